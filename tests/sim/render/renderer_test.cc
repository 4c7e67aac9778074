#include "sim/render/renderer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/sim/g1_motions.h"

namespace kinema::sim {
namespace {

constexpr int kWidth = 160, kHeight = 120;

class RendererTest : public ::testing::Test {
 protected:
  RendererTest() : robot_(testing::LoadG1()) {}

  std::vector<double> Qpos(const MotionFrame& f) {
    std::vector<double> q(robot_.nq());
    FrameConverter(robot_).ToQpos(f.root_position.data(), f.root_quaternion.data(), f.joints.data(),
                                  f.joints.size(), q.data());
    return q;
  }
  // The pixel box of the robot's body origins and a head-top point, as the renderer projects
  // them, grown by a margin.
  void RobotBox(Renderer& renderer, const std::vector<double>& qpos, int box[4]) {
    retarget::UniqueMjData d = retarget::MakeData(robot_.model());
    std::copy(qpos.begin(), qpos.end(), d->qpos);
    mj_kinematics(&robot_.model(), d.get());
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (int b : robot_.robot_bodies()) {
      double p[3] = {d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]};
      double x, y;
      ASSERT_TRUE(renderer.Project(p, &x, &y));
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
    box[0] = static_cast<int>(x0) - 3, box[1] = static_cast<int>(y0) - 6;
    box[2] = static_cast<int>(x1) + 3, box[3] = static_cast<int>(y1) + 3;
  }
  static double MeanDifference(const Image& a, const Image& b, const int box[4], bool inside) {
    double sum = 0;
    int n = 0;
    for (int y = 0; y < a.height(); ++y) {
      for (int x = 0; x < a.width(); ++x) {
        const bool in = x >= box[0] && x <= box[2] && y >= box[1] && y <= box[3];
        if (in != inside) continue;
        const Rgb p = a.At(x, y), q = b.At(x, y);
        sum += std::abs(p.r - q.r) + std::abs(p.g - q.g) + std::abs(p.b - q.b);
        ++n;
      }
    }
    return n > 0 ? sum / n : 0.0;
  }

  SimRobot robot_;
};

TEST_F(RendererTest, CreatesAHeadlessEglContext) {
  // No X: the device platform. Failing here means no picture can be made on this machine.
  Renderer renderer(robot_.model(), robot_.settings().render, kWidth, kHeight);
  EXPECT_NE(renderer.description().find("EGL"), std::string::npos) << renderer.description();
  EXPECT_NE(renderer.description().find("OpenGL"), std::string::npos) << renderer.description();
}

TEST_F(RendererTest, ARenderedFrameShowsTheRobotWhereItIsProjected) {
  Renderer renderer(robot_.model(), robot_.settings().render, kWidth, kHeight);
  const std::vector<double> stand = Qpos(testing::StandFrame(robot_));
  const CameraView view = FollowCamera(robot_.settings().render, stand.data(), robot_.root_qpos());
  const Image with_robot = renderer.Render(stand.data(), view, kWidth, kHeight);
  int box[4];
  RobotBox(renderer, stand, box);
  // The robot's box lies inside the image and covers a fair part of it.
  EXPECT_GE(box[0], 0);
  EXPECT_LT(box[2], kWidth);
  EXPECT_GT(box[3] - box[1], kHeight / 4);
  // The same view with the robot far away: only the floor and sky remain.
  std::vector<double> away = stand;
  away[robot_.root_qpos()] += 100.0;
  const Image empty = renderer.Render(away.data(), view, kWidth, kHeight);
  // Non-empty: the picture has structure (sky gradient, floor, robot), not one colour.
  double mean = 0, var = 0;
  for (size_t i = 0; i < with_robot.size_bytes(); ++i) mean += with_robot.data()[i];
  mean /= with_robot.size_bytes();
  for (size_t i = 0; i < with_robot.size_bytes(); ++i) {
    var += (with_robot.data()[i] - mean) * (with_robot.data()[i] - mean);
  }
  EXPECT_GT(std::sqrt(var / with_robot.size_bytes()), 10.0);
  // Inside the robot's box the pictures differ a lot; outside, hardly (reflections, shading).
  const double inside = MeanDifference(with_robot, empty, box, true);
  const double outside = MeanDifference(with_robot, empty, box, false);
  EXPECT_GT(inside, 30.0) << "box " << box[0] << "," << box[1] << " " << box[2] << "," << box[3];
  EXPECT_LT(outside, 6.0);
  EXPECT_GT(inside, 5 * outside);
}

TEST_F(RendererTest, TheGhostAddsATranslucentSecondRobot) {
  Renderer renderer(robot_.model(), robot_.settings().render, kWidth, kHeight);
  const std::vector<double> stand = Qpos(testing::StandFrame(robot_));
  std::vector<double> ghost = stand;
  ghost[robot_.root_qpos() + 1] += 0.6;  // beside the robot
  const CameraView view = FollowCamera(robot_.settings().render, stand.data(), robot_.root_qpos());
  const Image plain = renderer.Render(stand.data(), view, kWidth, kHeight);
  const Image with_ghost = renderer.Render(stand.data(), view, kWidth, kHeight, ghost.data());
  const int everywhere[4] = {0, 0, kWidth, kHeight};
  EXPECT_GT(MeanDifference(plain, with_ghost, everywhere, true), 1.0);
  // The same state gives the same picture (up to the rasteriser's rounding).
  const Image again = renderer.Render(stand.data(), view, kWidth, kHeight);
  EXPECT_LT(MeanDifference(plain, again, everywhere, true), 0.05);  // llvmpipe: +-1 at most
  EXPECT_THROW(renderer.Render(stand.data(), view, kWidth + 1, kHeight), std::invalid_argument);
}

}  // namespace
}  // namespace kinema::sim
