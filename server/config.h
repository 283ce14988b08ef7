#pragma once
/// @file
/// imapd's configuration: command-line flags (CLI11) and an optional config file with the
/// same keys (INI/TOML, `--config FILE`; flags given on the command line win).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace imap::server {

/// Everything imapd can be told. Defaults are the documented ones.
struct ServerConfig {
  std::string listen_host = "127.0.0.1";  ///< address to bind
  uint16_t listen_port = 7070;            ///< 0 picks a free port (logged)
  /// Scene file; empty = the bundled default scene when it exists.
  std::filesystem::path scene;
  /// Directory of LoadScene {"file": ...} scene files (default: deploy/scenes of the source tree).
  std::filesystem::path scenes_dir;
  /// Start without any scene (skip the bundled default scene).
  bool empty_scene = false;
  /// Root of `{"file": ...}` object specs and scene assets.
  std::filesystem::path models_root;
  /// Directory for warm roadmaps and other caches; empty = no on-disk cache.
  std::filesystem::path cache_dir;
  int workers = 0;                       ///< planning threads; 0 = hardware cores
  int io_threads = 2;                    ///< Asio I/O threads (I/O only, never planning)
  int max_connections = 256;             ///< further connections are closed at once
  /// Connections one peer address may hold; further ones from it are closed at once.
  int max_connections_per_ip = 64;
  /// The last this-many of max_connections (at most a quarter of them: see
  /// ReservedConnections) go only to addresses holding no connection yet, so a new client
  /// is served while other addresses fill the rest.
  int reserved_connections = 16;
  std::size_t max_request_bytes = 64u << 20;  ///< longest accepted line [bytes]
  /// Budget of bytes held for clients across all connections: incomplete lines, lines of
  /// requests in flight, replies not yet written. A complete line that does not fit gets
  /// `busy`; an incomplete one gets `busy` and its connection is closed [bytes].
  std::size_t max_buffered_bytes = 256u << 20;
  /// Replies waiting to be written on one connection above which reading pauses [bytes].
  std::size_t max_write_queue_bytes = 16u << 20;
  /// A line must end within this long of its first byte, or the connection is closed [ms].
  int line_timeout_ms = 30000;
  int request_timeout_ms = 60000;        ///< default deadline when a request gives none [ms]
  int max_timeout_ms = 3600000;          ///< upper bound of a request's own timeout_ms [ms]
  int queue_limit = 1024;                ///< queued planning requests before `busy`
  int max_inflight_per_connection = 64;  ///< requests + notifications in flight; reading pauses at it
  int idle_timeout_ms = 300000;          ///< a connection with nothing in flight and no input for this long is closed [ms]
  int shutdown_grace_ms = 10000;         ///< SIGTERM: time given to in-flight requests [ms]
  std::string token;                     ///< when set, every request must carry "auth"
  /// Wrong or missing tokens after which a connection is closed (with a token set).
  int max_auth_failures = 3;
  /// Wrong or missing tokens one peer address may send per minute; past it, its requests
  /// are refused unchecked until the minute's window has room again.
  int auth_failures_per_minute = 30;
  std::string log_level = "info";        ///< trace|debug|info|warn|error|off
  /// Scenes kept loaded: above this the least recently active one is evicted (never the
  /// active one nor the start-up scene).
  int max_scenes = 8;
  /// Most triangles an object of a request may have (files, inline data and procedural
  /// shapes; counted after polygons are fanned and glTF instances expanded).
  long long max_mesh_triangles = 2'000'000;
  /// Most vertices an object file or inline mesh data may store.
  long long max_mesh_vertices = 2'000'000;
  /// Warm roadmap per robot of a loaded scene: "visibility_prm", "prm" or "none".
  std::string roadmap = "visibility_prm";
};

/// The connections kept for new addresses: min(reserved_connections, max_connections / 4).
int ReservedConnections(const ServerConfig& config);

/// True when `a` equals `b`. Takes time that depends on the lengths only, never on where
/// the first difference is, so timing a wrong token tells nothing about the right one.
bool ConstantTimeEquals(std::string_view a, std::string_view b);

/// The source tree's deploy/models (compile definition), the default models root.
std::filesystem::path DefaultModelsRoot();
/// The bundled default scene (deploy/scenes/default.json of the source tree).
std::filesystem::path DefaultScenePath();

/// Parses "HOST:PORT" (IPv6 as "[::1]:7070"); throws std::invalid_argument naming the value.
std::pair<std::string, uint16_t> ParseListenAddress(const std::string& text);

/// True for 127.0.0.0/8, ::1 and "localhost".
bool IsLoopback(const std::string& host);

/// Checks cross-field rules (token required off loopback, positive sizes); throws
/// std::invalid_argument with the flag named.
void ValidateConfig(const ServerConfig& config);

/// Parses argv. Returns the config, or an exit code when parsing ended the program
/// (--help, --version, a bad flag: message printed).
std::variant<ServerConfig, int> ParseCommandLine(int argc, char** argv);

}  // namespace imap::server
