#pragma once
/// @file
/// Client-side helpers of the e2e tests, on top of imapd_process.h: a client connected to a
/// test's imapd, the error code of one call, one imapd shared by a test suite, a raw TCP
/// connection that sends bytes and reads reply lines, log counting, the warm-roadmap wait.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <regex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "clients/client.h"
#include "tests/e2e/imapd_process.h"
#include "tests/test_support.h"

namespace imap::e2e {

/// Longest wait for one reply in the e2e tests unless a test asks for another [ms].
inline constexpr std::chrono::milliseconds kReplyTimeout{120000};

/// A client of the imapd listening on 127.0.0.1:`port`. It waits at most `reply_timeout` for a
/// reply (0: forever) and sends `token` as "auth" when it is not empty.
inline Client Connect(uint16_t port, std::chrono::milliseconds reply_timeout = kReplyTimeout,
                      std::string token = "") {
  ClientOptions o;
  o.port = port;
  o.token = std::move(token);
  o.reply_timeout = reply_timeout;
  return Client(o);
}

/// The error code of `method(params)` on `c`, 0 when the call succeeded; the error's message
/// and data in `message` and `data` when they are given (left alone on success).
inline int ErrorCode(Client& c, std::string_view method, const Json& params, std::string* message = nullptr,
                     Json* data = nullptr) {
  try {
    c.call(method, params);
  } catch (const RpcError& e) {
    if (message) *message = e.what();
    if (data) *data = e.data();
    return e.code();
  }
  return 0;
}

/// The error code of one reply line, 0 when it is a result. Throws when it is not JSON.
inline int ErrorCode(const std::string& reply_line) {
  const Json j = Json::parse(reply_line);
  return j.contains("error") ? j["error"]["code"].get<int>() : 0;
}

/// A Status request line with id `id` (and "auth" when `auth` is not empty), '\n' included.
inline std::string StatusLine(int id, const std::string& auth = "") {
  std::string line = R"({"jsonrpc":"2.0","id":)" + std::to_string(id) + R"(,"method":"Status")";
  if (!auth.empty()) line += R"(,"auth":")" + auth + "\"";
  return line + "}\n";
}

/// The log lines of `server` matching `pattern` (ECMAScript regex, searched). With a positive
/// `wait_for_one`, first waits that long for one to arrive: imapd writes a line before it
/// answers, but the test reads its stderr on another thread, maybe after the reply.
inline std::size_t CountLog(ImapdProcess& server, const std::string& pattern,
                            std::chrono::milliseconds wait_for_one = std::chrono::milliseconds(0)) {
  if (wait_for_one.count() > 0) server.WaitForLog(pattern, wait_for_one);
  const std::regex re(pattern);
  std::size_t n = 0;
  for (const std::string& l : server.log()) n += std::regex_search(l, re) ? 1 : 0;
  return n;
}

/// The log lines of `server` matching `pattern` once there are at least `n` of them, or their
/// count after `timeout`: the reader thread may still be behind the lines written before a reply.
inline std::size_t CountLogOnceAtLeast(ImapdProcess& server, const std::string& pattern, std::size_t n,
                                       std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  std::size_t count = CountLog(server, pattern);
  while (count < n && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    count = CountLog(server, pattern);
  }
  return count;
}

/// Polls Status every 100 ms until every roadmap of the active scene has finished ("ready" or
/// "failed"; at least one roadmap) and returns Status's `roadmaps`; after `timeout` (times the
/// sanitizer builds' kTimeScale), a test failure and an empty array.
inline Json WaitForRoadmaps(Client& c, std::chrono::seconds timeout = std::chrono::seconds(180)) {
  timeout = std::chrono::seconds(static_cast<long>(static_cast<double>(timeout.count()) * imap::testing::kTimeScale));
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    const Json s = c.call("Status");
    bool done = !s["roadmaps"].empty();
    for (const Json& r : s["roadmaps"]) done = done && (r["state"] == "ready" || r["state"] == "failed");
    if (done) return s["roadmaps"];
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ADD_FAILURE() << "roadmaps not finished after " << timeout.count() << " s";
  return Json::array();
}

/// One imapd shared by every test of the suite `Suite`, a fixture declared as
/// `class Suite : public ImapdSuite<Suite>` (or `ImapdSuite<Suite, ::testing::TestWithParam<P>>`)
/// whose SetUpTestSuite calls StartImapd. The TearDownTestSuite given here stops it and expects
/// exit code 0; a suite that defines its own calls StopImapd.
template <class Suite, class Base = ::testing::Test>
class ImapdSuite : public Base {
 protected:
  /// Starts the suite's imapd (ImapdProcess's arguments).
  static void StartImapd(std::vector<std::string> args) { server_ = std::make_unique<ImapdProcess>(std::move(args)); }
  /// Stops it with SIGTERM and expects exit code 0; nothing when it is not running.
  static void StopImapd() {
    if (!server_) return;
    EXPECT_EQ(server_->Stop(), 0) << "the suite's imapd exit code";
    server_.reset();
  }
  static void TearDownTestSuite() { StopImapd(); }
  /// A client of the suite's imapd (see e2e::Connect).
  static Client Connect(std::chrono::milliseconds reply_timeout = kReplyTimeout) {
    return e2e::Connect(server_->port(), reply_timeout);
  }

  /// The suite's imapd while it runs.
  static inline std::unique_ptr<ImapdProcess> server_;
};

/// A plain TCP connection to 127.0.0.1:`port`, optionally from another loopback address
/// `source` (e.g. "127.0.0.2"): sends raw bytes, reads '\n'-terminated lines.
class RawConnection {
 public:
  explicit RawConnection(uint16_t port, const char* source = nullptr) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    if (fd_ < 0) throw std::runtime_error("socket failed");
    if (source) {
      sockaddr_in local{};
      local.sin_family = AF_INET;
      inet_pton(AF_INET, source, &local.sin_addr);
      if (bind(fd_, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0) {
        Close();
        throw std::runtime_error("bind failed");
      }
    }
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(port);
    inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
    if (connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      Close();
      throw std::runtime_error("connect failed");
    }
  }
  ~RawConnection() { Close(); }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  void Close() {
    if (fd_ >= 0) close(fd_);
    fd_ = -1;
  }
  int fd() const { return fd_; }

  /// Sends every byte (blocking); false when the server closed the connection.
  bool Send(const std::string& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n <= 0) return false;
      done += static_cast<std::size_t>(n);
    }
    return true;
  }

  /// The next line (without '\n'), or nullopt on EOF or after `timeout` (`eof` tells which).
  std::optional<std::string> ReadLine(std::chrono::milliseconds timeout = std::chrono::milliseconds(10000),
                                      bool* eof = nullptr) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const std::size_t nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      if (!Fill(until, eof)) return std::nullopt;
    }
  }

  /// Everything until the server closes; `closed` false when `timeout` passed first.
  std::string ReadToEof(std::chrono::milliseconds timeout, bool* closed) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    bool eof = false;
    while (Fill(until, &eof)) {
    }
    *closed = eof;
    std::string all = std::move(buffer_);
    buffer_.clear();
    return all;
  }

 private:
  // Reads what is there (waiting until `until`); false on EOF, error or timeout.
  bool Fill(std::chrono::steady_clock::time_point until, bool* eof) {
    if (eof) *eof = false;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now()).count();
    if (left <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left)) <= 0) return false;
    char chunk[65536];
    const ssize_t n = recv(fd_, chunk, sizeof chunk, 0);
    if (n <= 0) {
      if (eof) *eof = true;
      return false;
    }
    buffer_.append(chunk, static_cast<std::size_t>(n));
    return true;
  }

  int fd_ = -1;
  std::string buffer_;
};

}  // namespace imap::e2e
