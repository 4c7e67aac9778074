// Retarget allocates nothing per frame. Counted with
// tests/support/counting_allocator.h, so the check holds in every build; with
// KINEMA_CHECK_RUNTIME_MALLOC Eigen's own allocations are forbidden around the loop as well.
#include <gtest/gtest.h>

#include "retarget/ik/retarget.h"
#include "tests/retarget/fixtures.h"
#include "tests/support/counting_allocator.h"

namespace kinema::retarget {
namespace {

long Allocations() { return kinema::testing::HeapAllocations(); }

TEST(RetargetAllocTest, CountingWorks) {
  const long before = Allocations();
  std::vector<int>* v = new std::vector<int>(10);
  delete v;
  EXPECT_EQ(Allocations() - before, 2);
}

TEST(RetargetAllocTest, RetargetAllocatesNothingPerFrame) {
  for (const std::string robot : {"kinema", "g1"}) {
    SCOPED_TRACE(robot);
    const RetargetModel model = testing::LoadRobot(robot);
    const std::vector<msgs::SmplFrame>& clip = testing::ClipFrames();
    RetargetData data(model);
    msgs::RobotFrame out;
    Retarget(model, data, clip[0], &out);  // sizes the output vectors and strings
    const long before = Allocations();
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(false);
#endif
    for (size_t i = 1; i < clip.size(); ++i) {
      const RetargetResult r = Retarget(model, data, clip[i], &out);
      ASSERT_EQ(r.status, RetargetStatus::kOk);
    }
    msgs::SmplFrame bad = clip[5];
    bad.joint_positions[0] = std::numeric_limits<float>::quiet_NaN();
    Retarget(model, data, bad, &out);  // rejecting allocates nothing either
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(true);
#endif
    EXPECT_EQ(Allocations() - before, 0);
    EXPECT_EQ(data.frames, static_cast<int64_t>(clip.size()));
  }
}

}  // namespace
}  // namespace kinema::retarget
