// The 3D view: renderer, camera and orbit controls, lights, floor, and the robot built from the
// `scene` message. Kinema's world is Z up: the camera's up is +Z and everything is placed in
// world coordinates as they come (no rotated root group).
//
// Speed matters more than looks: the G1's ~400k triangles must render at >= 20 fps with
// software WebGL. Hence one Mesh per geom with shared geometries and materials, Lambert
// shading, no antialiasing, pixel ratio 1, no floor plane, shadows off unless asked for, a
// render loop that allocates nothing, and reduced meshes (simplify.js) where WebGL runs on the
// CPU.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { reduceTriangles, simplifierReady } from './simplify.js';

const FIRST_HIDDEN_GROUP = 3;   // MuJoCo groups 0-2 are visual, the rest collision
const CAMERA_OFFSET = new THREE.Vector3(2.2, -2.2, 0.7);   // from the orbit target, initially
const LIGHT_OFFSET = new THREE.Vector3(2.0, -1.5, 4.0);    // from the root body
const Y_TO_Z = new THREE.Matrix4().makeRotationX(Math.PI / 2);
const GRID_HALF_EXTENT_M = 10;
const GRID_CELL_M = 0.5;

export class RobotView {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, powerPreference:
      'high-performance' });
    this.renderer.setPixelRatio(1);
    this.renderer.shadowMap.enabled = false;
    this.renderer.shadowMap.type = THREE.PCFShadowMap;

    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x30363e);

    this.camera = new THREE.PerspectiveCamera(45, 1, 0.05, 100);
    this.camera.up.set(0, 0, 1);   // before the controls: they take the up axis from the camera
    this.camera.position.set(0, 0, 0.75).add(CAMERA_OFFSET);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0, 0, 0.75);
    this.controls.enableDamping = false;
    this.controls.update();

    this.addLights();
    this.addFloor();

    this.robot = new THREE.Group();   // one child group per body, all in world coordinates
    this.robot.name = 'robot';
    this.scene.add(this.robot);
    this.bodies = [];                 // THREE.Group per scene body
    this.geomMeshes = [];             // {mesh, group, loaded}
    this.meshGeometries = [];         // per scene mesh {full, reduced, vertices, faces}
    this.meshUsers = [];              // per scene mesh: the geom entries drawing it
    this.ownedGeometries = [];
    this.materials = new Map();       // rgba key -> material
    this.rootBody = 0;

    this.followRoot = true;
    this.showCollision = false;
    this.detail = 'full';             // 'full' or 'reduced' meshes
    this.rootPosition = new THREE.Vector3(0, 0, 0.75);
    this.hasRoot = false;
    this.delta = new THREE.Vector3();   // scratch for the follow camera

    // The canvas's size is watched rather than read every frame: reading it would force a
    // layout after each DOM change of the other panels.
    this.resized = true;
    new ResizeObserver(() => { this.resized = true; }).observe(canvas);
  }

  addLights() {
    const hemisphere = new THREE.HemisphereLight(0xdde8ff, 0x50463c, 2.0);
    hemisphere.position.set(0, 0, 1);   // sky is +Z
    this.scene.add(hemisphere);

    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.castShadow = false;
    sun.shadow.mapSize.set(1024, 1024);
    const box = sun.shadow.camera;
    box.left = -2.5; box.right = 2.5; box.top = 2.5; box.bottom = -2.5;
    box.near = 0.5; box.far = 12;
    sun.shadow.bias = -0.0005;
    sun.position.copy(LIGHT_OFFSET);
    this.scene.add(sun);
    this.scene.add(sun.target);   // the target moves with the robot: it must be in the scene
    this.sun = sun;
  }

  addFloor() {
    // A grid at z = 0 on the background, as in RViz: a filled floor plane would cover most of
    // the pixels, and software WebGL pays per pixel. The grid moves with the robot in whole
    // metres (it looks endless and stays on the world's metres). With shadows on, a
    // shadow-only plane darkens the background where the robot shades it.
    this.grid = makeGrid(GRID_HALF_EXTENT_M, GRID_CELL_M);
    this.scene.add(this.grid);

    this.shadowFloor = new THREE.Mesh(
      new THREE.PlaneGeometry(2 * GRID_HALF_EXTENT_M, 2 * GRID_HALF_EXTENT_M),
      new THREE.ShadowMaterial({ opacity: 0.4 }));
    this.shadowFloor.name = 'floor shadows';
    this.shadowFloor.receiveShadow = true;
    this.shadowFloor.visible = false;
    this.grid.add(this.shadowFloor);

    // World axes at the origin: x red, y green, z blue.
    const axes = new THREE.AxesHelper(0.3);
    axes.position.z = 0.002;   // above the grid
    this.scene.add(axes);
  }

  // Sizes the drawing buffer to the canvas's CSS size (pixel ratio 1) after it changed.
  fitToCanvas() {
    if (!this.resized) return;
    this.resized = false;
    const width = Math.max(1, this.canvas.clientWidth);
    const height = Math.max(1, this.canvas.clientHeight);
    this.renderer.setSize(width, height, false);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
  }

  setShadows(on) {
    this.renderer.shadowMap.enabled = on;
    this.sun.castShadow = on;
    this.shadowFloor.visible = on;
    // Materials compile with or without shadow code: they must be rebuilt.
    this.scene.traverse((object) => {
      if (object.material) object.material.needsUpdate = true;
    });
  }

  setCollisionVisible(on) {
    this.showCollision = on;
    for (const entry of this.geomMeshes) this.updateVisibility(entry);
  }

  updateVisibility(entry) {
    entry.mesh.visible = entry.loaded && (entry.group < FIRST_HIDDEN_GROUP || this.showCollision);
  }

  // Drops the current robot and builds the one of a `scene` message. Meshes stay empty (and
  // hidden) until their `mesh` messages arrive.
  build(sceneMessage) {
    this.clearRobot();
    const bodies = sceneMessage.bodies || [];
    for (let i = 0; i < bodies.length; ++i) {
      const group = new THREE.Group();
      group.name = bodies[i].name;
      this.robot.add(group);   // flat: poses are world poses, not relative to the parent
      this.bodies.push(group);
    }
    const meshes = sceneMessage.meshes || [];
    for (let i = 0; i < meshes.length; ++i) {
      const full = new THREE.BufferGeometry();
      const { vertices, faces } = meshes[i];
      this.meshGeometries.push({ full, reduced: null, vertices, faces });
      this.ownedGeometries.push(full);
      this.meshUsers.push([]);
    }
    const primitives = new Map();   // shared geometries of equal primitives
    for (const geom of sceneMessage.geoms || []) this.addGeom(geom, primitives);
    const root = sceneMessage.root_body;
    this.rootBody = Number.isInteger(root) && root >= 0 && root < bodies.length ? root : 0;
    this.hasRoot = false;
    this.robot.visible = false;   // until a pose places the bodies (all at the origin now)
  }

  addGeom(geom, primitives) {
    const body = this.bodies[geom.body];
    if (!body || !geom.rgba || geom.rgba[3] <= 0) return;
    let geometry;
    let loaded = true;
    if (geom.type === 'mesh') {
      const versions = this.meshGeometries[geom.mesh];
      if (!versions) return;
      geometry = versions.full;   // empty until its `mesh` message
      loaded = false;
    } else {
      geometry = this.primitive(geom.type, geom.size, primitives);
      if (!geometry) return;
    }
    const mesh = new THREE.Mesh(geometry, this.material(geom.rgba));
    mesh.castShadow = true;   // only the floor receives: no shadow acne on the robot
    const [px, py, pz] = geom.pos;
    const [qw, qx, qy, qz] = geom.quat;   // MuJoCo's order; THREE.Quaternion is (x, y, z, w)
    mesh.position.set(px, py, pz);
    mesh.quaternion.set(qx, qy, qz, qw);
    if (geom.type === 'ellipsoid') mesh.scale.set(geom.size[0], geom.size[1], geom.size[2]);
    body.add(mesh);
    const entry = { mesh, group: geom.group, loaded };
    this.geomMeshes.push(entry);
    if (geom.type === 'mesh') this.meshUsers[geom.mesh].push(entry);
    this.updateVisibility(entry);
  }

  // A primitive's geometry in MuJoCo's conventions (sizes, local Z as the long axis).
  primitive(type, size, cache) {
    const key = type + ':' + size.join(',');
    if (cache.has(key)) return cache.get(key);
    let geometry = null;
    switch (type) {
      case 'sphere':
        geometry = new THREE.SphereGeometry(size[0], 16, 12);
        break;
      case 'ellipsoid':   // a unit sphere, scaled by the mesh
        geometry = new THREE.SphereGeometry(1, 16, 12);
        break;
      case 'capsule':     // three's capsule runs along Y, MuJoCo's along Z
        geometry = new THREE.CapsuleGeometry(size[0], 2 * size[1], 6, 12).applyMatrix4(Y_TO_Z);
        break;
      case 'cylinder':
        geometry = new THREE.CylinderGeometry(size[0], size[0], 2 * size[1], 16)
          .applyMatrix4(Y_TO_Z);
        break;
      case 'box':
        geometry = new THREE.BoxGeometry(2 * size[0], 2 * size[1], 2 * size[2]);
        break;
      case 'plane':       // a finite plane as a thin slab; an infinite one (size 0) is skipped
        if (size[0] > 0 && size[1] > 0) {
          geometry = new THREE.BoxGeometry(2 * size[0], 2 * size[1], 0.002);
        }
        break;
      default:            // hfield and anything newer: not drawn
        break;
    }
    if (geometry) this.ownedGeometries.push(geometry);
    cache.set(key, geometry);
    return geometry;
  }

  material(rgba) {
    const key = rgba.join(',');
    let material = this.materials.get(key);
    if (!material) {
      const transparent = rgba[3] < 1;
      material = new THREE.MeshLambertMaterial({
        color: new THREE.Color().setRGB(rgba[0], rgba[1], rgba[2], THREE.SRGBColorSpace),
        transparent,
        opacity: rgba[3],
        depthWrite: !transparent,
      });
      this.materials.set(key, material);
    }
    return material;
  }

  // A `mesh` message: fills the geometry of that mesh and shows the geoms that use it; the
  // reduced version follows as soon as the simplifier is ready (at once, normally). Returns
  // why it was not used ('' when it was).
  setMesh(mesh) {
    const versions = this.meshGeometries[mesh.index];
    if (!versions) return 'the scene has no such mesh';
    // An index past the vertices would make WebGL fail every draw (and say so in the console).
    const vertexCount = mesh.vertices.length / 3;
    const faces = mesh.faces;
    if (vertexCount !== versions.vertices || faces.length !== 3 * versions.faces) {
      return `${vertexCount} vertices and ${faces.length / 3} faces, the scene said `
        + `${versions.vertices} and ${versions.faces}`;
    }
    for (let i = 0; i < faces.length; ++i) {
      if (faces[i] >= vertexCount) return `face index ${faces[i]} of ${vertexCount} vertices`;
    }
    const position = new THREE.BufferAttribute(mesh.vertices, 3);
    fillGeometry(versions.full, position, mesh.faces);
    versions.reduced = null;
    for (const entry of this.meshUsers[mesh.index]) {
      entry.loaded = true;
      this.useDetail(entry, versions);
      this.updateVisibility(entry);
    }
    simplifierReady.then(() => {
      if (this.meshGeometries[mesh.index] !== versions) return;   // another scene since
      // The same vertices (one buffer on the GPU), fewer triangles, their own normals.
      versions.reduced = fillGeometry(new THREE.BufferGeometry(), position,
        reduceTriangles(mesh.vertices, mesh.faces));
      this.ownedGeometries.push(versions.reduced);
      for (const entry of this.meshUsers[mesh.index]) this.useDetail(entry, versions);
    }, () => {});   // no WebAssembly: the full meshes only
    return '';
  }

  // 'full' or 'reduced' meshes from now on.
  setDetail(detail) {
    this.detail = detail;
    this.meshUsers.forEach((entries, i) => {
      for (const entry of entries) this.useDetail(entry, this.meshGeometries[i]);
    });
  }

  useDetail(entry, versions) {
    if (!entry.loaded) return;
    entry.mesh.geometry = this.detail === 'reduced' && versions.reduced ? versions.reduced
      : versions.full;
  }

  // Triangles of the loaded meshes' visual geoms, at each detail.
  meshTriangles() {
    const count = { full: 0, reduced: 0 };
    this.meshUsers.forEach((entries, i) => {
      const { full, reduced } = this.meshGeometries[i];
      for (const entry of entries) {
        if (!entry.loaded || entry.group >= FIRST_HIDDEN_GROUP) continue;
        count.full += full.index.count / 3;
        count.reduced += (reduced || full).index.count / 3;
      }
    });
    return count;
  }

  // Whether WebGL runs on the CPU (SwiftShader, llvmpipe): then the reduced meshes are the
  // default. Chrome names the real renderer only through the debug extension; Firefox in
  // RENDERER (and warns about the extension, so it is asked only when needed).
  isSoftwareRenderer() {
    const gl = this.renderer.getContext();
    let name = String(gl.getParameter(gl.RENDERER));
    if (/^WebKit WebGL$/i.test(name)) {
      const info = gl.getExtension('WEBGL_debug_renderer_info');
      if (info) name = String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL));
    }
    return /swiftshader|llvmpipe|softpipe|software/i.test(name);
  }

  // A robot_pose's bodies (x y z qw qx qy qz per body, world) onto the body groups.
  applyPose(pose) {
    const data = pose.bodies;
    const count = Math.min(pose.bodyCount, this.bodies.length);
    for (let i = 0; i < count; ++i) {
      const o = 7 * i;
      const group = this.bodies[i];
      group.position.set(data[o], data[o + 1], data[o + 2]);
      group.quaternion.set(data[o + 4], data[o + 5], data[o + 6], data[o + 3]);
    }
    this.robot.visible = true;
    if (this.rootBody < count) {
      const o = 7 * this.rootBody;
      this.rootPosition.set(data[o], data[o + 1], data[o + 2]);
      this.hasRoot = true;
    }
  }

  // Moves the orbit target (and the camera with it, keeping the view) to the root body.
  follow() {
    if (!this.followRoot || !this.hasRoot) return;
    this.delta.subVectors(this.rootPosition, this.controls.target);
    if (this.delta.lengthSq() === 0) return;
    this.controls.target.add(this.delta);
    this.camera.position.add(this.delta);
  }

  render() {
    this.fitToCanvas();
    this.follow();
    this.controls.update();
    this.grid.position.set(Math.round(this.rootPosition.x), Math.round(this.rootPosition.y), 0);
    // The sun (and its shadow box) stays over the robot.
    this.sun.target.position.copy(this.rootPosition);
    this.sun.position.copy(this.rootPosition).add(LIGHT_OFFSET);
    this.renderer.render(this.scene, this.camera);
  }

  triangles() {
    return this.renderer.info.render.triangles;
  }

  clearRobot() {
    for (const body of this.bodies) this.robot.remove(body);
    for (const geometry of this.ownedGeometries) geometry.dispose();
    for (const material of this.materials.values()) material.dispose();
    this.bodies = [];
    this.geomMeshes = [];
    this.meshGeometries = [];
    this.meshUsers = [];
    this.ownedGeometries = [];
    this.materials.clear();
  }
}

// The floor grid in the XY plane: lines every `cell`, brighter on whole metres, each line cut
// into cell-long segments. (SwiftShader drops a whole line that crosses the camera's near
// plane, so long lines vanish exactly where the grid is closest.)
function makeGrid(halfExtent, cell) {
  const cells = Math.round(2 * halfExtent / cell);
  const positions = [];
  const colors = [];
  const minor = new THREE.Color(0x454d57);
  const major = new THREE.Color(0x66707c);
  for (let i = 0; i <= cells; ++i) {
    const across = -halfExtent + i * cell;
    const color = Math.abs(across - Math.round(across)) < 1e-6 ? major : minor;
    for (let j = 0; j < cells; ++j) {
      const from = -halfExtent + j * cell;
      const to = from + cell;
      positions.push(from, across, 0, to, across, 0, across, from, 0, across, to, 0);
      for (let k = 0; k < 4; ++k) colors.push(color.r, color.g, color.b);
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
  geometry.setAttribute('color', new THREE.Float32BufferAttribute(colors, 3));
  const grid = new THREE.LineSegments(geometry,
    new THREE.LineBasicMaterial({ vertexColors: true }));
  grid.name = 'floor grid';
  return grid;
}

// Positions (a BufferAttribute, maybe shared) and triangles (u32) into a geometry, with
// 16-bit indices when they fit: half the index memory for the rasterizer to read.
function fillGeometry(geometry, position, triangles) {
  const index = position.count <= 65535 ? new Uint16Array(triangles) : triangles;
  geometry.setAttribute('position', position);
  geometry.setIndex(new THREE.BufferAttribute(index, 1));
  geometry.computeVertexNormals();
  geometry.computeBoundingSphere();
  return geometry;
}
