// End to end: the network-facing limits of imapd against a live server, each driven the way
// a hostile or careless client would: HTTP from a browser, deep JSON, lines without a
// newline, trickling clients, connection floods, fd exhaustion, disconnects with work in
// flight, one client starving others, a client that never reads, token guessing.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <regex>
#include <set>
#include <fstream>
#include <sstream>
#include <thread>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"

namespace imap::e2e {
namespace {

namespace pc = imap::protocol;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using std::chrono::seconds;

// ~0.3-1 s of work per request (the convex hull of 10 242 points dominates).
const char* kMediumInspect = R"({"object":{"shape":"icosphere","params":{"subdivisions":5}}})";
// Minutes of work: only ever cancelled.
const char* kVerySlowInspect = R"({"object":{"shape":"icosphere","params":{"subdivisions":8}}})";

Client Connect(uint16_t port, std::string token = "") { return e2e::Connect(port, seconds(60), std::move(token)); }

// utime + stime of a process [s].
double CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream rest(all.substr(all.rfind(')') + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i)
    if (i == 14 || i == 15) ticks += std::stod(field);
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

TEST(NetworkLimitsTest, HttpFromCurlIsAnsweredOnceAndNothingRuns) {
  ImapdProcess server({"--workers", "1"});
  const std::string url = "http://127.0.0.1:" + std::to_string(server.port()) + "/";
  const std::string body = R"({"jsonrpc":"2.0","id":1,"method":"LoadScene","params":{"scene":{"name":"from_web"}}})";
  // What a page's fetch() sends: a POST with the JSON-RPC line as its body.
  const CommandResult post =
      RunCommand("curl -s -i --max-time 10 -H 'Content-Type: text/plain' --data-binary '" + body + "' " + url);
  EXPECT_NE(post.out.find("HTTP/1.1 400"), std::string::npos) << post.out;
  EXPECT_NE(post.out.find("-32600"), std::string::npos) << post.out;
  EXPECT_NE(post.out.find("not an HTTP server"), std::string::npos) << post.out;
  const CommandResult get = RunCommand("curl -s -i --max-time 10 " + url);
  EXPECT_NE(get.out.find("HTTP/1.1 400"), std::string::npos) << get.out;
  // Nothing the request carried was executed: no LoadScene ran, no scene "from_web" exists.
  EXPECT_EQ(CountLog(server, "method=LoadScene"), 0u);
  Client c = Connect(server.port());
  EXPECT_EQ(c.call("Scenes").dump().find("from_web"), std::string::npos);
}

TEST(NetworkLimitsTest, HostHeaderLineClosesTheConnectionAndLaterLinesDoNotRun) {
  ImapdProcess server({"--workers", "1"});
  RawConnection raw(server.port());
  ASSERT_TRUE(raw.Send(StatusLine(1)));
  auto first = raw.ReadLine();
  ASSERT_TRUE(first);
  EXPECT_EQ(ErrorCode(*first), 0);
  // A header line followed by a request in the same packet: one error, closed, not run.
  ASSERT_TRUE(raw.Send("Host: 127.0.0.1\r\n" + std::string(R"({"jsonrpc":"2.0","id":2,"method":"LoadScene",)") +
                       R"("params":{"scene":{"name":"smuggled"}}})" + "\n"));
  bool closed = false;
  const std::string rest = raw.ReadToEof(milliseconds(5000), &closed);
  EXPECT_TRUE(closed);
  ASSERT_NE(rest.find('\n'), std::string::npos) << rest;
  EXPECT_EQ(ErrorCode(rest.substr(0, rest.find('\n'))), pc::kInvalidRequest);
  EXPECT_EQ(rest.find('\n'), rest.size() - 1) << "more than one reply: " << rest;
  EXPECT_EQ(CountLog(server, "method=LoadScene"), 0u);
}

TEST(NetworkLimitsTest, DeeplyNestedNotificationIsRefusedAndTheServerLives) {
  ImapdProcess server({"--workers", "1"});
  RawConnection raw(server.port());
  // 100k levels in a notification's params: recursion on it would overflow the stack.
  ASSERT_TRUE(raw.Send(R"({"jsonrpc":"2.0","method":"Inspect","params":{"object":)" + std::string(100000, '[') +
                       std::string(100000, ']') + "}}\n"));
  auto reply = raw.ReadLine();
  ASSERT_TRUE(reply);
  EXPECT_EQ(ErrorCode(*reply), pc::kInvalidRequest);
  ASSERT_TRUE(raw.Send(StatusLine(7)));
  reply = raw.ReadLine();
  ASSERT_TRUE(reply);
  EXPECT_EQ(Json::parse(*reply)["id"], 7);
  EXPECT_EQ(kill(server.pid(), 0), 0);
}

TEST(NetworkLimitsTest, LinesWithoutNewlineBeyondTheBufferBudgetGetBusyAndClose) {
  ImapdProcess server({"--workers", "1", "--max-request-bytes", "1000000", "--max-buffered-bytes", "3000000"});
  const std::string chunk = R"({"jsonrpc":"2.0","id":1,"method":"Status","params":{"pad":")" + std::string(900000, 'x');
  RawConnection a(server.port());
  RawConnection b(server.port());
  RawConnection c(server.port());
  ASSERT_TRUE(a.Send(chunk));
  std::this_thread::sleep_for(milliseconds(300));
  ASSERT_TRUE(b.Send(chunk));
  std::this_thread::sleep_for(milliseconds(300));
  c.Send(chunk);  // ~3.1 MB allocated in total would exceed the 3 MB budget
  bool closed = false;
  const std::string got = c.ReadToEof(milliseconds(5000), &closed);
  EXPECT_TRUE(closed);
  ASSERT_NE(got.find('\n'), std::string::npos) << got;
  EXPECT_EQ(ErrorCode(got.substr(0, got.find('\n'))), pc::kBusy);
  // The first two are still served once their lines end; a new client is served too.
  ASSERT_TRUE(a.Send("\"}}\n"));
  auto reply = a.ReadLine();
  ASSERT_TRUE(reply);
  EXPECT_EQ(Json::parse(*reply)["id"], 1);
  a.Close();
  Client other = Connect(server.port());
  EXPECT_EQ(other.call("Status")["protocol"], "imap/1");
}

TEST(NetworkLimitsTest, TricklingClientIsClosedAtTheLineDeadline) {
  ImapdProcess server({"--workers", "1", "--line-timeout-ms", "800", "--idle-timeout-ms", "600000"});
  RawConnection slow(server.port());
  const auto t0 = Clock::now();
  const std::string line = StatusLine(1);
  bool closed_by_server = false;
  for (std::size_t i = 0; i + 1 < line.size() && Clock::now() - t0 < seconds(5); ++i) {
    if (!slow.Send(line.substr(i, 1))) {
      closed_by_server = true;
      break;
    }
    pollfd p{slow.fd(), POLLIN, 0};
    if (poll(&p, 1, 100) > 0) break;  // the server answered (and closed)
  }
  bool closed = false;
  const std::string got = slow.ReadToEof(milliseconds(3000), &closed);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_TRUE(closed || closed_by_server);
  EXPECT_LT(s, 3.0);
  ASSERT_NE(got.find('\n'), std::string::npos) << got;
  EXPECT_EQ(ErrorCode(got.substr(0, got.find('\n'))), pc::kTimedOut);
  // A client that sends whole lines slowly is not affected.
  RawConnection steady(server.port());
  for (int i = 0; i < 3; ++i) {
    std::this_thread::sleep_for(milliseconds(500));
    ASSERT_TRUE(steady.Send(StatusLine(10 + i)));
    auto reply = steady.ReadLine();
    ASSERT_TRUE(reply);
    EXPECT_EQ(ErrorCode(*reply), 0);
  }
}

TEST(NetworkLimitsTest, IdleTimeoutCountsOnlyCompleteLines) {
  // Trickled bytes that never end a line do not keep a connection alive.
  ImapdProcess server({"--workers", "1", "--idle-timeout-ms", "600", "--line-timeout-ms", "600000"});
  RawConnection slow(server.port());
  const auto t0 = Clock::now();
  bool closed = false;
  while (Clock::now() - t0 < seconds(5)) {
    if (!slow.Send("{")) {
      closed = true;  // the server closed it already
      break;
    }
    pollfd p{slow.fd(), POLLIN, 0};
    if (poll(&p, 1, 100) > 0) {
      slow.ReadToEof(milliseconds(1000), &closed);
      break;
    }
  }
  EXPECT_TRUE(closed);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 3.0);
}

TEST(NetworkLimitsTest, PerAddressCapAndReserveKeepANewClientServed) {
  ImapdProcess server({"--workers", "1", "--max-connections", "8", "--reserved-connections", "2",
                       "--max-connections-per-ip", "5"});
  std::vector<std::unique_ptr<RawConnection>> flood;
  for (int i = 0; i < 5; ++i) flood.push_back(std::make_unique<RawConnection>(server.port()));
  for (auto& f : flood) {  // every one is served
    ASSERT_TRUE(f->Send(StatusLine(1)));
    ASSERT_TRUE(f->ReadLine());
  }
  RawConnection sixth(server.port());
  bool closed = false;
  std::string got = sixth.ReadToEof(milliseconds(3000), &closed);
  EXPECT_TRUE(closed);
  EXPECT_NE(got.find(std::to_string(pc::kBusy)), std::string::npos) << got;
  // Another address fills the rest up to the reserve, then only new addresses get in.
  std::vector<std::unique_ptr<RawConnection>> second;
  second.push_back(std::make_unique<RawConnection>(server.port(), "127.0.0.2"));
  ASSERT_TRUE(second.back()->Send(StatusLine(2)));
  ASSERT_TRUE(second.back()->ReadLine());
  RawConnection more(server.port(), "127.0.0.2");  // 7th of 8: reserved, 127.0.0.2 holds one
  got = more.ReadToEof(milliseconds(3000), &closed);
  EXPECT_TRUE(closed);
  RawConnection fresh(server.port(), "127.0.0.3");
  ASSERT_TRUE(fresh.Send(StatusLine(3)));
  auto reply = fresh.ReadLine();
  ASSERT_TRUE(reply);
  EXPECT_EQ(ErrorCode(*reply), 0);
}

TEST(NetworkLimitsTest, FdExhaustionBacksOffInsteadOfSpinning) {
  rlimit original{};
  ASSERT_EQ(getrlimit(RLIMIT_NOFILE, &original), 0);
  rlimit low = original;
  low.rlim_cur = 48;
  ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &low), 0);
  std::unique_ptr<ImapdProcess> server;
  try {
    server = std::make_unique<ImapdProcess>(std::vector<std::string>{"--workers", "1", "--empty-scene"});
  } catch (...) {
    setrlimit(RLIMIT_NOFILE, &original);
    throw;
  }
  ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &original), 0);  // only the server keeps the low limit
  std::vector<std::unique_ptr<RawConnection>> conns;
  for (int i = 0; i < 60; ++i) conns.push_back(std::make_unique<RawConnection>(server->port()));
  ASSERT_TRUE(server->WaitForLog("accept failed", seconds(10)));
  const double cpu0 = CpuSeconds(server->pid());
  std::this_thread::sleep_for(seconds(3));
  const double cpu = CpuSeconds(server->pid()) - cpu0;
  EXPECT_LT(cpu, 0.5) << "the accept loop spins";
  EXPECT_LE(CountLog(*server, "accept failed"), 2u);
  // Once descriptors are free again, new clients are served.
  conns.clear();
  Client c = Connect(server->port());
  EXPECT_EQ(c.call("Status")["protocol"], "imap/1");
  EXPECT_EQ(server->Stop(), 0);
}

TEST(NetworkLimitsTest, DisconnectCancelsNotificationsInFlight) {
  ImapdProcess server({"--workers", "1", "--max-inflight", "8"});
  {
    RawConnection quitter(server.port());
    std::string lines;
    for (int i = 0; i < 20; ++i)
      lines += std::string(R"({"jsonrpc":"2.0","method":"Inspect","params":)") + kVerySlowInspect + "}\n";
    ASSERT_TRUE(quitter.Send(lines));
    std::this_thread::sleep_for(milliseconds(300));
  }  // gone, with heavy notifications running and queued
  ASSERT_TRUE(server.WaitForLog("method=Inspect .*code=-32005", seconds(30)));
  Client other = Connect(server.port());
  const auto t0 = Clock::now();
  EXPECT_NEAR(other.call("Inspect", Json::parse(R"({"object":{"shape":"cube"}})"))["volume"].get<double>(), 0.001, 1e-12);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 10.0);
  // Only the 8 that were in flight ever started; the 12 lines behind them were dropped.
  std::this_thread::sleep_for(milliseconds(500));
  EXPECT_LE(CountLog(server, "method=Inspect .*code=-32005"), 8u);
}

TEST(NetworkLimitsTest, OneClientsBacklogDoesNotDelayAnother) {
  ImapdProcess server({"--workers", "1", "--max-inflight", "64"});
  RawConnection hog(server.port());
  std::string lines;
  for (int i = 1; i <= 8; ++i)
    lines += R"({"jsonrpc":"2.0","id":)" + std::to_string(i) + R"(,"method":"Inspect","params":)" + kMediumInspect + "}\n";
  ASSERT_TRUE(hog.Send(lines));
  std::this_thread::sleep_for(milliseconds(200));  // the hog's eight are queued first
  RawConnection polite(server.port());
  const auto t0 = Clock::now();
  ASSERT_TRUE(polite.Send(R"({"jsonrpc":"2.0","id":"status","method":"Status"})" "\n"));
  auto reply = polite.ReadLine();
  ASSERT_TRUE(reply);
  EXPECT_EQ(Json::parse(*reply)["id"], "status");  // inline: never queued behind planning
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 1.0);
  // The hog's jobs already answered when polite's request is queued (the log is written as a
  // job ends): on a loaded machine some may be, and they waited for nothing of polite's.
  const std::size_t hog_done = CountLog(server, "method=Inspect");
  ASSERT_TRUE(polite.Send(R"({"jsonrpc":"2.0","id":"polite","method":"Inspect","params":{"object":{"shape":"cube"}}})" "\n"));
  reply = polite.ReadLine(milliseconds(60000));
  ASSERT_TRUE(reply);
  EXPECT_EQ(ErrorCode(*reply), 0);
  for (int i = 0; i < 8; ++i) ASSERT_TRUE(hog.ReadLine(milliseconds(60000)));
  // Round robin: once queued, polite's request waited for the hog's running job and at most
  // one more, not for all those left.
  int hog_before = 0;
  bool seen = false;
  for (const auto& l : server.log()) {
    if (l.find("method=Inspect") == std::string::npos) continue;
    if (l.find("id=\"polite\"") != std::string::npos) {
      seen = true;
      break;
    }
    ++hog_before;
  }
  EXPECT_TRUE(seen);
  EXPECT_LE(hog_before - static_cast<int>(hog_done), 2) << hog_done << " of the hog's jobs were done before";
}

TEST(NetworkLimitsTest, PipelinedRequestsBeyondMaxInflightWaitUnstarted) {
  ImapdProcess server({"--workers", "1", "--max-inflight", "4"});
  RawConnection pipeliner(server.port());
  std::string lines;
  for (int i = 1; i <= 200; ++i)
    lines += R"({"jsonrpc":"2.0","id":)" + std::to_string(i) + R"(,"method":"Inspect","params":)" + kMediumInspect + "}\n";
  ASSERT_TRUE(pipeliner.Send(lines));  // one write: the server reads it in one or two chunks
  std::this_thread::sleep_for(milliseconds(300));
  Client observer = Connect(server.port());
  const Json status = observer.call("Status");
  // At most the pipeliner's 4 plus this Status are in flight; nothing more is queued.
  EXPECT_LE(status["requests"]["in_flight"].get<int>(), 5) << status.dump();
  EXPECT_LE(status["queue"]["queued"].get<int>(), 4) << status.dump();
}

TEST(NetworkLimitsTest, CancelAndStatusAreAnsweredWhileTheConnectionIsAtItsLimit) {
  ImapdProcess server({"--workers", "1", "--max-inflight", "4"});
  RawConnection c(server.port());
  std::string lines;
  for (int i = 1; i <= 6; ++i)
    lines += R"({"jsonrpc":"2.0","id":)" + std::to_string(i) + R"(,"method":"Inspect","params":)" + kVerySlowInspect + "}\n";
  ASSERT_TRUE(c.Send(lines));  // 4 in flight, 2 waiting
  std::this_thread::sleep_for(milliseconds(300));
  const auto t0 = Clock::now();
  ASSERT_TRUE(c.Send(R"({"jsonrpc":"2.0","id":"s","method":"Status"})" "\n"
                     R"({"jsonrpc":"2.0","id":"c","method":"Cancel","params":{"id":1}})" "\n"));
  std::set<std::string> answered;
  bool cancelled_one = false;
  while (answered.size() < 2 || !cancelled_one) {
    auto reply = c.ReadLine(milliseconds(20000));
    ASSERT_TRUE(reply) << "no reply";
    const Json j = Json::parse(*reply);
    if (j["id"] == "s" || j["id"] == "c") {
      EXPECT_EQ(ErrorCode(*reply), 0) << *reply;
      EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 1.0) << *reply;
      answered.insert(j["id"].get<std::string>());
    } else if (j["id"] == 1) {
      EXPECT_EQ(ErrorCode(*reply), pc::kCancelled);
      cancelled_one = true;
    }
  }
}

TEST(NetworkLimitsTest, ClientThatNeverReadsIsNotReadFromEither) {
  ImapdProcess server({"--workers", "1", "--max-inflight", "4", "--max-write-queue-bytes", "65536",
                       "--log-level", "warn"});
  RawConnection reader_less(server.port());
  // Each request is ~2 kB and so is its reply (the id is echoed).
  const std::string line = R"({"jsonrpc":"2.0","id":")" + std::string(2000, 'i') + R"(","method":"Nope"})" "\n";
  std::string burst;
  for (int i = 0; i < 32; ++i) burst += line;
  std::size_t sent = 0;
  auto blocked_since = Clock::now();
  bool blocked = false;
  while (sent < (80u << 20)) {
    const ssize_t n = send(reader_less.fd(), burst.data(), burst.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      blocked_since = Clock::now();
      if (static_cast<std::size_t>(n) < burst.size()) {
        // finish the partial burst so the stream stays line-aligned
        std::size_t done = static_cast<std::size_t>(n);
        while (done < burst.size() && Clock::now() - blocked_since < seconds(2)) {
          const ssize_t m = send(reader_less.fd(), burst.data() + done, burst.size() - done, MSG_NOSIGNAL | MSG_DONTWAIT);
          if (m > 0) {
            done += static_cast<std::size_t>(m);
            sent += static_cast<std::size_t>(m);
          } else {
            std::this_thread::sleep_for(milliseconds(5));
          }
        }
      }
      continue;
    }
    ASSERT_TRUE(errno == EAGAIN || errno == EWOULDBLOCK) << std::strerror(errno);
    if (Clock::now() - blocked_since > milliseconds(1500)) {
      blocked = true;
      break;
    }
    std::this_thread::sleep_for(milliseconds(5));
  }
  std::printf("a client that never reads got %zu bytes in before the server stopped reading\n", sent);
  EXPECT_TRUE(blocked) << sent << " bytes accepted from a client that reads nothing";
  EXPECT_LT(sent, 50u << 20);
  Client other = Connect(server.port());
  EXPECT_EQ(other.call("Status")["protocol"], "imap/1");
}

TEST(NetworkLimitsTest, FailedAuthsCloseTheConnectionAndBlockTheAddress) {
  ImapdProcess server({"--token", "s3cret", "--max-auth-failures", "3", "--auth-failures-per-minute", "5"});
  RawConnection guesser(server.port());
  std::string guesses;
  for (int i = 0; i < 6; ++i) guesses += StatusLine(i, "guess" + std::to_string(i));
  ASSERT_TRUE(guesser.Send(guesses));
  bool closed = false;
  const std::string got = guesser.ReadToEof(milliseconds(5000), &closed);
  EXPECT_TRUE(closed);
  std::istringstream replies(got);
  std::string r;
  int unauthorized = 0;
  while (std::getline(replies, r)) {
    EXPECT_EQ(ErrorCode(r), pc::kUnauthorized);
    ++unauthorized;
  }
  EXPECT_EQ(unauthorized, 3);  // the connection closed after the third
  // Two more failures use up the address's five per minute: then even the right token is
  // refused unchecked.
  RawConnection again(server.port());
  ASSERT_TRUE(again.Send(StatusLine(10, "x") + StatusLine(11, "y")));
  ASSERT_TRUE(again.ReadLine());
  ASSERT_TRUE(again.ReadLine());
  RawConnection right(server.port());
  ASSERT_TRUE(right.Send(StatusLine(12, "s3cret")));
  auto reply = right.ReadLine();
  ASSERT_TRUE(reply);
  EXPECT_EQ(ErrorCode(*reply), pc::kUnauthorized);
  EXPECT_NE(reply->find("retry in"), std::string::npos) << *reply;
  // Another address is not affected.
  RawConnection elsewhere(server.port(), "127.0.0.2");
  ASSERT_TRUE(elsewhere.Send(StatusLine(13, "s3cret")));
  reply = elsewhere.ReadLine();
  ASSERT_TRUE(reply);
  EXPECT_EQ(ErrorCode(*reply), 0);
}

}  // namespace
}  // namespace imap::e2e
