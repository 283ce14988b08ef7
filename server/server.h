#pragma once
/// @file
/// The daemon: I/O threads (Boost.Asio) separate from the planning worker pool, the
/// dispatcher with every offered method, the listener, and a draining shutdown on
/// SIGINT/SIGTERM (stop accepting; in-flight requests get the grace period, then are
/// cancelled; exit 0).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/config.h"
#include "server/dispatcher.h"
#include "server/server_state.h"
#include "server/worker_pool.h"

namespace boost::asio {
class io_context;
}

namespace imap::server {

class Listener;

class Server {
 public:
  /// Builds everything and binds the listen address; throws on a bad address, a port in
  /// use, or a scene that cannot be loaded.
  explicit Server(ServerConfig config);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// "HOST:PORT" actually bound.
  std::string local_address() const;
  uint16_t port() const;
  const Dispatcher& dispatcher() const { return dispatcher_; }

  /// Serves until Stop() or, when `handle_signals`, SIGINT/SIGTERM; then drains. Returns 0.
  int Run(bool handle_signals = true);
  /// Thread-safe: begins the draining shutdown (Run() returns when done).
  void Stop();
  /// After Run(): true when some request was still running kCancelWait after the grace
  /// period's cancel. Its worker cannot be joined, so the caller must end the process
  /// without destroying the server (std::_Exit), as imapd's main() does.
  bool abandoned_work() const { return abandoned_; }

  /// How long Drain() waits, after cancelling the requests still running when the grace
  /// period ends, before it gives up on them: a cancelled request stops within ~100 ms, and
  /// the process exits within a second of the grace period.
  static constexpr std::chrono::milliseconds kCancelWait{700};

 private:
  void Drain();

  Dispatcher dispatcher_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<ServerState> state_;
  std::unique_ptr<boost::asio::io_context> io_;
  std::shared_ptr<Listener> listener_;
  std::atomic<bool> draining_{false};
  std::vector<std::thread> io_threads_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_requested_ = false;
  bool abandoned_ = false;
};

/// Registers every offered method (server/handlers/methods.inc).
void RegisterMethods(Dispatcher& dispatcher);

}  // namespace imap::server
