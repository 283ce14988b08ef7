#include "server/config.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <stdexcept>
#include <thread>

#include "protocol/version.h"

namespace imap::server {

std::filesystem::path DefaultModelsRoot() { return IMAP_DEFAULT_MODELS_ROOT; }
std::filesystem::path DefaultScenePath() { return IMAP_DEFAULT_SCENE; }

std::pair<std::string, uint16_t> ParseListenAddress(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size())
    throw std::invalid_argument("--listen must be HOST:PORT, got \"" + text + "\"");
  std::string host = text.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  const std::string port_text = text.substr(colon + 1);
  std::size_t used = 0;
  long port = -1;
  try {
    port = std::stol(port_text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != port_text.size() || port < 0 || port > 65535)
    throw std::invalid_argument("--listen port must be 0..65535, got \"" + port_text + "\"");
  return {host, static_cast<uint16_t>(port)};
}

int ReservedConnections(const ServerConfig& config) {
  return std::min(config.reserved_connections, config.max_connections / 4);
}

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  // Every byte of the longer string is visited; a length difference counts as a mismatch.
  const std::size_t n = std::max(a.size(), b.size());
  volatile unsigned char diff = static_cast<unsigned char>(a.size() != b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff = static_cast<unsigned char>(diff | (x ^ y));
  }
  return diff == 0;
}

bool IsLoopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

void ValidateConfig(const ServerConfig& c) {
  auto need = [](bool ok, const std::string& msg) {
    if (!ok) throw std::invalid_argument(msg);
  };
  need(!IsLoopback(c.listen_host) ? !c.token.empty() : true,
       "--token is required when --listen is not a loopback address (got " + c.listen_host + ")");
  need(c.workers >= 0, "--workers must be >= 0, got " + std::to_string(c.workers));
  need(c.io_threads >= 1, "--io-threads must be >= 1, got " + std::to_string(c.io_threads));
  need(c.max_connections >= 1, "--max-connections must be >= 1, got " + std::to_string(c.max_connections));
  need(c.max_connections_per_ip >= 1,
       "--max-connections-per-ip must be >= 1, got " + std::to_string(c.max_connections_per_ip));
  need(c.reserved_connections >= 0,
       "--reserved-connections must be >= 0, got " + std::to_string(c.reserved_connections));
  need(c.max_request_bytes >= 64, "--max-request-bytes must be >= 64, got " + std::to_string(c.max_request_bytes));
  need(c.max_buffered_bytes >= c.max_request_bytes,
       "--max-buffered-bytes must be >= --max-request-bytes (" + std::to_string(c.max_request_bytes) + "), got " +
           std::to_string(c.max_buffered_bytes));
  need(c.max_write_queue_bytes >= 1,
       "--max-write-queue-bytes must be >= 1, got " + std::to_string(c.max_write_queue_bytes));
  need(c.line_timeout_ms >= 1, "--line-timeout-ms must be >= 1, got " + std::to_string(c.line_timeout_ms));
  need(c.max_auth_failures >= 1, "--max-auth-failures must be >= 1, got " + std::to_string(c.max_auth_failures));
  need(c.auth_failures_per_minute >= 1,
       "--auth-failures-per-minute must be >= 1, got " + std::to_string(c.auth_failures_per_minute));
  need(c.request_timeout_ms >= 1, "--request-timeout-ms must be >= 1, got " + std::to_string(c.request_timeout_ms));
  need(c.queue_limit >= 1, "--queue-limit must be >= 1, got " + std::to_string(c.queue_limit));
  need(c.max_inflight_per_connection >= 1,
       "--max-inflight must be >= 1, got " + std::to_string(c.max_inflight_per_connection));
  need(c.idle_timeout_ms >= 1, "--idle-timeout-ms must be >= 1, got " + std::to_string(c.idle_timeout_ms));
  need(c.shutdown_grace_ms >= 0, "--shutdown-grace-ms must be >= 0, got " + std::to_string(c.shutdown_grace_ms));
  need(c.max_mesh_triangles >= 1 && c.max_mesh_triangles <= 100'000'000,
       "--max-mesh-triangles must be in [1, 100000000], got " + std::to_string(c.max_mesh_triangles));
  need(c.max_mesh_vertices >= 3 && c.max_mesh_vertices <= 100'000'000,
       "--max-mesh-vertices must be in [3, 100000000], got " + std::to_string(c.max_mesh_vertices));
  need(c.max_scenes >= 2, "--max-scenes must be >= 2 (the start-up scene and one more), got " +
                              std::to_string(c.max_scenes));
  need(c.scene.empty() || std::filesystem::is_regular_file(c.scene),
       "--scene must be a file, got \"" + c.scene.string() + "\"");
}

std::variant<ServerConfig, int> ParseCommandLine(int argc, char** argv) {
  ServerConfig c;
  std::string listen = c.listen_host + ":" + std::to_string(c.listen_port);
  std::string models_root;
  std::string scene;
  std::string cache_dir;
  std::string scenes_dir;
  CLI::App app{"imapd: the IMAP grasp and manipulation planning daemon (JSON-RPC 2.0 over TCP, one message per line)"};
  app.set_config("--config", "", "Read options from an INI/TOML file (keys = long flag names)");
  app.set_version_flag("--version", std::string(protocol::kSoftwareVersion) + " (" +
                                        std::string(protocol::kProtocolVersion) + ")");
  app.add_option("--listen", listen, "HOST:PORT to listen on; port 0 picks a free one")->capture_default_str();
  app.add_option("--scene", scene, "Scene file to load (default: the bundled deploy/scenes/default.json)");
  app.add_option("--scenes-dir", scenes_dir, "Directory of LoadScene {\"file\": ...} scene files")
      ->default_str(DefaultScenePath().parent_path().string());
  app.add_flag("--empty-scene", c.empty_scene, "Start without a scene (skip the bundled default scene)");
  app.add_option("--models-root", models_root, "Root directory of {\"file\": ...} object specs")
      ->default_str(DefaultModelsRoot().string());
  app.add_option("--cache-dir", cache_dir, "Directory for caches (roadmaps); none by default");
  app.add_option("--workers", c.workers, "Planning worker threads (0 = number of cores)")->capture_default_str();
  app.add_option("--io-threads", c.io_threads, "Asio I/O threads")->capture_default_str();
  app.add_option("--max-connections", c.max_connections, "Maximum simultaneous connections")->capture_default_str();
  app.add_option("--max-connections-per-ip", c.max_connections_per_ip,
                 "Maximum simultaneous connections from one peer address")
      ->capture_default_str();
  app.add_option("--reserved-connections", c.reserved_connections,
                 "Connections of --max-connections kept for addresses that hold none yet (at most a quarter)")
      ->capture_default_str();
  app.add_option("--max-request-bytes", c.max_request_bytes, "Longest accepted request line [bytes]")
      ->capture_default_str();
  app.add_option("--max-buffered-bytes", c.max_buffered_bytes,
                 "Bytes held for clients across all connections (partial lines, lines in flight, unsent "
                 "replies); a line past it gets 'busy', a partial line past it 'busy' and a close [bytes]")
      ->capture_default_str();
  app.add_option("--max-write-queue-bytes", c.max_write_queue_bytes,
                 "Unsent reply bytes on one connection above which reading pauses [bytes]")
      ->capture_default_str();
  app.add_option("--line-timeout-ms", c.line_timeout_ms,
                 "A request line must end within this long of its first byte, or the connection is closed [ms]")
      ->capture_default_str();
  app.add_option("--request-timeout-ms", c.request_timeout_ms, "Default request deadline [ms]")->capture_default_str();
  app.add_option("--max-timeout-ms", c.max_timeout_ms, "Largest timeout_ms a request may ask for [ms]")
      ->capture_default_str();
  app.add_option("--queue-limit", c.queue_limit, "Queued planning requests before 'busy'")->capture_default_str();
  app.add_option("--max-inflight", c.max_inflight_per_connection, "Requests and notifications in flight per connection; further lines wait unread (Status and "
                 "Cancel still answered)")
      ->capture_default_str();
  app.add_option("--idle-timeout-ms", c.idle_timeout_ms,
                 "Close connections with nothing in flight and no complete line for this long [ms]")
      ->capture_default_str();
  app.add_option("--shutdown-grace-ms", c.shutdown_grace_ms, "SIGTERM grace period for in-flight requests [ms]")
      ->capture_default_str();
  app.add_option("--token", c.token,
                 "Shared secret every request must carry as \"auth\" (required off loopback; compared in constant "
                 "time)");
  app.add_option("--max-auth-failures", c.max_auth_failures,
                 "Wrong or missing tokens after which a connection is closed")
      ->capture_default_str();
  app.add_option("--auth-failures-per-minute", c.auth_failures_per_minute,
                 "Wrong or missing tokens one peer address may send per minute; past it its requests are "
                 "refused unchecked")
      ->capture_default_str();
  app.add_option("--log-level", c.log_level, "trace|debug|info|warn|error|off")->capture_default_str();
  app.add_option("--max-scenes", c.max_scenes,
                 "Scenes kept loaded; above it the least recently active is evicted (not the start-up scene)")
      ->capture_default_str();
  app.add_option("--max-mesh-triangles", c.max_mesh_triangles,
                 "Most triangles of a request's object (file, inline data or procedural shape)")
      ->capture_default_str();
  app.add_option("--max-mesh-vertices", c.max_mesh_vertices,
                 "Most vertices a request's object file or inline mesh data may store")
      ->capture_default_str();
  app.add_option("--roadmap", c.roadmap, "Warm roadmap per robot of a loaded scene (PlanPath)")
      ->check(CLI::IsMember({"visibility_prm", "prm", "none"}))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
    auto [host, port] = ParseListenAddress(listen);
    c.listen_host = host;
    c.listen_port = port;
    c.models_root = models_root.empty() ? DefaultModelsRoot() : std::filesystem::path(models_root);
    if (!models_root.empty() && !std::filesystem::is_directory(c.models_root))
      throw std::invalid_argument("--models-root must be a directory, got \"" + models_root + "\"");
    c.scene = scene;
    c.cache_dir = cache_dir;
    c.scenes_dir = scenes_dir.empty() ? DefaultScenePath().parent_path() : std::filesystem::path(scenes_dir);
    if (c.workers == 0) c.workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    ValidateConfig(c);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::invalid_argument& e) {
    std::cerr << "imapd: " << e.what() << "\n";
    return 2;
  }
  return c;
}

}  // namespace imap::server
