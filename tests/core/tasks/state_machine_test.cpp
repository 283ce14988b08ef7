#include "core/tasks/state_machine.h"
#include "tests/core/common/recording_sink.h"

#include <gtest/gtest.h>

namespace imap::tasks {
namespace {

enum class S { kGrasp, kCompat, kRegrasp, kDone, kFail };

struct Ctx {
  int compat_calls = 0;
  bool compatible_after_regrasp = true;
  std::vector<std::string> visited;
};

StateMachine<S, Ctx> MakeMachine() {
  StateMachine<S, Ctx> m(S::kDone, "done", S::kFail, "failed");
  m.AddState(
      S::kGrasp, "grasp", OperatorKind::kGraspSet,
      [](Ctx& c) {
        c.visited.push_back("grasp");
        return OperatorStatus{};
      },
      {{Flag::kSuccess, S::kCompat}}, S::kFail);
  m.AddState(
      S::kCompat, "compatibility", OperatorKind::kCompatibility,
      [](Ctx& c) {
        c.visited.push_back("compat");
        ++c.compat_calls;
        if (c.compat_calls == 1) return OperatorStatus{Flag::kUnreachable, "place pose out of reach"};
        return c.compatible_after_regrasp ? OperatorStatus{} : OperatorStatus{Flag::kNoSolution, "none"};
      },
      {{Flag::kSuccess, S::kDone}, {Flag::kUnreachable, S::kRegrasp}}, S::kFail);
  m.AddState(
      S::kRegrasp, "regrasp", OperatorKind::kRegrasp,
      [](Ctx& c) {
        c.visited.push_back("regrasp");
        return OperatorStatus{};
      },
      {{Flag::kSuccess, S::kCompat}}, S::kFail);
  return m;
}

TEST(StateMachineTest, FollowsFlagsAndRecordsEveryStep) {
  const auto m = MakeMachine();
  Ctx ctx;
  Trace trace;
  const MachineResult r = m.Run(S::kGrasp, ctx, trace);
  EXPECT_TRUE(r.succeeded);
  EXPECT_EQ(r.steps, 4);
  EXPECT_EQ(r.final_state, "done");
  EXPECT_EQ(ctx.visited, (std::vector<std::string>{"grasp", "compat", "regrasp", "compat"}));
  ASSERT_EQ(trace.entries().size(), 4u);
  EXPECT_EQ(trace.entries()[1].state, "compatibility");
  EXPECT_EQ(trace.entries()[1].op, OperatorKind::kCompatibility);
  EXPECT_EQ(trace.entries()[1].flag, Flag::kUnreachable);
  EXPECT_EQ(trace.entries()[1].reason, "place pose out of reach");
  EXPECT_EQ(trace.entries()[3].flag, Flag::kSuccess);
  EXPECT_TRUE(trace.entries()[3].reason.empty());
  for (const TraceEntry& e : trace.entries()) EXPECT_GE(e.duration_ms, 0.0);
  ASSERT_NE(trace.LastFailure(), nullptr);
  EXPECT_EQ(trace.LastFailure()->state, "compatibility");
  EXPECT_NE(trace.ToText().find("compatibility/compatibility: unreachable"), std::string::npos);
}

TEST(StateMachineTest, UnlistedFlagGoesToTheFallbackState) {
  const auto m = MakeMachine();
  Ctx ctx;
  ctx.compatible_after_regrasp = false;
  Trace trace;
  const MachineResult r = m.Run(S::kGrasp, ctx, trace);
  EXPECT_FALSE(r.succeeded);
  EXPECT_EQ(r.final_state, "failed");
  ASSERT_NE(trace.LastFailure(), nullptr);
  EXPECT_EQ(trace.LastFailure()->flag, Flag::kNoSolution);
  EXPECT_EQ(trace.LastFailure()->op, OperatorKind::kCompatibility);
}

TEST(StateMachineTest, StopsOnRequestAndRecordsIt) {
  const auto m = MakeMachine();
  Ctx ctx;
  Trace trace;
  StopSource source;
  source.RequestStop(StopReason::kCancelled);
  const MachineResult r = m.Run(S::kGrasp, ctx, trace, source.token());
  EXPECT_FALSE(r.succeeded);
  EXPECT_EQ(r.steps, 0);
  ASSERT_EQ(trace.entries().size(), 1u);
  EXPECT_EQ(trace.entries()[0].flag, Flag::kStopped);
  EXPECT_EQ(trace.entries()[0].reason, "cancelled");
}

TEST(StateMachineTest, StepLimitEndsALoop) {
  StateMachine<S, Ctx> m(S::kDone, "done", S::kFail, "failed");
  m.AddState(
      S::kGrasp, "loop", OperatorKind::kGrasp, [](Ctx&) { return OperatorStatus{}; }, {{Flag::kSuccess, S::kGrasp}},
      S::kFail);
  Ctx ctx;
  Trace trace;
  const MachineResult r = m.Run(S::kGrasp, ctx, trace, {}, 5);
  EXPECT_FALSE(r.succeeded);
  EXPECT_EQ(r.steps, 5);
  EXPECT_EQ(trace.entries().back().flag, Flag::kStopped);
  EXPECT_EQ(trace.entries().back().reason, "step limit 5 reached");
}

TEST(StateMachineTest, RejectsBadStates) {
  StateMachine<S, Ctx> m(S::kDone, "done", S::kFail, "failed");
  auto noop = [](Ctx&) { return OperatorStatus{}; };
  EXPECT_THROW(
      {
        try {
          m.AddState(S::kDone, "done", OperatorKind::kGrasp, noop, {}, S::kFail);
        } catch (const InvalidArgument& e) {
          EXPECT_STREQ(e.what(), "StateMachine::AddState: 'done' is a terminal state");
          throw;
        }
      },
      InvalidArgument);
  m.AddState(S::kGrasp, "grasp", OperatorKind::kGrasp, noop, {{Flag::kSuccess, S::kCompat}}, S::kFail);
  EXPECT_THROW(m.AddState(S::kGrasp, "grasp", OperatorKind::kGrasp, noop, {}, S::kFail), InvalidArgument);
  Ctx ctx;
  Trace trace;
  EXPECT_THROW(m.Run(S::kGrasp, ctx, trace), InvalidArgument);  // kCompat never added
}

TEST(OperatorTest, NamesOfFlagsAndOperators) {
  EXPECT_EQ(ToString(Flag::kInCollision), "in_collision");
  EXPECT_EQ(ToString(Flag::kSuccess), "success");
  EXPECT_EQ(ToString(OperatorKind::kStablePlacements), "stable_placements");
  EXPECT_EQ(ToString(OperatorKind::kLoopGenerator), "loop_generator");
}

TEST(StateMachineTest, AChooserReadsTheContext) {
  // A loop: "step" runs until the context says three steps are done.
  struct Loop {
    int done = 0;
  };
  enum class L { kStep, kEnd, kFail };
  StateMachine<L, Loop> m(L::kEnd, "end", L::kFail, "failed");
  m.AddState(
      L::kStep, "step", OperatorKind::kPathPlanner,
      [](Loop& c) {
        ++c.done;
        return OperatorStatus{};
      },
      [](Flag f, const Loop& c) { return f == Flag::kSuccess && c.done < 3 ? L::kStep : L::kEnd; });
  Loop ctx;
  Trace trace;
  const MachineResult r = m.Run(L::kStep, ctx, trace);
  EXPECT_TRUE(r.succeeded);
  EXPECT_EQ(ctx.done, 3);
  EXPECT_EQ(trace.entries().size(), 3u);
  EXPECT_THROW(m.AddState(L::kFail, "x", OperatorKind::kGrasp, [](Loop&) { return OperatorStatus{}; },
                          [](Flag, const Loop&) { return L::kEnd; }),
               InvalidArgument);
}

}  // namespace
}  // namespace imap::tasks

namespace imap::tasks {
namespace {

using StateSink = imap::testing::RecordingSink;

TEST(StateMachineTest, ReportsEachStateItEntersWithTheStartOfItsShare) {
  const auto m = MakeMachine();
  Ctx ctx;
  Trace trace;
  StateSink sink;
  const MachineResult r = m.Run(S::kGrasp, ctx, trace, {}, 64, Progress(&sink));
  EXPECT_TRUE(r.succeeded);
  EXPECT_EQ(sink.states, (std::vector<std::string>{"grasp", "compatibility", "regrasp", "compatibility"}));
  // Three states, added grasp, compatibility, regrasp: shares start at 0, 1/3, 2/3.
  ASSERT_EQ(sink.fractions.size(), 4u);
  EXPECT_DOUBLE_EQ(sink.fractions[0], 0.0);
  EXPECT_DOUBLE_EQ(sink.fractions[1], 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(sink.fractions[2], 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(sink.fractions[3], 1.0 / 3.0);  // a loop back: the listener clamps it
  EXPECT_EQ(sink.messages[3], "step 4");
}

TEST(StateMachineTest, StateProgressMapsANestedComputationIntoTheStatesShare) {
  const auto m = MakeMachine();
  StateSink sink;
  const Progress p = m.StateProgress(S::kRegrasp, Progress(&sink));
  p.Report("planning", 0.5, "");
  ASSERT_EQ(sink.states.size(), 1u);
  EXPECT_EQ(sink.states[0], "regrasp");
  EXPECT_EQ(sink.messages[0], "planning");
  EXPECT_DOUBLE_EQ(sink.fractions[0], 2.0 / 3.0 + 0.5 / 3.0);
  EXPECT_THROW(m.StateProgress(S::kDone, Progress(&sink)), InvalidArgument);
}

}  // namespace
}  // namespace imap::tasks
