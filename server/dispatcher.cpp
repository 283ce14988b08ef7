#include "server/dispatcher.h"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "core/common/check.h"
#include "protocol/error_codes.h"
#include "protocol/message.h"
#include "protocol/params.h"
#include "server/rpc_error.h"
#include "server/server_state.h"

namespace imap::server {

RpcError StoppedError(StopReason reason) {
  nlohmann::json data{{"reason", ToString(reason)}};
  if (reason == StopReason::kDeadline)
    return RpcError(protocol::kTimedOut, "timed out: the request's deadline passed", std::move(data));
  return RpcError(protocol::kCancelled, "cancelled (" + std::string(ToString(reason)) + ")", std::move(data));
}

void ThrowIfStopped(const StopToken& stop) {
  const StopReason reason = stop.reason();
  if (reason != StopReason::kNone) throw StoppedError(reason);
}

namespace {

nlohmann::json SceneVersion(const RequestContext& ctx) {
  return ctx.scene ? nlohmann::json(ctx.scene->version) : nlohmann::json(nullptr);
}

/// An error's data with "scene_version" added (an object; null data becomes one).
nlohmann::json WithSceneVersion(nlohmann::json data, const RequestContext& ctx) {
  if (data.is_null()) data = nlohmann::json::object();
  if (data.is_object() && !data.contains("scene_version")) data["scene_version"] = SceneVersion(ctx);
  return data;
}

}  // namespace

void Dispatcher::Register(std::string name, Handler handler, Execution execution) {
  if (methods_.count(name)) throw std::invalid_argument("method registered twice: " + name);
  MethodEntry entry{name, std::move(handler), execution};
  methods_.emplace(std::move(name), std::move(entry));
}

const MethodEntry* Dispatcher::Find(const std::string& method) const {
  const auto it = methods_.find(method);
  return it == methods_.end() ? nullptr : &it->second;
}

std::vector<std::string> Dispatcher::methods() const {
  std::vector<std::string> names;
  for (const auto& [name, entry] : methods_) names.push_back(name);
  return names;
}

protocol::Response Dispatcher::Handle(const MethodEntry& entry, RequestContext& ctx) const noexcept {
  auto error = [&ctx](int code, std::string message, nlohmann::json data) {
    return protocol::Response{ctx.id, std::nullopt, protocol::ErrorObject{code, std::move(message), std::move(data)}};
  };
  try {
    try {
      ThrowIfStopped(ctx.stop);  // e.g. the deadline passed while queued
      ctx.scene = ctx.server.scene();
      nlohmann::json result = entry.handler(ctx);
      if (result.is_object()) result["scene_version"] = SceneVersion(ctx);
      return protocol::Response{ctx.id, std::move(result), std::nullopt};
    } catch (const RpcError& e) {
      return error(e.code(), e.what(), WithSceneVersion(e.data(), ctx));
    } catch (const protocol::ParamError& e) {
      return error(protocol::kInvalidParams, e.what(), WithSceneVersion(nullptr, ctx));
    } catch (const imap::InvalidArgument& e) {
      return error(protocol::kInvalidParams, e.what(), WithSceneVersion(nullptr, ctx));
    } catch (const imap::IoError& e) {
      return error(protocol::kIoError, e.what(), WithSceneVersion(nullptr, ctx));
    } catch (const nlohmann::json::exception& e) {
      // A handler read a field with the wrong type without the checked helpers: still
      // the caller's input, but a gap in our validation worth a log line.
      spdlog::warn("request {} ({}) unchecked json access: {}", ctx.id.dump(), entry.name, e.what());
      return error(protocol::kInvalidParams, std::string("invalid params: ") + e.what(), nullptr);
    } catch (const std::exception& e) {
      spdlog::error("request {} ({}) failed: {}", ctx.id.dump(), entry.name, e.what());
      return error(protocol::kInternalError, "internal error", nullptr);
    } catch (...) {
      spdlog::error("request {} ({}) failed: unknown exception", ctx.id.dump(), entry.name);
      return error(protocol::kInternalError, "internal error", nullptr);
    }
  } catch (...) {
    // Building the error itself failed (e.g. out of memory): the minimal reply.
    protocol::Response minimal;
    minimal.error = protocol::ErrorObject{protocol::kInternalError, "internal error", nullptr};
    return minimal;
  }
}

}  // namespace imap::server
