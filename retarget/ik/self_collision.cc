#include "retarget/ik/self_collision.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <utility>

namespace kinema::retarget {
namespace {

bool CanCollide(const mjModel& m, int g1, int g2) {
  return (m.geom_contype[g1] & m.geom_conaffinity[g2]) != 0 ||
         (m.geom_contype[g2] & m.geom_conaffinity[g1]) != 0;
}

bool Excluded(const mjModel& m, int body1, int body2) {
  const int signature = (std::min(body1, body2) << 16) + std::max(body1, body2);
  for (int i = 0; i < m.nexclude; ++i) {
    if (m.exclude_signature[i] == signature) return true;
  }
  return false;
}

// The geom's bounding box in its frame: its mesh's vertices (a mesh geom's frame is the mesh's),
// or the primitive's extent.
GeomBox BoundingBox(const mjModel& m, int g) {
  GeomBox box;
  const mjtNum* size = m.geom_size + 3 * g;
  switch (m.geom_type[g]) {
    case mjGEOM_SPHERE:
      box.half.setConstant(size[0]);
      break;
    case mjGEOM_CAPSULE:
      box.half = Eigen::Vector3d(size[0], size[0], size[1] + size[0]);
      break;
    case mjGEOM_CYLINDER:
      box.half = Eigen::Vector3d(size[0], size[0], size[1]);
      break;
    case mjGEOM_BOX:
    case mjGEOM_ELLIPSOID:
      box.half = Eigen::Vector3d(size[0], size[1], size[2]);
      break;
    case mjGEOM_MESH: {
      const int mesh = m.geom_dataid[g];
      const float* vertices = m.mesh_vert + 3 * m.mesh_vertadr[mesh];
      Eigen::Vector3d low = Eigen::Vector3d::Constant(INFINITY);
      Eigen::Vector3d high = -low;
      for (int v = 0; v < m.mesh_vertnum[mesh]; ++v) {
        const Eigen::Vector3d p(vertices[3 * v], vertices[3 * v + 1], vertices[3 * v + 2]);
        low = low.cwiseMin(p);
        high = high.cwiseMax(p);
      }
      box.centre = (low + high) / 2.0;
      box.half = (high - low) / 2.0;
      break;
    }
    default:  // planes and height fields: unbounded, every pair goes to the narrow phase
      box.half.setConstant(INFINITY);
  }
  return box;
}

// Whether the two geoms' boxes, the first grown by `margin`, overlap: the separating-axis test
// on the 15 axes of two oriented boxes.
bool BoxesWithin(const GeomBox& a, const mjtNum* pos_a, const mjtNum* mat_a, const GeomBox& b,
                 const mjtNum* pos_b, const mjtNum* mat_b, double margin) {
  using Matrix = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  const Eigen::Map<const Matrix> ra(mat_a), rb(mat_b);
  const Eigen::Vector3d ca = Eigen::Map<const Eigen::Vector3d>(pos_a) + ra * a.centre;
  const Eigen::Vector3d cb = Eigen::Map<const Eigen::Vector3d>(pos_b) + rb * b.centre;
  const Eigen::Vector3d ha = a.half.array() + margin;
  const Eigen::Vector3d& hb = b.half;
  if (!ha.allFinite() || !hb.allFinite()) return true;
  const Matrix r = ra.transpose() * rb;                  // b's axes in a's frame
  const Matrix abs_r = r.cwiseAbs().array() + 1e-9;      // parallel edges
  const Eigen::Vector3d t = ra.transpose() * (cb - ca);  // in a's frame
  for (int i = 0; i < 3; ++i) {
    if (std::abs(t[i]) > ha[i] + abs_r.row(i).dot(hb)) return false;
  }
  for (int j = 0; j < 3; ++j) {
    if (std::abs(t.dot(r.col(j))) > abs_r.col(j).dot(ha) + hb[j]) return false;
  }
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double distance = std::abs(t[i2] * r(i1, j) - t[i1] * r(i2, j));
      const double extent = ha[i1] * abs_r(i2, j) + ha[i2] * abs_r(i1, j) + hb[j1] * abs_r(i, j2) +
                            hb[j2] * abs_r(i, j1);
      if (distance > extent) return false;
    }
  }
  return true;
}

// A world point in the body's frame.
Eigen::Vector3d BodyPoint(const mjData& d, int body, const Eigen::Vector3d& world) {
  using Matrix = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  const Eigen::Map<const Matrix> rotation(d.xmat + 9 * body);
  return rotation.transpose() * (world - Eigen::Map<const Eigen::Vector3d>(d.xpos + 3 * body));
}

}  // namespace

SelfCollisionGeoms::SelfCollisionGeoms(const mjModel& m, const SelfCollisionPairs& bodies) {
  boxes_.reserve(m.ngeom);
  for (int g = 0; g < m.ngeom; ++g) boxes_.push_back(BoundingBox(m, g));
  for (int a = 0; a < m.ngeom; ++a) {
    for (int b = a + 1; b < m.ngeom; ++b) {
      const int body_a = m.geom_bodyid[a], body_b = m.geom_bodyid[b];
      if (!bodies.Counts(body_a, body_b) || !CanCollide(m, a, b) || Excluded(m, body_a, body_b)) {
        continue;
      }
      SelfCollisionGeomPair pair{a, b, body_a, body_b, nullptr};
      if (m.geom_type[a] > m.geom_type[b]) {
        std::swap(pair.geom1, pair.geom2);
        std::swap(pair.body1, pair.body2);
      }
      pair.collide = mjCOLLISIONFUNC[m.geom_type[pair.geom1]][m.geom_type[pair.geom2]];
      if (pair.collide != nullptr) pairs_.push_back(pair);
    }
  }
}

int SelfCollisionGeoms::FindNear(const mjModel& m, const mjData& d, double activation,
                                 mjContact* scratch, std::vector<NearContact>* near) const {
  const int capacity = static_cast<int>(near->size());
  int count = 0;
  int farthest = 0;  // index in `near` of the farthest kept contact once it is full
  for (const SelfCollisionGeomPair& pair : pairs_) {
    const Eigen::Map<const Eigen::Vector3d> centre1(d.geom_xpos + 3 * pair.geom1);
    const Eigen::Map<const Eigen::Vector3d> centre2(d.geom_xpos + 3 * pair.geom2);
    const double reach = m.geom_rbound[pair.geom1] + m.geom_rbound[pair.geom2] + activation;
    if ((centre1 - centre2).squaredNorm() > reach * reach) continue;
    if (!BoxesWithin(boxes_[pair.geom1], d.geom_xpos + 3 * pair.geom1, d.geom_xmat + 9 * pair.geom1,
                     boxes_[pair.geom2], d.geom_xpos + 3 * pair.geom2, d.geom_xmat + 9 * pair.geom2,
                     activation)) {
      continue;
    }
    const int found = pair.collide(&m, &d, scratch, pair.geom1, pair.geom2, activation);
    for (int i = 0; i < found; ++i) {
      const mjContact& c = scratch[i];
      if (!(c.dist < activation)) continue;
      NearContact* slot = nullptr;
      if (count < capacity) {
        slot = &(*near)[count++];
      } else if (c.dist < (*near)[farthest].distance) {
        slot = &(*near)[farthest];
      } else {
        continue;
      }
      const Eigen::Vector3d point(c.pos[0], c.pos[1], c.pos[2]);
      const Eigen::Vector3d normal(c.frame[0], c.frame[1], c.frame[2]);
      slot->distance = c.dist;
      slot->normal = normal;
      slot->body1 = pair.body1;
      slot->body2 = pair.body2;
      slot->point1 = BodyPoint(d, pair.body1, point - 0.5 * c.dist * normal);
      slot->point2 = BodyPoint(d, pair.body2, point + 0.5 * c.dist * normal);
      if (count == capacity) {
        farthest = 0;
        for (int k = 1; k < count; ++k) {
          if ((*near)[k].distance > (*near)[farthest].distance) farthest = k;
        }
      }
    }
  }
  return count;
}

}  // namespace kinema::retarget
