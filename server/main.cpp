// imapd: the IMAP planning daemon. See server/server.h and protocol/PROTOCOL.md.
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>

#include "server/config.h"
#include "server/server.h"

int main(int argc, char** argv) {
  auto parsed = imap::server::ParseCommandLine(argc, argv);
  if (const int* code = std::get_if<int>(&parsed)) return *code;
  const imap::server::ServerConfig& config = std::get<imap::server::ServerConfig>(parsed);

  auto logger = spdlog::stderr_logger_mt("imapd");
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %v");
  logger->set_level(spdlog::level::from_str(config.log_level));
  logger->flush_on(spdlog::level::trace);
  spdlog::set_default_logger(logger);

  try {
    imap::server::Server server(config);
    const int code = server.Run(/*handle_signals=*/true);
    if (server.abandoned_work()) {
      // A worker is still inside a request that ignored its cancellation: destroying the
      // server would wait for it. The log is flushed on every line.
      std::fflush(nullptr);
      std::_Exit(code);
    }
    return code;
  } catch (const std::exception& e) {
    spdlog::critical("imapd: {}", e.what());
    return 1;
  }
}
