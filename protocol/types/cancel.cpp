#include "protocol/types/cancel.h"

#include "protocol/params.h"
#include "protocol/types/result_fields.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

namespace {
bool IsRequestId(const json& id) { return id.is_string() || id.is_number_integer() || id.is_number_unsigned(); }
}  // namespace

CancelRequest DecodeCancelRequest(const json& params) {
  const json& p = RequireObject(params, "params");
  CheckMembers(p, "params", {"id"}, "Cancel");
  const json& id = RequireMember(p, "params", "id");
  if (!IsRequestId(id)) ThrowParamError("params.id", "must be a request id (string or integer)", id);
  return {id};
}

json Encode(const CancelRequest& request) { return {{"id", request.id}}; }

CancelResult DecodeCancelResult(const json& result) {
  const json& r = rf::Object(result, "result");
  CancelResult out;
  out.cancelled = rf::BoolAt(r, "result", "cancelled");
  out.id = rf::Member(r, "result", "id");
  if (!IsRequestId(out.id)) ThrowParamError("result.id", "must be a request id (string or integer)", out.id);
  out.scene_version = rf::OptionalIntegerAt(r, "result", "scene_version");
  return out;
}

json Encode(const CancelResult& result) {
  json out = {{"cancelled", result.cancelled}, {"id", result.id}};
  rf::EncodeSceneVersion(out, result.scene_version);
  return out;
}

}  // namespace imap::protocol
