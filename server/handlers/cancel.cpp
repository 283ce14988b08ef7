// Cancel {"id": <request id>}: stops an in-flight request of the same connection. The
// cancelled request itself answers -32005 (cancelled) once its handler notices.
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "server/request_context.h"
#include "server/rpc_error.h"

namespace imap::server::handlers {

nlohmann::json HandleCancel(RequestContext& ctx) {
  const nlohmann::json& params = protocol::RequireObject(ctx.params, "params");
  protocol::CheckMembers(params, "params", {"id"}, "Cancel");
  const nlohmann::json& id = protocol::RequireMember(params, "params", "id");
  if (!id.is_string() && !id.is_number_integer() && !id.is_number_unsigned())
    protocol::ThrowParamError("params.id", "must be a request id (string or integer)", id);
  if (id == ctx.id) protocol::ThrowParamError("params.id", "must not be the Cancel request's own id", id);
  if (!ctx.cancel_request || !ctx.cancel_request(id))
    throw RpcError(protocol::kNotFound, "no request with id " + id.dump() + " in flight on this connection",
                   nlohmann::json{{"id", id}});
  return {{"cancelled", true}, {"id", id}};
}

}  // namespace imap::server::handlers
