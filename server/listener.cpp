#include "server/listener.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>

#include "protocol/error_codes.h"
#include "protocol/message.h"
#include "server/server_state.h"

namespace imap::server {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;

namespace {
constexpr auto kFirstBackoff = std::chrono::milliseconds(50);
constexpr auto kMaxBackoff = std::chrono::milliseconds(1000);
constexpr auto kLogInterval = std::chrono::seconds(10);

}  // namespace

Listener::Listener(asio::io_context& io, const asio::ip::tcp::endpoint& endpoint, SessionServices services)
    : io_(io),
      acceptor_(asio::make_strand(io)),
      services_(services),
      peers_(std::make_shared<PeerRegistry>(services.state.config())),
      backoff_timer_(acceptor_.get_executor()) {
  services_.peers = peers_;
  services_.budget = std::make_shared<ByteBudget>(services.state.config().max_buffered_bytes);
  acceptor_.open(endpoint.protocol());
  acceptor_.set_option(asio::socket_base::reuse_address(true));
  acceptor_.bind(endpoint);
  acceptor_.listen(asio::socket_base::max_listen_connections);
  endpoint_ = acceptor_.local_endpoint();
}

void Listener::Start() { DoAccept(); }

void Listener::Stop() {
  asio::post(acceptor_.get_executor(), [self = shared_from_this()] {
    boost::system::error_code ignored;
    self->acceptor_.close(ignored);
    self->backoff_timer_.cancel();
  });
}

std::vector<std::shared_ptr<Session>> Listener::sessions() {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<Session>> live;
  for (const auto& weak : sessions_)
    if (auto s = weak.lock()) live.push_back(std::move(s));
  return live;
}

void Listener::OnAcceptError(const boost::system::error_code& ec) {
  ++errors_since_log_;
  const auto now = Clock::now();
  if (now - last_error_log_ >= kLogInterval) {
    spdlog::warn("accept failed: {} ({} failure(s) in the last {} s; retrying with back-off)", ec.message(),
                 errors_since_log_, std::chrono::duration_cast<std::chrono::seconds>(kLogInterval).count());
    last_error_log_ = now;
    errors_since_log_ = 0;
  }
  backoff_ = backoff_.count() == 0 ? kFirstBackoff : std::min(backoff_ * 2, kMaxBackoff);
  backoff_timer_.expires_after(backoff_);
  backoff_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& wait_ec) {
    if (wait_ec || !self->acceptor_.is_open()) return;
    self->DoAccept();
  });
}

void Listener::Refuse(asio::ip::tcp::socket& socket, const std::string& why) {
  ++refusals_since_log_;
  const auto now = Clock::now();
  if (now - last_refusal_log_ >= kLogInterval) {
    spdlog::warn("refusing connection: {} ({} refused in the last {} s)", why, refusals_since_log_,
                 std::chrono::duration_cast<std::chrono::seconds>(kLogInterval).count());
    last_refusal_log_ = now;
    refusals_since_log_ = 0;
  }
  const std::string line =
      protocol::ToLine(protocol::MakeError(nullptr, protocol::kBusy, "busy: too many connections; retry later"));
  boost::system::error_code ignored;
  socket.non_blocking(true, ignored);  // never wait for a peer that does not read
  asio::write(socket, asio::buffer(line), ignored);
  socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  socket.close(ignored);
}

void Listener::DoAccept() {
  acceptor_.async_accept(asio::make_strand(io_), [self = shared_from_this()](const boost::system::error_code& ec,
                                                                            asio::ip::tcp::socket socket) {
    if (ec == asio::error::operation_aborted || !self->acceptor_.is_open()) return;
    if (ec) {
      self->OnAcceptError(ec);
      return;
    }
    self->backoff_ = std::chrono::milliseconds(0);
    std::string why;
    PeerRegistry::Slot slot = self->peers_->TryAdmit(PeerAddressOf(socket), &why);
    if (!slot) {
      self->Refuse(socket, why);
    } else {
      boost::system::error_code ignored;
      socket.set_option(asio::ip::tcp::no_delay(true), ignored);
      auto session = std::make_shared<Session>(std::move(socket), self->services_, std::move(slot));
      {
        std::lock_guard lock(self->mutex_);
        std::erase_if(self->sessions_, [](const std::weak_ptr<Session>& w) { return w.expired(); });
        self->sessions_.push_back(session);
      }
      session->Start();
    }
    self->DoAccept();
  });
}

}  // namespace imap::server
