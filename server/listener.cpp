#include "server/listener.h"

#include <spdlog/spdlog.h>

#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>

#include "protocol/error_codes.h"
#include "protocol/message.h"
#include "server/server_state.h"

namespace imap::server {

namespace asio = boost::asio;

Listener::Listener(asio::io_context& io, const asio::ip::tcp::endpoint& endpoint, SessionServices services)
    : io_(io), acceptor_(asio::make_strand(io)), services_(services) {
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
  });
}

std::vector<std::shared_ptr<Session>> Listener::sessions() {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<Session>> live;
  for (const auto& weak : sessions_)
    if (auto s = weak.lock()) live.push_back(std::move(s));
  return live;
}

void Listener::DoAccept() {
  acceptor_.async_accept(asio::make_strand(io_), [self = shared_from_this()](const boost::system::error_code& ec,
                                                                            asio::ip::tcp::socket socket) {
    if (ec == asio::error::operation_aborted || !self->acceptor_.is_open()) return;
    if (ec) {
      spdlog::warn("accept failed: {}", ec.message());
    } else if (self->services_.state.connections.load() >= self->services_.state.config().max_connections) {
      spdlog::warn("refusing connection: {} connections open (--max-connections)",
                   self->services_.state.connections.load());
      const std::string line = protocol::ToLine(
          protocol::MakeError(nullptr, protocol::kBusy, "busy: too many connections; retry later"));
      boost::system::error_code ignored;
      asio::write(socket, asio::buffer(line), ignored);
      socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
      socket.close(ignored);
    } else {
      boost::system::error_code ignored;
      socket.set_option(asio::ip::tcp::no_delay(true), ignored);
      auto session = std::make_shared<Session>(std::move(socket), self->services_);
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
