#include "protocol/message.h"

#include <cmath>

#include "protocol/error_codes.h"
#include "protocol/version.h"

namespace imap::protocol {
namespace {

// The id to echo in an error for a malformed request: the id if it is a valid one.
Json EchoableId(const Json& message) {
  if (!message.is_object()) return nullptr;
  const auto it = message.find("id");
  if (it == message.end()) return nullptr;
  if (it->is_string() || it->is_number_integer() || it->is_number_unsigned()) return *it;
  return nullptr;
}

Json Invalid(const Json& message, std::string_view why) {
  return MakeError(EchoableId(message), kInvalidRequest, why);
}

}  // namespace

Incoming ParseRequest(const Json& message) {
  if (!message.is_object()) return Invalid(message, "a request must be a JSON object");
  const auto version = message.find("jsonrpc");
  if (version == message.end() || !version->is_string() || *version != kJsonRpcVersion)
    return Invalid(message, "\"jsonrpc\" must be \"2.0\"");
  const auto method = message.find("method");
  if (method == message.end() || !method->is_string())
    return Invalid(message, "\"method\" must be a string");
  Request req;
  req.method = method->get<std::string>();
  if (const auto id = message.find("id"); id == message.end()) {
    req.is_notification = true;
  } else if (id->is_string() || id->is_number_integer() || id->is_number_unsigned()) {
    req.id = *id;
  } else if (id->is_number_float() && std::isfinite(id->get<double>()) &&
             std::floor(id->get<double>()) == id->get<double>()) {
    req.id = *id;
  } else {
    return Invalid(message, "\"id\" must be a string or an integer");
  }
  if (const auto params = message.find("params"); params != message.end()) {
    if (!params->is_object() && !params->is_array())
      return Invalid(message, "\"params\" must be an object or an array");
    req.params = *params;
  }
  // Envelope extensions, top level first, then inside params (removed from params).
  auto take = [&](const char* key) -> std::optional<Json> {
    if (const auto it = message.find(key); it != message.end()) {
      if (req.params.is_object()) req.params.erase(key);
      return *it;
    }
    if (req.params.is_object()) {
      if (const auto it = req.params.find(key); it != req.params.end()) {
        Json v = *it;
        req.params.erase(it);
        return v;
      }
    }
    return std::nullopt;
  };
  if (auto auth = take("auth")) {
    if (!auth->is_string()) return Invalid(message, "\"auth\" must be a string");
    req.auth = auth->get<std::string>();
  }
  if (auto timeout = take("timeout_ms")) {
    if (!timeout->is_number() || !std::isfinite(timeout->get<double>()) ||
        timeout->get<double>() <= 0.0)
      return Invalid(message, "\"timeout_ms\" must be a positive number, got " + timeout->dump());
    req.timeout_ms = timeout->get<double>();
  }
  // "progress" is named by its path ("progress" or "params.progress") and answers -32602.
  const bool progress_top = message.contains("progress");
  if (auto progress = take("progress")) {
    if (progress->is_boolean()) {
      req.progress = progress->get<bool>();
    } else if (!progress->is_null()) {
      req.envelope_error = std::string(progress_top ? "progress" : "params.progress") +
                           " must be a boolean (true or false), got " + progress->dump();
    }
  }
  return req;
}

std::size_t JsonNestingDepth(std::string_view text, std::size_t limit) {
  std::size_t depth = 0;
  std::size_t deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;  // the escaped character, whatever it is, cannot end the string
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    switch (c) {
      case '"':
        in_string = true;
        break;
      case '[':
      case '{':
        if (++depth > deepest) {
          deepest = depth;
          if (deepest > limit) return limit + 1;
        }
        break;
      case ']':
      case '}':
        if (depth > 0) --depth;
        break;
      default:
        break;
    }
  }
  return deepest;
}

ParsedLine ParseLine(std::string_view line) {
  ParsedLine out;
  if (JsonNestingDepth(line, kMaxJsonDepth) > kMaxJsonDepth) {
    out.line_error = MakeError(nullptr, kInvalidRequest,
                               "invalid request: JSON nested deeper than " + std::to_string(kMaxJsonDepth) +
                                   " levels",
                               Json{{"max_depth", kMaxJsonDepth}});
    return out;
  }
  Json message = Json::parse(line.begin(), line.end(), nullptr, /*allow_exceptions=*/false);
  if (message.is_discarded()) {
    out.line_error = MakeError(nullptr, kParseError, "parse error: the line is not valid JSON");
    return out;
  }
  if (message.is_array()) {
    if (message.empty()) {
      out.line_error = MakeError(nullptr, kInvalidRequest, "empty batch");
      return out;
    }
    out.is_batch = true;
    out.items.reserve(message.size());
    for (const Json& element : message) out.items.push_back(ParseRequest(element));
    return out;
  }
  out.items.push_back(ParseRequest(message));
  return out;
}

Json MakeResult(const Json& id, Json result) {
  return Json{{"jsonrpc", kJsonRpcVersion}, {"id", id}, {"result", std::move(result)}};
}

Json MakeError(const Json& id, int code, std::string_view message, Json data) {
  Json error{{"code", code}, {"message", message}};
  if (!data.is_null()) error["data"] = std::move(data);
  return Json{{"jsonrpc", kJsonRpcVersion}, {"id", id}, {"error", std::move(error)}};
}

Json ToJson(Response response) {
  if (response.error)
    return MakeError(response.id, response.error->code, response.error->message, std::move(response.error->data));
  if (response.result) return MakeResult(response.id, std::move(*response.result));
  return MakeError(response.id, kInternalError, "internal error");
}

Json MakeNotification(std::string_view method, Json params) {
  return Json{{"jsonrpc", kJsonRpcVersion}, {"method", method}, {"params", std::move(params)}};
}

Json MakeRequest(const Json& id, std::string_view method, Json params) {
  Json req{{"jsonrpc", kJsonRpcVersion}, {"method", method}};
  if (!params.is_null()) req["params"] = std::move(params);
  if (!id.is_null()) req["id"] = id;
  return req;
}

std::optional<Response> ParseResponse(const Json& message, std::string* why) {
  auto fail = [&](const char* reason) -> std::optional<Response> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (!message.is_object()) return fail("a response must be a JSON object");
  const auto id = message.find("id");
  if (id == message.end()) return fail("a response must carry an id");
  Response r;
  r.id = *id;
  const auto result = message.find("result");
  const auto error = message.find("error");
  if ((result == message.end()) == (error == message.end()))
    return fail("a response must carry exactly one of result and error");
  if (result != message.end()) {
    r.result = *result;
    return r;
  }
  if (!error->is_object()) return fail("\"error\" must be an object");
  const auto code = error->find("code");
  const auto text = error->find("message");
  if (code == error->end() || !code->is_number_integer()) return fail("error.code must be an integer");
  ErrorObject e;
  e.code = code->get<int>();
  if (text != error->end() && text->is_string()) e.message = text->get<std::string>();
  if (const auto data = error->find("data"); data != error->end()) e.data = *data;
  r.error = std::move(e);
  return r;
}

std::string ToLine(const Json& message) {
  std::string s = message.dump(-1, ' ', false, Json::error_handler_t::replace);
  s.push_back('\n');
  return s;
}

}  // namespace imap::protocol
