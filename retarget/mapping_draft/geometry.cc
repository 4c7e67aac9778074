#include "retarget/mapping_draft/geometry.h"

#include <algorithm>
#include <cmath>

namespace kinema::mapping_draft {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

struct Placed {
  Vector3d centre;
  Matrix3d rotation;  // columns: the geom's axes in the world
  Vector3d size;      // MuJoCo geom_size
};

Placed PlaceOf(const mjModel& m, const mjData& d, int g) {
  return {Vector3d(d.geom_xpos + 3 * g), RowMajor(d.geom_xmat + 9 * g),
          Vector3d(m.geom_size + 3 * g)};
}

// A mesh geom's vertices in the world (compiled meshes are in the geom's frame).
std::vector<Vector3d> MeshVertices(const mjModel& m, const mjData& d, int g) {
  std::vector<Vector3d> vertices;
  const int mesh = m.geom_dataid[g];
  if (mesh < 0) return vertices;
  const Placed p = PlaceOf(m, d, g);
  const float* v = m.mesh_vert + 3 * m.mesh_vertadr[mesh];
  vertices.reserve(m.mesh_vertnum[mesh]);
  for (int i = 0; i < m.mesh_vertnum[mesh]; ++i) {
    vertices.push_back(p.centre + p.rotation * Vector3d(v[3 * i], v[3 * i + 1], v[3 * i + 2]));
  }
  return vertices;
}

template <typename Visit>
void ForCollisionGeoms(const mjModel& m, int body, Visit visit) {
  for (int g = m.body_geomadr[body]; g >= 0 && g < m.body_geomadr[body] + m.body_geomnum[body];
       ++g) {
    if (IsCollisionGeom(m, g)) visit(g);
  }
}

}  // namespace

Matrix3d RowMajor(const double* m) {
  Matrix3d r;
  r << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  return r;
}

bool IsCollisionGeom(const mjModel& m, int geom) {
  return m.geom_contype[geom] != 0 || m.geom_conaffinity[geom] != 0;
}

double GeomExtent(const mjModel& m, const mjData& d, int g, const Vector3d& dir) {
  const Placed p = PlaceOf(m, d, g);
  const double c = p.centre.dot(dir);
  const Vector3d local = p.rotation.transpose() * dir;  // the direction in the geom's axes
  switch (m.geom_type[g]) {
    case mjGEOM_SPHERE:
      return c + p.size[0];
    case mjGEOM_CAPSULE:
      return c + std::abs(local.z()) * p.size[1] + p.size[0];
    case mjGEOM_CYLINDER:
      return c + std::abs(local.z()) * p.size[1] +
             p.size[0] * std::sqrt(std::max(0.0, 1.0 - local.z() * local.z()));
    case mjGEOM_BOX:
      return c + local.cwiseAbs().dot(p.size);
    case mjGEOM_ELLIPSOID:
      return c + local.cwiseProduct(p.size).norm();
    case mjGEOM_MESH: {
      double extent = -INFINITY;
      for (const Vector3d& v : MeshVertices(m, d, g)) extent = std::max(extent, v.dot(dir));
      return extent;
    }
    default:
      return -INFINITY;
  }
}

double BodyExtent(const mjModel& m, const mjData& d, int body, const Vector3d& dir) {
  double extent = -INFINITY;
  ForCollisionGeoms(m, body, [&](int g) { extent = std::max(extent, GeomExtent(m, d, g, dir)); });
  return extent;
}

std::vector<Vector3d> SolePoints(const mjModel& m, const mjData& d, int body, double tolerance) {
  const Vector3d down(0, 0, -1);
  std::vector<Vector3d> points;
  ForCollisionGeoms(m, body, [&](int g) {
    const Placed p = PlaceOf(m, d, g);
    const Vector3d axis = p.rotation.col(2);
    switch (m.geom_type[g]) {
      case mjGEOM_SPHERE:
        points.push_back(p.centre + p.size[0] * down);
        break;
      case mjGEOM_CAPSULE:
        for (double end : {-1.0, 1.0}) {
          points.push_back(p.centre + end * p.size[1] * axis + p.size[0] * down);
        }
        break;
      case mjGEOM_CYLINDER: {
        // The rim's lowest point at each end; a standing cylinder's whole rim, sampled.
        const Vector3d across = down - down.dot(axis) * axis;
        for (double end : {-1.0, 1.0}) {
          const Vector3d e = p.centre + end * p.size[1] * axis;
          if (across.norm() > 1e-6) {
            points.push_back(e + p.size[0] * across.normalized());
          } else {
            for (int k = 0; k < 16; ++k) {
              const double a = 2 * M_PI * k / 16;
              points.push_back(e + p.size[0] * (std::cos(a) * p.rotation.col(0) +
                                                std::sin(a) * p.rotation.col(1)));
            }
          }
        }
        break;
      }
      case mjGEOM_BOX:
        for (int k = 0; k < 8; ++k) {
          const Vector3d corner((k & 1 ? 1 : -1) * p.size[0], (k & 2 ? 1 : -1) * p.size[1],
                                (k & 4 ? 1 : -1) * p.size[2]);
          points.push_back(p.centre + p.rotation * corner);
        }
        break;
      case mjGEOM_ELLIPSOID: {
        // The lowest point of x^T S^-2 x = 1 in the direction `down`: S^2 n / |S n|.
        const Vector3d n = p.rotation.transpose() * down;
        const Vector3d s2n = p.size.cwiseProduct(p.size).cwiseProduct(n);
        points.push_back(p.centre + p.rotation * (s2n / p.size.cwiseProduct(n).norm()));
        break;
      }
      case mjGEOM_MESH: {
        const std::vector<Vector3d> vertices = MeshVertices(m, d, g);
        points.insert(points.end(), vertices.begin(), vertices.end());
        break;
      }
      default:
        break;
    }
  });
  if (points.empty()) return points;
  double lowest = INFINITY;
  for (const Vector3d& q : points) lowest = std::min(lowest, q.z());
  points.erase(std::remove_if(points.begin(), points.end(),
                              [&](const Vector3d& q) { return q.z() > lowest + tolerance; }),
               points.end());
  return points;
}

bool DistalPoint(const mjModel& m, const mjData& d, int body, const Vector3d& dir,
                 Vector3d* point) {
  int far = -1;
  double reach = -INFINITY;
  ForCollisionGeoms(m, body, [&](int g) {
    const double e = GeomExtent(m, d, g, dir);
    if (std::isfinite(e) && e > reach) {
      reach = e;
      far = g;
    }
  });
  if (far < 0) return false;
  // Its half thickness across `dir`: the smaller of its reaches along two directions across.
  const Vector3d a = dir.unitOrthogonal(), b = dir.cross(a);
  const Vector3d c(d.geom_xpos + 3 * far);
  double half = INFINITY;
  for (const Vector3d& across : {a, b}) {
    half = std::min(half, 0.5 * (GeomExtent(m, d, far, across) + GeomExtent(m, d, far, -across)));
  }
  *point = c + (reach - c.dot(dir) - half) * dir;
  return true;
}

}  // namespace kinema::mapping_draft
