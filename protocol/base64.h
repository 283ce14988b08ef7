#pragma once
/// @file
/// RFC 4648 base64 (standard alphabet, padding optional on decode) for mesh files carried
/// inline in an object spec ({"data": "<base64>", "format": "stl"}).

#include <optional>
#include <string>
#include <string_view>

namespace imap::protocol {

/// Encodes bytes as base64 with padding.
std::string EncodeBase64(std::string_view bytes);
/// Decodes base64; whitespace is ignored; nullopt on any other invalid character or length.
std::optional<std::string> DecodeBase64(std::string_view text);

}  // namespace imap::protocol
