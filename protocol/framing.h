#pragma once
/// @file
/// Newline-delimited framing with a maximum line length. A line longer than the limit is
/// reported once (kOversized) and then discarded up to and including its newline: the
/// stream resynchronises at the next newline and the connection stays usable.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace imap::protocol {

/// Splits a byte stream into lines. Not thread-safe; one per connection.
class LineFramer {
 public:
  /// What Feed() found.
  struct Event {
    enum class Kind { kLine, kOversized };
    Kind kind = Kind::kLine;
    std::string line;  ///< the line without '\n' (and without a trailing '\r'); empty for kOversized
  };

  /// `max_line_bytes` > 0: the longest accepted line [bytes], counting every byte before
  /// the newline (a trailing carriage return included).
  explicit LineFramer(std::size_t max_line_bytes);

  /// Consumes `data`, appending complete lines (blank lines skipped) and oversize events to
  /// `events` in stream order.
  void Feed(std::string_view data, std::vector<Event>& events);

  /// Bytes buffered of the current incomplete line.
  std::size_t pending_bytes() const { return partial_.size(); }
  /// Bytes allocated for the current incomplete line (>= pending_bytes()).
  std::size_t pending_capacity() const { return partial_.capacity(); }
  /// True while the rest of an oversized line is being skipped.
  bool discarding() const { return discarding_; }
  std::size_t max_line_bytes() const { return max_line_bytes_; }

 private:
  std::size_t max_line_bytes_;
  std::string partial_;
  bool discarding_ = false;
};

/// True when `line` (one framed line, without its newline) is HTTP rather than JSON-RPC:
/// a request line starting with an HTTP method and a space (GET, POST, PUT, OPTIONS, HEAD,
/// DELETE, PATCH, CONNECT, TRACE; case-sensitive, as RFC 9110 defines methods), any line
/// ending in " HTTP/1.x" (a request line with another method), or a
/// `Host:` header line (field name case-insensitive, spaces before the colon tolerated).
/// A browser's cross-origin request always starts with such a request line and always
/// carries Host, so a server that refuses these lines refuses every request a web page
/// can send it. No JSON text starts with a letter other than t/f/n, and a JSON string
/// value containing "Host:" is not a line starting with it.
bool LooksLikeHttp(std::string_view line);

}  // namespace imap::protocol
