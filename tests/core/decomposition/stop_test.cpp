// Decompose, its methods and the repair before them honour a StopToken: a stop ends them
// promptly with stop_reason kStopped (repair: `stopped`, mesh unchanged), and a token that
// never fires changes nothing.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "core/common/stop_token.h"
#include "core/decomposition/acd.h"
#include "core/decomposition/decomposition.h"
#include "core/decomposition/iad.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/repair.h"
#include "core/geometry/shapes.h"

namespace imap::decomposition {
namespace {

using Clock = std::chrono::steady_clock;

StopToken Stopped() {
  StopSource source;
  source.RequestStop(imap::StopReason::kCancelled);
  return source.token();
}

double SecondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Many cuts: a fine torus to a tiny tolerance (seconds of work).
DecompositionOptions HeavyAcd() {
  DecompositionOptions o;
  o.method = Method::kApproximateConvex;
  o.acd.lambda = 1e-6;
  o.acd.max_parts = 4096;
  return o;
}

TEST(DecompositionStopTest, AStoppedTokenEndsAcdAtOnceWithStopReasonStopped) {
  const geometry::Mesh torus = geometry::MakeTorus(0.05, 0.015, 128, 64);
  const auto t0 = Clock::now();
  const DecompositionResult r = Decompose(torus, HeavyAcd(), Stopped());
  EXPECT_LT(SecondsSince(t0), 0.5);
  EXPECT_EQ(r.stop_reason, StopReason::kStopped);
  EXPECT_STREQ(StopReasonName(r.stop_reason), "stopped");
  // What it returns still covers the input: the uncut torus (its hull not computed).
  ASSERT_EQ(r.parts.size(), 1u);
  EXPECT_EQ(r.parts[0].mesh.num_triangles(), torus.num_triangles());
}

TEST(DecompositionStopTest, AcdStoppedFromAnotherThreadReturnsWithinAFewHundredMilliseconds) {
  const geometry::Mesh torus = geometry::MakeTorus(0.05, 0.015, 128, 64);
  StopSource source;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    source.RequestStop(imap::StopReason::kCancelled);
  });
  const auto t0 = Clock::now();
  const DecompositionResult r = Decompose(torus, HeavyAcd(), source.token());
  const double seconds = SecondsSince(t0);
  stopper.join();
  EXPECT_EQ(r.stop_reason, StopReason::kStopped) << "finished in " << seconds << " s, before the stop";
  EXPECT_LT(seconds, 0.2 + 0.5) << "the goal is 100 ms after the stop; 500 ms allows for a loaded machine";
  // The parts so far and the pending ones cover the input.
  double sum = 0.0;
  for (const Part& p : r.parts) sum += p.volume;
  EXPECT_NEAR(sum, geometry::CalcSignedVolume(torus), 1e-6 * geometry::CalcSignedVolume(torus));
}

TEST(DecompositionStopTest, ATokenThatNeverFiresGivesTheSameDecomposition) {
  const geometry::Mesh mug = geometry::MakeMug(0.04, 0.1, 0.005, 24);
  DecompositionOptions o;
  const DecompositionResult plain = Decompose(mug, o);
  StopSource far(Clock::now() + std::chrono::hours(1));
  const DecompositionResult polled = Decompose(mug, o, far.token());
  EXPECT_NE(plain.stop_reason, StopReason::kStopped);
  EXPECT_EQ(polled.stop_reason, plain.stop_reason);
  ASSERT_EQ(polled.parts.size(), plain.parts.size());
  for (std::size_t i = 0; i < plain.parts.size(); ++i) {
    EXPECT_TRUE(polled.parts[i].mesh.vertices == plain.parts[i].mesh.vertices) << "part " << i;
    EXPECT_EQ(polled.parts[i].concavity, plain.parts[i].concavity) << "part " << i;
  }
  o.method = Method::kInertialAxis;
  const DecompositionResult iad = Decompose(mug, o, far.token());
  EXPECT_EQ(iad.stop_reason, Decompose(mug, o).stop_reason);
}

TEST(DecompositionStopTest, AStoppedTokenEndsIadWithTheWholeObjectUncut) {
  const geometry::Mesh torus = geometry::MakeTorus(0.05, 0.015, 64, 32);
  IadOptions o;
  o.mode = IadMode::kRecursive;
  o.max_depth = 8;
  const DecompositionResult r = DecomposeInertialAxes(torus, o, Stopped());
  EXPECT_EQ(r.stop_reason, StopReason::kStopped);
  ASSERT_EQ(r.parts.size(), 1u);
  EXPECT_EQ(r.parts[0].concavity, 0.0);  // not measured
}

TEST(DecompositionStopTest, AStoppedTokenLeavesTheRepairUndoneAndTheMeshUnchanged) {
  geometry::Mesh open = geometry::MakeIcosphere(0.05, 3);
  open.triangles.pop_back();  // a hole: not solid, repairable
  const geometry::Mesh before = open;
  const geometry::RepairReport report = geometry::RepairMesh(open, {}, Stopped());
  EXPECT_TRUE(report.stopped);
  EXPECT_TRUE(open.triangles == before.triangles);
  EXPECT_TRUE(open.vertices == before.vertices);
  // Through Decompose: no parts, stop_reason kStopped, the repair report says so.
  const DecompositionResult r = Decompose(before, {}, Stopped());
  EXPECT_EQ(r.stop_reason, StopReason::kStopped);
  EXPECT_TRUE(r.parts.empty());
  ASSERT_TRUE(r.repair.has_value());
  EXPECT_TRUE(r.repair->stopped);
  // Not stopped, the same mesh is repaired into a solid.
  geometry::Mesh again = before;
  EXPECT_FALSE(geometry::RepairMesh(again).stopped);
  EXPECT_TRUE(geometry::ValidateMesh(again).IsSolid());
}

}  // namespace
}  // namespace imap::decomposition
