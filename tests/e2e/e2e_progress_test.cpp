// Progress notifications end to end: a request sent with "progress": true gets Progress
// notifications addressed to its id while it runs — at least one, all before its response,
// fraction in [0, 1] and non-decreasing, at least 100 ms apart — and a request without it
// gets none. Spacing is checked on the server's own clock (params.elapsed_ms, exact) and on
// arrival, where kArrivalSlack allows for the scheduling of imapd's I/O thread and this
// reader (a notification posted at t may be written a few ms later than the next one's
// delay; both are then still well above a burst).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_process.h"
#include "tests/test_support.h"

namespace imap::e2e {
namespace {

namespace pc = imap::protocol;
using Clock = std::chrono::steady_clock;

constexpr double kIntervalMs = 100.0;
constexpr double kArrivalSlackMs = 25.0;

/// One notification as received.
struct Received {
  Json params;
  Clock::time_point at;
};

/// What came back for one request: its notifications (in arrival order) and its response.
struct Exchange {
  std::vector<Received> progress;  ///< Progress notifications addressed to the request
  std::vector<Json> others;        ///< any other message that is not the response
  Json response;
};

/// Sends `request` (a complete JSON-RPC request with an id) and reads until its response.
Exchange SendAndCollect(Client& c, const Json& request) {
  c.send_line(request.dump());
  Exchange out;
  for (;;) {
    const Json m = Json::parse(c.read_line());
    if (m.contains("id") && m["id"] == request["id"]) {
      out.response = m;
      return out;
    }
    if (m.value("method", "") == "Progress" && m["params"].value("id", Json()) == request["id"]) {
      out.progress.push_back({m["params"], Clock::now()});
    } else {
      out.others.push_back(m);
    }
  }
}

Json Request(const Json& id, const char* method, const char* params, bool progress) {
  Json r{{"jsonrpc", "2.0"}, {"id", id}, {"method", method}, {"params", Json::parse(params)}};
  if (progress) r["progress"] = true;
  return r;
}

/// The properties every request's notifications must have.
void ExpectWellFormedProgress(const Exchange& e, const std::string& what) {
  ASSERT_TRUE(e.response.contains("result")) << what << ": " << e.response.dump().substr(0, 500);
  ASSERT_GE(e.progress.size(), 1u) << what << ": no Progress notification before the response";
  EXPECT_TRUE(e.others.empty()) << what << ": unexpected " << e.others.front().dump().substr(0, 300);
  double last = 0.0;
  for (std::size_t i = 0; i < e.progress.size(); ++i) {
    const Json& p = e.progress[i].params;
    ASSERT_TRUE(p["state"].is_string()) << p;
    EXPECT_FALSE(p["state"].get<std::string>().empty()) << p;
    ASSERT_TRUE(p["message"].is_string()) << p;
    ASSERT_TRUE(p["fraction"].is_number()) << p;
    const double f = p["fraction"].get<double>();
    EXPECT_GE(f, 0.0) << p;
    EXPECT_LE(f, 1.0) << p;
    EXPECT_GE(f, last) << what << ": fraction went down at notification " << i << ": " << p;
    last = f;
    if (i == 0) continue;
    const Json& q = e.progress[i - 1].params;
    EXPECT_GE(p["elapsed_ms"].get<double>() - q["elapsed_ms"].get<double>(), kIntervalMs)
        << what << ": server-side gap at notification " << i << ": " << q << " then " << p;
    const double arrival = std::chrono::duration<double, std::milli>(e.progress[i].at - e.progress[i - 1].at).count();
    EXPECT_GE(arrival, kIntervalMs - kArrivalSlackMs) << what << ": arrival gap at notification " << i;
  }
}

class ProgressE2eTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = new ImapdProcess({"--workers", "2"}); }
  static void TearDownTestSuite() {
    EXPECT_EQ(server_->Stop(), 0);
    delete server_;
  }
  static Client Connect() {
    ClientOptions o;
    o.port = server_->port();
    o.reply_timeout = std::chrono::seconds(180);
    return Client(o);
  }
  static inline ImapdProcess* server_ = nullptr;
};

// An ACD of a torus: many cuts, well over 300 ms.
constexpr const char* kDecompose =
    R"({"object":{"shape":"torus","params":{"major_segments":96,"minor_segments":48}},
        "method":"acd","lambda":0.001,"max_parts":96,"output":"summary"})";
constexpr const char* kGraspPlan = R"({"object":{"scene_object":"glass"},"robot":"jido","max_grasps":10})";
constexpr const char* kPickPlace = R"({"robot":"jido","object":"glass","place":{"support":"kitchen_table"},
    "planner":"rrt_connect","seed":2,"time_limit":120})";

TEST_F(ProgressE2eTest, DecomposeReportsCutsBeforeItsResponse) {
  Client c = Connect();
  const auto t0 = Clock::now();
  const Exchange e = SendAndCollect(c, Request(11, "Decompose", kDecompose, true));
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  ExpectWellFormedProgress(e, "Decompose");
  EXPECT_GT(ms, 300.0) << "the decomposition is too quick to show the throttle";
  EXPECT_GE(e.progress.size(), 2u) << "a " << ms << " ms decomposition reported once";
  EXPECT_EQ(e.progress.back().params["state"], "cutting");
  EXPECT_NE(e.progress.back().params["message"].get<std::string>().find("cuts"), std::string::npos);
  // Nothing follows the response: a Status answered next finds no stray notification.
  const Exchange after = SendAndCollect(c, Json{{"jsonrpc", "2.0"}, {"id", 12}, {"method", "Status"}});
  EXPECT_TRUE(after.others.empty()) << after.others.front().dump().substr(0, 300);
}

// The client library skips the notifications: a call asking for progress gets its result.
TEST_F(ProgressE2eTest, TheClientLibrarySkipsProgressNotifications) {
  Client c = Connect();
  Json params = Json::parse(kDecompose);
  params["progress"] = true;
  const Json r = c.call("Decompose", params);
  EXPECT_GT(r["parts"].size(), 1u) << r.dump().substr(0, 300);
  EXPECT_EQ(c.call("Status")["scene"]["name"], "default");  // nothing stray left to read
}

TEST_F(ProgressE2eTest, GraspPlanReportsCandidates) {
  Client c = Connect();
  const Exchange e = SendAndCollect(c, Request("grasps", "GraspPlan", kGraspPlan, true));
  ExpectWellFormedProgress(e, "GraspPlan");
  EXPECT_EQ(e.progress.front().params["state"], "frames");
  for (const Received& r : e.progress) {
    const std::string state = r.params["state"];
    EXPECT_TRUE(state == "frames" || state == "reaching") << r.params;
  }
}

TEST_F(ProgressE2eTest, PickPlaceReportsTheControllerStates) {
  Client c = Connect();
  const Exchange e = SendAndCollect(c, Request(21, "PickPlace", kPickPlace, true));
  ExpectWellFormedProgress(e, "PickPlace");
  EXPECT_EQ(e.progress.front().params["state"], "grasp_set");
  const std::vector<std::string> states = {"grasp_set",        "placements", "compatibility", "regrasp",
                                           "transit_to_grasp", "transfer",   "release"};
  for (const Received& r : e.progress)
    EXPECT_NE(std::find(states.begin(), states.end(), r.params["state"].get<std::string>()), states.end()) << r.params;
}

TEST_F(ProgressE2eTest, HandOverReportsTheControllerStates) {
  Client c = Connect();
  const Exchange e = SendAndCollect(c, Request(23, "HandOver", R"({"giver":"jido","receiver":"jido2","object":"glass",
      "planner":"rrt_connect","seed":1,"time_limit":120})", true));
  ExpectWellFormedProgress(e, "HandOver");
  EXPECT_EQ(e.progress.front().params["state"], "decomposition");
  const std::vector<std::string> states = {"decomposition",    "double_grasp",       "exchange_configurations",
                                           "compatibility",    "giver_transit",      "giver_transfer",
                                           "receiver_transit", "giver_release",      "fallback_placement",
                                           "fallback_pick_place"};
  for (const Received& r : e.progress)
    EXPECT_NE(std::find(states.begin(), states.end(), r.params["state"].get<std::string>()), states.end()) << r.params;
}

TEST_F(ProgressE2eTest, PlanPathReportsWhileSearchingAndBeforeAnErrorResponse) {
  Client c = Connect();
  // A goal the planner does not reach: it searches until its time limit, then answers -32004.
  const Exchange e = SendAndCollect(c, Request(25, "PlanPath", R"({"robot":"jido","goal":{"base_x":-19.0,"base_y":-19.0},
      "planner":"rrt_connect","seed":3,"time_limit":0.5})", true));
  ASSERT_TRUE(e.response.contains("error")) << e.response.dump().substr(0, 300);
  EXPECT_EQ(e.response["error"]["code"], pc::kTimedOut);
  ASSERT_GE(e.progress.size(), 3u);  // 0, >= 100, >= 200 ... ms of a 500 ms search
  EXPECT_EQ(e.progress.front().params["state"], "checking");
  EXPECT_EQ(e.progress.back().params["state"], "searching");
  EXPECT_EQ(e.progress.back().params["message"], "rrt_connect");
  double last = 0.0;
  for (std::size_t i = 0; i < e.progress.size(); ++i) {
    const Json& p = e.progress[i].params;
    EXPECT_GE(p["fraction"].get<double>(), last) << p;
    EXPECT_LE(p["fraction"].get<double>(), 1.0) << p;
    last = p["fraction"].get<double>();
    if (i > 0) {
      EXPECT_GE(p["elapsed_ms"].get<double>() - e.progress[i - 1].params["elapsed_ms"].get<double>(), kIntervalMs);
    }
  }
}

TEST_F(ProgressE2eTest, ProgressInsideParamsCountsAsTheEnvelopeMember) {
  Client c = Connect();
  Json request = Request(31, "Decompose", kDecompose, false);
  request["params"]["progress"] = true;
  const Exchange e = SendAndCollect(c, request);
  ExpectWellFormedProgress(e, "Decompose with params.progress");
}

TEST_F(ProgressE2eTest, NoNotificationWithoutProgress) {
  Client c = Connect();
  for (const bool explicit_false : {false, true}) {
    Json request = Request(41, "Decompose", kDecompose, false);
    if (explicit_false) request["progress"] = false;
    const Exchange e = SendAndCollect(c, request);
    ASSERT_TRUE(e.response.contains("result")) << e.response.dump().substr(0, 300);
    EXPECT_TRUE(e.progress.empty()) << e.progress.size() << " notifications";
    EXPECT_TRUE(e.others.empty());
  }
}

TEST_F(ProgressE2eTest, ANonBooleanProgressIsRefusedNamingTheMember) {
  Client c = Connect();
  Json top = Request(51, "Decompose", kDecompose, false);
  top["progress"] = 1;
  const Exchange a = SendAndCollect(c, top);
  ASSERT_TRUE(a.response.contains("error")) << a.response;
  EXPECT_EQ(a.response["error"]["code"], pc::kInvalidParams);
  EXPECT_EQ(a.response["error"]["message"], "progress must be a boolean (true or false), got 1");
  EXPECT_TRUE(a.progress.empty());
  Json inner = Request(52, "GraspPlan", kGraspPlan, false);
  inner["params"]["progress"] = "yes";
  const Exchange b = SendAndCollect(c, inner);
  ASSERT_TRUE(b.response.contains("error")) << b.response;
  EXPECT_EQ(b.response["error"]["code"], pc::kInvalidParams);
  EXPECT_EQ(b.response["error"]["message"], R"(params.progress must be a boolean (true or false), got "yes")");
}

// A notification has no id to address progress to: it runs and nothing at all comes back.
TEST(ProgressNotificationE2eTest, ANotificationWithProgressGetsNoNotification) {
  ImapdProcess server({"--workers", "1"});  // one worker: the request below runs after it
  ClientOptions o;
  o.port = server.port();
  o.reply_timeout = std::chrono::seconds(180);
  Client c(o);
  Json notification = Request(nullptr, "Decompose", kDecompose, true);
  notification.erase("id");
  c.send_line(notification.dump());
  const Exchange e = SendAndCollect(c, Request(61, "Decompose", kDecompose, false));
  ASSERT_TRUE(e.response.contains("result")) << e.response.dump().substr(0, 300);
  EXPECT_TRUE(e.progress.empty());
  EXPECT_TRUE(e.others.empty()) << e.others.front().dump().substr(0, 300);
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace imap::e2e

namespace imap::e2e {
namespace {

// The drop rule: with --max-write-queue-bytes 400 a notification (~200 bytes) never fits in
// the quarter of it that progress may use, so every one is dropped; the response still comes.
TEST(ProgressWriteQueueE2eTest, NotificationsAreDroppedBeyondTheirShareOfTheWriteQueue) {
  ImapdProcess server({"--workers", "1", "--max-write-queue-bytes", "400"});
  ClientOptions o;
  o.port = server.port();
  o.reply_timeout = std::chrono::seconds(180);
  Client c(o);
  const Exchange e = SendAndCollect(c, Request(71, "Decompose", kDecompose, true));
  ASSERT_TRUE(e.response.contains("result")) << e.response.dump().substr(0, 300);
  EXPECT_TRUE(e.progress.empty()) << e.progress.size() << " notifications";
  EXPECT_TRUE(e.others.empty());
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace imap::e2e
