#include "core/tasks/holding.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fmt/format.h>

#include <algorithm>

#include "core/common/check.h"

namespace imap::tasks {

using Eigen::Isometry3d;
using Eigen::VectorXd;

HeldGrasp MakeHeldGrasp(const robot::RobotModel& model, const Isometry3d& X_WO, const grasp::RobotGrasp& grasp,
                        int id) {
  model.CheckConfiguration(grasp.q, "MakeHeldGrasp grasp.q");
  HeldGrasp held;
  held.X_OT = X_WO.inverse() * grasp.X_WT;
  held.id = id;
  // +Z_G of the grasp frame (the approach axis) expressed in T.
  held.approach_T = (held.X_OT.linear().transpose() * grasp.grasp.X_OG.linear().col(2)).normalized();
  const int tool = model.GetLink(model.description().tool.link, "tool_frame.link");
  const std::vector<int> arm = model.QIndicesMoving(tool);
  std::vector<int> hand;
  for (const std::string& name : model.description().end_effector.links) {
    const auto l = model.FindLink(name);
    if (!l) continue;
    for (int i : model.QIndicesMoving(*l)) {
      if (std::find(arm.begin(), arm.end(), i) == arm.end() && std::find(hand.begin(), hand.end(), i) == hand.end()) {
        hand.push_back(i);
      }
    }
  }
  std::sort(hand.begin(), hand.end());
  for (int i : hand) held.hand_q.emplace_back(i, grasp.q[i]);
  return held;
}

void ApplyHand(const HeldGrasp& grasp, VectorXd& q) {
  for (const auto& [i, v] : grasp.hand_q) {
    IMAP_CHECK_ARG(i >= 0 && i < q.size(), fmt::format("ApplyHand: hand entry {} out of range [0, {})", i, q.size()));
    q[i] = v;
  }
}

Isometry3d CalcHeldObjectPose(const scene::SceneModel& scene, int robot, const HeldGrasp& grasp, const VectorXd& q,
                              robot::RobotData& data) {
  const scene::RobotInstance& inst = scene.robots().at(static_cast<std::size_t>(robot));
  robot::CalcForwardKinematics(inst.model(), q, data, inst.X_WM);
  return robot::CalcToolPose(inst.model(), data) * grasp.X_OT.inverse();
}

HoldingData::HoldingData(const scene::SceneModel& scene, int r)
    : robot(r), kinematics(scene.robots().at(static_cast<std::size_t>(r)).model()), collision(scene), scratch(scene) {
  const robot::RobotModel& model = scene.robots()[static_cast<std::size_t>(r)].model();
  if (model.description().arm.ik == robot::IkKind::kAnalyticSphericalWrist) ik.emplace(model);
  if (ik) {
    reach = robot::CalcArmReach(*ik);
  } else {
    Rng rng(1);
    reach = robot::CalcArmReach(model, rng);
  }
}

void AttachHeld(const scene::SceneModel& scene, scene::SceneState& state, int robot, int object,
                const HeldGrasp& grasp) {
  IMAP_CHECK_ARG(robot >= 0 && robot < static_cast<int>(scene.robots().size()),
                 fmt::format("AttachHeld: robot index {} out of range [0, {})", robot, scene.robots().size()));
  const robot::ToolFrame& tool = scene.robots()[static_cast<std::size_t>(robot)].model().description().tool;
  scene::Attach(scene, state, object, robot, tool.link, tool.X_LT * grasp.X_OT.inverse());
}

bool IsHoldingInCollision(const scene::SceneModel& scene, const scene::SceneState& held_state, int robot,
                          const VectorXd& q, scene::CollisionData& data) {
  // Links against the environment only; then everything but the environment, attached object
  // included (the collision checker skips the object against the carrying hand).
  scene::CollisionFilter links_env;
  links_env.self = false;
  links_env.objects = false;
  links_env.other_robots = false;
  links_env.attached = false;
  if (scene::IsInCollision(scene, held_state, robot, q, data, links_env)) return true;
  scene::CollisionFilter rest;
  rest.environment = false;
  return scene::IsInCollision(scene, held_state, robot, q, data, rest);
}

namespace {

struct EnvHit {
  const fcl::CollisionObjectd* query = nullptr;
  int ignore = -1;
  bool hit = false;
};

bool EnvHitCallback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* cdata) {
  auto* h = static_cast<EnvHit*>(cdata);
  const fcl::CollisionObjectd* env = o1 == h->query ? o2 : o1;
  if (scene::SceneModel::EnvironmentBodyOf(*env) == h->ignore) return false;
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(o1, o2, request, result);
  if (result.isCollision()) h->hit = true;
  return h->hit;
}

bool TouchesEnvironment(const scene::SceneModel& scene, const scene::Body& body, const Isometry3d& X_WO, int ignore) {
  for (const scene::PlacedGeometry& g : body.shapes) {
    fcl::CollisionObjectd obj(std::const_pointer_cast<fcl::CollisionGeometryd>(g.geometry));
    const Isometry3d X_WG = X_WO * g.X_BG;
    obj.setTransform(fcl::Transform3d(X_WG.matrix()));
    obj.computeAABB();
    EnvHit h;
    h.query = &obj;
    h.ignore = ignore;
    scene.environment_manager().collide(&obj, &h, EnvHitCallback);
    if (h.hit) return true;
  }
  return false;
}

}  // namespace

bool IsHeldObjectClear(const scene::SceneModel& scene, int object, const Isometry3d& X_WO, int support_body,
                       double clearance) {
  IMAP_CHECK_ARG(
      object >= 0 && object < static_cast<int>(scene.objects().size()),
      fmt::format("IsHeldObjectClear: object index {} out of range [0, {})", object, scene.objects().size()));
  const scene::Body& body = scene.objects()[static_cast<std::size_t>(object)];
  if (TouchesEnvironment(scene, body, X_WO, support_body)) return false;
  if (support_body >= 0 && clearance > 0.0) {
    Isometry3d X_lift = X_WO;
    X_lift.translation().z() += clearance;
    if (TouchesEnvironment(scene, body, X_lift, -1)) return false;
  }
  return true;
}

int SupportBody(const scene::SceneModel& scene, int support) {
  if (support < 0) return -1;
  IMAP_CHECK_ARG(support < static_cast<int>(scene.supports().size()),
                 fmt::format("support index {} out of range [0, {})", support, scene.supports().size()));
  const scene::Support& s = scene.supports()[static_cast<std::size_t>(support)];
  return s.body.empty() ? -1 : scene.FindEnvironmentBody(s.body).value_or(-1);
}

HoldingResult FindHoldingConfiguration(const scene::SceneModel& scene, const scene::SceneState& state, int object,
                                       const HeldGrasp& grasp, const Isometry3d& X_WO, int support_body,
                                       HoldingData& data, Rng& rng, const HoldingOptions& options) {
  const int r = data.robot;
  IMAP_CHECK_ARG(
      object >= 0 && object < static_cast<int>(scene.objects().size()),
      fmt::format("FindHoldingConfiguration: object index {} out of range [0, {})", object, scene.objects().size()));
  for (const scene::Attachment& a : state.attachments) {
    IMAP_CHECK_ARG(a.object != object, fmt::format("FindHoldingConfiguration: object '{}' is attached in the state",
                                                   scene.objects()[static_cast<std::size_t>(object)].name));
  }
  const scene::RobotInstance& inst = scene.robots()[static_cast<std::size_t>(r)];
  for (const auto& [i, v] : grasp.hand_q) {
    IMAP_CHECK_ARG(
        i >= 0 && i < inst.model().num_q(),
        fmt::format("FindHoldingConfiguration: hand entry index {} out of range [0, {})", i, inst.model().num_q()));
    IMAP_CHECK_ARG(v >= inst.model().q_lower()[i] && v <= inst.model().q_upper()[i],
                   fmt::format("FindHoldingConfiguration: hand entry '{}' = {} is outside [{}, {}]",
                               inst.model().q_name(i), v, inst.model().q_lower()[i], inst.model().q_upper()[i]));
  }
  HoldingResult result;
  const std::string& oname = scene.objects()[static_cast<std::size_t>(object)].name;
  if (!IsHeldObjectClear(scene, object, X_WO, support_body, options.clearance)) {
    result.status = {Flag::kInCollision,
                     fmt::format("object '{}' at the requested pose collides with the environment", oname)};
    return result;
  }
  data.scratch = state;
  data.scratch.X_WO[static_cast<std::size_t>(object)] = X_WO;
  AttachHeld(scene, data.scratch, r, object, grasp);
  VectorXd q_start = state.q[static_cast<std::size_t>(r)];
  ApplyHand(grasp, q_start);
  auto filter = [&](const VectorXd& q) { return !IsHoldingInCollision(scene, data.scratch, r, q, data.collision); };
  const Isometry3d X_WT = X_WO * grasp.X_OT;
  robot::ReachOptions reach_options = options.reach;
  if (!reach_options.arm_reach) reach_options.arm_reach = data.reach;
  reach_options.abandon = [&stop = options.stop, abandon = std::move(reach_options.abandon)] {
    return stop.stop_requested() || (abandon && abandon());
  };
  const robot::ReachResult reach =
      robot::FindReachingConfiguration(inst.model(), data.ik ? &*data.ik : nullptr, X_WT, X_WO.translation(), q_start,
                                       data.kinematics, rng, reach_options, filter, inst.X_WM);
  result.base_samples = reach.base_samples;
  result.ik_solutions = reach.ik_solutions;
  if (reach.found) {
    result.q = reach.q;
    return result;
  }
  if (options.stop.stop_requested()) {  // not a verdict on this pose: nothing may learn from it
    result.status = {Flag::kStopped, std::string(ToString(options.stop.reason()))};
    return result;
  }
  if (reach.ik_solutions == 0) {
    result.status = {Flag::kUnreachable, fmt::format("robot '{}' cannot reach grasp {} of '{}': {}", inst.name,
                                                     grasp.id, oname, reach.reason)};
  } else {
    result.status = {
        Flag::kInCollision,
        fmt::format("robot '{}' holding '{}' with grasp {}: all {} arm solutions collide ({} base samples)", inst.name,
                    oname, grasp.id, reach.ik_solutions, reach.base_samples)};
  }
  return result;
}

}  // namespace imap::tasks
