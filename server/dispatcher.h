#pragma once
/// @file
/// The method registry and the one place that catches (house style, "Errors"): a handler
/// returns its result or throws; Handle() turns every exception into a JSON-RPC error.
///   imap::InvalidArgument, protocol::ParamError -> -32602 with the message
///   imap::IoError                               -> -32012 (io error) with the message
///   RpcError                                    -> its code/message/data
///   anything else                               -> -32603 "internal error", logged

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "protocol/message.h"
#include "server/request_context.h"

namespace imap::server {

/// Where a method runs.
enum class Execution {
  kInline,  ///< on the connection's strand (cheap, must never block: Status, Cancel)
  kWorker,  ///< on the planning pool (everything that computes)
};

/// A handler: params in, result out (or throw).
using Handler = std::function<nlohmann::json(RequestContext&)>;

/// One registered method.
struct MethodEntry {
  std::string name;
  Handler handler;
  Execution execution = Execution::kWorker;
};

/// Immutable after start-up; Handle() is thread-safe.
class Dispatcher {
 public:
  /// Adds a method; throws std::invalid_argument on a duplicate name.
  void Register(std::string name, Handler handler, Execution execution);
  /// The entry, or nullptr when the method is not offered.
  const MethodEntry* Find(const std::string& method) const;
  /// Names of the offered methods, sorted.
  std::vector<std::string> methods() const;

  /// Runs `entry` for `ctx`, returns the response (its wire form: protocol::ToJson). Never
  /// throws. A request already stopped (deadline passed in the queue) is not run.
  protocol::Response Handle(const MethodEntry& entry, RequestContext& ctx) const noexcept;

 private:
  std::map<std::string, MethodEntry> methods_;
};

}  // namespace imap::server
