#include "server/dispatcher.h"

#include <gtest/gtest.h>

#include "core/common/check.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "server/rpc_error.h"
#include "server/server.h"
#include "server/server_state.h"
#include "server/worker_pool.h"

namespace imap::server {
namespace {

using nlohmann::json;

class DispatcherTest : public ::testing::Test {
 protected:
  json Run(const std::string& method, StopToken stop = {}) {
    const MethodEntry* entry = dispatcher_.Find(method);
    EXPECT_NE(entry, nullptr);
    RequestContext ctx{id_, method, params_, "test:0", stop, state_, nullptr};
    return protocol::ToJson(dispatcher_.Handle(*entry, ctx));
  }
  void Add(const std::string& name, Handler h) { dispatcher_.Register(name, std::move(h), Execution::kInline); }

  Dispatcher dispatcher_;
  WorkerPool pool_{1, 4};
  ServerState state_{ServerConfig{}, pool_, dispatcher_};
  json id_ = 7;
  json params_ = json::object();
};

TEST_F(DispatcherTest, MapsEachExceptionKindToItsCode) {
  Add("Ok", [](RequestContext&) { return json{{"x", 1}}; });
  Add("Arg", [](RequestContext&) -> json { IMAP_CHECK_ARG(false, "radius must be > 0, got -1"); return {}; });
  Add("Param", [](RequestContext&) -> json { throw protocol::ParamError("params.x must be a number, got \"a\""); });
  Add("Io", [](RequestContext&) -> json { throw IoError("mug.stl: no triangles"); });
  Add("Rpc", [](RequestContext&) -> json { throw RpcError(protocol::kNoIkSolution, "no IK", json{{"arm", "left"}}); });
  Add("Bug", [](RequestContext&) -> json { throw std::logic_error("secret detail"); });
  Add("Json", [](RequestContext& c) -> json { return c.params.at("missing"); });

  EXPECT_EQ(Run("Ok")["result"]["x"], 1);
  EXPECT_EQ(Run("Ok")["id"], 7);
  const json arg = Run("Arg");
  EXPECT_EQ(arg["error"]["code"], protocol::kInvalidParams);
  EXPECT_EQ(arg["error"]["message"], "radius must be > 0, got -1");
  EXPECT_EQ(Run("Param")["error"]["code"], protocol::kInvalidParams);
  EXPECT_EQ(Run("Io")["error"]["code"], protocol::kIoError);
  EXPECT_EQ(Run("Io")["error"]["message"], "mug.stl: no triangles");
  const json rpc = Run("Rpc");
  EXPECT_EQ(rpc["error"]["code"], protocol::kNoIkSolution);
  EXPECT_EQ(rpc["error"]["data"]["arm"], "left");
  const json bug = Run("Bug");
  EXPECT_EQ(bug["error"]["code"], protocol::kInternalError);
  EXPECT_EQ(bug["error"]["message"], "internal error");  // no internals leak to clients
  EXPECT_EQ(Run("Json")["error"]["code"], protocol::kInvalidParams);
}

// The typed response carries what the session logs (code, message) without reading JSON,
// and its wire form is exactly the JSON-RPC response.
TEST_F(DispatcherTest, ResponseIsTypedAndItsWireFormIsTheJsonRpcResponse) {
  Add("Ok", [](RequestContext&) { return json{{"x", 1}}; });
  Add("Rpc", [](RequestContext&) -> json { throw RpcError(protocol::kNoIkSolution, "no IK", json{{"arm", "left"}}); });
  RequestContext ok_ctx{id_, "Ok", params_, "test:0", StopToken{}, state_, nullptr};
  const protocol::Response ok = dispatcher_.Handle(*dispatcher_.Find("Ok"), ok_ctx);
  ASSERT_TRUE(ok.result.has_value());
  EXPECT_FALSE(ok.error.has_value());
  EXPECT_EQ((*ok.result)["x"], 1);
  EXPECT_EQ(ok.id, 7);
  EXPECT_EQ(protocol::ToJson(ok), (json{{"jsonrpc", "2.0"}, {"id", 7}, {"result", *ok.result}}));
  RequestContext rpc_ctx{id_, "Rpc", params_, "test:0", StopToken{}, state_, nullptr};
  const protocol::Response rpc = dispatcher_.Handle(*dispatcher_.Find("Rpc"), rpc_ctx);
  ASSERT_TRUE(rpc.error.has_value());
  EXPECT_FALSE(rpc.result.has_value());
  EXPECT_EQ(rpc.error->code, protocol::kNoIkSolution);
  EXPECT_EQ(rpc.error->message, "no IK");
  EXPECT_EQ(rpc.error->data["arm"], "left");
  const json wire = protocol::ToJson(rpc);
  EXPECT_EQ(wire["jsonrpc"], "2.0");
  EXPECT_EQ(wire["id"], 7);
  EXPECT_EQ(wire["error"]["code"], protocol::kNoIkSolution);
  EXPECT_EQ(wire["error"]["message"], "no IK");
  EXPECT_EQ(wire["error"]["data"], rpc.error->data);
  EXPECT_FALSE(wire.contains("result"));
}

TEST_F(DispatcherTest, StoppedRequestIsNotRun) {
  bool ran = false;
  Add("Work", [&](RequestContext&) { ran = true; return json::object(); });
  StopSource expired(StopSource::Clock::now() - std::chrono::milliseconds(1));
  EXPECT_EQ(Run("Work", expired.token())["error"]["code"], protocol::kTimedOut);
  StopSource cancelled;
  cancelled.RequestStop(StopReason::kCancelled);
  const json r = Run("Work", cancelled.token());
  EXPECT_EQ(r["error"]["code"], protocol::kCancelled);
  EXPECT_EQ(r["error"]["data"]["reason"], "cancelled");
  EXPECT_FALSE(ran);
}

TEST_F(DispatcherTest, DuplicateRegistrationAndUnknownMethod) {
  Add("A", [](RequestContext&) { return json(); });
  EXPECT_THROW(Add("A", [](RequestContext&) { return json(); }), std::invalid_argument);
  EXPECT_EQ(dispatcher_.Find("GraspPlan"), nullptr);
  EXPECT_EQ(dispatcher_.methods(), std::vector<std::string>{"A"});
}

TEST(RegisteredMethodsTest, OnlyImplementedMethodsAreOffered) {
  Dispatcher d;
  RegisterMethods(d);
  for (const char* m : {"Status", "Cancel", "Inspect", "Scenes", "LoadScene", "GraspPlan", "Decompose", "PlanPath",
                        "PickPlace", "HandOver"}) {
    EXPECT_NE(d.Find(m), nullptr) << m;
  }
  for (const char* m : {"status", "Pickplace", "Plan"}) EXPECT_EQ(d.Find(m), nullptr) << m;
}

}  // namespace
}  // namespace imap::server
