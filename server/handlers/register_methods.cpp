#include <nlohmann/json.hpp>

#include "server/dispatcher.h"
#include "server/server.h"

namespace imap::server {

namespace handlers {
#define IMAP_METHOD(name, execution) nlohmann::json Handle##name(RequestContext& ctx);
#include "server/handlers/methods.inc"
#undef IMAP_METHOD
}  // namespace handlers

void RegisterMethods(Dispatcher& dispatcher) {
#define IMAP_METHOD(name, execution) dispatcher.Register(#name, &handlers::Handle##name, Execution::execution);
#include "server/handlers/methods.inc"
#undef IMAP_METHOD
}

}  // namespace imap::server
