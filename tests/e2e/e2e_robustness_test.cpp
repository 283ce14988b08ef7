// End to end: malformed input, oversized lines, disconnects, busy, auth, concurrency,
// shutdown. Each bad input gets the right error and the server keeps serving.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"

namespace imap::e2e {
namespace {

namespace pc = imap::protocol;

Client Connect(uint16_t port, std::string token = "") { return e2e::Connect(port, std::chrono::seconds(60), std::move(token)); }

Json ReadJson(Client& c) { return Json::parse(c.read_line()); }

// ~2-4 s of work (the convex hull of 40 962 points dominates): long enough to be in flight.
const char* kSlowInspect = R"({"object":{"shape":"icosphere","params":{"subdivisions":6}}})";
// Cancelled long before it would finish (minutes): for disconnect/cancel tests only.
const char* kVerySlowInspect = R"({"object":{"shape":"icosphere","params":{"subdivisions":8}}})";

TEST(RobustnessTest, MalformedLinesGetErrorsAndTheConnectionStaysUsable) {
  ImapdProcess server({"--workers", "1", "--max-request-bytes", "4096"});
  Client c = Connect(server.port());
  c.send_line("{not json");
  Json r = ReadJson(c);
  EXPECT_EQ(r["error"]["code"], pc::kParseError);
  EXPECT_TRUE(r["id"].is_null());
  c.send_line(R"({"jsonrpc":"2.0","id":1})");
  r = ReadJson(c);
  EXPECT_EQ(r["error"]["code"], pc::kInvalidRequest);
  EXPECT_EQ(r["id"], 1);
  c.send_line(R"({"jsonrpc":"2.0","id":2,"method":"Status","params":"x"})");
  EXPECT_EQ(ReadJson(c)["error"]["code"], pc::kInvalidRequest);
  c.send_line(R"({"jsonrpc":"2.0","id":3,"method":"Nope"})");
  r = ReadJson(c);
  EXPECT_EQ(r["error"]["code"], pc::kMethodNotFound);
  EXPECT_EQ(r["id"], 3);
  // Oversized line: one error, then the stream resynchronises at the newline.
  c.send_line(std::string(R"({"jsonrpc":"2.0","id":4,"method":"Status","params":{"pad":")") + std::string(10000, 'x') + "\"}}");
  r = ReadJson(c);
  EXPECT_EQ(r["error"]["code"], pc::kRequestTooLarge);
  EXPECT_EQ(r["error"]["data"]["max_bytes"], 4096);
  // A notification gets no reply; the next request does.
  c.send_line(R"({"jsonrpc":"2.0","method":"Status"})");
  EXPECT_EQ(c.call("Status")["protocol"], "imap/1");
  // Batch: replies in one array, in order, notifications omitted, bad elements answered.
  c.send_line(R"([{"jsonrpc":"2.0","id":"a","method":"Status"},{"jsonrpc":"2.0","method":"Status"},17,)"
              R"({"jsonrpc":"2.0","id":"b","method":"Inspect","params":{"object":{"shape":"cube"}}}])");
  r = ReadJson(c);
  ASSERT_TRUE(r.is_array());
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0]["id"], "a");
  EXPECT_EQ(r[1]["error"]["code"], pc::kInvalidRequest);
  EXPECT_EQ(r[2]["id"], "b");
  EXPECT_NEAR(r[2]["result"]["volume"].get<double>(), 0.001, 1e-12);
  c.send_line("[]");
  EXPECT_EQ(ReadJson(c)["error"]["code"], pc::kInvalidRequest);
  // A duplicate id while the first is in flight is refused.
  c.send_line(std::string(R"({"jsonrpc":"2.0","id":9,"method":"Inspect","params":)") + kSlowInspect + "}");
  c.send_line(R"({"jsonrpc":"2.0","id":9,"method":"Status"})");
  r = ReadJson(c);
  EXPECT_EQ(r["error"]["code"], pc::kInvalidRequest);
  EXPECT_EQ(ReadJson(c)["id"], 9);  // the slow one completes
  EXPECT_EQ(server.Stop(), 0);
}

TEST(RobustnessTest, ClientDisconnectingMidRequestCancelsItAndOthersAreServed) {
  ImapdProcess server({"--workers", "1"});
  {
    Client quitter = Connect(server.port());
    quitter.send("Inspect", Json::parse(kVerySlowInspect));
  }  // closed with the request in flight
  ASSERT_TRUE(server.WaitForLog("method=Inspect .*code=-32005", std::chrono::seconds(30)));
  EXPECT_TRUE(server.WaitForLog("method=Inspect .*message=\"cancelled \\(disconnected\\)\"", std::chrono::seconds(1)));
  Client other = Connect(server.port());
  EXPECT_NEAR(other.call("Inspect", Json::parse(R"({"object":{"shape":"cube","params":{"side":2}}})"))["volume"].get<double>(), 8.0, 1e-12);
  // A connection that sends half a line and vanishes does not disturb anything either.
  {
    Client half = Connect(server.port());
    half.send_line(R"({"jsonrpc":"2.0","id":1,"method":"Sta)");
  }
  EXPECT_EQ(other.call("Status")["protocol"], "imap/1");
  EXPECT_EQ(server.Stop(), 0);
}

TEST(RobustnessTest, FullQueueAnswersBusyAtOnce) {
  ImapdProcess server({"--workers", "1", "--queue-limit", "1"});
  Client c = Connect(server.port());
  std::vector<int64_t> ids;
  for (int i = 0; i < 4; ++i) ids.push_back(c.send("Inspect", Json::parse(kSlowInspect)));
  int busy = 0, ok = 0;
  for (int i = 0; i < 4; ++i) {
    const pc::Response r = c.receive();
    if (r.error && r.error->code == pc::kBusy) ++busy;
    if (r.result) ++ok;
  }
  EXPECT_GE(busy, 2);  // 1 running + 1 queued at most
  EXPECT_GE(ok, 1);
  EXPECT_EQ(server.Stop(), 0);
}

TEST(RobustnessTest, TokenIsRequiredWhenConfigured) {
  ImapdProcess server({"--token", "s3cret"});
  Client anonymous = Connect(server.port());
  try {
    anonymous.call("Status");
    FAIL();
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), pc::kUnauthorized);
  }
  Client wrong = Connect(server.port(), "guess");
  EXPECT_THROW(wrong.call("Status"), RpcError);
  Client right = Connect(server.port(), "s3cret");
  EXPECT_EQ(right.call("Status")["protocol"], "imap/1");
  EXPECT_EQ(server.Stop(), 0);
}

TEST(RobustnessTest, NonLoopbackListenWithoutTokenIsRefused) {
  const CommandResult r = RunCommand(ImapdPath() + " --listen 0.0.0.0:0 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("--token is required"), std::string::npos) << r.out;
}

TEST(RobustnessTest, ThirtyTwoClientsTimesFiftyRequestsAllAnsweredCorrectly) {
  ImapdProcess server({"--workers", "2", "--log-level", "warn"});
  constexpr int kClients = 32;
  constexpr int kRequests = 50;
  std::atomic<int> correct{0};
  std::vector<std::string> failures(kClients);
  std::vector<std::thread> threads;
  for (int t = 0; t < kClients; ++t) {
    threads.emplace_back([&, t] {
      try {
        Client c = Connect(server.port());
        std::vector<Call> calls;
        for (int i = 0; i < kRequests; ++i) {
          if (i % 5 == 0) {
            calls.push_back({"Status", Json::object(), {}});
          } else {
            const double s = 0.01 * (1 + t) + 0.001 * i;  // a distinct cube per request
            calls.push_back({"Inspect", Json{{"object", {{"shape", "cube"}, {"params", {{"side", s}}}}}}, {}});
          }
        }
        const std::vector<Outcome> out = c.call_many(calls, /*window=*/8);
        for (int i = 0; i < kRequests; ++i) {
          if (!out[i].ok()) {
            failures[t] = out[i].error->message;
            continue;
          }
          if (i % 5 == 0) {
            correct += (*out[i].result)["protocol"] == "imap/1";
          } else {
            const double s = 0.01 * (1 + t) + 0.001 * i;
            correct += std::abs((*out[i].result)["volume"].get<double>() - s * s * s) < 1e-12 * (1 + s * s * s);
          }
        }
      } catch (const std::exception& e) {
        failures[t] = e.what();
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < kClients; ++t) EXPECT_TRUE(failures[t].empty()) << "client " << t << ": " << failures[t];
  EXPECT_EQ(correct.load(), kClients * kRequests);
  EXPECT_EQ(server.Stop(), 0);
}

TEST(RobustnessTest, SigtermDrainsInFlightRequestsAndExitsZero) {
  ImapdProcess server({"--workers", "1", "--shutdown-grace-ms", "30000"});
  Client c = Connect(server.port());
  const int64_t id = c.send("Inspect", Json::parse(R"({"object":{"shape":"icosphere","params":{"subdivisions":6}}})"));
  ASSERT_TRUE(server.WaitForLog("listening on"));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  kill(server.pid(), SIGTERM);
  const pc::Response r = c.receive();  // finished within the grace period, not dropped
  EXPECT_EQ(r.id, id);
  EXPECT_TRUE(r.result.has_value());
  EXPECT_EQ(server.Stop(/*signo=*/0), 0);  // already signalled: just wait for the exit
  EXPECT_TRUE(server.WaitForLog("draining", std::chrono::seconds(1)));
}

TEST(RobustnessTest, SigintWithExpiredGraceCancelsAndExitsZero) {
  ImapdProcess server({"--workers", "1", "--shutdown-grace-ms", "0"});
  Client c = Connect(server.port());
  c.send("Inspect", Json::parse(kVerySlowInspect));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(server.Stop(SIGINT), 0);
}

}  // namespace
}  // namespace imap::e2e
