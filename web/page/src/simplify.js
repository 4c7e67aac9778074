// Reduced meshes for software WebGL. SwiftShader draws a few million triangles a second on two
// cores, and the time goes per triangle, not into shading: the G1's ~400k triangles give
// ~8 fps whatever the material. Its CAD meshes spend most of their triangles on tiny fillets;
// meshoptimizer's edge-collapse simplifier with an absolute error of one millimetre keeps
// ~7% of them (~26k), which looks the same from a metre away, and gives ~30 fps.

import { MeshoptSimplifier } from 'meshoptimizer/meshopt_simplifier.js';

export const REDUCED_ERROR_M = 0.001;

// Resolves when the simplifier (WebAssembly) is ready; rejects where it cannot run.
export const simplifierReady = MeshoptSimplifier.supported
  ? MeshoptSimplifier.ready
  : Promise.reject(new Error('no WebAssembly'));
// Nobody may be waiting yet: an unsupported simplifier must not be an unhandled rejection.
simplifierReady.catch(() => {});

// The reduced triangle list (indices into the same vertices) of a mesh: Uint32Array.
export function reduceTriangles(positions, indices) {
  const [reduced] = MeshoptSimplifier.simplify(indices, positions, 3, 0, REDUCED_ERROR_M,
    ['ErrorAbsolute']);
  return reduced;
}
