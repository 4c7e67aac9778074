// The SMPL skeleton the robot follows: bones as line segments and joints as small spheres
// (one instanced mesh), beside the robot: shifted along world Y by the "skeleton offset".

import * as THREE from 'three';

const JOINT_RADIUS = 0.025;
const BONE_COLOR = 0xffa040;
const JOINT_COLOR = 0xffd090;

export class SkeletonView {
  constructor(scene) {
    this.group = new THREE.Group();
    this.group.name = 'smpl';
    this.group.position.y = 1.0;
    this.group.visible = false;
    scene.add(this.group);
    this.enabled = true;
    this.parents = [];
    this.bones = null;
    this.joints = null;
    this.matrix = new THREE.Matrix4();   // scratch for the joint instances
    this.shownFrame = null;              // the pose last drawn, to skip redrawing it
  }

  setOffset(metres) {
    this.group.position.y = metres;
  }

  setEnabled(on) {
    this.enabled = on;
    if (!on) this.group.visible = false;
  }

  // The joints' parents from `scene.smpl.parents` (-1 for the root).
  build(parents) {
    this.clear();
    this.parents = Array.isArray(parents) ? parents.slice() : [];
    const count = this.parents.length;
    if (count === 0) return;
    const boneCount = this.parents.filter((p) => p >= 0).length;
    const positions = new Float32Array(6 * boneCount);
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3)
      .setUsage(THREE.DynamicDrawUsage));
    this.bones = new THREE.LineSegments(geometry,
      new THREE.LineBasicMaterial({ color: BONE_COLOR }));
    this.bones.frustumCulled = false;   // its bounds change every frame
    this.group.add(this.bones);

    this.joints = new THREE.InstancedMesh(
      new THREE.SphereGeometry(JOINT_RADIUS, 8, 6),
      new THREE.MeshLambertMaterial({ color: JOINT_COLOR }),
      count);
    this.joints.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    this.joints.frustumCulled = false;
    this.group.add(this.joints);
    this.shownFrame = null;
  }

  // Draws an smpl_pose (or hides the skeleton for null). Allocates nothing.
  show(pose) {
    if (!this.enabled || !pose || !this.bones || pose.jointCount < this.parents.length) {
      this.group.visible = false;
      return;
    }
    this.group.visible = true;
    if (pose === this.shownFrame) return;
    this.shownFrame = pose;
    const joints = pose.joints;
    const attribute = this.bones.geometry.getAttribute('position');
    const lines = attribute.array;
    let k = 0;
    for (let j = 0; j < this.parents.length; ++j) {
      const p = this.parents[j];
      this.matrix.makeTranslation(joints[3 * j], joints[3 * j + 1], joints[3 * j + 2]);
      this.joints.setMatrixAt(j, this.matrix);
      if (p < 0) continue;
      lines[k++] = joints[3 * p]; lines[k++] = joints[3 * p + 1]; lines[k++] = joints[3 * p + 2];
      lines[k++] = joints[3 * j]; lines[k++] = joints[3 * j + 1]; lines[k++] = joints[3 * j + 2];
    }
    attribute.needsUpdate = true;
    this.joints.instanceMatrix.needsUpdate = true;
  }

  clear() {
    for (const object of [this.bones, this.joints]) {
      if (!object) continue;
      this.group.remove(object);
      object.geometry.dispose();
      object.material.dispose();
    }
    this.bones = null;
    this.joints = null;
    this.group.visible = false;
  }
}
