#pragma once
/// @file
/// JSON-RPC 2.0 messages as IMAP uses them: requests, notifications, responses and
/// batches, one message per line (see framing.h and PROTOCOL.md).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace imap::protocol {

using Json = nlohmann::json;

/// A request (has an id) or a notification (no id, no reply).
struct Request {
  Json id;                  ///< number or string; null when is_notification
  bool is_notification = false;
  std::string method;
  Json params = Json::object();  ///< always an object or an array (never null)
  /// Envelope extension: the shared secret, top-level "auth" (or params.auth, removed).
  std::optional<std::string> auth;
  /// Envelope extension: the deadline [ms], top-level "timeout_ms" (or params.timeout_ms, removed).
  std::optional<double> timeout_ms;
  /// Envelope extension: send Progress notifications while it runs, top-level "progress" (or
  /// params.progress, removed). Never honoured for a notification (nowhere to address them).
  bool progress = false;
  /// Set when an envelope member is malformed in a way the method's params would be
  /// (-32602, e.g. `"progress": 1`): the message naming it. The request is refused with it
  /// (a notification silently, as any notification whose params are invalid).
  std::optional<std::string> envelope_error;
};

/// A JSON-RPC error object.
struct ErrorObject {
  int code = 0;
  std::string message;
  Json data;  ///< null when absent
};

/// A response as a client reads it: exactly one of result / error.
struct Response {
  Json id;
  std::optional<Json> result;
  std::optional<ErrorObject> error;
};

/// One element of an incoming line: a well-formed request, or the error response the
/// server must send for a malformed element.
using Incoming = std::variant<Request, Json>;

/// Deepest nesting of arrays and objects a line may have (the top-level value is depth 1).
/// Deeper lines are refused before any DOM is built, so parsing, copying and destroying an
/// accepted document (all recursive in nlohmann::json) stay within a bounded stack.
inline constexpr std::size_t kMaxJsonDepth = 256;

/// The nesting depth of arrays and objects in `text`, counted by a linear scan that skips
/// string contents (escapes included); stops counting once it exceeds `limit` and returns
/// limit + 1. Meaningful for valid JSON; for invalid text it is an upper bound of what a
/// parser would reach before failing.
std::size_t JsonNestingDepth(std::string_view text, std::size_t limit = kMaxJsonDepth);

/// The parsed content of one line.
struct ParsedLine {
  bool is_batch = false;
  /// Elements in input order (one unless is_batch).
  std::vector<Incoming> items;
  /// Set when the whole line is rejected (parse error, empty batch): send it alone.
  std::optional<Json> line_error;
};

/// Parses one line (without its newline). Never throws. A line nested deeper than
/// kMaxJsonDepth is refused whole (-32600) before it is parsed.
ParsedLine ParseLine(std::string_view line);

/// Validates one JSON value as a request. Never throws: returns the error response
/// (-32600, id echoed when readable) for a malformed one.
Incoming ParseRequest(const Json& message);

/// A success response {"jsonrpc":"2.0","id":id,"result":result}.
Json MakeResult(const Json& id, Json result);
/// An error response; `data` omitted when null.
Json MakeError(const Json& id, int code, std::string_view message, Json data = nullptr);
/// The wire form of `response`: MakeResult or MakeError (exactly one of result / error must be
/// set; with neither, an internal error).
Json ToJson(Response response);
/// A notification {"jsonrpc":"2.0","method":method,"params":params}.
Json MakeNotification(std::string_view method, Json params);
/// A request object; `id` null makes a notification.
Json MakeRequest(const Json& id, std::string_view method, Json params);

/// Reads a response object; nullopt (with `why`) if it is not one.
std::optional<Response> ParseResponse(const Json& message, std::string* why = nullptr);

/// Serializes to one line ending in '\n'. Invalid UTF-8 in strings is replaced (U+FFFD),
/// so this never throws.
std::string ToLine(const Json& message);

}  // namespace imap::protocol
