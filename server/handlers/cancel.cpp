// Cancel {"id": <request id>}: stops an in-flight request of the same connection. The
// cancelled request itself answers -32005 (cancelled) once its handler notices.
// Wire types: protocol/types/cancel.h.
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "protocol/types/cancel.h"
#include "server/request_context.h"
#include "server/rpc_error.h"

namespace imap::server::handlers {

nlohmann::json HandleCancel(RequestContext& ctx) {
  const protocol::CancelRequest request = protocol::DecodeCancelRequest(ctx.params);
  if (request.id == ctx.id)
    protocol::ThrowParamError("params.id", "must not be the Cancel request's own id", request.id);
  if (!ctx.cancel_request || !ctx.cancel_request(request.id))
    throw RpcError(protocol::kNotFound, "no request with id " + request.id.dump() + " in flight on this connection",
                   nlohmann::json{{"id", request.id}});
  protocol::CancelResult result;
  result.cancelled = true;
  result.id = request.id;
  return protocol::Encode(result);
}

}  // namespace imap::server::handlers
