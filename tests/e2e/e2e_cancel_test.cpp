// End to end: a Cancel or a passed deadline stops every planning method promptly, on inputs
// that would run for many seconds; SIGTERM cancels what still runs when the grace period ends
// and the process exits soon after.
//
// Margins: the daemon's goal is 100 ms from the Cancel (or the deadline) to the reply; on a
// two-core machine with a load average of ten it measured 3-230 ms. The tests allow
// kReplyMargin (500 ms, times the sanitizer time scale) so that a loaded CI machine does not
// fail them; a loop that does not poll its stop token answers seconds late instead.
#include <signal.h>

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"
#include "tests/test_support.h"

namespace imap::e2e {
namespace {

namespace pc = imap::protocol;
using Clock = std::chrono::steady_clock;
using Ms = std::chrono::milliseconds;

constexpr auto kReplyMargin = Ms(static_cast<int>(500 * imap::testing::kTimeScale));
constexpr auto kRunBeforeCancel = Ms(300);

double MsSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

/// A request that runs for many seconds (each far longer than the test's waits).
struct HeavyRequest {
  const char* name;
  const char* method;
  const char* params;
};

// Each is measured to run for more than 10 s uncancelled on a desktop core.
const HeavyRequest kHeavy[] = {
    // Candidate evaluation: a Barrett hand on a fine sphere, every spread and standoff step.
    {"GraspPlanCandidates", "GraspPlan",
     R"({"object":{"shape":"icosphere","params":{"subdivisions":5}},"end_effector":"barrett",
         "max_grasps":1000,"spread_steps":8,"standoff_steps":4,
         "frames":{"roll_steps":16,"tilt_steps":2,"displacement_steps":16}})"},
    // The decomposition of a non-convex planner before its candidates.
    {"GraspPlanDecomposition", "GraspPlan",
     R"({"object":{"shape":"torus","params":{"major_segments":128,"minor_segments":64}},
         "decomposition":{"method":"acd","lambda":1e-6,"max_parts":4096},"max_grasps":1000})"},
    // Approximate convex decomposition (cuts, candidate planes, part analyses).
    {"DecomposeAcd", "Decompose",
     R"({"object":{"shape":"torus","params":{"major_segments":128,"minor_segments":64}},
         "method":"acd","lambda":1e-6,"max_parts":4096,"output":"summary"})"},
    // Inertial-axis decomposition, every axis to the deepest split.
    {"DecomposeIad", "Decompose",
     R"({"object":{"shape":"torus","params":{"major_segments":256,"minor_segments":128}},
         "method":"iad","iad":{"max_depth":16,"max_parts":4096},"output":"summary"})"},
    // Task planning: grasps, IK, placements, motions in the default scene, every local path
    // checked every 0.5 mm (the transfer motion alone runs for 20 s; at the default 2 cm the
    // whole task is done in 0.6 s, within the deadline test's 400 ms on a fast core).
    {"PickPlace", "PickPlace",
     R"({"robot":"jido","object":"glass","place":{"support":"kitchen_table"},"planner":"rrt_connect",
         "seed":2,"time_limit":600,"max_grasps":100,"resolution":0.0005})"},
    // An exchange region out of the scene's free space: the giver's transfer motion is
    // searched until the time limit.
    {"HandOver", "HandOver",
     R"({"giver":"jido","receiver":"jido2","object":"glass","planner":"rrt_connect","seed":1,"time_limit":600,
         "exchange_region":{"min":[8,8],"max":[9,9]},"allow_fallback":false})"},
    // A motion to a goal the planner cannot reach, with a long time limit.
    {"PlanPath", "PlanPath",
     R"({"robot":"jido","goal":{"base_x":-19.0,"base_y":-19.0},"planner":"rrt_connect","seed":3,"time_limit":600})"},
};

class CancelE2eTest : public ImapdSuite<CancelE2eTest, ::testing::TestWithParam<HeavyRequest>> {
 protected:
  static void SetUpTestSuite() { StartImapd({"--workers", "2", "--max-timeout-ms", "3600000"}); }
};

TEST_P(CancelE2eTest, CancelStopsTheRequestWithinTheMargin) {
  const HeavyRequest& h = GetParam();
  Client c = Connect();
  const int64_t id = c.send(h.method, Json::parse(h.params), /*timeout_ms=*/3600000.0);
  std::this_thread::sleep_for(kRunBeforeCancel);
  const auto cancelled_at = Clock::now();
  const int64_t cancel = c.send("Cancel", Json{{"id", id}});
  pc::Response heavy, ack;
  for (int i = 0; i < 2; ++i) {
    pc::Response r = c.receive();
    if (r.id == id) {
      heavy = std::move(r);
      const double ms = MsSince(cancelled_at);
      EXPECT_LE(ms, static_cast<double>(kReplyMargin.count()))
          << h.name << ": answered " << ms << " ms after the Cancel";
    } else {
      ack = std::move(r);
    }
  }
  ASSERT_EQ(ack.id, cancel);
  ASSERT_TRUE(ack.result.has_value()) << ack.error->message;
  EXPECT_EQ((*ack.result)["cancelled"], true) << h.name << ": finished before the Cancel";
  ASSERT_TRUE(heavy.error.has_value()) << h.name << ": finished instead of being cancelled";
  EXPECT_EQ(heavy.error->code, pc::kCancelled) << h.name << ": " << heavy.error->message;
  EXPECT_EQ(c.status().protocol, "imap/1");  // the connection and the server carry on
}

TEST_P(CancelE2eTest, DeadlineStopsTheRequestWithinTheMargin) {
  const HeavyRequest& h = GetParam();
  Client c = Connect();
  constexpr double kDeadlineMs = 400.0;
  const auto sent = Clock::now();
  c.send(h.method, Json::parse(h.params), kDeadlineMs);
  const pc::Response r = c.receive();
  const double ms = MsSince(sent);
  EXPECT_LE(ms, kDeadlineMs + static_cast<double>(kReplyMargin.count()))
      << h.name << ": answered " << ms << " ms after it was sent, deadline " << kDeadlineMs << " ms";
  ASSERT_TRUE(r.error.has_value()) << h.name << ": finished within its deadline";
  EXPECT_EQ(r.error->code, pc::kTimedOut) << h.name << ": " << r.error->message;
}

INSTANTIATE_TEST_SUITE_P(HeavyInputs, CancelE2eTest, ::testing::ValuesIn(kHeavy),
                         [](const ::testing::TestParamInfo<HeavyRequest>& p) { return std::string(p.param.name); });

// Shutdown with requests still running when the grace period ends: they are answered
// "cancelled (shutdown)" at its end and the process exits within a second of it.
TEST(ShutdownE2eTest, SigtermCancelsWhatRunsWhenTheGraceEndsAndExitsWithinASecond) {
  constexpr int kGraceMs = 1000;
  ImapdProcess server(
      {"--workers", "2", "--shutdown-grace-ms", std::to_string(kGraceMs), "--max-timeout-ms", "3600000"});
  Client c = Connect(server.port(), std::chrono::seconds(60));
  // Two heavy requests, one per worker, and a third one queued behind them.
  std::vector<int64_t> ids;
  for (const int k : {0, 2, 3}) ids.push_back(c.send(kHeavy[k].method, Json::parse(kHeavy[k].params), 3600000.0));
  std::this_thread::sleep_for(kRunBeforeCancel);
  const auto signalled = Clock::now();
  ASSERT_EQ(kill(server.pid(), SIGTERM), 0);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const pc::Response r = c.receive();
    const double ms = MsSince(signalled);
    ASSERT_TRUE(r.error.has_value()) << "request " << r.id << " finished during the grace period";
    EXPECT_EQ(r.error->code, pc::kCancelled) << r.error->message;
    EXPECT_EQ(r.error->data["reason"], "shutdown") << r.error->data;
    EXPECT_GE(ms, kGraceMs - 50.0) << "answered before the grace period ended";
    EXPECT_LE(ms, kGraceMs + static_cast<double>(kReplyMargin.count())) << "answered " << ms << " ms after SIGTERM";
  }
  EXPECT_EQ(server.Stop(/*signo=*/0, std::chrono::seconds(30)), 0);  // already signalled: wait for the exit
  const double exited = MsSince(signalled);
  EXPECT_LE(exited, kGraceMs + 1000.0 * imap::testing::kTimeScale) << "exited " << exited << " ms after SIGTERM";
}

// A notification has no id to cancel it by; it must not hold the exit up either.
TEST(ShutdownE2eTest, SigtermExitsWithinASecondOfTheGraceWithAHeavyNotificationRunning) {
  constexpr int kGraceMs = 500;
  ImapdProcess server({"--workers", "1", "--shutdown-grace-ms", std::to_string(kGraceMs)});
  Client c = Connect(server.port(), /*reply_timeout=*/std::chrono::milliseconds(0));
  Json notification{{"jsonrpc", "2.0"}, {"method", kHeavy[2].method}, {"params", Json::parse(kHeavy[2].params)}};
  c.send_line(notification.dump());
  EXPECT_EQ(c.status().protocol, "imap/1");  // the notification was read; Status runs inline
  std::this_thread::sleep_for(kRunBeforeCancel);
  const auto signalled = Clock::now();
  ASSERT_EQ(kill(server.pid(), SIGTERM), 0);
  EXPECT_EQ(server.Stop(/*signo=*/0, std::chrono::seconds(30)), 0);
  const double exited = MsSince(signalled);
  EXPECT_LE(exited, kGraceMs + 1000.0 * imap::testing::kTimeScale) << "exited " << exited << " ms after SIGTERM";
}

}  // namespace
}  // namespace imap::e2e
