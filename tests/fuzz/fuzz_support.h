#pragma once
/// @file
/// Shared pieces of the libFuzzer targets (tests/fuzz/fuzz_*.cpp). Each target defines
/// `LLVMFuzzerTestOneInput`; it is linked either with libFuzzer (-DIMAP_FUZZ=ON, clang:
/// `deploy/fuzz.sh TARGET SECONDS`) or with replay_main.cpp, which runs every file of a
/// corpus folder once (the ctest tests `fuzz.replay.<target>`).
///
/// Contract of every target: for any input it returns normally. The code under test may
/// refuse the input with one of the documented exceptions (imap::IoError,
/// imap::InvalidArgument, protocol::ParamError); anything else escaping (another exception,
/// a crash, a sanitizer report, an allocation over libFuzzer's -rss_limit_mb) is a finding.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "protocol/message.h"

namespace imap::fuzz {

/// The source tree (compile definition IMAP_SOURCE_DIR): bundled models and scenes.
inline std::filesystem::path SourceDir() { return IMAP_SOURCE_DIR; }

/// A scratch folder of this process's own under the system temporary folder
/// ("imap-fuzz-<name>-<pid>"), made at the first call and removed with its content when the
/// process exits normally.
inline const std::filesystem::path& ScratchDir(const std::string& name) {
  struct Dir {
    std::filesystem::path path;
    explicit Dir(std::filesystem::path p) : path(std::move(p)) { std::filesystem::create_directories(path); }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir(std::filesystem::temp_directory_path() /
                       ("imap-fuzz-" + name + "-" + std::to_string(::getpid())));
  return dir.path;
}

/// The input as text.
inline std::string_view AsText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// The input as the value of a request param: wrapped in a JSON-RPC request line and read by
/// protocol::ParseLine, so it gets the server's own JSON limits (nesting depth). nullopt when
/// the line is refused or the value is not JSON.
inline std::optional<nlohmann::json> AsWireValue(const std::uint8_t* data, std::size_t size) {
  const std::string line = R"({"jsonrpc":"2.0","id":1,"method":"F","params":{"v":)" +
                           std::string(AsText(data, size)) + "}}";
  protocol::ParsedLine parsed = protocol::ParseLine(line);
  if (parsed.line_error || parsed.items.size() != 1) return std::nullopt;
  auto* request = std::get_if<protocol::Request>(&parsed.items.front());
  if (!request || !request->params.is_object() || !request->params.contains("v")) return std::nullopt;
  return std::move(request->params["v"]);
}

}  // namespace imap::fuzz
