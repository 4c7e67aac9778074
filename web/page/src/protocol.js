// Decoding of the bridge's binary messages (web/README.md, "Protocol"). Little-endian, starting
// with a u32 kind. The decoded arrays are views into the message's ArrayBuffer: nothing is
// copied, and each message has a buffer of its own, so a view stays valid as long as it is kept.

export const KIND_ROBOT_POSE = 1;
export const KIND_MESH = 2;
export const KIND_SMPL_POSE = 3;

const utf8 = new TextDecoder('utf-8');

// A stream id is UTF-8, zero-padded to a multiple of 4 bytes.
function padded(length) {
  return (length + 3) & ~3;
}

function streamId(buffer, offset, length) {
  return utf8.decode(new Uint8Array(buffer, offset, length));
}

export class DecodeError extends Error {}

function need(buffer, bytes, what) {
  if (buffer.byteLength < bytes) {
    throw new DecodeError(`${what}: ${buffer.byteLength} bytes, expected ${bytes}`);
  }
}

// robot_pose (kind 1): u32 kind, u32 B, u32 frame, u32 L, f32 residual, stream id (padded),
// f32 [7 B] per body x y z qw qx qy qz.
function decodeRobotPose(buffer, view) {
  need(buffer, 20, 'robot_pose');
  const bodyCount = view.getUint32(4, true);
  const frame = view.getUint32(8, true);
  const idLength = view.getUint32(12, true);
  const residual = view.getFloat32(16, true);
  const dataOffset = 20 + padded(idLength);
  need(buffer, dataOffset + 28 * bodyCount, 'robot_pose');
  return {
    kind: KIND_ROBOT_POSE,
    bodyCount,
    frame,
    residual,
    stream: streamId(buffer, 20, idLength),
    bodies: new Float32Array(buffer, dataOffset, 7 * bodyCount),
  };
}

// mesh (kind 2): u32 kind, u32 mesh index, u32 V, u32 F, f32 [3 V], u32 [3 F].
function decodeMesh(buffer, view) {
  need(buffer, 16, 'mesh');
  const index = view.getUint32(4, true);
  const vertexCount = view.getUint32(8, true);
  const faceCount = view.getUint32(12, true);
  need(buffer, 16 + 12 * vertexCount + 12 * faceCount, 'mesh');
  return {
    kind: KIND_MESH,
    index,
    vertices: new Float32Array(buffer, 16, 3 * vertexCount),
    faces: new Uint32Array(buffer, 16 + 12 * vertexCount, 3 * faceCount),
  };
}

// smpl_pose (kind 3): u32 kind, u32 J, u32 frame, u32 L, u32 segment, stream id (padded),
// f32 [3 J] joint positions.
function decodeSmplPose(buffer, view) {
  need(buffer, 20, 'smpl_pose');
  const jointCount = view.getUint32(4, true);
  const frame = view.getUint32(8, true);
  const idLength = view.getUint32(12, true);
  const segment = view.getUint32(16, true);
  const dataOffset = 20 + padded(idLength);
  need(buffer, dataOffset + 12 * jointCount, 'smpl_pose');
  return {
    kind: KIND_SMPL_POSE,
    jointCount,
    frame,
    segment,
    stream: streamId(buffer, 20, idLength),
    joints: new Float32Array(buffer, dataOffset, 3 * jointCount),
  };
}

// Returns the decoded message, null for a kind this page does not know (a newer bridge), and
// throws DecodeError for a message too short for its own header.
export function decodeBinary(buffer) {
  need(buffer, 4, 'binary message');
  const view = new DataView(buffer);
  switch (view.getUint32(0, true)) {
    case KIND_ROBOT_POSE: return decodeRobotPose(buffer, view);
    case KIND_MESH: return decodeMesh(buffer, view);
    case KIND_SMPL_POSE: return decodeSmplPose(buffer, view);
    default: return null;
  }
}
