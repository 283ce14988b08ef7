#pragma once
/// @file
/// Protocol and software versions reported by `Status` and checked by clients.

#include <string_view>

namespace imap::protocol {

/// The wire protocol name and major version; bumped only on incompatible changes.
inline constexpr std::string_view kProtocolVersion = "imap/1";
/// The JSON-RPC version string every message carries.
inline constexpr std::string_view kJsonRpcVersion = "2.0";
/// The software version (CMake project version).
inline constexpr std::string_view kSoftwareVersion = "0.1.0";
/// Default maximum length of one message line [bytes] (64 MiB).
inline constexpr std::size_t kDefaultMaxLineBytes = 64u << 20;

}  // namespace imap::protocol
