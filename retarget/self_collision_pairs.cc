#include "retarget/self_collision_pairs.h"

#include <stdexcept>

namespace kinema::retarget {
namespace {

int Depth(const mjModel& m, int body) {
  int depth = 0;
  for (; body > 0; body = m.body_parentid[body]) ++depth;
  return depth;
}

}  // namespace

int TreeDistance(const mjModel& m, int body_a, int body_b) {
  int depth_a = Depth(m, body_a), depth_b = Depth(m, body_b);
  int distance = 0;
  while (body_a != body_b) {
    if (depth_a >= depth_b) {
      body_a = m.body_parentid[body_a];
      --depth_a;
    } else {
      body_b = m.body_parentid[body_b];
      --depth_b;
    }
    ++distance;
  }
  return distance;
}

SelfCollisionPairs::SelfCollisionPairs(const mjModel& m, const std::vector<int>& bodies,
                                       const SelfCollisionRule& rule)
    : nbody_(m.nbody), counts_(static_cast<size_t>(m.nbody) * m.nbody, 0) {
  for (int a : bodies) {
    for (int b : bodies) {
      if (a != b && TreeDistance(m, a, b) >= rule.min_tree_distance) {
        counts_[static_cast<size_t>(a) * nbody_ + b] = 1;
      }
    }
  }
  for (const auto& [first, second] : rule.exclude) {
    const int a = mj_name2id(&m, mjOBJ_BODY, first.c_str());
    const int b = mj_name2id(&m, mjOBJ_BODY, second.c_str());
    if (a < 0 || b < 0) {
      throw std::invalid_argument("\"" + (a < 0 ? first : second) + "\" is not a body");
    }
    counts_[static_cast<size_t>(a) * nbody_ + b] = 0;
    counts_[static_cast<size_t>(b) * nbody_ + a] = 0;
  }
}

}  // namespace kinema::retarget
