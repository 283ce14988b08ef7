#pragma once
/// @file
/// How a handler answers with a JSON-RPC error: it throws RpcError (code from
/// protocol/error_codes.h, message, optional data). Only the dispatcher catches it.

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "core/common/stop_token.h"

namespace imap::server {

/// A handler's error reply.
class RpcError : public std::runtime_error {
 public:
  RpcError(int code, const std::string& message, nlohmann::json data = nullptr)
      : std::runtime_error(message), code_(code), data_(std::move(data)) {}
  int code() const { return code_; }
  const nlohmann::json& data() const { return data_; }

 private:
  int code_;
  nlohmann::json data_;
};

/// Throws RpcError(kTimedOut or kCancelled, with data {"reason": ...}) when `stop` fired.
/// Handlers call it between stages of work that does not poll the token itself.
void ThrowIfStopped(const StopToken& stop);

/// The error for a stopped request: kTimedOut for a deadline, kCancelled otherwise.
RpcError StoppedError(StopReason reason);

}  // namespace imap::server
