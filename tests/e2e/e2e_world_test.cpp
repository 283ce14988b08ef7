// The caller's world end to end (PROTOCOL.md, "World", "UpdateScene"): a supervisor that plans
// task after task from where the robots stopped, either by applying each plan's final_world
// with UpdateScene or by passing it as the next request's world — replayed independently in
// the scene loaded in-process, checked at a tenth of the planner's resolution — plus attached
// objects, scene versions, warnings and start-in-collision answers.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <array>
#include <map>
#include <string>
#include <thread>

#include "clients/client.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_file.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_process.h"

namespace imap {
namespace {

namespace pc = imap::protocol;
using Json = nlohmann::json;
using ::testing::HasSubstr;

std::filesystem::path SourceDir() { return IMAP_SOURCE_DIR; }

Client Connect(const e2e::ImapdProcess& server) {
  ClientOptions o;
  o.port = server.port();
  o.reply_timeout = std::chrono::seconds(300);
  return Client(o);
}

/// The error of a call (code 0 on success).
struct CallError {
  int code = 0;
  std::string message;
  Json data;
};
CallError ErrorOf(Client& c, const std::string& method, const Json& params) {
  try {
    c.call(method, params);
  } catch (const RpcError& e) {
    return {e.code(), e.what(), e.data()};
  }
  return {};
}

Eigen::Isometry3d PoseOf(const Json& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Json& o = p["orientation"];
  X.linear() = Eigen::Quaterniond(o["w"].get<double>(), o["x"].get<double>(), o["y"].get<double>(), o["z"].get<double>())
                   .normalized()
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(p["position"][0].get<double>(), p["position"][1].get<double>(),
                                    p["position"][2].get<double>());
  return X;
}

/// An independent replay of plans in the default scene loaded in-process: it follows the
/// world the plans describe and checks every motion at fine resolution.
class Replay {
 public:
  /// The default scene.
  Replay() : Replay(scene::LoadScene(SourceDir() / "deploy/scenes/default.json", SourceDir() / "deploy/models")) {}
  explicit Replay(std::shared_ptr<const scene::SceneModel> scene) : scene_(std::move(scene)), state_(*scene_), data_(*scene_) {}

  const scene::SceneModel& scene() const { return *scene_; }
  scene::SceneState& state() { return state_; }

  /// Checks `motions` (a plan's) in order: each starts where the previous motion of its robot
  /// ended (bit for bit), every state of its waypoint polyline at steps of at most `step` in
  /// every joint is free in the replayed world — a transit or transfer against everything
  /// (a transfer carrying its object, attached where the robot holds it at the transfer's
  /// start), the motions in contact with the object (approach, lift, lower, release, retreat)
  /// against the robot itself and the environment. Then the world follows: the robots at
  /// their ends, the object left where the last motion that carried it put it.
  void Check(const Json& motions, std::size_t begin = 0, std::size_t end = SIZE_MAX, double step = 1e-3) {
    for (std::size_t i = begin; i < std::min(end, motions.size()); ++i) {
      const Json& m = motions[i];
      const int r = scene_->GetRobot(m["robot"].get<std::string>());
      const std::string type = m["type"];
      std::vector<Eigen::VectorXd> wp;
      for (const Json& q : m["waypoints"]) {
        Eigen::VectorXd v(static_cast<Eigen::Index>(q.size()));
        for (std::size_t j = 0; j < q.size(); ++j) v[static_cast<Eigen::Index>(j)] = q[j].get<double>();
        wp.push_back(v);
      }
      ASSERT_GE(wp.size(), 2u) << type;
      ASSERT_EQ(wp.front(), state_.q[static_cast<std::size_t>(r)])
          << type << " of " << m["robot"] << " does not start where the robot is";
      const bool carrying = !m["object"].is_null() && (type == "transfer" || type == "lift" || type == "lower");
      const int object = m["object"].is_null() ? -1 : scene_->GetObject(m["object"].get<std::string>());
      if (carrying && !IsAttached(object)) scene::AttachInPlace(*scene_, state_, object, r, HoldingLink(r));
      scene::CollisionFilter filter;
      if (type != "transit" && type != "transfer") filter.objects = filter.other_robots = filter.attached = false;
      const bool mobile = scene_->robots()[static_cast<std::size_t>(r)].model().num_base_q() == 3;
      for (std::size_t k = 0; k + 1 < wp.size(); ++k) {
        Eigen::VectorXd d = wp[k + 1] - wp[k];
        // The base's yaw turns the short way round, as the planner interpolates it (SE(2)).
        if (mobile) d[2] = std::remainder(d[2], 2.0 * M_PI);
        const int n = std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / step)));
        for (int s = 0; s <= n; ++s) {
          const Eigen::VectorXd q = wp[k] + (static_cast<double>(s) / n) * d;
          if (!scene::IsInCollision(*scene_, state_, r, q, data_, filter)) continue;
          std::string pairs;
          for (const auto& p : scene::FindCollisions(*scene_, state_, r, q, data_, filter)) pairs += p.a + " - " + p.b + "; ";
          FAIL() << type << " of " << m["robot"] << " collides at segment " << k << " step " << s << "/" << n << ": "
                 << pairs;
        }
      }
      state_.q[static_cast<std::size_t>(r)] = wp.back();
      if (type == "lower" && IsAttached(object)) scene::Detach(*scene_, state_, object);
      ++checked_motions_;
    }
  }

  /// Hands `object` over at the robots' current configurations: from whoever holds it to `robot`.
  void HandTo(int object, int robot) {
    if (IsAttached(object)) scene::Detach(*scene_, state_, object);
    scene::AttachInPlace(*scene_, state_, object, robot, HoldingLink(robot));
  }

  /// Puts the robots at the configurations of a wire world (a final_world).
  void SetConfigurations(const Json& world) {
    for (auto it = world["robots"].begin(); it != world["robots"].end(); ++it) {
      const int r = scene_->GetRobot(it.key());
      const robot::RobotModel& m = scene_->robots()[static_cast<std::size_t>(r)].model();
      for (auto q = it.value()["configuration"].begin(); q != it.value()["configuration"].end(); ++q)
        state_.q[static_cast<std::size_t>(r)][*m.FindQ(q.key())] = q.value().get<double>();
    }
  }

  bool IsAttached(int object) const {
    return std::any_of(state_.attachments.begin(), state_.attachments.end(),
                       [&](const scene::Attachment& a) { return a.object == object; });
  }
  int checked_motions() const { return checked_motions_; }

  /// The replayed world agrees with a reported final_world: configurations bit for bit,
  /// object poses within 1e-9 m / 1e-9, the same attachments.
  void ExpectMatches(const Json& final_world) {
    for (std::size_t r = 0; r < scene_->robots().size(); ++r) {
      const robot::RobotModel& m = scene_->robots()[r].model();
      const Json& q = final_world["robots"][scene_->robots()[r].name]["configuration"];
      ASSERT_EQ(q.size(), static_cast<std::size_t>(m.num_q()));
      for (int i = 0; i < m.num_q(); ++i) EXPECT_EQ(q[m.q_name(i)].get<double>(), state_.q[r][i]) << m.q_name(i);
    }
    for (std::size_t o = 0; o < scene_->objects().size(); ++o) {
      const Eigen::Isometry3d X = scene::CalcObjectPose(*scene_, state_, static_cast<int>(o));
      const Eigen::Isometry3d Y = PoseOf(final_world["objects"][scene_->objects()[o].name]["pose"]);
      EXPECT_LT((X.translation() - Y.translation()).norm(), 1e-9) << scene_->objects()[o].name;
      EXPECT_LT((X.linear() - Y.linear()).norm(), 1e-9) << scene_->objects()[o].name;
    }
    const Json attached = final_world.value("attached", Json::object());
    EXPECT_EQ(attached.size(), state_.attachments.size());
    for (const scene::Attachment& a : state_.attachments) {
      const std::string name = scene_->objects()[static_cast<std::size_t>(a.object)].name;
      ASSERT_TRUE(attached.contains(name)) << name;
      EXPECT_EQ(attached[name]["robot"], scene_->robots()[static_cast<std::size_t>(a.robot)].name);
    }
  }

 private:
  std::string HoldingLink(int robot) const {
    return scene_->robots()[static_cast<std::size_t>(robot)].model().description().tool.link;
  }

  std::shared_ptr<const scene::SceneModel> scene_;
  scene::SceneState state_;
  scene::CollisionData data_;
  int checked_motions_ = 0;
};

const Json kPlanner = {{"planner", "rrt_connect"}, {"seed", 3}, {"time_limit", 120}};

Json With(Json params, const Json& more) {
  params.update(more);
  return params;
}

/// The supervisor's three tasks; `world` null: each plan's final_world is applied with
/// UpdateScene (set_world, if_version), else passed as the next request's world.
std::vector<Json> RunSupervisor(Client& c, bool edits) {
  std::vector<Json> plans;
  Json world = nullptr;
  auto next = [&](const std::string& method, Json params) {
    if (!edits && !world.is_null()) params["world"] = world;
    Json r = c.call(method, With(std::move(params), kPlanner));
    EXPECT_TRUE(r.contains("final_world"));
    if (edits) {
      const std::uint64_t v = r["scene_version"];
      const Json u = c.call("UpdateScene", {{"edits", {{{"op", "set_world"}, {"world", r["final_world"]}}}}, {"if_version", v}});
      EXPECT_EQ(u["version"], v + 1);
      EXPECT_EQ(u["scene_version"], v + 1);
      EXPECT_EQ(u["rebuild"], false);
    } else {
      world = r["final_world"];
    }
    plans.push_back(std::move(r));
  };
  next("PickPlace", {{"robot", "jido"}, {"object", "glass"}, {"place", {{"support", "kitchen_table"}}}});
  next("PickPlace", {{"robot", "jido"}, {"object", "glass"}, {"place", {{"support", "living_table"}}}});
  next("HandOver", {{"giver", "jido"}, {"receiver", "human"}, {"object", "bottle"}});
  return plans;
}

void ReplaySupervisor(const std::vector<Json>& plans) {
  Replay replay;
  ASSERT_EQ(plans.size(), 3u);
  replay.Check(plans[0]["motions"]);
  replay.ExpectMatches(plans[0]["final_world"]);
  replay.Check(plans[1]["motions"]);
  replay.ExpectMatches(plans[1]["final_world"]);
  ASSERT_EQ(plans[2]["fallback"], false);
  // The giver lets go once the receiver holds the bottle at the exchange: the hand-over is
  // just before the giver's release.
  const Json& motions = plans[2]["motions"];
  std::size_t release = 0;
  while (release < motions.size() && !(motions[release]["type"] == "release" && motions[release]["robot"] == "jido")) ++release;
  ASSERT_LT(release, motions.size());
  replay.Check(motions, 0, release);
  replay.HandTo(replay.scene().GetObject("bottle"), replay.scene().GetRobot("human"));
  replay.Check(motions, release);
  replay.ExpectMatches(plans[2]["final_world"]);
  EXPECT_EQ(plans[2]["final_world"]["attached"]["bottle"]["robot"], "human");
  EXPECT_GE(replay.checked_motions(), 20);
}

TEST(WorldE2eTest, ASupervisorPlansTaskAfterTaskByApplyingEachFinalWorld) {
  e2e::ImapdProcess server({"--workers", "2"});
  Client c = Connect(server);
  const std::vector<Json> plans = RunSupervisor(c, true);
  ReplaySupervisor(plans);
  // The second pick starts where the first plan left the robot, not at the scene's start.
  EXPECT_EQ(plans[1]["motions"][0]["waypoints"][0], plans[0]["motions"].back()["waypoints"].back());
  EXPECT_EQ(c.call("Scenes")["scenes"][0]["version"], 4);
}

TEST(WorldE2eTest, PassingTheWorldPerRequestGivesTheSamePlansAsEdits) {
  std::vector<Json> by_edits, by_world;
  {
    e2e::ImapdProcess server({"--workers", "2"});
    Client c = Connect(server);
    by_edits = RunSupervisor(c, true);
  }
  {
    e2e::ImapdProcess server({"--workers", "2"});
    Client c = Connect(server);
    by_world = RunSupervisor(c, false);
    // No edit was made: every reply is of version 1.
    for (const Json& p : by_world) EXPECT_EQ(p["scene_version"], 1);
  }
  ReplaySupervisor(by_world);
  ASSERT_EQ(by_edits.size(), by_world.size());
  for (std::size_t i = 0; i < by_edits.size(); ++i) {
    EXPECT_EQ(by_edits[i]["motions"], by_world[i]["motions"]) << "plan " << i;
    EXPECT_EQ(by_edits[i]["final_world"], by_world[i]["final_world"]) << "plan " << i;
  }
}

TEST(WorldE2eTest, ARobotHoldingTheBottleCarriesItCollisionFree) {
  e2e::ImapdProcess server({"--workers", "2"});
  Client c = Connect(server);
  // A grasp of the bottle where it stands, then the robot at it, holding it.
  const Json g = c.call("GraspPlan", {{"robot", "jido"}, {"object", {{"scene_object", "bottle"}}}, {"max_grasps", 1}});
  const Json q = g["grasps"][0]["robot_configuration"];
  const Json world = {{"robots", {{"jido", {{"configuration", q}}}}},
                      {"attached", {{"bottle", {{"robot", "jido"}}}}}};
  const Json r = c.call("PlanPath", {{"robot", "jido"}, {"goal", {{"base_x", 6.0}, {"base_y", 2.0}}}, {"world", world},
                                     {"planner", "rrt_connect"}, {"seed", 2}});
  EXPECT_EQ(r["attached"], "bottle");
  ASSERT_TRUE(r["final_world"]["attached"].contains("bottle"));
  EXPECT_EQ(r["final_world"]["attached"]["bottle"]["link"], "gripper_palm");
  Replay replay;
  const int jido = replay.scene().GetRobot("jido");
  const robot::RobotModel& m = replay.scene().robots()[static_cast<std::size_t>(jido)].model();
  for (auto it = q.begin(); it != q.end(); ++it) replay.state().q[static_cast<std::size_t>(jido)][*m.FindQ(it.key())] = it.value();
  scene::AttachInPlace(replay.scene(), replay.state(), replay.scene().GetObject("bottle"), jido, "gripper_palm");
  // As a transfer: robot and bottle against everything, every 1 mm.
  const Json motion = {{"type", "transfer"}, {"robot", "jido"}, {"object", "bottle"}, {"waypoints", r["waypoints"]}};
  replay.Check(Json::array({motion}));
  replay.ExpectMatches(r["final_world"]);
  // The bottle arrives with the robot, far from where it stood.
  EXPECT_GT(PoseOf(r["final_world"]["objects"]["bottle"]["pose"]).translation().x(), 5.0);
}

TEST(WorldE2eTest, EditsVersionsAndUnloadAnswerAsDocumented) {
  e2e::ImapdProcess server({"--workers", "2"});
  Client c = Connect(server);
  EXPECT_EQ(c.call("Status")["scene_version"], 1);
  const Json add = c.call("UpdateScene", Json::parse(R"({"edits": [
      {"op": "add_object", "name": "cup", "object": {"shape": "box", "params": {"sx": 0.1, "sy": 0.1, "sz": 0.1}},
       "pose": {"position": [1.6, 2.3, 0.8]}},
      {"op": "move_object", "name": "cup", "pose": {"position": [1.6, 2.3, 0.812]}}]})"));
  EXPECT_EQ(add["version"], 2);
  ASSERT_EQ(add["warnings"].size(), 1u) << add;
  EXPECT_EQ(add["warnings"][0]["kind"], "object_floating");
  EXPECT_THAT(add["warnings"][0]["message"].get<std::string>(), HasSubstr("cup floats 12.0 mm above support 'living_table'"));
  EXPECT_THAT(c.call("Scenes")["scenes"][0]["objects"], ::testing::Contains("cup"));
  // All or none: a bad second edit leaves the first undone.
  const CallError bad = ErrorOf(c, "UpdateScene", Json::parse(R"({"edits": [
      {"op": "remove_object", "name": "cup"}, {"op": "move_object", "name": "cupp", "pose": {}}]})"));
  EXPECT_EQ(bad.code, pc::kNotFound);
  EXPECT_THAT(bad.message, HasSubstr("params.edits[1].name: no movable object 'cupp'"));
  EXPECT_EQ(bad.data["scene_version"], 2);
  EXPECT_THAT(c.call("Scenes")["scenes"][0]["objects"], ::testing::Contains("cup"));
  const CallError conflict = ErrorOf(c, "UpdateScene", Json::parse(R"({"edits": [], "if_version": 1})"));
  EXPECT_EQ(conflict.code, pc::kVersionConflict);
  EXPECT_EQ(conflict.data["version"], 2);
  EXPECT_EQ(c.call("UpdateScene", Json::parse(R"({"edits": [], "if_version": 2})"))["version"], 3);
  // An attached object cannot be moved; detached with a pose it stands there.
  const CallError moved = ErrorOf(c, "UpdateScene", Json::parse(R"({"edits": [
      {"op": "attach", "object": "cup", "robot": "jido"}, {"op": "move_object", "name": "cup", "pose": {}}]})"));
  EXPECT_EQ(moved.code, pc::kInvalidParams);
  EXPECT_THAT(moved.message, HasSubstr("params.edits[1].name: 'cup' is attached to robot 'jido'"));
  // Unknown joints and links are named with the closest one.
  EXPECT_THAT(ErrorOf(c, "UpdateScene", Json::parse(R"({"edits": [{"op": "set_configuration", "robot": "jido",
      "configuration": {"arm_joint_1": 0}}]})")).message, HasSubstr("params.edits[0].configuration: robot 'jido' has no joint 'arm_joint_1'; did you mean arm_joint1?"));
  EXPECT_THAT(ErrorOf(c, "UpdateScene", Json::parse(R"({"edits": [{"op": "attach", "object": "cup", "robot": "jido",
      "link": "gripper_plam"}]})")).message, HasSubstr("params.edits[0].link: robot 'jido' has no link 'gripper_plam'; did you mean gripper_palm?"));
  // A joint outside its limits is accepted and warned of.
  const Json lim = c.call("UpdateScene", Json::parse(R"({"edits": [{"op": "set_configuration", "robot": "jido",
      "configuration": {"arm_joint1": 10}}]})"));
  ASSERT_FALSE(lim["warnings"].empty());
  EXPECT_EQ(lim["warnings"][0]["kind"], "joint_outside_limits");
  // Planning from there says which joint.
  const CallError from = ErrorOf(c, "PickPlace", {{"robot", "jido"}, {"object", "glass"}, {"place", {{"support", "kitchen_table"}}}});
  EXPECT_EQ(from.code, pc::kInvalidParams);
  EXPECT_THAT(from.message, HasSubstr("joint 'arm_joint1' = 10 is outside its limits"));
  // Errors and results of every method carry the version.
  EXPECT_EQ(from.data["scene_version"], 4);
  EXPECT_EQ(c.call("Status")["scene_version"], 4);
  // Unload: nothing is active afterwards, planning says so.
  const Json u = c.call("UnloadScene", {{"name", "default"}});
  EXPECT_EQ(u["unloaded"], "default");
  EXPECT_TRUE(u["active"].is_null());
  EXPECT_TRUE(u["scene_version"].is_null());
  EXPECT_EQ(ErrorOf(c, "UnloadScene", {{"name", "default"}}).code, pc::kNotFound);
  EXPECT_EQ(ErrorOf(c, "PickPlace", {{"robot", "jido"}, {"object", "glass"}, {"place", {{"support", "kitchen_table"}}}}).code,
            pc::kNotFound);
  EXPECT_TRUE(c.call("Scenes")["scenes"].empty());
}

// Small requests cannot add unbounded geometry: one UpdateScene adds at most the triangle
// limit in all, and nothing when it is refused.
TEST(WorldE2eTest, OneUpdateSceneAddsAtMostTheTriangleLimitInAll) {
  e2e::ImapdProcess server({"--workers", "2", "--max-mesh-triangles", "5000"});
  Client c = Connect(server);
  Json edits = Json::array();
  const char* names[] = {"s0", "s1", "s2", "s3", "s4", "s5", "s6", "s7", "s8", "s9"};
  for (int i = 0; i < 10; ++i) {  // 10 spheres of 1280 triangles: 12 800 > 5000
    edits.push_back({{"op", "add_object"}, {"name", names[i]},
                     {"object", {{"shape", "icosphere"}, {"params", {{"radius", 0.05}, {"subdivisions", 3}}}}},
                     {"pose", {{"position", {1.0 + 0.2 * i, 3.0, 0.05}}}}});
  }
  const CallError e = ErrorOf(c, "UpdateScene", {{"edits", edits}});
  EXPECT_EQ(e.code, pc::kInvalidParams);
  EXPECT_THAT(e.message, HasSubstr("params.edits[3]: the edits add more than 5000 triangles in all"));
  EXPECT_THAT(c.call("Scenes")["scenes"][0]["objects"], ::testing::Not(::testing::Contains("s0")));
  edits.erase(edits.begin() + 3, edits.end());
  EXPECT_EQ(c.call("UpdateScene", {{"edits", edits}})["version"], 2);
}

TEST(WorldE2eTest, AStartInCollisionIsNamedByEveryPlanningMethod) {
  e2e::ImapdProcess server({"--workers", "2"});
  Client c = Connect(server);
  // jido's base under the living table with the arm up: the arm goes through the top.
  const Json world = {{"robots", {{"jido", {{"configuration", {{"base_x", 1.5}, {"base_y", 2.0}}}}}}}};
  for (const auto& [method, params] : std::vector<std::pair<std::string, Json>>{
           {"PickPlace", {{"robot", "jido"}, {"object", "mug"}, {"place", {{"support", "kitchen_table"}}}}},
           {"HandOver", {{"giver", "jido"}, {"receiver", "human"}, {"object", "bottle"}}},
           {"GraspPlan", {{"robot", "jido"}, {"object", {{"scene_object", "bottle"}}}}},
           {"PlanPath", {{"robot", "jido"}, {"goal", {{"base_x", 3.0}}}}}}) {
    const CallError e = ErrorOf(c, method, With(params, {{"world", world}}));
    EXPECT_EQ(e.code, pc::kStartInCollision) << method << ": " << e.message;
    EXPECT_THAT(e.message, HasSubstr("the start configuration of robot 'jido' is in collision: ")) << method;
    EXPECT_THAT(e.message, HasSubstr(" - environment/living_table")) << method;
    EXPECT_EQ(e.data["robot"], "jido") << method;
    EXPECT_FALSE(e.data["pairs"].empty()) << method;
  }
  // The same world as an edit: accepted, with the collision as a warning.
  const Json u = c.call("UpdateScene", {{"edits", {{{"op", "set_world"}, {"world", world}}}}});
  bool named = false;
  for (const Json& w : u["warnings"])
    named = named || (w["kind"] == "robot_in_collision" &&
                      w["message"].get<std::string>().find(" - environment/living_table") != std::string::npos);
  EXPECT_TRUE(named) << u["warnings"];
}

TEST(WorldE2eTest, AnInlineSceneWithACollidingRobotLoadsWithWarnings) {
  e2e::ImapdProcess server({"--workers", "2"});
  Client c = Connect(server);
  const Json r = c.call("LoadScene", Json::parse(R"({"scene": {"name": "tight",
      "environment": [{"name": "wall", "box": [0.2, 4, 2], "pose": {"xyz": [0.45, 0, 1]}}],
      "robots": [{"name": "jido", "model": "robots/jido.json", "base": [0, 0, 0]}]}})"));
  EXPECT_EQ(r["version"], 1);
  ASSERT_FALSE(r["warnings"].empty());
  EXPECT_EQ(r["warnings"][0]["kind"], "robot_in_collision");
  EXPECT_THAT(r["warnings"][0]["message"].get<std::string>(), HasSubstr("jido/base_link - environment/wall, depth"));
}

// A corridor 4 m wide between two walls, jido at its west end.
const Json kRoom = Json::parse(R"({"name": "room",
  "environment": [{"name": "north", "box": [8, 0.1, 1], "pose": {"xyz": [4, 4.05, 0.5]}},
                  {"name": "south", "box": [8, 0.1, 1], "pose": {"xyz": [4, -0.05, 0.5]}}],
  "robots": [{"name": "jido", "model": "robots/jido.json", "base": [1.0, 2.0, 0.0]}]})");

TEST(WorldE2eTest, AThousandEditsOfMovableObjectsNeverRebuildTheRoadmapAndOneStaticEditDoesOnce) {
  e2e::ImapdProcess server({"--workers", "2", "--roadmap", "visibility_prm", "--empty-scene"});
  Client c = Connect(server);
  c.call("LoadScene", {{"scene", kRoom}});
  auto wait_ready = [&] {
    for (int i = 0; i < 600; ++i) {
      const Json st = c.call("Status");
      if (st["roadmaps"].size() == 1 && st["roadmaps"][0]["state"] == "ready") return st;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    ADD_FAILURE() << "the roadmap did not get ready";
    return c.call("Status");
  };
  const long long builds = wait_ready()["roadmap_builds"];
  std::mt19937 rng(11);
  // Boxes along the two walls, the corridor between them free: every query has a path, and
  // the roadmap edges near the walls are the ones the boxes block.
  std::uniform_real_distribution<double> x(2.5, 6.5), y_side(0.2, 0.8);
  auto y = [&](std::mt19937& g) { return (g() % 2 == 0 ? 0.0 : 3.0) + y_side(g); };
  std::map<std::string, std::array<double, 2>> boxes;  // what the scene holds: the replay's truth
  auto scene_json = [&] {
    Json doc = kRoom;
    doc["objects"] = Json::array();
    for (const auto& [name, p] : boxes)
      doc["objects"].push_back({{"name", name}, {"box", {0.1, 0.1, 0.1}}, {"pose", {{"xyz", {p[0], p[1], 0.05}}}}});
    return doc;
  };
  const std::vector<std::array<double, 2>> goals = {{7.0, 1.6}, {7.0, 2.4}, {1.0, 1.6}, {1.0, 2.4}};
  int queries = 0, next_name = 0;
  Json last_world = nullptr;
  for (int edit = 1; edit <= 1000; ++edit) {
    const int kind = boxes.size() < 5 ? 0 : boxes.size() >= 30 ? 2 : static_cast<int>(rng() % 3);
    Json e;
    if (kind == 0) {
      std::string name = std::to_string(next_name++);
      name.insert(0, 1, 'b');
      boxes[name] = {x(rng), y(rng)};
      e = {{"op", "add_object"}, {"name", name}, {"object", {{"shape", "box"}, {"params", {{"sx", 0.1}, {"sy", 0.1}, {"sz", 0.1}}}}},
           {"pose", {{"position", {boxes[name][0], boxes[name][1], 0.05}}}}};
    } else {
      auto it = boxes.begin();
      std::advance(it, static_cast<long>(rng() % boxes.size()));
      if (kind == 1) {
        it->second = {x(rng), y(rng)};
        e = {{"op", "move_object"}, {"name", it->first}, {"pose", {{"position", {it->second[0], it->second[1], 0.05}}}}};
      } else {
        e = {{"op", "remove_object"}, {"name", it->first}};
        boxes.erase(it);
      }
    }
    const Json u = c.call("UpdateScene", {{"edits", Json::array({e})}});
    ASSERT_EQ(u["version"], edit + 1);
    ASSERT_EQ(u["rebuild"], false);
    if (edit % 50 != 0) continue;
    // A query through the boxes on the warm roadmap, re-checked in the world as edited.
    const auto& g = goals[static_cast<std::size_t>(queries++) % goals.size()];
    const Json r = c.call("PlanPath", {{"robot", "jido"}, {"goal", {{"base_x", g[0]}, {"base_y", g[1]}}}});
    EXPECT_EQ(r["stats"]["roadmap"]["state"], "ready");
    EXPECT_EQ(r["solved_by"], "roadmap");
    Replay replay(scene::LoadSceneFromJson(scene_json(), "room", SourceDir() / "deploy/models"));
    if (!last_world.is_null()) replay.SetConfigurations(last_world);
    last_world = r["final_world"];
    replay.Check(Json::array({{{"type", "transit"}, {"robot", "jido"}, {"object", nullptr}, {"waypoints", r["waypoints"]}}}));
    // The next query starts where this one ended.
    c.call("UpdateScene", {{"edits", {{{"op", "set_world"}, {"world", r["final_world"]}}}}});
    ++edit;
  }
  EXPECT_EQ(queries, 20);
  const Json st = c.call("Status");
  EXPECT_EQ(st["roadmap_builds"], builds) << "an edit of movable objects rebuilt the roadmap";
  EXPECT_EQ(st["roadmaps"][0]["state"], "ready");
  // One static edit: exactly one rebuild, planning cold meanwhile.
  const Json wall = c.call("UpdateScene", Json::parse(R"({"edits": [{"op": "add_obstacle", "name": "pillar",
      "object": {"shape": "box", "params": {"sx": 0.2, "sy": 0.2, "sz": 1.0}}, "pose": {"position": [2.5, 3.5, 0.5]}}]})"));
  EXPECT_EQ(wall["rebuild"], true);
  EXPECT_EQ(c.call("Status")["roadmap_builds"], builds + 1);
  const Json cold = c.call("PlanPath", {{"robot", "jido"}, {"goal", {{"base_x", 1.5}, {"base_y", 2.0}}}});
  EXPECT_EQ(cold["stats"]["roadmap"]["state"], "not_ready");
  EXPECT_EQ(wait_ready()["roadmap_builds"], builds + 1);
  const Json warm = c.call("PlanPath", {{"robot", "jido"}, {"goal", {{"base_x", 1.0}, {"base_y", 2.0}}}});
  EXPECT_EQ(warm["stats"]["roadmap"]["state"], "ready");
}

}  // namespace
}  // namespace imap
