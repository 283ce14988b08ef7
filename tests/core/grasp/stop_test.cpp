// The grasp planner honours its StopToken between candidates and between the calls of a slow
// filter (the robot stage's IK), and a token that never fires changes nothing.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "core/common/stop_token.h"
#include "core/geometry/shapes.h"
#include "core/grasp/grasp_planner.h"
#include "planner_hands.h"

namespace imap::grasp {
namespace {

using Clock = std::chrono::steady_clock;

using testing::Gripper;

GraspPlannerOptions ManyCandidates() {
  GraspPlannerOptions o;
  o.max_grasps = 1000;
  o.threads = 1;
  o.frames.roll_steps = 16;
  o.frames.displacement_steps = 16;
  return o;
}

TEST(GraspStopTest, ASlowFilterIsNotCalledForTheRestOfAChunkOnceStopped) {
  const auto obj = MakeGraspObject(geometry::MakeBox(0.05, 0.07, 0.12), true);
  StopSource source;
  int calls = 0;
  // 30 ms per grasp: a chunk of 16 grasps would take ~0.5 s after the stop.
  const GraspFilter slow = [&](const Grasp&) {
    ++calls;
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    return FilterVerdict::kAccept;
  };
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    source.RequestStop(imap::StopReason::kCancelled);
  });
  const auto t0 = Clock::now();
  const GraspPlanResult r = PlanGrasps(*obj, Gripper(), ManyCandidates(), nullptr, source.token(), slow);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  stopper.join();
  EXPECT_EQ(r.status, GraspPlanStatus::kStopped);
  EXPECT_EQ(r.reason, "cancelled");
  // The goal is one filter call (30 ms) after the stop; 300 ms allows for a loaded machine.
  EXPECT_LT(ms, 100.0 + 300.0) << calls << " filter calls";
}

TEST(GraspStopTest, ATokenThatNeverFiresGivesTheSameGrasps) {
  const auto obj = MakeGraspObject(geometry::MakeCylinder(0.03, 0.14, 40), true);
  GraspPlannerOptions o;
  o.max_grasps = 20;
  const GraspPlanResult plain = PlanGrasps(*obj, Gripper(), o, nullptr);
  StopSource far(Clock::now() + std::chrono::hours(1));
  const GraspPlanResult polled = PlanGrasps(*obj, Gripper(), o, nullptr, far.token(),
                                            [](const Grasp&) { return FilterVerdict::kAccept; });
  EXPECT_EQ(plain.status, GraspPlanStatus::kOk);
  EXPECT_EQ(polled.status, GraspPlanStatus::kOk);
  ASSERT_EQ(polled.grasps.size(), plain.grasps.size());
  for (std::size_t i = 0; i < plain.grasps.size(); ++i) {
    EXPECT_EQ(polled.grasps[i].candidate, plain.grasps[i].candidate) << i;
    EXPECT_EQ(polled.grasps[i].quality.total, plain.grasps[i].quality.total) << i;
  }
}

}  // namespace
}  // namespace imap::grasp
