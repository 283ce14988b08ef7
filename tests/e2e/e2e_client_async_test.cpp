// End to end: the C++ client's asynchronous, thread-safe API (clients/client.h) against a live
// imapd — pipelined async calls from several threads, cancel from another thread, progress
// callbacks, reconnect after the server closed the connection, reply timeouts, the Expected
// variants, and a reply of the wrong shape mapped onto ReplyError.
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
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

constexpr auto kMargin = Ms(static_cast<int>(500 * imap::testing::kTimeScale));

double MsSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// An ACD that runs for many seconds (tests/e2e/e2e_cancel_test.cpp, DecomposeAcd).
constexpr const char* kHeavyDecompose =
    R"({"object":{"shape":"torus","params":{"major_segments":128,"minor_segments":64}},
        "method":"acd","lambda":1e-6,"max_parts":4096,"output":"summary"})";
// An ACD of a torus with many cuts, well over 300 ms (e2e_progress_test.cpp).
constexpr const char* kDecompose =
    R"({"object":{"shape":"torus","params":{"major_segments":96,"minor_segments":48}},
        "method":"acd","lambda":0.001,"max_parts":96,"output":"summary"})";

pc::InspectRequest Cube(double side) {
  pc::InspectRequest r;
  r.object.kind = pc::ObjectSpec::Kind::kShape;
  r.object.shape = "cube";
  r.object.shape_params = Json{{"side", side}};
  return r;
}

class ClientAsyncTest : public ImapdSuite<ClientAsyncTest> {
 protected:
  static void SetUpTestSuite() { StartImapd({"--workers", "2", "--max-timeout-ms", "3600000"}); }
  static ClientOptions Options() {
    ClientOptions o;
    o.port = server_->port();
    o.reply_timeout = std::chrono::seconds(120);
    return o;
  }
};

TEST_F(ClientAsyncTest, PipelinedCallsFromSeveralThreadsGetTheirOwnReplies) {
  Client c(Options());
  constexpr int kThreads = 4;
  constexpr int kPerThread = 25;
  std::atomic<int> wrong{0};
  std::atomic<int> callbacks{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      std::vector<std::pair<double, Pending<pc::InspectResult>>> futures;
      for (int i = 0; i < kPerThread; ++i) {
        const double side = 1.0 + t * kPerThread + i;
        if (i % 5 == 4) {
          // A callback and a synchronous call mixed in on the same connection.
          c.async_inspect(Cube(side), [&, side](Expected<pc::InspectResult> r) {
            if (!r.ok() || std::abs(*r->volume - side * side * side) > 1e-9 * side * side * side) ++wrong;
            ++callbacks;
          });
          const pc::InspectResult s = c.inspect(Cube(side + 0.5));
          if (std::abs(*s.volume - std::pow(side + 0.5, 3)) > 1e-9 * std::pow(side + 0.5, 3)) ++wrong;
        } else {
          futures.emplace_back(side, c.async_inspect(Cube(side)));
        }
      }
      for (auto& [side, p] : futures) {
        const pc::InspectResult r = p.get();
        if (std::abs(*r.volume - side * side * side) > 1e-9 * side * side * side) ++wrong;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  const auto until = Clock::now() + std::chrono::seconds(30);
  while (callbacks < kThreads * kPerThread / 5 && Clock::now() < until) std::this_thread::sleep_for(Ms(5));
  EXPECT_EQ(callbacks.load(), kThreads * kPerThread / 5);
  EXPECT_EQ(wrong.load(), 0);
}

TEST_F(ClientAsyncTest, CancelFromAnotherThreadEndsALongDecompose) {
  Client c(Options());
  std::atomic<int64_t> running_id{0};
  CallOptions o;
  o.timeout_ms = 3600000;
  o.on_progress = [&](const Progress& p) { running_id = p.id; };
  std::atomic<int> code{0};
  Clock::time_point cancelled_at{};
  std::atomic<double> reply_after_cancel_ms{-1};
  std::thread waiter([&] {
    try {
      c.decompose(pc::DecodeDecomposeRequest(Json::parse(kHeavyDecompose)), o);
    } catch (const RpcError& e) {
      code = e.code();
      reply_after_cancel_ms = MsSince(cancelled_at);
    }
  });
  // The first progress report tells the request's id (the waiting thread's call has no other).
  const auto until = Clock::now() + std::chrono::seconds(30);
  while (running_id == 0 && Clock::now() < until) std::this_thread::sleep_for(Ms(5));
  ASSERT_NE(running_id.load(), 0) << "no progress report from the decomposition";
  std::this_thread::sleep_for(Ms(200));
  cancelled_at = Clock::now();
  const pc::CancelResult ack = c.cancel(running_id.load());
  waiter.join();
  EXPECT_TRUE(ack.cancelled);
  EXPECT_EQ(ack.id, running_id.load());
  EXPECT_EQ(code.load(), pc::kCancelled);
  EXPECT_LT(reply_after_cancel_ms.load(), static_cast<double>(kMargin.count()));
  EXPECT_EQ(c.status().protocol, "imap/1");  // the connection is fine
}

TEST_F(ClientAsyncTest, ProgressCallbackGetsNonDecreasingFractionsOfItsRequest) {
  Client c(Options());
  std::mutex mu;
  std::vector<Progress> seen;
  CallOptions o;
  o.on_progress = [&](const Progress& p) {
    std::lock_guard lock(mu);
    seen.push_back(p);
  };
  Pending<pc::DecomposeResult> p = c.async_decompose(pc::DecodeDecomposeRequest(Json::parse(kDecompose)), o);
  const pc::DecomposeResult r = p.get();
  EXPECT_GT(r.decomposition.parts.size(), 1u);
  std::lock_guard lock(mu);
  ASSERT_GE(seen.size(), 2u);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].id, p.id);
    EXPECT_GE(seen[i].fraction, 0.0);
    EXPECT_LE(seen[i].fraction, 1.0);
    EXPECT_FALSE(seen[i].state.empty());
    if (i > 0) {
      EXPECT_GE(seen[i].fraction, seen[i - 1].fraction) << "report " << i;
      EXPECT_GT(seen[i].elapsed_ms, seen[i - 1].elapsed_ms) << "report " << i;
    }
  }
  EXPECT_GT(seen.back().fraction, seen.front().fraction);
}

TEST_F(ClientAsyncTest, ReplyTimeoutFailsTheCallCancelsItAndKeepsTheConnection) {
  Client c(Options());
  CallOptions o;
  o.timeout_ms = 3600000;
  o.reply_timeout = Ms(300);
  const auto t0 = Clock::now();
  try {
    c.decompose(pc::DecodeDecomposeRequest(Json::parse(kHeavyDecompose)), o);
    FAIL() << "a many-second decomposition answered within 300 ms";
  } catch (const TimeoutError& e) {
    EXPECT_NE(std::string(e.what()).find("Decompose"), std::string::npos) << e.what();
  }
  const double ms = MsSince(t0);
  EXPECT_GE(ms, 300.0);
  EXPECT_LT(ms, 300.0 + static_cast<double>(kMargin.count()));
  // The Client cancelled it: the server's queue is idle again soon, and the connection works.
  const auto until = Clock::now() + kMargin * 4;
  int64_t active = -1;
  while (Clock::now() < until) {
    active = c.status().queue.active;
    if (active == 0) break;
    std::this_thread::sleep_for(Ms(20));
  }
  EXPECT_EQ(active, 0) << "the timed-out decomposition still runs";
  EXPECT_EQ(c.inspect(Cube(2.0)).volume.value_or(0), 8.0);
}

TEST_F(ClientAsyncTest, ExpectedVariantsReturnErrorsInsteadOfThrowing) {
  Client c(Options());
  Expected<Json> bad = c.try_call("Inspect", Json{{"object", {{"shape", "cube"}}}, {"density", "heavy"}});
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().kind, CallError::Kind::kRpc);
  EXPECT_EQ(bad.error().code, pc::kInvalidParams);
  EXPECT_NE(bad.error().message.find("params.density"), std::string::npos) << bad.error().message;
  EXPECT_THROW(bad.value(), RpcError);
  const Expected<pc::CancelResult> none = c.try_cancel(987654);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code, pc::kNotFound);
  const Expected<pc::InspectResult> good = c.try_inspect(Cube(3.0));
  ASSERT_TRUE(good.ok()) << good.error().message;
  EXPECT_DOUBLE_EQ(good->volume.value_or(0), 27.0);
  // A connection that cannot be made is a value too.
  ClientOptions nowhere = Options();
  nowhere.port = 1;
  EXPECT_THROW(Client{nowhere}, ConnectionError);
}

TEST_F(ClientAsyncTest, SynchronousWaitInsideACallbackIsRefused) {
  Client c(Options());
  std::promise<std::string> what;
  c.async_status([&](Expected<pc::StatusResult>) {
    try {
      c.status();
      what.set_value("no exception");
    } catch (const std::logic_error& e) {
      what.set_value(e.what());
    }
  });
  auto f = what.get_future();
  ASSERT_EQ(f.wait_for(std::chrono::seconds(10)), std::future_status::ready) << "the callback deadlocked";
  EXPECT_NE(f.get().find("reader thread"), std::string::npos);
}

// The server closes idle connections after 300 ms: the next call connects again.
TEST(ClientReconnectTest, NextCallReconnectsAfterTheServerClosedTheConnection) {
  ImapdProcess server({"--workers", "1", "--idle-timeout-ms", "300"});
  ClientOptions o;
  o.port = server.port();
  o.reply_timeout = std::chrono::seconds(60);
  Client c(o);
  EXPECT_EQ(c.status().protocol, "imap/1");
  ASSERT_GE(CountLog(server, "closing idle connection", Ms(5000)), 1u) << "the server did not close the idle connection";
  std::this_thread::sleep_for(Ms(100));
  EXPECT_EQ(c.status().protocol, "imap/1");  // a new connection
  Pending<pc::InspectResult> p = c.async_inspect(Cube(2.0));
  EXPECT_EQ(p.get().volume.value_or(0), 8.0);
  EXPECT_EQ(server.Stop(), 0);
}

// The token goes with every request, async ones and those after a reconnect included.
TEST(ClientReconnectTest, TheTokenIsSentOnEveryRequestAndAfterAReconnect) {
  ImapdProcess server({"--workers", "1", "--token", "s3cret", "--idle-timeout-ms", "300"});
  ClientOptions o;
  o.port = server.port();
  o.reply_timeout = std::chrono::seconds(60);
  o.token = "s3cret";
  Client good(o);
  EXPECT_EQ(good.async_inspect(Cube(2.0)).get().volume.value_or(0), 8.0);
  ASSERT_GE(CountLog(server, "closing idle connection", Ms(5000)), 1u);
  std::this_thread::sleep_for(Ms(100));
  EXPECT_EQ(good.try_status()->protocol, "imap/1");
  o.token = "wrong";
  Client bad(o);
  const Expected<pc::StatusResult> refused = bad.try_status();
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, pc::kUnauthorized);
  EXPECT_EQ(server.Stop(), 0);
}

// A request in flight when the server goes away fails with ConnectionError, not a hang.
TEST(ClientReconnectTest, RequestInFlightFailsWithConnectionErrorWhenTheServerDies) {
  auto server = std::make_unique<ImapdProcess>(std::vector<std::string>{"--workers", "1", "--shutdown-grace-ms", "0",
                                                                        "--max-timeout-ms", "3600000"});
  ClientOptions o;
  o.port = server->port();
  o.reply_timeout = std::chrono::seconds(60);
  Client c(o);
  CallOptions call;
  call.timeout_ms = 3600000;
  Pending<pc::DecomposeResult> p = c.async_decompose(pc::DecodeDecomposeRequest(Json::parse(kHeavyDecompose)), call);
  std::this_thread::sleep_for(Ms(300));
  server->Stop();
  try {
    p.get();
    FAIL() << "the decomposition succeeded";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), pc::kCancelled);  // shutdown cancelled it and answered before closing
  } catch (const ConnectionError&) {
  }
  EXPECT_THROW(c.status(), ConnectionError);  // nothing to reconnect to
}

// A fake server whose Status result has a string where a number belongs: ReplyError naming
// the member, never a nlohmann exception; the connection stays usable.
TEST(ClientReplyTest, AResultOfTheWrongShapeIsAReplyError) {
  const int listener = socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(listener, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(listen(listener, 1), 0);
  socklen_t len = sizeof addr;
  getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len);
  std::thread fake([listener] {
    const int s = accept(listener, nullptr, nullptr);
    std::string in;
    char buf[4096];
    int answered = 0;
    while (answered < 2) {
      const ssize_t n = recv(s, buf, sizeof buf, 0);
      if (n <= 0) break;
      in.append(buf, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = in.find('\n')) != std::string::npos) {
        const Json req = Json::parse(in.substr(0, nl));
        in.erase(0, nl + 1);
        const std::string reply =
            answered++ == 0
                ? protocol::ToLine(protocol::MakeResult(req["id"], Json{{"version", 5}, {"protocol", "imap/1"}}))
                : protocol::ToLine(protocol::MakeResult(req["id"], Json{{"cancelled", true}, {"id", 1}}));
        send(s, reply.data(), reply.size(), MSG_NOSIGNAL);
      }
    }
    close(s);
  });
  ClientOptions o;
  o.port = ntohs(addr.sin_port);
  o.reply_timeout = std::chrono::seconds(10);
  Client c(o);
  try {
    c.status();
    ADD_FAILURE() << "a malformed Status result was accepted";
  } catch (const ReplyError& e) {
    EXPECT_NE(std::string(e.what()).find("Status reply: "), std::string::npos) << e.what();
  }
  EXPECT_EQ(c.cancel(1).id, 1);  // the same connection answers the next call
  fake.join();
  close(listener);
}

// A fake server that closes the first connection after reading one request, and answers every
// request of the second with {"ok": 1}. The failed request's callback starts another call: it
// fails at once (a callback cannot reconnect) instead of deadlocking; the next call from another
// thread connects again.
TEST(ClientReplyTest, ACallbackOfABrokenConnectionFailsFastAndTheNextCallReconnects) {
  const int listener = socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(listener, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(listen(listener, 2), 0);
  socklen_t len = sizeof addr;
  getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len);
  std::thread fake([listener] {
    char buf[4096];
    const int first = accept(listener, nullptr, nullptr);
    std::string got;
    while (got.find('\n') == std::string::npos) {
      const ssize_t n = recv(first, buf, sizeof buf, 0);
      if (n <= 0) break;
      got.append(buf, static_cast<std::size_t>(n));
    }
    close(first);  // one request read, never answered
    const int second = accept(listener, nullptr, nullptr);
    std::string in;
    for (;;) {
      const ssize_t n = recv(second, buf, sizeof buf, 0);
      if (n <= 0) break;
      in.append(buf, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = in.find('\n')) != std::string::npos) {
        const Json req = Json::parse(in.substr(0, nl));
        in.erase(0, nl + 1);
        const std::string reply = protocol::ToLine(protocol::MakeResult(req["id"], Json{{"ok", 1}}));
        send(second, reply.data(), reply.size(), MSG_NOSIGNAL);
      }
    }
    close(second);
  });
  ClientOptions o;
  o.port = ntohs(addr.sin_port);
  o.reply_timeout = std::chrono::seconds(10);
  auto c = std::make_unique<Client>(o);
  std::promise<CallError> first_error, inner_error;
  c->async_call("Status", Json::object(), [&](Expected<Json> r) {
    first_error.set_value(r.ok() ? CallError{} : r.error());
    c->async_call("Status", Json::object(),
                  [&](Expected<Json> inner) { inner_error.set_value(inner.ok() ? CallError{} : inner.error()); });
  });
  auto f1 = first_error.get_future();
  auto f2 = inner_error.get_future();
  ASSERT_EQ(f1.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  ASSERT_EQ(f2.wait_for(std::chrono::seconds(10)), std::future_status::ready) << "the inner call deadlocked";
  EXPECT_EQ(f1.get().message, "the server closed the connection");
  EXPECT_NE(f2.get().message.find("a callback cannot reconnect"), std::string::npos);
  EXPECT_EQ(c->call("Status")["ok"], 1);  // a new connection
  c.reset();
  fake.join();
  close(listener);
}

}  // namespace
}  // namespace imap::e2e
