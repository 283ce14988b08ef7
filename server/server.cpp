#include "server/server.h"

#include <spdlog/spdlog.h>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>

#include <fmt/ranges.h>

#include <algorithm>
#include <cstdio>

#include "protocol/version.h"
#include "server/listener.h"
#include "server/scene_loading.h"

namespace imap::server {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;

Server::Server(ServerConfig config) {
  RegisterMethods(dispatcher_);
  pool_ = std::make_unique<WorkerPool>(config.workers, static_cast<std::size_t>(config.queue_limit));
  state_ = std::make_unique<ServerState>(std::move(config), *pool_, dispatcher_);
  LoadStartupScene(*state_);
  io_ = std::make_unique<asio::io_context>(state_->config().io_threads);
  const auto address = asio::ip::make_address(
      state_->config().listen_host == "localhost" ? std::string("127.0.0.1") : state_->config().listen_host);
  listener_ = std::make_shared<Listener>(*io_, asio::ip::tcp::endpoint(address, state_->config().listen_port),
                                         SessionServices{dispatcher_, *state_, *pool_, draining_});
}

Server::~Server() {
  if (io_) io_->stop();
  for (std::thread& t : io_threads_)
    if (t.joinable()) t.join();
  if (pool_) pool_->Shutdown();
}

std::string Server::local_address() const {
  const auto ep = listener_->local_endpoint();
  const std::string host = ep.address().is_v6() ? "[" + ep.address().to_string() + "]" : ep.address().to_string();
  return host + ":" + std::to_string(ep.port());
}

uint16_t Server::port() const { return listener_->local_endpoint().port(); }

void Server::Stop() {
  {
    std::lock_guard lock(mutex_);
    stop_requested_ = true;
  }
  cv_.notify_all();
}

int Server::Run(bool handle_signals) {
  auto work = asio::make_work_guard(*io_);
  std::unique_ptr<asio::signal_set> signals;
  std::function<void(const boost::system::error_code&, int)> on_signal;
  if (handle_signals) {
    signals = std::make_unique<asio::signal_set>(*io_, SIGINT, SIGTERM);
    // Re-armed so that a second signal during the drain is logged, not fatal.
    on_signal = [this, &signals, &on_signal](const boost::system::error_code& ec, int signo) {
      if (ec) return;
      spdlog::info("received signal {}: draining", signo);
      Stop();
      signals->async_wait(on_signal);
    };
    signals->async_wait(on_signal);
  }
  listener_->Start();
  for (int i = 0; i < state_->config().io_threads; ++i) io_threads_.emplace_back([this] { io_->run(); });
  spdlog::info("imapd {} ({}) workers={} io_threads={} queue_limit={} models_root={} methods={}",
               protocol::kSoftwareVersion, protocol::kProtocolVersion, pool_->threads(),
               state_->config().io_threads, state_->config().queue_limit, state_->config().models_root.string(),
               fmt::join(dispatcher_.methods(), ","));
  // Always printed (tools parse it to find the port), even when --log-level hides info.
  if (spdlog::default_logger()->should_log(spdlog::level::info)) {
    spdlog::info("listening on {}", local_address());
  } else {
    std::fprintf(stderr, "listening on %s\n", local_address().c_str());
    std::fflush(stderr);
  }
  {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [this] { return stop_requested_; });
  }
  if (signals) {
    boost::system::error_code ignored;
    signals->cancel(ignored);
  }
  Drain();
  work.reset();
  io_->stop();
  for (std::thread& t : io_threads_) t.join();
  io_threads_.clear();
  spdlog::info("stopped ({} requests served)", state_->requests_total.load());
  return 0;
}

void Server::Drain() {
  listener_->Stop();
  draining_ = true;
  const auto grace = std::chrono::milliseconds(state_->config().shutdown_grace_ms);
  const auto wait_idle = [this](Clock::time_point until) {
    while (state_->requests_in_flight.load() > 0 && Clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return state_->requests_in_flight.load() == 0;
  };
  const auto grace_end = Clock::now() + grace;
  if (!wait_idle(grace_end)) {
    spdlog::warn("grace period over: cancelling {} in-flight requests", state_->requests_in_flight.load());
    for (const auto& session : listener_->sessions()) session->CancelAll(StopReason::kShutdown);
    if (!wait_idle(Clock::now() + kCancelWait)) {
      abandoned_ = true;
      spdlog::warn("{} requests did not stop within {} ms of the cancel; exiting without them",
                   state_->requests_in_flight.load(), kCancelWait.count());
    }
  }
  // Give the last replies a moment to be written, then close every connection.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  for (const auto& session : listener_->sessions()) session->Close();
  // A worker still running abandoned work cannot be joined in time; the process exits
  // without it (main() checks abandoned_work()).
  if (!abandoned_) pool_->Shutdown();
}

}  // namespace imap::server
