// Every offered method (server/handlers/methods.inc) refuses a param it does not know with
// -32602 naming the field and the method, before it looks at the scene or does any work: a
// method added without its CheckMembers fails here.
#include <gtest/gtest.h>

#include <string>

#include "protocol/error_codes.h"
#include "server/dispatcher.h"
#include "server/server.h"
#include "server/server_state.h"
#include "server/worker_pool.h"

namespace imap::server {
namespace {

using nlohmann::json;

class StrictParamsTest : public ::testing::Test {
 protected:
  StrictParamsTest() { RegisterMethods(dispatcher_); }
  json Run(const std::string& method, const json& params) {
    const MethodEntry* entry = dispatcher_.Find(method);
    EXPECT_NE(entry, nullptr) << method;
    RequestContext ctx{id_, method, params, "test:0", StopToken{}, state_, nullptr};
    return protocol::ToJson(dispatcher_.Handle(*entry, ctx));
  }

  Dispatcher dispatcher_;
  WorkerPool pool_{1, 4};
  ServerState state_{ServerConfig{}, pool_, dispatcher_};  // no scene loaded
  json id_ = 1;
};

TEST_F(StrictParamsTest, EveryRegisteredMethodRefusesAnUnknownParamNamingIt) {
  ASSERT_GE(dispatcher_.methods().size(), 10u);
  for (const std::string& method : dispatcher_.methods()) {
    const json r = Run(method, json{{"zzz_not_a_param", 1}});
    EXPECT_EQ(r["error"]["code"], protocol::kInvalidParams) << method << ": " << r.dump();
    const std::string msg = r["error"]["message"].is_string() ? r["error"]["message"].get<std::string>() : "";
    EXPECT_EQ(msg.rfind("params.zzz_not_a_param is not a parameter of " + method, 0), 0u) << msg;
  }
}

TEST_F(StrictParamsTest, AnUnknownParamIsRefusedWhateverItsValue) {
  for (const json& value : {json(nullptr), json::object(), json::array(), json("x")}) {
    const json r = Run("Status", json{{"verbose", value}});
    EXPECT_EQ(r["error"]["code"], protocol::kInvalidParams) << value.dump();
  }
  EXPECT_TRUE(Run("Status", json::object()).contains("result"));
}

}  // namespace
}  // namespace imap::server
