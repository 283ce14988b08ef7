#include "clients/client.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "protocol/error_codes.h"

namespace imap {

namespace {

using Clock = std::chrono::steady_clock;

/// How often the reader thread wakes to check reply timeouts when nothing arrives.
constexpr int kReaderTickMs = 20;

CallError Failure(CallError::Kind kind, std::string message) {
  CallError e;
  e.kind = kind;
  e.message = std::move(message);
  return e;
}

/// What the reader hands to a request's completion: the result, or the error.
using RawOutcome = Expected<Json>;
using RawDone = std::function<void(RawOutcome)>;

void CloseFd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

}  // namespace

std::exception_ptr CallError::ToException() const {
  switch (kind) {
    case Kind::kRpc:
      return std::make_exception_ptr(RpcError(code, message, data));
    case Kind::kTimeout:
      return std::make_exception_ptr(TimeoutError(message));
    case Kind::kReply:
      return std::make_exception_ptr(ReplyError(message));
    case Kind::kConnection:
      break;
  }
  return std::make_exception_ptr(ConnectionError(message));
}

void CallError::Throw() const { std::rethrow_exception(ToException()); }

struct Client::Impl {
  explicit Impl(ClientOptions o) : options(std::move(o)) {}
  ~Impl() { Close("the client was closed"); }

  struct Entry {
    RawDone done;
    ProgressCallback progress;
    Clock::time_point deadline = Clock::time_point::max();
    std::string method;
  };

  ClientOptions options;

  // io_mu: connecting, writing and closing the socket (fd changes only under it).
  std::mutex io_mu;
  int fd = -1;
  std::thread reader;

  // mu: everything below.
  std::mutex mu;
  std::condition_variable unclaimed_cv;
  bool connected = false;
  uint64_t generation = 0;  // connections made so far; the reader's is the current one
  std::string broken_reason = "not connected";
  int64_t next_id = 1;
  std::map<int64_t, Entry> pending;
  std::set<int64_t> abandoned;             // timed-out requests: their replies are dropped
  std::vector<int64_t> cancels_to_send;    // timed-out requests still to be cancelled
  std::deque<std::string> unclaimed;       // lines no pending entry claims (receive, read_line)
  std::atomic<std::thread::id> reader_id{};

  // --- connection -------------------------------------------------------------------------

  // Opens a socket connected to host:port within the connect timeout. Throws.
  int Dial() const {
    const std::string where = options.host + ":" + std::to_string(options.port);
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    addrinfo* list = nullptr;
    const std::string port = std::to_string(options.port);
    const int rc = ::getaddrinfo(options.host.c_str(), port.c_str(), &hints, &list);
    if (rc != 0) throw ConnectionError("cannot resolve " + options.host + ": " + ::gai_strerror(rc));
    const auto until = Clock::now() + options.connect_timeout;
    std::string last_error = "no address";
    bool timed_out = false;
    int result = -1;
    for (addrinfo* a = list; a && result < 0; a = a->ai_next) {
      int s = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
      if (s < 0) {
        last_error = std::strerror(errno);
        continue;
      }
      const int flags = ::fcntl(s, F_GETFL, 0);
      ::fcntl(s, F_SETFL, flags | O_NONBLOCK);
      int err = 0;
      if (::connect(s, a->ai_addr, a->ai_addrlen) != 0) {
        err = errno;
        if (err == EINPROGRESS) {
          const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()).count();
          pollfd p{s, POLLOUT, 0};
          const int n = left > 0 ? ::poll(&p, 1, static_cast<int>(left)) : 0;
          if (n <= 0) {
            err = ETIMEDOUT;
            timed_out = true;
          } else {
            socklen_t len = sizeof err;
            ::getsockopt(s, SOL_SOCKET, SO_ERROR, &err, &len);
          }
        }
      }
      if (err != 0) {
        last_error = std::strerror(err);
        ::close(s);
        continue;
      }
      ::fcntl(s, F_SETFL, flags & ~O_NONBLOCK);
      const int one = 1;
      ::setsockopt(s, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      result = s;
    }
    ::freeaddrinfo(list);
    if (result < 0 && timed_out) throw TimeoutError("connect to " + where + " timed out");
    if (result < 0) throw ConnectionError("cannot connect to " + where + ": " + last_error);
    return result;
  }

  // Connects when not connected. Caller holds io_mu. Throws ConnectionError.
  void EnsureConnectedLocked() {
    {
      std::lock_guard lock(mu);
      if (connected) return;
      if (reader.joinable() && std::this_thread::get_id() == reader.get_id())
        throw ConnectionError("the connection broke (" + broken_reason + "); a callback cannot reconnect");
    }
    if (reader.joinable()) reader.join();
    CloseFd(fd);
    fd = Dial();
    uint64_t gen = 0;
    {
      std::lock_guard lock(mu);
      connected = true;
      gen = ++generation;
      abandoned.clear();
      cancels_to_send.clear();
    }
    reader = std::thread([this, gen, s = fd] { ReadLoop(gen, s); });
  }

  // Marks connection `gen` broken (no-op for an older one), shuts its socket `s` down and wakes
  // receive()/read_line(); returns the requests in flight, for FailAll. `s` must stay open
  // during the call: the reader's own socket, or the current one under io_mu.
  std::map<int64_t, Entry> TakeBroken(uint64_t gen, int s, const std::string& reason) {
    std::map<int64_t, Entry> failed;
    {
      std::lock_guard lock(mu);
      if (gen != generation || !connected) return failed;
      connected = false;
      broken_reason = reason;
      failed.swap(pending);
      unclaimed_cv.notify_all();
    }
    ::shutdown(s, SHUT_RDWR);
    return failed;
  }

  // Fails each of `failed` with ConnectionError(reason). Called with no lock held.
  static void FailAll(std::map<int64_t, Entry>& failed, const std::string& reason) {
    for (auto& [id, e] : failed) e.done(Failure(CallError::Kind::kConnection, reason));
  }

  // TakeBroken + FailAll, on the reader thread.
  void Broken(uint64_t gen, int s, const std::string& reason) {
    auto failed = TakeBroken(gen, s, reason);
    FailAll(failed, reason);
  }

  // Closes the connection (destructor): requests in flight fail with ConnectionError(reason).
  void Close(const std::string& reason) {
    std::map<int64_t, Entry> failed;
    {
      std::lock_guard io(io_mu);
      uint64_t gen = 0;
      {
        std::lock_guard lock(mu);
        gen = generation;
      }
      if (fd >= 0) failed = TakeBroken(gen, fd, reason);
    }
    FailAll(failed, reason);
    if (reader.joinable()) {
      if (std::this_thread::get_id() == reader.get_id()) reader.detach();
      else reader.join();
    }
    std::lock_guard io(io_mu);
    CloseFd(fd);
  }

  // Writes all of `bytes` on the current socket. Caller holds io_mu. False on failure.
  bool WriteAllLocked(const std::string& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::send(fd, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      done += static_cast<std::size_t>(n);
    }
    return true;
  }

  // --- reader -------------------------------------------------------------------------------

  void ReadLoop(uint64_t gen, int s) {
    reader_id = std::this_thread::get_id();
    std::string buffer;
    std::size_t scanned = 0;
    char chunk[65536];
    for (;;) {
      ExpireTimeouts(gen);
      pollfd p{s, POLLIN, 0};
      const int n = ::poll(&p, 1, kReaderTickMs);
      if (n < 0 && errno != EINTR) {
        Broken(gen, s, std::string("poll failed: ") + std::strerror(errno));
        return;
      }
      if (n <= 0) continue;
      const ssize_t got = ::recv(s, chunk, sizeof chunk, 0);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) {
        Broken(gen, s, got == 0 ? "the server closed the connection" : std::string("read failed: ") + std::strerror(errno));
        return;
      }
      buffer.append(chunk, static_cast<std::size_t>(got));
      std::size_t start = 0;
      for (;;) {
        const std::size_t nl = buffer.find('\n', scanned);
        if (nl == std::string::npos) break;
        std::string line = buffer.substr(start, nl - start);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        start = nl + 1;
        scanned = start;
        if (!Dispatch(gen, s, std::move(line))) return;
      }
      buffer.erase(0, start);
      scanned = buffer.size();
      if (buffer.size() > options.max_line_bytes) {
        Broken(gen, s, "reply line longer than max_line_bytes");
        return;
      }
    }
  }

  // Routes one line; false when the connection was declared broken.
  bool Dispatch(uint64_t gen, int s, std::string line) {
    const Json message = Json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (message.is_discarded()) {
      Broken(gen, s, "the server sent invalid JSON: " + line.substr(0, 200));
      return false;
    }
    if (message.is_array()) {
      // A batch reply (the client library sends no batches: a send_line caller did).
      Unclaimed(std::move(line));
      return true;
    }
    if (message.is_object() && message.contains("method") && !message.contains("id")) {
      ProgressCallback progress;
      Progress p;
      const Json& params = message.contains("params") ? message["params"] : Json();
      if (message["method"] == "Progress" && params.is_object() && params.contains("id") &&
          params["id"].is_number_integer()) {
        p.id = params["id"].get<int64_t>();
        std::lock_guard lock(mu);
        const auto it = pending.find(p.id);
        if (it != pending.end()) progress = it->second.progress;
        if (it == pending.end() && abandoned.count(p.id)) return true;
      }
      if (!progress) {
        Unclaimed(std::move(line));
        return true;
      }
      auto text = [&](const char* k) { return params.contains(k) && params[k].is_string() ? params[k].get<std::string>() : ""; };
      auto number = [&](const char* k) { return params.contains(k) && params[k].is_number() ? params[k].get<double>() : 0.0; };
      p.state = text("state");
      p.message = text("message");
      p.fraction = number("fraction");
      p.elapsed_ms = number("elapsed_ms");
      progress(p);
      return true;
    }
    std::string why;
    auto response = protocol::ParseResponse(message, &why);
    if (!response) {
      Broken(gen, s, "the server sent a non-response (" + why + "): " + line.substr(0, 200));
      return false;
    }
    if (response->id.is_number_integer()) {
      const int64_t id = response->id.get<int64_t>();
      Entry entry;
      {
        std::lock_guard lock(mu);
        const auto it = pending.find(id);
        if (it == pending.end()) {
          if (abandoned.erase(id)) return true;
        } else {
          entry = std::move(it->second);
          pending.erase(it);
        }
      }
      if (entry.done) {
        Complete(entry, std::move(*response));
        return true;
      }
    } else if (response->id.is_null() && response->error) {
      // A connection-level error (e.g. a request line too large): every request waiting gets it.
      std::map<int64_t, Entry> all;
      {
        std::lock_guard lock(mu);
        all.swap(pending);
      }
      if (!all.empty()) {
        for (auto& [id, e] : all) Complete(e, protocol::Response(*response));
        return true;
      }
    }
    Unclaimed(std::move(line));
    return true;
  }

  static void Complete(Entry& entry, protocol::Response&& r) {
    if (r.error) {
      CallError e;
      e.kind = CallError::Kind::kRpc;
      e.code = r.error->code;
      e.message = std::move(r.error->message);
      e.data = std::move(r.error->data);
      entry.done(std::move(e));
    } else {
      entry.done(std::move(*r.result));
    }
  }

  void Unclaimed(std::string line) {
    std::lock_guard lock(mu);
    unclaimed.push_back(std::move(line));
    unclaimed_cv.notify_all();
  }

  // Fails the requests whose reply timeout passed and sends Cancel for them.
  void ExpireTimeouts(uint64_t gen) {
    std::vector<Entry> expired;
    std::vector<int64_t> to_cancel;
    {
      std::lock_guard lock(mu);
      if (gen != generation || !connected) return;
      const auto now = Clock::now();
      for (auto it = pending.begin(); it != pending.end();) {
        if (it->second.deadline <= now) {
          abandoned.insert(it->first);
          cancels_to_send.push_back(it->first);
          expired.push_back(std::move(it->second));
          it = pending.erase(it);
        } else {
          ++it;
        }
      }
      to_cancel = cancels_to_send;
    }
    if (!to_cancel.empty()) {
      // Never block the reader on a writer: retry on the next tick when the socket is busy.
      std::unique_lock io(io_mu, std::try_to_lock);
      if (io.owns_lock()) {
        std::string lines;
        {
          std::lock_guard lock(mu);
          for (const int64_t id : to_cancel) {
            const int64_t cancel_id = next_id++;
            abandoned.insert(cancel_id);
            lines += protocol::ToLine(Envelope(cancel_id, "Cancel", Json{{"id", id}}, {}, false));
          }
          cancels_to_send.clear();
        }
        (void)WriteAllLocked(lines);  // fd is this reader's socket while it runs
      }
    }
    for (Entry& e : expired)
      e.done(Failure(CallError::Kind::kTimeout, e.method + ": no reply within the reply timeout"));
  }

  // --- requests -----------------------------------------------------------------------------

  Json Envelope(int64_t id, std::string_view method, Json params, std::optional<double> timeout_ms,
                bool progress) const {
    Json req = protocol::MakeRequest(id, method, std::move(params));
    if (!options.token.empty()) req["auth"] = options.token;
    if (timeout_ms) req["timeout_ms"] = *timeout_ms;
    if (progress) req["progress"] = true;
    return req;
  }

  // True (with the reason) when called on the reader thread of a broken connection: that
  // thread is failing the requests in flight and must not wait for io_mu (a reconnecting thread
  // holds it while it joins the reader).
  bool BrokenOnReader(std::string* reason) {
    if (std::this_thread::get_id() != reader_id.load()) return false;
    std::lock_guard lock(mu);
    if (connected) return false;
    *reason = "the connection broke (" + broken_reason + "); a callback cannot reconnect";
    return true;
  }

  // Sends a request; `done` (may be empty: the reply is left unclaimed) gets its outcome. Returns
  // the id, 0 when it could not be sent (then `done` was called here with the error; without
  // `done`, throws ConnectionError).
  int64_t Start(std::string_view method, Json params, const CallOptions& call, RawDone done) {
    if (std::string why; BrokenOnReader(&why)) {
      if (!done) throw ConnectionError(why);
      done(Failure(CallError::Kind::kConnection, why));
      return 0;
    }
    std::unique_lock io(io_mu);
    try {
      EnsureConnectedLocked();
    } catch (const ConnectionError& e) {
      io.unlock();
      if (!done) throw;
      done(Failure(dynamic_cast<const TimeoutError*>(&e) ? CallError::Kind::kTimeout : CallError::Kind::kConnection,
                   e.what()));
      return 0;
    }
    const bool with_entry = static_cast<bool>(done);
    int64_t id = 0;
    uint64_t gen = 0;
    std::optional<std::string> broke;  // the connection broke since EnsureConnectedLocked
    {
      // Checked and registered under one lock: a break after this fails the entry (TakeBroken).
      std::lock_guard lock(mu);
      if (!connected) {
        broke = broken_reason;
      } else {
        id = next_id++;
        gen = generation;
        if (with_entry) {
          Entry e;
          e.done = std::move(done);
          e.progress = call.on_progress;
          e.method = std::string(method);
          const auto wait = call.reply_timeout.value_or(options.reply_timeout);
          if (wait.count() > 0) e.deadline = Clock::now() + wait;
          pending.emplace(id, std::move(e));
        }
      }
    }
    if (broke) {  // `done` is still ours: called with no lock held
      io.unlock();
      if (!with_entry) throw ConnectionError(*broke);
      done(Failure(CallError::Kind::kConnection, *broke));
      return 0;
    }
    const std::string line =
        protocol::ToLine(Envelope(id, method, std::move(params), call.timeout_ms, static_cast<bool>(call.on_progress)));
    if (!WriteAllLocked(line)) {
      const std::string reason = std::string("write failed: ") + std::strerror(errno);
      auto failed = TakeBroken(gen, fd, reason);  // this request's entry included, when it has one
      io.unlock();
      FailAll(failed, reason);
      if (!with_entry) throw ConnectionError(reason);
    }
    return id;
  }

  // Waits for an unclaimed line (receive, read_line).
  std::string NextUnclaimed() {
    std::unique_lock lock(mu);
    const auto wait = options.reply_timeout;
    auto ready = [&] { return !unclaimed.empty() || !connected; };
    if (wait.count() > 0) {
      if (!unclaimed_cv.wait_for(lock, wait, ready)) throw TimeoutError("no reply within the reply timeout");
    } else {
      unclaimed_cv.wait(lock, ready);
    }
    if (unclaimed.empty()) throw ConnectionError(broken_reason);
    std::string line = std::move(unclaimed.front());
    unclaimed.pop_front();
    return line;
  }

  void RefuseOnReader() const {
    if (std::this_thread::get_id() == reader_id.load())
      throw std::logic_error("imap::Client: waiting for a reply on the client's reader thread (in a callback)");
  }

  // Starts `method` and hands its decoded outcome to `done`.
  template <class T, class Decode>
  int64_t StartTyped(std::string_view method, Json params, const CallOptions& call,
                     Decode decode, Callback<T> done) {
    std::string name(method);
    return Start(method, std::move(params), call,
                      [decode, done = std::move(done), name](RawOutcome outcome) {
                        if (!outcome.ok()) {
                          done(outcome.error());
                          return;
                        }
                        std::optional<T> value;
                        try {
                          value.emplace(decode(*outcome));
                        } catch (const std::exception& e) {
                          done(Failure(CallError::Kind::kReply, name + " reply: " + e.what()));
                          return;
                        }
                        done(std::move(*value));
                      });
  }

  template <class T, class Decode>
  Pending<T> AsyncTyped(std::string_view method, Json params, const CallOptions& call,
                        Decode decode) {
    auto promise = std::make_shared<std::promise<T>>();
    Pending<T> p;
    p.future = promise->get_future();
    p.id = StartTyped<T>(method, std::move(params), call, decode, Callback<T>([promise](Expected<T> e) {
                           if (e.ok()) promise->set_value(std::move(*e));
                           else promise->set_exception(e.error().ToException());
                         }));
    return p;
  }

  template <class T, class Decode>
  Expected<T> WaitTyped(std::string_view method, Json params, const CallOptions& call,
                        Decode decode) {
    RefuseOnReader();
    auto promise = std::make_shared<std::promise<Expected<T>>>();
    auto future = promise->get_future();
    StartTyped<T>(method, std::move(params), call, decode,
                  Callback<T>([promise](Expected<T> e) { promise->set_value(std::move(e)); }));
    return future.get();
  }
};

namespace {

Json Identity(const Json& j) { return j; }

CallOptions WithTimeout(std::optional<double> timeout_ms) {
  CallOptions o;
  o.timeout_ms = timeout_ms;
  return o;
}

}  // namespace

protocol::ObjectSpec ObjectFromLocalFile(const std::string& path) {
  const auto dot = path.rfind('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != "stl" && ext != "obj" && ext != "ply" && ext != "off" && ext != "glb")
    throw std::runtime_error(path + ": unsupported mesh extension (stl, obj, ply, off, glb)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  protocol::ObjectSpec spec;
  spec.kind = protocol::ObjectSpec::Kind::kData;
  spec.data = bytes.str();
  spec.format = ext;
  return spec;
}

Client::Client(ClientOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  std::lock_guard io(impl_->io_mu);
  impl_->EnsureConnectedLocked();
}
Client::~Client() = default;
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;

const ClientOptions& Client::options() const { return impl_->options; }

Json Client::call(std::string_view method, Json params, std::optional<double> timeout_ms) {
  return call(method, std::move(params), WithTimeout(timeout_ms));
}

Json Client::call(std::string_view method, Json params, const CallOptions& options) {
  return try_call(method, std::move(params), options).value();
}

Expected<Json> Client::try_call(std::string_view method, Json params, const CallOptions& options) {
  return impl_->WaitTyped<Json>(method, std::move(params), options, Identity);
}

Pending<Json> Client::async_call(std::string_view method, Json params, const CallOptions& options) {
  return impl_->AsyncTyped<Json>(method, std::move(params), options, Identity);
}

int64_t Client::async_call(std::string_view method, Json params, Callback<Json> done, const CallOptions& options) {
  return impl_->StartTyped<Json>(method, std::move(params), options, Identity, std::move(done));
}

int64_t Client::send(std::string_view method, Json params, std::optional<double> timeout_ms) {
  return impl_->Start(method, std::move(params), WithTimeout(timeout_ms), nullptr);
}

protocol::Response Client::receive() {
  impl_->RefuseOnReader();
  for (;;) {
    const std::string line = impl_->NextUnclaimed();
    const Json message = Json::parse(line, nullptr, /*allow_exceptions=*/false);
    // Server notifications (Progress) carry a method and no id: they are not replies.
    if (message.is_object() && message.contains("method") && !message.contains("id")) continue;
    std::string why;
    auto response = protocol::ParseResponse(message, &why);
    if (!response) throw ConnectionError("the server sent a non-response (" + why + "): " + line.substr(0, 200));
    return std::move(*response);
  }
}

std::vector<Outcome> Client::call_many(const std::vector<Call>& calls, std::size_t window) {
  impl_->RefuseOnReader();
  if (window == 0) window = 1;
  struct Shared {
    std::mutex mu;
    std::condition_variable cv;
    std::size_t in_flight = 0;
    std::size_t done = 0;
  };
  auto shared = std::make_shared<Shared>();
  std::vector<Outcome> outcomes(calls.size());
  for (std::size_t i = 0; i < calls.size(); ++i) {
    {
      std::unique_lock lock(shared->mu);
      shared->cv.wait(lock, [&] { return shared->in_flight < window; });
      ++shared->in_flight;
    }
    Outcome* slot = &outcomes[i];
    impl_->Start(calls[i].method, calls[i].params, WithTimeout(calls[i].timeout_ms), [shared, slot](RawOutcome r) {
      if (r.ok()) {
        slot->result = std::move(*r);
      } else {
        const CallError& e = r.error();
        protocol::ErrorObject error;
        error.code = e.kind == CallError::Kind::kRpc ? e.code : protocol::kInternalError;
        error.message = e.kind == CallError::Kind::kRpc ? e.message : "connection: " + e.message;
        error.data = e.data;
        slot->error = std::move(error);
      }
      std::lock_guard lock(shared->mu);
      --shared->in_flight;
      ++shared->done;
      shared->cv.notify_all();
    });
  }
  std::unique_lock lock(shared->mu);
  shared->cv.wait(lock, [&] { return shared->done == calls.size(); });
  return outcomes;
}

#define IMAP_CLIENT_TYPED_CALL(name, Method, Request, Result, Decoder)                                          \
  protocol::Result Client::name(const protocol::Request& request, std::optional<double> timeout_ms) {          \
    return try_##name(request, WithTimeout(timeout_ms)).value();                                                \
  }                                                                                                             \
  protocol::Result Client::name(const protocol::Request& request, const CallOptions& options) {                \
    return try_##name(request, options).value();                                                                \
  }                                                                                                             \
  Expected<protocol::Result> Client::try_##name(const protocol::Request& request, const CallOptions& options) { \
    return impl_->WaitTyped<protocol::Result>(Method, protocol::Encode(request), options, protocol::Decoder);    \
  }                                                                                                             \
  Pending<protocol::Result> Client::async_##name(const protocol::Request& request, const CallOptions& options) { \
    return impl_->AsyncTyped<protocol::Result>(Method, protocol::Encode(request), options, protocol::Decoder);   \
  }                                                                                                             \
  int64_t Client::async_##name(const protocol::Request& request, Callback<protocol::Result> done,              \
                               const CallOptions& options) {                                                    \
    return impl_->StartTyped<protocol::Result>(Method, protocol::Encode(request), options, protocol::Decoder,    \
                                        std::move(done));                                                       \
  }
IMAP_CLIENT_TYPED_CALL(inspect, "Inspect", InspectRequest, InspectResult, DecodeInspectResult)
IMAP_CLIENT_TYPED_CALL(decompose, "Decompose", DecomposeRequest, DecomposeResult, DecodeDecomposeResult)
IMAP_CLIENT_TYPED_CALL(grasp_plan, "GraspPlan", GraspPlanRequest, GraspPlanResult, DecodeGraspPlanResult)
IMAP_CLIENT_TYPED_CALL(plan_path, "PlanPath", PlanPathRequest, PlanPathResult, DecodePlanPathResult)
IMAP_CLIENT_TYPED_CALL(pick_place, "PickPlace", PickPlaceRequest, PickPlaceResult, DecodePickPlaceResult)
IMAP_CLIENT_TYPED_CALL(hand_over, "HandOver", HandOverRequest, HandOverResult, DecodeHandOverResult)
IMAP_CLIENT_TYPED_CALL(load_scene, "LoadScene", LoadSceneRequest, LoadSceneResult, DecodeLoadSceneResult)
IMAP_CLIENT_TYPED_CALL(update_scene, "UpdateScene", UpdateSceneRequest, UpdateSceneResult, DecodeUpdateSceneResult)
IMAP_CLIENT_TYPED_CALL(unload_scene, "UnloadScene", UnloadSceneRequest, UnloadSceneResult, DecodeUnloadSceneResult)
#undef IMAP_CLIENT_TYPED_CALL

protocol::StatusResult Client::status(std::optional<double> timeout_ms) { return try_status(WithTimeout(timeout_ms)).value(); }
protocol::StatusResult Client::status(const CallOptions& options) { return try_status(options).value(); }
Expected<protocol::StatusResult> Client::try_status(const CallOptions& options) {
  return impl_->WaitTyped<protocol::StatusResult>("Status", protocol::Encode(protocol::StatusRequest{}), options,
                                           protocol::DecodeStatusResult);
}
Pending<protocol::StatusResult> Client::async_status(const CallOptions& options) {
  return impl_->AsyncTyped<protocol::StatusResult>("Status", protocol::Encode(protocol::StatusRequest{}), options,
                                            protocol::DecodeStatusResult);
}
int64_t Client::async_status(Callback<protocol::StatusResult> done, const CallOptions& options) {
  return impl_->StartTyped<protocol::StatusResult>("Status", protocol::Encode(protocol::StatusRequest{}), options,
                                            protocol::DecodeStatusResult, std::move(done));
}

protocol::ScenesResult Client::scenes(std::optional<double> timeout_ms) { return try_scenes(WithTimeout(timeout_ms)).value(); }
protocol::ScenesResult Client::scenes(const CallOptions& options) { return try_scenes(options).value(); }
Expected<protocol::ScenesResult> Client::try_scenes(const CallOptions& options) {
  return impl_->WaitTyped<protocol::ScenesResult>("Scenes", protocol::Encode(protocol::ScenesRequest{}), options,
                                           protocol::DecodeScenesResult);
}
Pending<protocol::ScenesResult> Client::async_scenes(const CallOptions& options) {
  return impl_->AsyncTyped<protocol::ScenesResult>("Scenes", protocol::Encode(protocol::ScenesRequest{}), options,
                                            protocol::DecodeScenesResult);
}
int64_t Client::async_scenes(Callback<protocol::ScenesResult> done, const CallOptions& options) {
  return impl_->StartTyped<protocol::ScenesResult>("Scenes", protocol::Encode(protocol::ScenesRequest{}), options,
                                            protocol::DecodeScenesResult, std::move(done));
}

protocol::InspectResult Client::inspect(const protocol::ObjectSpec& object, double density,
                                        std::optional<double> timeout_ms) {
  return inspect(protocol::InspectRequest{object, density}, timeout_ms);
}

protocol::CancelResult Client::cancel(const protocol::CancelRequest& request) {
  return impl_->WaitTyped<protocol::CancelResult>("Cancel", protocol::Encode(request), {}, protocol::DecodeCancelResult)
      .value();
}
protocol::CancelResult Client::cancel(int64_t id) { return cancel(protocol::CancelRequest{id}); }
Expected<protocol::CancelResult> Client::try_cancel(int64_t id) {
  return impl_->WaitTyped<protocol::CancelResult>("Cancel", protocol::Encode(protocol::CancelRequest{id}), {},
                                           protocol::DecodeCancelResult);
}
Pending<protocol::CancelResult> Client::async_cancel(int64_t id) {
  return impl_->AsyncTyped<protocol::CancelResult>("Cancel", protocol::Encode(protocol::CancelRequest{id}), {},
                                            protocol::DecodeCancelResult);
}

void Client::send_line(std::string_view line) {
  std::string out(line);
  if (out.empty() || out.back() != '\n') out.push_back('\n');
  std::string reason;
  if (impl_->BrokenOnReader(&reason)) throw ConnectionError(reason);
  std::lock_guard io(impl_->io_mu);
  impl_->EnsureConnectedLocked();
  if (!impl_->WriteAllLocked(out)) throw ConnectionError(std::string("write failed: ") + std::strerror(errno));
}

std::string Client::read_line() {
  impl_->RefuseOnReader();
  return impl_->NextUnclaimed();
}

}  // namespace imap
