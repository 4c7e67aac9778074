// Which pairs of a robot's bodies must not touch: the one rule the IK keeps (retarget/ik/
// self_collision.h), the retargeting metrics count and the sim node judges. Bodies at least
// `min_tree_distance` apart in the kinematic tree (1 = parent and child, which share a joint and
// may touch), less the pairs a config excludes by name.
#pragma once

#include <mujoco/mujoco.h>

#include <string>
#include <utility>
#include <vector>

namespace kinema::retarget {

struct SelfCollisionRule {
  int min_tree_distance = 2;
  std::vector<std::pair<std::string, std::string>> exclude;  // body names
};

// Edges between two bodies of the model's tree (through their lowest common ancestor).
int TreeDistance(const mjModel& m, int body_a, int body_b);

class SelfCollisionPairs {
 public:
  SelfCollisionPairs() = default;
  // `bodies`: the robot's body ids (a scene's floor and props are not the robot). Throws
  // std::invalid_argument naming an excluded body the model lacks.
  SelfCollisionPairs(const mjModel& m, const std::vector<int>& bodies,
                     const SelfCollisionRule& rule);

  bool Counts(int body_a, int body_b) const {
    return counts_[static_cast<size_t>(body_a) * nbody_ + body_b] != 0;
  }

 private:
  int nbody_ = 0;
  std::vector<char> counts_;  // [nbody * nbody]
};

}  // namespace kinema::retarget
