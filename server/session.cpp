#include "server/session.h"

#include <spdlog/spdlog.h>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>

#include "protocol/error_codes.h"
#include "server/dispatcher.h"
#include "server/server_state.h"
#include "server/worker_pool.h"

namespace imap::server {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;

namespace {
constexpr std::size_t kReadChunkBytes = 64 * 1024;

std::string PeerOf(const asio::ip::tcp::socket& socket) {
  boost::system::error_code ec;
  const auto ep = socket.remote_endpoint(ec);
  if (ec) return "unknown";
  const auto addr = ep.address();
  return (addr.is_v6() ? "[" + addr.to_string() + "]" : addr.to_string()) + ":" + std::to_string(ep.port());
}

// Batch replies are sent once every element has finished, in input order.
struct BatchState {
  explicit BatchState(std::size_t n) : responses(n), remaining(n) {}
  std::vector<nlohmann::json> responses;  // null: a notification (no reply)
  std::size_t remaining;
};
}  // namespace

Session::Session(asio::ip::tcp::socket socket, SessionServices services)
    : socket_(std::move(socket)),
      services_(services),
      peer_(PeerOf(socket_)),
      read_buffer_(kReadChunkBytes),
      framer_(services.state.config().max_request_bytes),
      idle_timer_(socket_.get_executor()),
      last_input_(Clock::now()) {
  ++services_.state.connections;
}

Session::~Session() {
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

void Session::DoRead() {
  const int limit = services_.state.config().max_inflight_per_connection;
  if (closed_ || input_done_ || reading_) return;
  // Backpressure: stop reading while too much is in flight or waiting to be written.
  if (requests_ >= limit || write_queue_.size() >= static_cast<std::size_t>(limit)) return;
  reading_ = true;
  socket_.async_read_some(asio::buffer(read_buffer_),
                          [self = shared_from_this()](const boost::system::error_code& ec, std::size_t n) {
                            self->OnRead(ec, n);
                          });
}

void Session::OnRead(const boost::system::error_code& ec, std::size_t bytes) {
  reading_ = false;
  if (closed_) return;
  if (ec) {
    input_done_ = true;
    if (ec != asio::error::eof && ec != asio::error::operation_aborted)
      spdlog::debug("read error peer={}: {}", peer_, ec.message());
    // The client is gone (or stopped sending): what it asked for is no longer wanted.
    CancelInflight(StopReason::kDisconnected);
    MaybeClose();
    return;
  }
  last_input_ = Clock::now();
  events_.clear();
  framer_.Feed(std::string_view(read_buffer_.data(), bytes), events_);
  for (auto& event : events_) {
    if (closed_) return;
    if (event.kind == protocol::LineFramer::Event::Kind::kOversized) {
      const Json reply = protocol::MakeError(
          nullptr, protocol::kRequestTooLarge,
          "request too large: the line exceeds " + std::to_string(framer_.max_line_bytes()) +
              " bytes; skipped up to the next newline",
          Json{{"max_bytes", framer_.max_line_bytes()}});
      LogRequest("-", nullptr, 0.0, reply);
      WriteLine(reply);
    } else {
      HandleLine(event.line);
    }
  }
  DoRead();
}

void Session::HandleLine(const std::string& line) {
  protocol::ParsedLine parsed = protocol::ParseLine(line);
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
    StartRequest(std::get<protocol::Request>(std::move(item)), [this](Json response) {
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
    if (auto* error = std::get_if<Json>(&parsed.items[i])) {
      LogRequest("-", error->value("id", Json()), 0.0, *error);
      complete_one(i, std::move(*error));
      continue;
    }
    StartRequest(std::get<protocol::Request>(std::move(parsed.items[i])),
                 [complete_one, i](Json response) { complete_one(i, std::move(response)); });
  }
}

void Session::StartRequest(protocol::Request request, Completion done) {
  const auto t0 = Clock::now();
  const ServerConfig& config = services_.state.config();
  const bool notification = request.is_notification;
  auto reject = [&](int code, const std::string& message) {
    Json response = protocol::MakeError(request.id, code, message);
    LogRequest(request.method, request.id, 0.0, response);
    done(notification ? Json() : std::move(response));
  };
  if (!config.token.empty() && request.auth != config.token)
    return reject(protocol::kUnauthorized, "unauthorized: missing or wrong \"auth\" token");
  if (services_.draining.load())
    return reject(protocol::kShuttingDown, "shutting down: the server takes no new requests");
  const MethodEntry* entry = services_.dispatcher.Find(request.method);
  if (!entry) return reject(protocol::kMethodNotFound, "method not found: " + request.method);
  const std::string key = notification ? std::string() : request.id.dump();
  if (!notification && inflight_.count(key))
    return reject(protocol::kInvalidRequest, "id " + key + " is already in flight on this connection");

  double timeout_ms = request.timeout_ms.value_or(config.request_timeout_ms);
  timeout_ms = std::min(timeout_ms, static_cast<double>(config.max_timeout_ms));
  StopSource source(t0 + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double, std::milli>(timeout_ms)));
  if (!notification) inflight_.emplace(key, source);
  ++requests_;
  ++services_.state.requests_in_flight;

  auto req = std::make_shared<protocol::Request>(std::move(request));
  auto finish = [self = shared_from_this(), req, key, t0, done = std::move(done)](Json response) {
    self->Finish(req->method, req->id, req->is_notification, key, t0, std::move(response), done);
  };

  if (entry->execution == Execution::kInline) {
    RequestContext ctx{req->id, req->method, req->params, peer_, source.token(), services_.state,
                       [this](const Json& id) { return CancelById(id); }};
    finish(services_.dispatcher.Handle(*entry, ctx));
    return;
  }
  auto job = [self = shared_from_this(), entry, req, token = source.token(), finish]() mutable {
    RequestContext ctx{req->id, req->method, req->params, self->peer_, token, self->services_.state, nullptr};
    Json response = self->services_.dispatcher.Handle(*entry, ctx);
    asio::post(self->socket_.get_executor(),
               [finish = std::move(finish), response = std::move(response)]() mutable { finish(std::move(response)); });
  };
  if (!services_.pool.TrySubmit(std::move(job))) {
    finish(protocol::MakeError(req->id, protocol::kBusy,
                               "busy: the work queue is full (" + std::to_string(services_.pool.queue_limit()) +
                                   " queued); retry later"));
  }
}

void Session::Finish(const std::string& method, const Json& id, bool notification, const std::string& key,
                     Clock::time_point t0, Json response, const Completion& done) {
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  LogRequest(method, id, ms, response);
  if (!notification) inflight_.erase(key);
  --requests_;
  --services_.state.requests_in_flight;
  ++services_.state.requests_total;
  done(notification ? Json() : std::move(response));
  DoRead();
  MaybeClose();
}

void Session::WriteLine(const Json& message) {
  if (closed_) return;
  write_queue_.push_back(protocol::ToLine(message));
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
                        self->input_done_ = true;
                        self->CancelInflight(StopReason::kDisconnected);
                        self->CloseNow();
                        return;
                      }
                      self->write_queue_.pop_front();
                      if (!self->write_queue_.empty()) {
                        self->DoWrite();
                        return;
                      }
                      self->DoRead();
                      self->MaybeClose();
                    });
}

void Session::ArmIdleTimer() {
  const auto idle = std::chrono::milliseconds(services_.state.config().idle_timeout_ms);
  idle_timer_.expires_at(last_input_ + idle);
  idle_timer_.async_wait([self = shared_from_this(), idle](const boost::system::error_code& ec) {
    if (ec || self->closed_) return;
    if (self->requests_ == 0 && !self->writing_ && Clock::now() - self->last_input_ >= idle) {
      spdlog::info("closing idle connection peer={} (no input for {} ms)", self->peer_, idle.count());
      self->CloseNow();
      return;
    }
    if (self->requests_ > 0) self->last_input_ = std::max(self->last_input_, Clock::now() - idle / 2);
    self->ArmIdleTimer();
  });
}

void Session::MaybeClose() {
  if (closed_ || !input_done_ || requests_ > 0 || writing_ || !write_queue_.empty()) return;
  CloseNow();
}

void Session::CloseNow() {
  if (closed_) return;
  closed_ = true;
  CancelInflight(StopReason::kDisconnected);
  write_queue_.clear();
  idle_timer_.cancel();
  boost::system::error_code ignored;
  socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
}

void Session::CancelInflight(StopReason reason) {
  for (auto& [key, source] : inflight_) source.RequestStop(reason);
}

bool Session::CancelById(const Json& id) {
  const auto it = inflight_.find(id.dump());
  if (it == inflight_.end()) return false;
  it->second.RequestStop(StopReason::kCancelled);
  return true;
}

void Session::LogRequest(const std::string& method, const Json& id, double ms, const Json& response) const {
  const auto error = response.is_object() ? response.find("error") : response.end();
  if (!response.is_object() || error == response.end()) {
    spdlog::info("request id={} method={} peer={} ms={:.2f} outcome=ok", id.dump(), method, peer_, ms);
    return;
  }
  const int code = error->value("code", 0);
  spdlog::info("request id={} method={} peer={} ms={:.2f} outcome=error code={} ({}) message=\"{}\"", id.dump(), method,
               peer_, ms, code, protocol::ErrorName(code), error->value("message", std::string()));
}

}  // namespace imap::server
