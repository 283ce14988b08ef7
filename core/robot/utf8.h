#pragma once
/// @file
/// UTF-8 well-formedness of XML text (URDF, SRDF) before TinyXML reads it: TinyXML 2.6 reads
/// past the end of its buffer on some malformed sequences in names (the urdf fuzzer's
/// finding), and XML requires well-formed text anyway.

#include <cstddef>
#include <string_view>

namespace imap::robot {

/// Offset of the first byte of `text` that is not part of a well-formed UTF-8 sequence
/// (overlong forms, surrogates and code points above U+10FFFF included), or
/// std::string_view::npos when the whole text is well-formed.
std::size_t FirstInvalidUtf8(std::string_view text);

}  // namespace imap::robot
