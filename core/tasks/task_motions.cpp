#include "core/tasks/task_motions.h"

#include <fmt/format.h>

#include <algorithm>
#include <ompl/base/ScopedState.h>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/planning/robot_space.h"
#include "core/planning/validity.h"
#include "core/robot/ik_numeric.h"
#include "core/robot/kinematics.h"
#include "core/scene/collision_checker.h"

namespace imap::tasks {

namespace ob = ompl::base;
using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::VectorXd;

std::string_view ToString(MotionKind kind) {
  switch (kind) {
    case MotionKind::kTransit: return "transit";
    case MotionKind::kApproach: return "approach";
    case MotionKind::kLift: return "lift";
    case MotionKind::kTransfer: return "transfer";
    case MotionKind::kLower: return "lower";
    case MotionKind::kRelease: return "release";
    case MotionKind::kRetreat: return "retreat";
  }
  return "unknown";
}

namespace {

OperatorStatus PlanFailure(const planning::PathResult& r, const std::string& what) {
  Flag flag = Flag::kNoSolution;
  if (r.status == planning::PlanStatus::kTimeout || r.status == planning::PlanStatus::kCancelled) flag = Flag::kStopped;
  if (r.status == planning::PlanStatus::kInvalidStart || r.status == planning::PlanStatus::kInvalidGoal)
    flag = Flag::kInCollision;
  return {flag, fmt::format("{}: {} ({})", what, r.reason, planning::PlanStatusName(r.status))};
}

/// `object` out of the way in `world`: detached from whoever holds it and moved far away.
scene::SceneState WithoutObject(const scene::SceneModel& scene, const scene::SceneState& world, int object) {
  scene::SceneState s = world;
  if (object < 0) return s;
  for (const scene::Attachment& a : s.attachments) {
    if (a.object == object) {
      scene::Detach(scene, s, object);
      break;
    }
  }
  s.X_WO[static_cast<std::size_t>(object)] = Eigen::Translation3d(1e4, 1e4, 1e4) * Isometry3d::Identity();
  return s;
}

/// The model of scene robot `robot`; throws imap::InvalidArgument for a null scene or a bad index.
const robot::RobotModel& CheckedModel(const std::shared_ptr<const scene::SceneModel>& scene, int robot) {
  IMAP_CHECK_ARG(scene != nullptr, "MotionPlanner: scene is null");
  IMAP_CHECK_ARG(robot >= 0 && robot < static_cast<int>(scene->robots().size()),
                 fmt::format("MotionPlanner: robot index {} out of range [0, {})", robot, scene->robots().size()));
  return scene->robots()[static_cast<std::size_t>(robot)].model();
}

}  // namespace

MotionPlanner::MotionPlanner(std::shared_ptr<const scene::SceneModel> scene, int robot, const MotionOptions& options,
                             std::chrono::steady_clock::time_point deadline, StopToken stop)
    : scene_(std::move(scene)),
      robot_(robot),
      options_(options),
      deadline_(deadline),
      stop_(std::move(stop)),
      chain_(robot::MakeArmChain(CheckedModel(scene_, robot_))),
      kinematics_(CheckedModel(scene_, robot_)) {
  IMAP_CHECK_ARG(options_.resolution > 0.0, "MotionOptions.resolution must be > 0 m");
  IMAP_CHECK_ARG(options_.approach_distance >= 0.0, "MotionOptions.approach_distance must be >= 0 m");
  IMAP_CHECK_ARG(options_.lift_height > 0.0, "MotionOptions.lift_height must be > 0 m");
  IMAP_CHECK_ARG(options_.approach_steps >= 1 && options_.lift_steps >= 1, "MotionOptions steps must be >= 1");
  if (options_.planner == planning::PlannerType::kRoadmap && !options_.roadmap)
    options_.planner = planning::PlannerType::kRrtConnect;
}

double MotionPlanner::remaining() const {
  const double s = std::chrono::duration<double>(deadline_ - std::chrono::steady_clock::now()).count();
  return std::max(1e-3, s);
}

planning::PathRequest MotionPlanner::MakeRequest(const scene::SceneState& world) const {
  planning::PathRequest r;
  r.scene = scene_;
  r.state = std::make_shared<const scene::SceneState>(world);
  r.robot = robot_;
  r.planner = options_.planner;
  if (r.planner == planning::PlannerType::kRoadmap) r.roadmap = options_.roadmap;
  r.time_limit = remaining();
  r.resolution = options_.resolution;
  r.seed = Rng::Derive(options_.seed, calls_);
  r.stop = stop_;
  return r;
}

bool MotionPlanner::ToolLine(const VectorXd& q0, const Vector3d& offset_W, int steps, std::vector<VectorXd>& line) {
  const scene::RobotInstance& ri = scene_->robots()[static_cast<std::size_t>(robot_)];
  const robot::RobotModel& model = ri.model();
  robot::RobotData& data = kinematics_;
  robot::CalcForwardKinematics(model, q0, data, ri.X_WM);
  const Isometry3d X_WT0 = robot::CalcToolPose(model, data);
  line.assign(1, q0);
  Rng rng(Rng::Derive(options_.seed, 11));
  robot::NumericIkOptions ik;
  ik.max_restarts = 0;
  for (int k = 1; k <= steps; ++k) {
    Isometry3d X = X_WT0;
    X.translation() += offset_W * (static_cast<double>(k) / steps);
    VectorXd q = line.back();
    const robot::NumericIkResult res = robot::SolveIkNumeric(model, chain_, X, q, data, rng, ik, ri.X_WM);
    if (!res.solved || !model.WithinLimits(q, 1e-9)) return false;
    line.push_back(std::move(q));
  }
  return true;
}

double MotionPlanner::Length(const std::vector<VectorXd>& line, bool plan_hand) const {
  if (line.size() < 2) return 0.0;
  const scene::RobotInstance& ri = scene_->robots()[static_cast<std::size_t>(robot_)];
  planning::SpaceOptions so;
  so.plan_hand = plan_hand;
  planning::RobotSpace space(ri.collision->robot, line.front(), so);
  ob::ScopedState<> a(space.space()), b(space.space());
  double length = 0.0;
  for (std::size_t i = 1; i < line.size(); ++i) {
    space.ToState(line[i - 1], a.get());
    space.ToState(line[i], b.get());
    length += space.space()->distance(a.get(), b.get());
  }
  return length;
}

std::string MotionPlanner::CheckHeldLine(const scene::SceneState& world, const std::vector<VectorXd>& line,
                                         const HeldGrasp& grasp, int object, int support) {
  const scene::RobotInstance& ri = scene_->robots()[static_cast<std::size_t>(robot_)];
  scene::SceneState held = world;
  AttachHeld(*scene_, held, robot_, object, grasp);
  planning::SpaceOptions so;
  so.plan_base = false;
  planning::RobotSpace space(ri.collision->robot, line.front(), so);
  // The robot's links against everything (the held object excepted: the hand touches it), and
  // the held object against everything but the environment; the object against the
  // environment is tested separately with its support exempt.
  scene::CollisionFilter links;
  links.attached = false;
  scene::CollisionFilter rest;
  rest.environment = false;
  planning::RobotValidity va(scene_, held, robot_, space, links, options_.resolution);
  planning::RobotValidity vb(scene_, held, robot_, space, rest, options_.resolution);
  const int support_body = SupportBody(*scene_, support);
  robot::RobotData data(ri.model());
  ob::ScopedState<> s0(space.space()), s1(space.space()), st(space.space());
  VectorXd q = line.front();
  auto object_clear = [&](const ob::State* s) {
    space.FromState(s, q);
    return IsHeldObjectClear(*scene_, object, CalcHeldObjectPose(*scene_, robot_, grasp, q, data), support_body, 0.0);
  };
  for (std::size_t i = 0; i < line.size(); ++i) {
    space.ToState(line[i], s1.get());
    if (!va.IsValid(s1.get()) || !vb.IsValid(s1.get())) return fmt::format("waypoint {} of {} collides", i, line.size());
    if (i == 0) {
      if (!object_clear(s1.get())) return "the object collides at the start";
      space.ToState(line[i], s0.get());
      continue;
    }
    if (!va.CheckMotion(s0.get(), s1.get()) || !vb.CheckMotion(s0.get(), s1.get()))
      return fmt::format("segment {} of {} collides", i, line.size() - 1);
    const int n = va.CalcSteps(s0.get(), s1.get(), options_.resolution);
    for (int k = 1; k <= n; ++k) {
      space.space()->interpolate(s0.get(), s1.get(), static_cast<double>(k) / n, st.get());
      if (!object_clear(st.get())) return fmt::format("the object collides on segment {}", i);
    }
    space.space()->copyState(s0.get(), s1.get());
  }
  return {};
}

std::string MotionPlanner::CheckFreeLine(const scene::SceneState& world, const std::vector<VectorXd>& line, int object,
                                         bool plan_hand) {
  const scene::RobotInstance& ri = scene_->robots()[static_cast<std::size_t>(robot_)];
  const scene::SceneState free = WithoutObject(*scene_, world, object);
  planning::SpaceOptions so;
  so.plan_base = false;
  so.plan_hand = plan_hand;
  planning::RobotSpace space(ri.collision->robot, line.front(), so);
  planning::RobotValidity v(scene_, free, robot_, space, scene::CollisionFilter{}, options_.resolution);
  ob::ScopedState<> s0(space.space()), s1(space.space());
  for (std::size_t i = 0; i < line.size(); ++i) {
    space.ToState(line[i], s1.get());
    if (!v.IsValid(s1.get())) return fmt::format("waypoint {} of {} collides", i, line.size());
    if (i > 0 && !v.CheckMotion(s0.get(), s1.get())) return fmt::format("segment {} of {} collides", i, line.size() - 1);
    space.space()->copyState(s0.get(), s1.get());
  }
  return {};
}

OperatorStatus MotionPlanner::Reach(const scene::SceneState& world, const VectorXd& q_from, const VectorXd& q_grasp,
                                    const HeldGrasp& grasp, int object, std::vector<Motion>& out) {
  // The straight approach at the configured distance; when the arm cannot follow the line or
  // the pre-grasp is blocked, twice as far (long open fingers, e.g. the human hand's, may still
  // touch the object there), then half and a quarter (at least 1 cm); last, none: the transit
  // goes to the grasp configuration with the hand open (free of collision: the grasp planner
  // checked it) and the approach is the closing alone.
  // A hand that is not open (the robot's named open posture) opens first, where it is, in the
  // world as it is (the object resting): its own transit motion.
  VectorXd q_start = q_from;
  const robot::RobotModel& model = scene_->robots()[static_cast<std::size_t>(robot_)].model();
  if (!model.open_hand().empty() && !robot::HasPosture(model.open_hand(), q_from)) {
    VectorXd q_opened = q_from;
    robot::ApplyPosture(model.open_hand(), q_opened);
    std::vector<VectorXd> opening = {q_from, q_opened};
    const std::string why = CheckFreeLine(world, opening, -1, true);
    if (!why.empty()) return {Flag::kInCollision, "opening the hand before the transit: " + why};
    Motion open;
    open.kind = MotionKind::kTransit;
    open.robot = robot_;
    open.grasp = grasp.id;
    open.length = Length(opening, true);
    open.waypoints = std::move(opening);
    out.push_back(std::move(open));
    q_start = q_opened;
  }
  planning::PathResult r;
  planning::ApproachRequest a;
  for (const double factor : {1.0, 2.0, 0.5, 0.25, 0.0}) {
    const double distance = options_.approach_distance * factor;
    if (factor != 1.0 && factor != 0.0 && distance < 0.01) continue;
    a.path = MakeRequest(world);
    ++calls_;
    a.path.start = q_start;
    a.path.goal = q_grasp;
    a.approach_T = grasp.approach_T;
    a.distance = distance;
    a.steps = distance > 0.0 ? options_.approach_steps : 1;
    a.object = object;
    r = planning::PlanApproach(a);
    const bool stopped = r.status == planning::PlanStatus::kTimeout || r.status == planning::PlanStatus::kCancelled;
    if (r.ok() || stopped) break;
  }
  if (!r.ok()) return PlanFailure(r, "transit to the grasp");
  // PlanApproach's waypoints: the transit to the pre-grasp, then `steps` straight waypoints and
  // the closing of the hand when its entries differ.
  bool closes = false;
  for (const auto& [i, v] : grasp.hand_q) closes = closes || q_start[i] != v;
  const std::size_t straight = static_cast<std::size_t>(a.steps) + (closes ? 1 : 0);
  if (r.waypoints.size() < straight + 1)
    return {Flag::kNoSolution, "transit to the grasp: the approach path is shorter than its straight part"};
  const std::size_t pre = r.waypoints.size() - 1 - straight;
  Motion transit;
  transit.kind = MotionKind::kTransit;
  transit.robot = robot_;
  transit.grasp = grasp.id;
  transit.solved_by = r.solved_by;
  transit.waypoints.assign(r.waypoints.begin(), r.waypoints.begin() + static_cast<std::ptrdiff_t>(pre) + 1);
  Motion approach;
  approach.kind = MotionKind::kApproach;
  approach.robot = robot_;
  approach.object = object;
  approach.grasp = grasp.id;
  approach.waypoints.assign(r.waypoints.begin() + static_cast<std::ptrdiff_t>(pre), r.waypoints.end());
  transit.length = Length(transit.waypoints, false);
  approach.length = std::max(0.0, r.length - transit.length);
  out.push_back(std::move(transit));
  out.push_back(std::move(approach));
  return {};
}

void MotionPlanner::AddHeldMotion(MotionKind kind, std::vector<VectorXd> line, const HeldGrasp& grasp, int object,
                                  int support, std::vector<Motion>& out) const {
  Motion m;
  m.kind = kind;
  m.robot = robot_;
  m.object = object;
  m.grasp = grasp.id;
  m.support = support;
  m.length = Length(line, false);
  m.waypoints = std::move(line);
  out.push_back(std::move(m));
}

OperatorStatus MotionPlanner::Lift(const scene::SceneState& world, const VectorXd& q_grasp, const HeldGrasp& grasp,
                                   int object, int support, std::vector<Motion>& out, VectorXd* q_lifted) {
  std::vector<VectorXd> line;
  if (!ToolLine(q_grasp, Vector3d(0, 0, options_.lift_height), options_.lift_steps, line))
    return {Flag::kUnreachable, fmt::format("lift: no arm IK solution {} m above the grasp", options_.lift_height)};
  const std::string why = CheckHeldLine(world, line, grasp, object, support);
  if (!why.empty()) return {Flag::kInCollision, "lift: " + why};
  *q_lifted = line.back();
  AddHeldMotion(MotionKind::kLift, std::move(line), grasp, object, support, out);
  return {};
}

bool MotionPlanner::CalcLowering(const VectorXd& q_place, std::vector<VectorXd>& lowering) {
  if (!ToolLine(q_place, Vector3d(0, 0, options_.lift_height), options_.lift_steps, lowering)) return false;
  std::reverse(lowering.begin(), lowering.end());
  return true;
}

OperatorStatus MotionPlanner::Lower(const scene::SceneState& world, std::vector<VectorXd> lowering,
                                    const HeldGrasp& grasp, int object, int support, std::vector<Motion>& out) {
  const std::string why = CheckHeldLine(world, lowering, grasp, object, support);
  if (!why.empty()) return {Flag::kInCollision, "lower: " + why};
  AddHeldMotion(MotionKind::kLower, std::move(lowering), grasp, object, support, out);
  return {};
}

OperatorStatus MotionPlanner::Transfer(const scene::SceneState& world, const VectorXd& q_a, const VectorXd& q_b,
                                       const HeldGrasp& grasp, int object, std::vector<Motion>& out) {
  scene::SceneState held = world;
  AttachHeld(*scene_, held, robot_, object, grasp);
  planning::PathRequest r = MakeRequest(held);
  ++calls_;
  r.start = q_a;
  r.goal = q_b;
  const planning::PathResult res = planning::PlanPath(r);
  if (!res.ok()) return PlanFailure(res, "transfer");
  Motion m;
  m.kind = MotionKind::kTransfer;
  m.robot = robot_;
  m.object = object;
  m.grasp = grasp.id;
  m.solved_by = res.solved_by;
  m.length = res.length;
  m.waypoints = res.waypoints;
  out.push_back(std::move(m));
  return {};
}

OperatorStatus MotionPlanner::Release(const scene::SceneState& world, const VectorXd& q_grasp,
                                      const VectorXd& q_open_hand, const HeldGrasp& grasp, int object,
                                      std::vector<Motion>& out, VectorXd* q_end) {
  // Open fully when there is room, else part of the way (another hand may hold the object);
  // "open" is the robot's named open posture where it has one.
  VectorXd q_target = q_open_hand;
  robot::ApplyPosture(scene_->robots()[static_cast<std::size_t>(robot_)].model().open_hand(), q_target);
  VectorXd q_open = q_grasp;
  std::vector<VectorXd> opening;
  std::string why;
  for (const double fraction : {1.0, 0.5, 0.25}) {
    for (const auto& [i, v] : grasp.hand_q) q_open[i] = v + fraction * (q_target[i] - v);
    opening = {q_grasp, q_open};
    why = CheckFreeLine(world, opening, object, true);
    if (why.empty()) break;
  }
  if (!why.empty()) return {Flag::kInCollision, "release: opening the hand: " + why};
  const scene::RobotInstance& ri = scene_->robots()[static_cast<std::size_t>(robot_)];
  robot::RobotData data(ri.model());
  robot::CalcForwardKinematics(ri.model(), q_open, data, ri.X_WM);
  const Vector3d a_W = robot::CalcToolPose(ri.model(), data).linear() * grasp.approach_T;
  // Back along the approach axis by approach_distance, or less (halved down to 1 cm).
  std::vector<VectorXd> line;
  OperatorStatus retreat_status;
  for (double distance = options_.approach_distance;; distance *= 0.5) {
    if (!ToolLine(q_open, -a_W * distance, options_.approach_steps, line)) {
      retreat_status = {Flag::kUnreachable,
                        fmt::format("retreat: no arm IK solution {} m back along the approach axis", distance)};
    } else {
      why = CheckFreeLine(world, line, object, false);
      retreat_status = why.empty() ? OperatorStatus{} : OperatorStatus{Flag::kInCollision, "retreat: " + why};
    }
    if (retreat_status.ok() || distance * 0.5 < 0.01) break;
  }
  if (!retreat_status.ok()) return retreat_status;
  Motion release;
  release.kind = MotionKind::kRelease;
  release.robot = robot_;
  release.object = object;
  release.grasp = grasp.id;
  release.length = Length(opening, true);
  release.waypoints = opening;
  Motion retreat;
  retreat.kind = MotionKind::kRetreat;
  retreat.robot = robot_;
  retreat.object = object;
  retreat.grasp = grasp.id;
  retreat.length = Length(line, false);
  retreat.waypoints = std::move(line);
  *q_end = retreat.waypoints.back();
  out.push_back(std::move(release));
  out.push_back(std::move(retreat));
  return {};
}

}  // namespace imap::tasks
