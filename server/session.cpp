#include "server/session.h"

#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>

#include "protocol/error_codes.h"
#include "server/dispatcher.h"
#include "server/progress.h"
#include "server/server_state.h"
#include "server/worker_pool.h"

namespace imap::server {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;

namespace {
constexpr std::size_t kReadChunkBytes = 64 * 1024;
// How long a closing connection may take to write its last replies before it is dropped.
constexpr auto kCloseLinger = std::chrono::seconds(2);
// A Progress notification is dropped when the unsent replies would exceed this share of
// --max-write-queue-bytes: progress never holds back a response or the reading of requests.
constexpr std::size_t kProgressQueueShareDivisor = 4;

std::atomic<std::uint64_t> g_next_session_serial{1};

// "HOST:PORT" ("[HOST]:PORT" for IPv6), or "unknown".
std::string PeerOf(const asio::ip::tcp::socket& socket) {
  boost::system::error_code ec;
  const auto ep = socket.remote_endpoint(ec);
  if (ec) return "unknown";
  const std::string host = PeerAddressOf(socket);
  return (host.find(':') != std::string::npos ? "[" + host + "]" : host) + ":" + std::to_string(ep.port());
}

// Batch replies are sent once every element has finished, in input order.
struct BatchState {
  explicit BatchState(std::size_t n) : responses(n), remaining(n) {}
  std::vector<nlohmann::json> responses;  // null: a notification (no reply)
  std::size_t remaining;
};
}  // namespace

std::string PeerAddressOf(const asio::ip::tcp::socket& socket) {
  boost::system::error_code ec;
  const auto ep = socket.remote_endpoint(ec);
  if (ec) return "unknown";
  auto addr = ep.address();
  if (addr.is_v6() && addr.to_v6().is_v4_mapped())
    addr = asio::ip::make_address_v4(asio::ip::v4_mapped, addr.to_v6());
  return addr.to_string();
}

Session::Session(asio::ip::tcp::socket socket, SessionServices services, PeerRegistry::Slot slot)
    : socket_(std::move(socket)),
      services_(std::move(services)),
      slot_(std::move(slot)),
      serial_(g_next_session_serial.fetch_add(1)),
      peer_(PeerOf(socket_)),
      address_(PeerAddressOf(socket_)),
      read_buffer_(kReadChunkBytes),
      framer_(services_.state.config().max_request_bytes),
      idle_timer_(socket_.get_executor()),
      line_timer_(socket_.get_executor()),
      close_timer_(socket_.get_executor()),
      last_input_(Clock::now()) {
  ++services_.state.connections;
}

Session::~Session() {
  if (services_.budget) services_.budget->Give(partial_charged_ + write_queue_bytes_);
  --services_.state.connections;
  spdlog::debug("connection closed peer={}", peer_);
}

void Session::Start() {
  spdlog::debug("connection opened peer={}", peer_);
  asio::dispatch(socket_.get_executor(), [self = shared_from_this()] {
    self->ArmIdleTimer();
    self->DoRead();
  });
}

void Session::CancelAll(StopReason reason) {
  asio::post(socket_.get_executor(), [self = shared_from_this(), reason] { self->CancelInflight(reason); });
}

void Session::Close() {
  asio::post(socket_.get_executor(), [self = shared_from_this()] { self->CloseNow(); });
}

bool Session::Writable() const {
  const ServerConfig& config = services_.state.config();
  return write_queue_bytes_ < config.max_write_queue_bytes &&
         write_queue_.size() < static_cast<std::size_t>(config.max_inflight_per_connection);
}

void Session::DoRead() {
  if (closed_ || input_done_ || reading_) return;
  // Backpressure: no more input while --max-inflight lines already wait for a place (a
  // Cancel or Status sent after fewer is still read and answered), or while the client
  // does not read its replies. The socket is still watched for a disconnect.
  const auto limit = static_cast<std::size_t>(services_.state.config().max_inflight_per_connection);
  if (pending_.size() >= limit || !Writable()) {
    WatchForDisconnect();
    return;
  }
  reading_ = true;
  socket_.async_read_some(asio::buffer(read_buffer_),
                          [self = shared_from_this()](const boost::system::error_code& ec, std::size_t n) {
                            self->OnRead(ec, n);
                          });
}

void Session::WatchForDisconnect() {
  if (watching_ || closed_ || input_done_) return;
  watching_ = true;
  socket_.async_wait(asio::socket_base::wait_read, [self = shared_from_this()](const boost::system::error_code& ec) {
    self->watching_ = false;
    if (self->closed_ || self->input_done_) return;
    char byte = 0;
    const ssize_t n = ec ? -1 : ::recv(self->socket_.native_handle(), &byte, 1, MSG_PEEK | MSG_DONTWAIT);
    if (n > 0) return;  // input waiting: read once there is room (not watched meanwhile)
    if (n < 0 && !ec && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      self->WatchForDisconnect();
      return;
    }
    // End of input or an error: the client is gone; what it asked for is no longer wanted.
    self->DropInput(StopReason::kDisconnected);
    self->MaybeClose();
  });
}

void Session::DropInput(StopReason reason) {
  input_done_ = true;
  if (!pending_.empty()) spdlog::debug("peer={}: {} lines dropped unstarted", peer_, pending_.size());
  pending_.clear();
  CancelInflight(reason);
  line_started_.reset();
  line_timer_.cancel();
}

void Session::OnRead(const boost::system::error_code& ec, std::size_t bytes) {
  reading_ = false;
  if (closed_ || input_done_) return;
  if (ec) {
    if (ec != asio::error::eof && ec != asio::error::operation_aborted)
      spdlog::debug("read error peer={}: {}", peer_, ec.message());
    DropInput(StopReason::kDisconnected);
    MaybeClose();
    return;
  }
  events_.clear();
  framer_.Feed(std::string_view(read_buffer_.data(), bytes), events_);
  // The incomplete line is re-charged below; the lines that ended are charged one by one.
  if (services_.budget) services_.budget->Give(partial_charged_);
  partial_charged_ = 0;
  for (auto& event : events_) {
    if (closed_ || input_done_) break;
    last_input_ = Clock::now();
    if (event.kind == protocol::LineFramer::Event::Kind::kOversized) {
      ++lines_seen_;
      const Json reply = protocol::MakeError(
          nullptr, protocol::kRequestTooLarge,
          "request too large: the line exceeds " + std::to_string(framer_.max_line_bytes()) +
              " bytes (--max-request-bytes); skipped up to the next newline",
          Json{{"max_bytes", framer_.max_line_bytes()}});
      LogRequest("-", nullptr, 0.0, reply);
      WriteLine(reply);
    } else {
      AcceptLine(std::move(event.line));
    }
  }
  const bool line_ended = !events_.empty();
  events_.clear();
  if (closed_ || input_done_) {
    MaybeClose();
    return;
  }
  const std::size_t partial = framer_.pending_bytes() > 0 ? framer_.pending_capacity() : 0;
  if (partial > 0) {
    if (services_.budget && !services_.budget->TryTake(partial)) {
      const Json reply = protocol::MakeError(
          nullptr, protocol::kBusy,
          "busy: the server's buffer budget (--max-buffered-bytes " + std::to_string(services_.budget->limit()) +
              ") is used up; this connection is closed, retry later");
      LogRequest("-", nullptr, 0.0, reply);
      WriteLine(reply);
      BeginClose("buffer budget used up by an incomplete line");
      return;
    }
    partial_charged_ = partial;
  }
  UpdateLineDeadline(line_ended);
  ProcessPending();
}

void Session::AcceptLine(std::string line) {
  ++lines_seen_;
  if (protocol::LooksLikeHttp(line)) {
    RefuseHttp();
    return;
  }
  auto charge = std::make_shared<Charge>();
  if (services_.budget) {
    if (!services_.budget->TryTake(line.size())) {
      const Json reply = protocol::MakeError(
          nullptr, protocol::kBusy,
          "busy: the server's buffer budget (--max-buffered-bytes " + std::to_string(services_.budget->limit()) +
              ") is used up; the line was not executed, retry later");
      LogRequest("-", nullptr, 0.0, reply);
      WriteLine(reply);
      return;
    }
    charge->budget = services_.budget;
    charge->bytes = line.size();
  }
  PendingLine pending{protocol::ParseLine(line), std::move(charge), 0};
  line.clear();
  line.shrink_to_fit();
  for (const auto& item : pending.parsed.items) {
    const auto* request = std::get_if<protocol::Request>(&item);
    if (!request) continue;
    const MethodEntry* entry = services_.dispatcher.Find(request->method);
    if (entry && entry->execution == Execution::kWorker) ++pending.worker_items;
  }
  pending_.push_back(std::move(pending));
}

void Session::RefuseHttp() {
  const std::string body = protocol::ToLine(protocol::MakeError(
      nullptr, protocol::kInvalidRequest,
      "invalid request: this is an imapd JSON-RPC port (one JSON message per line), not an HTTP server; "
      "the connection is closed"));
  spdlog::warn("peer={}: HTTP request refused and connection closed", peer_);
  DropInput(StopReason::kDisconnected);
  if (lines_seen_ == 1) {
    // An HTTP client reads an HTTP response; a browser's script cannot read it (no CORS).
    WriteRaw("HTTP/1.1 400 Bad Request\r\nContent-Type: application/json\r\nContent-Length: " +
             std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body);
  } else {
    WriteRaw(body);
  }
  BeginClose("HTTP request");
}

void Session::ProcessPending() {
  if (processing_) {
    process_again_ = true;
    return;
  }
  processing_ = true;
  const int limit = services_.state.config().max_inflight_per_connection;
  do {
    process_again_ = false;
    bool stalled = false;  // a line needing the pool waits: only inline-only lines may pass it
    for (std::size_t i = 0; i < pending_.size() && !closed_ && !input_done_;) {
      if (!Writable()) break;
      PendingLine& line = pending_[i];
      if (line.worker_items > limit) {
        const Json reply = protocol::MakeError(
            nullptr, protocol::kInvalidRequest,
            "invalid request: a batch may hold at most " + std::to_string(limit) +
                " planning requests (--max-inflight); this one holds " + std::to_string(line.worker_items),
            Json{{"max_inflight", limit}});
        LogRequest("-", nullptr, 0.0, reply);
        pending_.erase(pending_.begin() + static_cast<std::ptrdiff_t>(i));
        WriteLine(reply);
        continue;
      }
      const bool fits = line.worker_items == 0 || (!stalled && requests_ + line.worker_items <= limit);
      if (!fits) {
        stalled = true;
        ++i;
        continue;
      }
      PendingLine taken = std::move(line);
      pending_.erase(pending_.begin() + static_cast<std::ptrdiff_t>(i));
      HandleParsed(std::move(taken));
    }
  } while (process_again_ && !closed_);
  processing_ = false;
  DoRead();
  MaybeClose();
}

void Session::HandleParsed(PendingLine line) {
  protocol::ParsedLine& parsed = line.parsed;
  if (parsed.line_error) {
    LogRequest("-", nullptr, 0.0, *parsed.line_error);
    WriteLine(*parsed.line_error);
    return;
  }
  if (!parsed.is_batch) {
    auto& item = parsed.items.front();
    if (auto* error = std::get_if<Json>(&item)) {
      LogRequest("-", error->value("id", Json()), 0.0, *error);
      WriteLine(*error);
      return;
    }
    StartRequest(std::get<protocol::Request>(std::move(item)), line.charge, [this](Json response) {
      if (!response.is_null()) WriteLine(response);
    });
    return;
  }
  auto batch = std::make_shared<BatchState>(parsed.items.size());
  auto complete_one = [this, batch](std::size_t index, Json response) {
    batch->responses[index] = std::move(response);
    if (--batch->remaining > 0) return;
    Json out = Json::array();
    for (Json& r : batch->responses)
      if (!r.is_null()) out.push_back(std::move(r));
    if (!out.empty()) WriteLine(out);  // a batch of notifications gets no reply at all
  };
  for (std::size_t i = 0; i < parsed.items.size(); ++i) {
    if (closed_ || input_done_) return;  // closing (e.g. too many failed auths): the rest is not run
    if (auto* error = std::get_if<Json>(&parsed.items[i])) {
      LogRequest("-", error->value("id", Json()), 0.0, *error);
      complete_one(i, std::move(*error));
      continue;
    }
    StartRequest(std::get<protocol::Request>(std::move(parsed.items[i])), line.charge,
                 [complete_one, i](Json response) { complete_one(i, std::move(response)); });
  }
}

bool Session::CheckAuth(const protocol::Request& request, std::string* why) {
  const ServerConfig& config = services_.state.config();
  if (config.token.empty()) return true;
  const double blocked = services_.peers ? services_.peers->AuthBlockedFor(address_) : 0.0;
  if (blocked > 0.0) {
    *why = "unauthorized: too many failed authentications from " + address_ + " (--auth-failures-per-minute " +
           std::to_string(config.auth_failures_per_minute) + "); retry in " +
           std::to_string(static_cast<int>(std::ceil(blocked))) + " s";
  } else if (request.auth && ConstantTimeEquals(*request.auth, config.token)) {
    return true;
  } else {
    if (services_.peers) services_.peers->RecordAuthFailure(address_);
    *why = "unauthorized: missing or wrong \"auth\" token";
  }
  ++auth_failures_;
  return false;
}

void Session::StartRequest(protocol::Request request, std::shared_ptr<Charge> charge, Completion done) {
  const auto t0 = Clock::now();
  const ServerConfig& config = services_.state.config();
  const bool notification = request.is_notification;
  auto reject = [&](int code, const std::string& message) {
    protocol::Response response{request.id, std::nullopt, protocol::ErrorObject{code, message, nullptr}};
    LogRequest(request.method, request.id, 0.0, response.error ? &*response.error : nullptr);
    done(notification ? Json() : protocol::ToJson(std::move(response)));
  };
  if (std::string why; !CheckAuth(request, &why)) {
    reject(protocol::kUnauthorized, why);
    if (auth_failures_ >= config.max_auth_failures)
      BeginClose(std::to_string(auth_failures_) + " failed authentications (--max-auth-failures)");
    return;
  }
  if (services_.draining.load())
    return reject(protocol::kShuttingDown, "shutting down: the server takes no new requests");
  const MethodEntry* entry = services_.dispatcher.Find(request.method);
  if (!entry) return reject(protocol::kMethodNotFound, "method not found: " + request.method);
  if (request.envelope_error) return reject(protocol::kInvalidParams, *request.envelope_error);
  const std::string key = notification ? std::string() : request.id.dump();
  if (!notification && by_id_.count(key))
    return reject(protocol::kInvalidRequest, "id " + key + " is already in flight on this connection");

  double timeout_ms = request.timeout_ms.value_or(config.request_timeout_ms);
  timeout_ms = std::min(timeout_ms, static_cast<double>(config.max_timeout_ms));
  StopSource source(t0 + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double, std::milli>(timeout_ms)));
  const std::uint64_t serial = ++next_serial_;
  running_.emplace(serial, source);
  if (!notification) by_id_.emplace(key, serial);
  ++requests_;
  ++services_.state.requests_in_flight;

  auto req = std::make_shared<protocol::Request>(std::move(request));
  auto finish = [self = shared_from_this(), req, serial, t0, charge = std::move(charge),
                 done = std::move(done)](protocol::Response response) {
    self->Finish(req->method, req->id, serial, req->is_notification, t0, std::move(response), done);
  };

  if (entry->execution == Execution::kInline) {
    RequestContext ctx{req->id, req->method, req->params, peer_, source.token(), services_.state,
                       [this](const Json& id) { return CancelById(id); }};
    finish(services_.dispatcher.Handle(*entry, ctx));
    return;
  }
  // Progress (a request, not a notification, that asked for it): notifications go through
  // this strand, so they precede the response, posted after Disable() below.
  std::shared_ptr<ProgressReporter> progress;
  if (req->progress && !notification) {
    progress = std::make_shared<ProgressReporter>(
        req->id,
        [weak = weak_from_this(), serial](Json message) {
          if (const auto self = weak.lock())
            asio::post(self->socket_.get_executor(), [self, serial, message = std::move(message)] {
              self->WriteProgress(serial, message);
            });
        },
        t0);
  }
  auto job = [self = shared_from_this(), entry, req, token = source.token(), finish, progress]() mutable {
    RequestContext ctx{req->id, req->method, req->params, self->peer_, token, self->services_.state, nullptr};
    if (progress) ctx.progress = progress->progress();
    protocol::Response response = self->services_.dispatcher.Handle(*entry, ctx);
    if (progress) progress->Disable();
    asio::post(self->socket_.get_executor(),
               [finish = std::move(finish), response = std::move(response)]() mutable { finish(std::move(response)); });
  };
  if (!services_.pool.TrySubmit(std::move(job), serial_)) {
    finish(protocol::Response{req->id, std::nullopt,
                              protocol::ErrorObject{protocol::kBusy,
                                                    "busy: the work queue is full (" +
                                                        std::to_string(services_.pool.queue_limit()) +
                                                        " queued); retry later",
                                                    nullptr}});
  }
}

void Session::Finish(const std::string& method, const Json& id, std::uint64_t serial, bool notification,
                     Clock::time_point t0, protocol::Response response, const Completion& done) {
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  LogRequest(method, id, ms, response.error ? &*response.error : nullptr);
  running_.erase(serial);
  if (!notification) {
    const auto it = by_id_.find(id.dump());
    if (it != by_id_.end() && it->second == serial) by_id_.erase(it);
  }
  --requests_;
  --services_.state.requests_in_flight;
  ++services_.state.requests_total;
  done(notification ? Json() : protocol::ToJson(std::move(response)));
  ProcessPending();
}

void Session::WriteLine(const Json& message) { WriteRaw(protocol::ToLine(message)); }

void Session::WriteProgress(std::uint64_t serial, const Json& notification) {
  // Once Finish ran the request's response is queued (or sent): nothing may follow it.
  if (closed_ || running_.find(serial) == running_.end()) return;
  std::string line = protocol::ToLine(notification);
  const std::size_t limit = services_.state.config().max_write_queue_bytes / kProgressQueueShareDivisor;
  if (write_queue_bytes_ + line.size() > limit) {
    spdlog::debug("peer={}: progress notification dropped ({} bytes unsent)", peer_, write_queue_bytes_);
    return;
  }
  WriteRaw(std::move(line));
}

void Session::WriteRaw(std::string bytes) {
  if (closed_) return;
  if (services_.budget) services_.budget->Take(bytes.size());
  write_queue_bytes_ += bytes.size();
  write_queue_.push_back(std::move(bytes));
  if (!writing_) DoWrite();
}

void Session::DoWrite() {
  writing_ = true;
  asio::async_write(socket_, asio::buffer(write_queue_.front()),
                    [self = shared_from_this()](const boost::system::error_code& ec, std::size_t) {
                      self->writing_ = false;
                      if (self->closed_) return;
                      if (ec) {
                        spdlog::debug("write error peer={}: {}", self->peer_, ec.message());
                        self->DropInput(StopReason::kDisconnected);
                        self->CloseNow();
                        return;
                      }
                      const std::size_t n = self->write_queue_.front().size();
                      if (self->services_.budget) self->services_.budget->Give(n);
                      self->write_queue_bytes_ -= n;
                      self->write_queue_.pop_front();
                      if (!self->write_queue_.empty()) self->DoWrite();
                      self->ProcessPending();
                    });
}

void Session::ArmIdleTimer() {
  const auto idle = std::chrono::milliseconds(services_.state.config().idle_timeout_ms);
  idle_timer_.expires_at(last_input_ + idle);
  idle_timer_.async_wait([self = shared_from_this(), idle](const boost::system::error_code& ec) {
    if (ec || self->closed_) return;
    if (self->requests_ == 0 && self->pending_.empty() && !self->writing_ &&
        Clock::now() - self->last_input_ >= idle) {
      spdlog::info("closing idle connection peer={} (no complete line for {} ms)", self->peer_, idle.count());
      self->CloseNow();
      return;
    }
    if (self->requests_ > 0 || !self->pending_.empty())
      self->last_input_ = std::max(self->last_input_, Clock::now() - idle / 2);
    self->ArmIdleTimer();
  });
}

void Session::UpdateLineDeadline(bool line_ended) {
  const bool partial = framer_.pending_bytes() > 0 || framer_.discarding();
  if (!partial) {
    if (line_started_) line_timer_.cancel();
    line_started_.reset();
    return;
  }
  if (line_started_ && !line_ended) return;  // the same line goes on: its deadline stands
  line_started_ = Clock::now();
  const auto timeout = std::chrono::milliseconds(services_.state.config().line_timeout_ms);
  line_timer_.expires_at(*line_started_ + timeout);
  line_timer_.async_wait([self = shared_from_this(), started = *line_started_,
                          timeout](const boost::system::error_code& ec) {
    if (ec || self->closed_ || self->input_done_ || self->line_started_ != started) return;
    const Json reply = protocol::MakeError(
        nullptr, protocol::kTimedOut,
        "timed out: a request line must end within " + std::to_string(timeout.count()) +
            " ms of its first byte (--line-timeout-ms); the connection is closed");
    self->LogRequest("-", nullptr, 0.0, reply);
    self->WriteLine(reply);
    self->BeginClose("line not completed in time");
  });
}

void Session::BeginClose(const std::string& why) {
  if (closed_ || closing_) return;
  spdlog::info("closing connection peer={}: {}", peer_, why);
  closing_ = true;
  DropInput(StopReason::kDisconnected);
  // Replies already queued get a moment to be written; a client that does not read them
  // does not keep the connection.
  close_timer_.expires_after(kCloseLinger);
  close_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    if (!ec) self->CloseNow();
  });
  MaybeClose();
}

void Session::MaybeClose() {
  if (closed_ || !input_done_ || writing_ || !write_queue_.empty()) return;
  if (requests_ > 0 && !closing_) return;
  CloseNow();
}

void Session::CloseNow() {
  if (closed_) return;
  closed_ = true;
  CancelInflight(StopReason::kDisconnected);
  pending_.clear();
  if (services_.budget) services_.budget->Give(write_queue_bytes_ + partial_charged_);
  write_queue_bytes_ = 0;
  partial_charged_ = 0;
  write_queue_.clear();
  idle_timer_.cancel();
  line_timer_.cancel();
  close_timer_.cancel();
  boost::system::error_code ignored;
  socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
}

void Session::CancelInflight(StopReason reason) {
  for (auto& [serial, source] : running_) source.RequestStop(reason);
}

bool Session::CancelById(const Json& id) {
  const auto it = by_id_.find(id.dump());
  if (it == by_id_.end()) return false;
  const auto source = running_.find(it->second);
  if (source == running_.end()) return false;
  source->second.RequestStop(StopReason::kCancelled);
  return true;
}

void Session::LogRequest(const std::string& method, const Json& id, double ms,
                         const protocol::ErrorObject* error) const {
  if (error == nullptr) {
    spdlog::info("request id={} method={} peer={} ms={:.2f} outcome=ok", id.dump(), method, peer_, ms);
    return;
  }
  spdlog::info("request id={} method={} peer={} ms={:.2f} outcome=error code={} ({}) message=\"{}\"", id.dump(), method,
               peer_, ms, error->code, protocol::ErrorName(error->code), error->message);
}

void Session::LogRequest(const std::string& method, const Json& id, double ms, const Json& response) const {
  const auto error = response.is_object() ? response.find("error") : response.end();
  if (!response.is_object() || error == response.end() || !error->is_object()) {
    LogRequest(method, id, ms, static_cast<const protocol::ErrorObject*>(nullptr));
    return;
  }
  const auto code = error->find("code");
  const auto message = error->find("message");
  const protocol::ErrorObject e{code != error->end() && code->is_number_integer() ? code->get<int>() : 0,
                                message != error->end() && message->is_string() ? message->get<std::string>()
                                                                                 : std::string(),
                                nullptr};
  LogRequest(method, id, ms, &e);
}

}  // namespace imap::server
