#pragma once
/// @file
/// Cancel (PROTOCOL.md, "Cancel"): stops an in-flight request of the same connection by its id.
/// Request decoding is strict (unknown members refused); result decoding checks the type of
/// every member it knows and ignores the others, which a newer server may add.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>

namespace imap::protocol {

/// Params of Cancel.
struct CancelRequest {
  /// The id of the request to stop: a JSON string or integer, as that request sent it. That it
  /// is not the Cancel request's own id is the server's to check (it needs the envelope).
  nlohmann::json id;
  bool operator==(const CancelRequest&) const = default;
};

/// The reply of Cancel.
struct CancelResult {
  bool cancelled = true;  ///< always true: a request not in flight is an error (-32007)
  nlohmann::json id;      ///< the id of the request stopped, as given
  /// The version of the active scene the request used (PROTOCOL.md, "Scene versions"); the
  /// dispatcher adds it to every reply, null when no scene is loaded.
  std::optional<int64_t> scene_version;
  bool operator==(const CancelResult&) const = default;
};

/// Strict: `id` (string or integer) is required, other members are refused; throws ParamError
/// naming the field ("params.id must be a request id (string or integer), got 1.5").
CancelRequest DecodeCancelRequest(const nlohmann::json& params);
/// {"id": id}.
nlohmann::json Encode(const CancelRequest& request);
/// The reply's `result`; throws ParamError naming the path ("result.id") of a missing member or
/// one of the wrong type; members it does not know are ignored.
CancelResult DecodeCancelResult(const nlohmann::json& result);
/// {"cancelled": true, "id": id}.
nlohmann::json Encode(const CancelResult& result);

}  // namespace imap::protocol
