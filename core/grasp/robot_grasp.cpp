#include "core/grasp/robot_grasp.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <variant>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/grasp/fingertips.h"
#include "core/grasp/hand_fit.h"
#include "core/robot/ik_analytic.h"
#include "core/robot/kinematics.h"
#include "core/robot/reach.h"

namespace imap::grasp {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Clock = std::chrono::steady_clock;

namespace {

/// The same hand grasp (one candidate can give grasps of several parts or frames): candidate,
/// frame and first contact equal.
bool IsSameGrasp(const Grasp& a, const Grasp& b) {
  return a.candidate == b.candidate && a.X_OG.isApprox(b.X_OG, 0.0) && a.contacts.size() == b.contacts.size() &&
         (a.contacts.empty() || a.contacts[0].point == b.contacts[0].point);
}

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

/// Obstacles within this distance of the object's bounding box are given to the hand filter [m].
constexpr double kObstacleMargin = 0.4;

/// Fingertip placement bisects each finger joint to this width [rad or m]: the fingers end
/// within it of touching, as the planner's tips are placed within contact_tolerance (1e-6 m).
/// A finer width buys nothing and costs a collision check per halving (1e-9 took 10 more).
constexpr double kFingerTolerance = 1e-6;

/// Fingertip placement's bisection first splits the colliding step at this distance either side
/// of the finger value where the hand stage's fingertip is reached (ExpectedContact) [m]: the
/// planner's tips touch within contact_tolerance (1e-6 m), so the contact is between the two
/// splits and three more halvings reach kFingerTolerance, not eleven from the whole step.
constexpr double kContactBracket = 4e-6;

/// Pre-shapes tried when the open hand collides at a grasp: the fingers at k / kPreshapeLevels
/// of their way from open to closed, k = 1 .. kPreshapeLevels - 1.
constexpr int kPreshapeLevels = 8;

/// A whole-robot grasp is kept only if each planned fingertip centre has a robot fingertip
/// centre within this distance once the fingers are closed [m]: the robot's tips then make the
/// planned contacts (the finger closing stops within 1e-6 of touching), not others nearby.
constexpr double kFingertipTolerance = 1e-4;

}  // namespace

HandModel MakeHandModel(const robot::RobotModel& robot) {
  const robot::EndEffectorDescription& ee = robot.description().end_effector;
  IMAP_CHECK_ARG(!ee.links.empty(), fmt::format("robot '{}' has no end-effector", robot.name()));
  HandModel hand;
  const Isometry3d X_LT = robot.description().tool.X_LT;
  if (const auto* g = std::get_if<robot::Gripper3Params>(&ee.params)) {
    hand.type = EndEffectorType::kGripper3;
    hand.gripper3.tip_radius = g->tip_radius;
    hand.gripper3.tip_spacing = g->tip_spacing;
    // The sidecar's opening is the gap between the fingertip surfaces; ours is
    // between the tip-centre lines.
    hand.gripper3.min_opening = g->min_opening + 2 * g->tip_radius;
    hand.gripper3.max_opening = g->max_opening + 2 * g->tip_radius;
    // The palm is the tool link's own geometry: its front face (towards the tips) sets the
    // finger length, its extents the palm box (tool frame T: Z approach, Y closing = X_G).
    hand.gripper3_body.finger_length = X_LT.translation().z();
    const robot::Link& palm = robot.links()[static_cast<std::size_t>(robot.GetLink(robot.description().tool.link,
                                                                                    "tool_frame.link"))];
    Eigen::AlignedBox3d box_T;
    for (const robot::CollisionShape& c : palm.collisions) {
      if (c.type != robot::ShapeType::kBox) continue;  // palms are boxes in our models; others keep the defaults
      const Isometry3d X_TG = X_LT.inverse() * c.X_LG;
      for (int k = 0; k < 8; ++k) {
        const Vector3d corner(k & 1 ? 0.5 : -0.5, k & 2 ? 0.5 : -0.5, k & 4 ? 0.5 : -0.5);
        box_T.extend(X_TG * corner.cwiseProduct(c.size));
      }
    }
    if (!box_T.isEmpty() && box_T.max().z() < 0.0) {
      hand.gripper3_body.finger_length = -box_T.max().z();
      hand.gripper3_body.palm_thickness = box_T.max().z() - box_T.min().z();
      hand.gripper3_body.palm_size_x = box_T.max().y() - box_T.min().y();
      hand.gripper3_body.palm_size_y = box_T.max().x() - box_T.min().x();
    }
    // With an opening joint, the body is the robot's own shapes (its finger plates included:
    // a plate touching first would stop the finger short of its planned contact).
    if (!g->opening_joint.empty()) hand.gripper3_body.shapes = FitGripper3Shapes(robot);
  } else if (const auto* b = std::get_if<robot::BarrettParams>(&ee.params)) {
    hand.type = EndEffectorType::kBarrett;
    // The sidecar's dimensions give the palm and sweep settings; the fingers are the URDF's.
    hand.multi = FitMultiFingerHand(robot, MakeBarrettHand(b->inner_link_length, b->outer_link_length, b->coupling,
                                                           b->inner_max, b->spread_max, b->finger_radius));
  } else if (const auto* h = std::get_if<robot::HumanHandParams>(&ee.params)) {
    hand.type = EndEffectorType::kHumanHand;
    std::array<double, 3> thumb{}, index{}, middle{};
    double tau = 1.0;
    bool have_t = false, have_i = false, have_m = false;
    for (const robot::HumanFinger& f : h->fingers) {
      IMAP_CHECK_ARG(f.link_lengths.size() == 3,
                     fmt::format("human_hand finger '{}' needs 3 link lengths, got {}", f.name, f.link_lengths.size()));
      const std::array<double, 3> l{f.link_lengths[0], f.link_lengths[1], f.link_lengths[2]};
      if (f.name == "thumb") { thumb = l; have_t = true; tau = f.coupling; }
      if (f.name == "index") { index = l; have_i = true; }
      if (f.name == "middle") { middle = l; have_m = true; }
    }
    IMAP_CHECK_ARG(have_t && have_i && have_m, "human_hand needs fingers named thumb, index and middle (thesis 3.7.1)");
    hand.multi = FitMultiFingerHand(robot, MakeHumanHand(index, middle, thumb, tau));
  }
  return hand;
}

Isometry3d CalcToolInGrasp(const HandModel& hand, const Grasp& grasp) {
  if (hand.type == EndEffectorType::kGripper3) {
    Isometry3d X_GT = Isometry3d::Identity();
    X_GT.linear() = Gripper3ToolAxesInGrasp();
    return X_GT;
  }
  return grasp.X_OG.inverse() * grasp.X_OH * hand.X_HT;
}

std::shared_ptr<const SceneGraspTarget> PrepareSceneGraspTarget(const scene::SceneModel& scene,
                                                                const scene::SceneState& state, int object) {
  IMAP_CHECK_ARG(object >= 0 && object < static_cast<int>(scene.objects().size()),
                 fmt::format("object index {} out of range", object));
  const scene::Body& body = scene.objects()[object];
  IMAP_CHECK_ARG(body.mesh != nullptr, fmt::format("object '{}' has no surface mesh", body.name));
  auto target = std::make_shared<SceneGraspTarget>();
  target->object = object;
  target->X_WO = scene::CalcObjectPose(scene, state, object);
  const Isometry3d X_OW = target->X_WO.inverse();
  target->grasp_object = MakeGraspObject(*body.mesh, true);
  geometry::Aabb box_W = geometry::Transformed(*body.mesh, target->X_WO).CalcBoundingBox();
  box_W.min.array() -= kObstacleMargin;
  box_W.max.array() += kObstacleMargin;
  std::vector<geometry::Mesh> obstacles;
  auto add_obstacle = [&](const scene::Body& b, const Isometry3d& X_WB) {
    if (!b.mesh) return;
    geometry::Mesh m = geometry::Transformed(*b.mesh, X_WB);
    const geometry::Aabb bb = m.CalcBoundingBox();
    if ((bb.max.array() < box_W.min.array()).any() || (bb.min.array() > box_W.max.array()).any()) return;
    m.Transform(X_OW);
    obstacles.push_back(std::move(m));
  };
  for (const scene::Body& e : scene.environment()) add_obstacle(e, e.X_WB);
  for (int i = 0; i < static_cast<int>(scene.objects().size()); ++i) {
    if (i != object) add_obstacle(scene.objects()[i], scene::CalcObjectPose(scene, state, i));
  }
  target->num_obstacles = static_cast<int>(obstacles.size());
  target->world = std::make_unique<GraspCollisionWorld>(target->grasp_object->mesh, obstacles);
  return target;
}

RobotGraspResult PlanRobotGrasps(const scene::SceneModel& scene, const scene::SceneState& state, int robot,
                                 int object, const GraspPlannerOptions& options, const StopToken& stop) {
  const auto target = PrepareSceneGraspTarget(scene, state, object);
  return PlanRobotGrasps(scene, state, robot, *target, options, stop);
}

RobotGraspResult PlanRobotGrasps(const scene::SceneModel& scene, const scene::SceneState& state, int robot,
                                 const SceneGraspTarget& target, const GraspPlannerOptions& options,
                                 const StopToken& stop) {
  // Quality only for the hand grasps the robot stage accepts (PlanRobotGrasps copies it back).
  GraspPlannerOptions hand_options = options;
  hand_options.quality_after_filter = true;
  return PlanRobotGrasps(scene, state, robot, target, options, stop,
                         [&](const HandModel& hand, const GraspFilter& robot_filter) {
                           return PlanGrasps(*target.grasp_object, hand, hand_options, target.world.get(), stop,
                                             robot_filter);
                         });
}

struct RobotGraspStage::Impl {
  const scene::SceneModel& scene;
  const scene::SceneState& state;
  int robot;
  const SceneGraspTarget& target;
  GraspPlannerOptions options;
  const scene::RobotInstance& inst;
  const robot::RobotModel& model;
  HandModel hand;
  scene::SceneState without_target;
  scene::CollisionData cdata;
  robot::RobotData rdata;
  /// Finger joints (FindRobotHandJoints), each closed from its open value (thesis 3.6); the
  /// spread is set to the plan's.
  std::vector<RobotFingerJoint> fingers;
  std::optional<int> spread_q;
  std::vector<int> ee_link_ids;
  /// Per finger (as `fingers`): the end-effector links its joint moves (mimic links included),
  /// and a filter testing only them. While finger i closes, every other link stays where a
  /// collision-free check left it, so only these links (against the world and, as self pairs,
  /// against the rest of the robot) can start to collide: the answers are those of testing
  /// every end-effector link, at a fraction of the cost.
  std::vector<std::vector<int>> finger_link_ids;
  std::vector<scene::CollisionFilter> finger_filters;
  /// Links moved by no arm entry (the mobile base, a torso): tested alone before the arm IK.
  std::vector<int> base_link_ids;
  scene::CollisionFilter base_filter;
  robot::ReachOptions reach_options;
  /// End-effector links rigidly placed by the tool pose and the hand joints (their pose does
  /// not depend on the base or the arm solution), tested alone against the world.
  std::vector<int> hand_link_ids;
  scene::CollisionFilter hand_filter;
  /// Arm links the tool pose alone places (robot::FindToolPlacedLinks less the hand links: the
  /// wrist housing, the flange), tested alone against the world at the first configuration of a
  /// grasp that collides: when they collide there, they collide at every configuration.
  std::vector<int> wrist_link_ids;
  scene::CollisionFilter wrist_filter;
  bool hand_blocked = false;  ///< this grasp's hand or wrist collides whatever the configuration
  StopToken stop;             ///< ends a grasp's base placement search once it fires
  /// Per finger (as `fingers`): the value it starts closing from at this grasp. Thesis 3.6
  /// closes the fingers from open; where the open hand itself collides at the grasp pose (the
  /// Barrett's straight fingers reach 0.13 m past the palm: into the bowl under a banana, the
  /// shelf board over a book), they start from the most open pre-shape at which the hand
  /// touches nothing, the target included (a BarrettHand is pre-shaped so in practice).
  std::vector<double> finger_start;
  Eigen::VectorXd q_scratch;
  /// The robot's fingertip spheres (FindRobotFingertips of the finger joints), and the link
  /// poses they are read from once the fingers are placed.
  std::vector<RobotFingertip> fingertips;
  robot::RobotData tip_data;
  int attempts = 0;
  std::vector<RobotGrasp> grasps;
  RobotGraspStats stats;

  Impl(const scene::SceneModel& scene_in, const scene::SceneState& state_in, int robot_in,
       const SceneGraspTarget& target_in, const GraspPlannerOptions& options_in, StopToken stop_in)
      : scene(scene_in),
        state(state_in),
        robot(robot_in),
        target(target_in),
        options(options_in),
        inst(scene_in.robots()[static_cast<std::size_t>(robot_in)]),
        model(inst.model()),
        hand(MakeHandModel(model)),
        without_target(state_in),
        cdata(scene_in),
        rdata(model),
        stop(std::move(stop_in)),
        tip_data(model) {
    // The target is checked by the hand filter; the arm and base must avoid everything else.
    without_target.X_WO[static_cast<std::size_t>(target.object)].translation() += Vector3d(1e6, 1e6, 1e6);
    const robot::EndEffectorDescription& ee = model.description().end_effector;
    const RobotHandJoints hand_joints = FindRobotHandJoints(model);
    fingers = hand_joints.fingers;
    if (hand_joints.spread_q >= 0) spread_q = hand_joints.spread_q;
    // While a finger closes only the end-effector links its joint moves change pose: only they
    // are tested.
    for (const std::string& name : ee.links) ee_link_ids.push_back(model.GetLink(name, "end_effector.links"));
    finger_link_ids.resize(fingers.size());
    for (std::size_t i = 0; i < fingers.size(); ++i) {
      for (int l : ee_link_ids) {
        const std::vector<int> moving = model.QIndicesMoving(l);
        if (std::binary_search(moving.begin(), moving.end(), fingers[i].q)) finger_link_ids[i].push_back(l);
      }
    }
    finger_filters.resize(fingers.size());
    for (std::size_t i = 0; i < fingers.size(); ++i) finger_filters[i].links = finger_link_ids[i];
    // Numeric arms: the reach shells once per robot model and seed (CalcArmReachShared), not
    // per plan or grasp. Mobile bases: a placement whose own links collide is dropped before
    // the IK (a numeric solve costs ~100 forward kinematics, an analytic one up to 8
    // whole-robot collision tests; the base test is one query on a few links, and rejects only
    // what the whole-robot test would).
    if (inst.collision->ik == nullptr) {
      reach_options.arm_reach = robot::CalcArmReachShared(
          inst.collision->robot, Rng::Derive(0x5eed, static_cast<std::uint64_t>(robot)));
    }
    if (model.num_base_q() > 0) {
      const robot::IkChain chain = robot::MakeArmChain(model);
      for (int l = 0; l < model.num_links(); ++l) {
        const std::vector<int> moving = model.QIndicesMoving(l);
        const bool arm_moves = std::any_of(moving.begin(), moving.end(), [&](int i) {
          return std::find(chain.q_indices.begin(), chain.q_indices.end(), i) != chain.q_indices.end();
        });
        if (!arm_moves && !model.links()[static_cast<std::size_t>(l)].collisions.empty()) base_link_ids.push_back(l);
      }
      base_filter.self = false;
      base_filter.attached = false;
      base_filter.links = base_link_ids;
      if (!base_link_ids.empty()) {
        reach_options.base_filter = [this](const Eigen::VectorXd& q) {
          return !hand_blocked && !scene::IsInCollision(scene, without_target, robot, q, cdata, base_filter);
        };
      }
    }
    {
      const std::vector<int> tool_q =
          model.QIndicesMoving(model.GetLink(model.description().tool.link, "tool_frame.link"));
      for (int l : ee_link_ids) {
        const std::vector<int> link_q = model.QIndicesMoving(l);
        if (std::includes(link_q.begin(), link_q.end(), tool_q.begin(), tool_q.end())) hand_link_ids.push_back(l);
      }
      hand_filter.self = false;
      hand_filter.links = hand_link_ids;
      for (int l : robot::FindToolPlacedLinks(model)) {
        if (std::find(hand_link_ids.begin(), hand_link_ids.end(), l) == hand_link_ids.end()) {
          wrist_link_ids.push_back(l);
        }
      }
      // Self pairs and attached objects depend on the rest of the configuration: not tested.
      wrist_filter.self = false;
      wrist_filter.attached = false;
      wrist_filter.links = wrist_link_ids;
    }
    // Once the hand or the wrist is known to collide at this grasp, no base placement can help.
    // So does a stop: a search over many placements (each an IK solve) takes long.
    reach_options.abandon = [this] { return hand_blocked || stop.stop_requested(); };
    q_scratch = state.q[static_cast<std::size_t>(robot)];
    finger_start.resize(fingers.size());
    attempts = options.robot_attempts > 0 ? options.robot_attempts : std::max(4 * options.max_grasps, 16);
    std::vector<int> finger_q;
    for (const RobotFingerJoint& f : fingers) finger_q.push_back(f.q);
    fingertips = FindRobotFingertips(model, finger_q);
  }

  /// Sets the fingers of q to this grasp's starting values (finger_start).
  void OpenHand(Eigen::VectorXd& q) const {
    for (std::size_t i = 0; i < fingers.size(); ++i) q[fingers[i].q] = finger_start[i];
  }

  /// With the fingers of q open and the hand colliding, the most open pre-shape (fingers at
  /// k / kPreshapeLevels of their range, smallest k first) at which the hand links are free of
  /// the world and the target; it is stored in finger_start and left in q. False if none.
  bool FindPreshape(Eigen::VectorXd& q) {
    for (int k = 1; k < kPreshapeLevels; ++k) {
      const double a = static_cast<double>(k) / kPreshapeLevels;
      for (const RobotFingerJoint& f : fingers) q[f.q] = f.open + a * (f.closed - f.open);
      if (!scene::IsInCollision(scene, state, robot, q, cdata, hand_filter)) {
        for (std::size_t i = 0; i < fingers.size(); ++i) finger_start[i] = q[fingers[i].q];
        return true;
      }
    }
    return false;
  }

  /// For a finger whose links slide on prismatic joints (gripper3): the finger value, from
  /// `start` towards f.closed, at which the first of its links' tip spheres reaches one of the
  /// hand stage's fingertip centres (grasp.fingertips, in O), projected on the sphere's line of
  /// motion; nullopt for other fingers or without fingertips. `rd` holds the robot's link and
  /// joint poses with the finger at `start`. Only a hint for where the bisection splits first:
  /// the placement checks every value it keeps.
  std::optional<double> ExpectedContact(const Grasp& grasp, const RobotFingerJoint& f, double start,
                                        const std::vector<int>& links, const robot::RobotData& rd) const {
    if (grasp.fingertips.empty() || links.empty()) return std::nullopt;
    const double dir = f.closed < start ? -1.0 : 1.0;  // closing direction in joint values
    std::optional<double> first;
    for (const int l : links) {
      const robot::Link& link = model.links()[static_cast<std::size_t>(l)];
      if (link.parent_joint < 0) return std::nullopt;
      const robot::Joint& j = model.joints()[static_cast<std::size_t>(link.parent_joint)];
      double gain = 0.0;  // d(joint value) / d(finger value)
      if (j.q_index == f.q) gain = 1.0;
      if (j.mimic_q_index == f.q) gain = j.mimic_multiplier;
      if (j.type != robot::JointType::kPrismatic || gain == 0.0) return std::nullopt;
      const Vector3d u_W = rd.X_WJ[static_cast<std::size_t>(link.parent_joint)].linear() * j.axis_J * gain;
      if (u_W.squaredNorm() == 0.0) return std::nullopt;
      for (const robot::CollisionShape& c : link.collisions) {
        if (c.type != robot::ShapeType::kSphere) continue;
        const Vector3d p_W = rd.X_WL[static_cast<std::size_t>(l)] * c.X_LG.translation();
        Vector3d tip_W = Vector3d::Zero();  // the nearest fingertip centre
        double best = std::numeric_limits<double>::infinity();
        for (const Vector3d& t_O : grasp.fingertips) {
          const Vector3d t = target.X_WO * t_O;
          if ((t - p_W).squaredNorm() < best) {
            best = (t - p_W).squaredNorm();
            tip_W = t;
          }
        }
        if (!std::isfinite(best)) continue;
        const double v = start + (tip_W - p_W).dot(u_W) / u_W.squaredNorm();
        if ((v - start) * dir < 0.0 || (v - f.closed) * dir > 0.0) continue;  // behind the start or past closed
        if (!first || (v - *first) * dir < 0.0) first = v;  // reached first when closing
      }
    }
    return first;
  }

  FilterVerdict Try(const Grasp& grasp) {
    if (stats.hand_grasps >= attempts) return FilterVerdict::kStop;
    if (stop.stop_requested()) return FilterVerdict::kReject;  // the planner stops at its next poll
    const auto t_robot = Clock::now();
    struct AddTime {  // robot-stage time, whichever way the verdict leaves
      Clock::time_point t;
      double& ms;
      ~AddTime() { ms += Ms(t, Clock::now()); }
    } add_time{t_robot, stats.ms_robot};
    const Isometry3d& X_WO = target.X_WO;
    const robot::SphericalWristIk* ik = inst.collision->ik.get();
    const Eigen::VectorXd& q_start = state.q[static_cast<std::size_t>(robot)];
    ++stats.hand_grasps;
    const Grasp* g = &grasp;
    const Isometry3d X_WT = X_WO * g->X_OG * CalcToolInGrasp(hand, *g);
    Rng rng(Rng::Derive(options.seed, static_cast<std::uint64_t>(g->candidate)));
    for (std::size_t i = 0; i < fingers.size(); ++i) finger_start[i] = fingers[i].open;
    Eigen::VectorXd q_hand_open = q_start;
    OpenHand(q_hand_open);
    double spread = 0.0;
    for (const auto& [name, value] : g->hand_joints) {
      if (name == "spread") spread = value;
    }
    if (spread_q) {
      q_hand_open[*spread_q] = std::clamp(spread, model.q_lower()[*spread_q], model.q_upper()[*spread_q]);
    }
    // The hand's pose is fixed by the grasp (tool at X_WT, fingers open), and so is the wrist's
    // (wrist_link_ids): when the first configuration that collides has the wrist colliding,
    // every configuration will, and the search ends there. When it has the hand itself
    // colliding, the fingers are pre-shaped (FindPreshape) for all configurations of this
    // grasp, or, with no free pre-shape, the search ends too.
    hand_blocked = false;
    bool hand_checked = false;
    auto free_of_collision = [&](const Eigen::VectorXd& q) {
      if (hand_blocked) return false;
      q_scratch = q;
      OpenHand(q_scratch);
      if (spread_q) q_scratch[*spread_q] = q_hand_open[*spread_q];
      if (!scene::IsInCollision(scene, without_target, robot, q_scratch, cdata)) return true;
      if (hand_checked) return false;
      hand_checked = true;
      if (!wrist_link_ids.empty() &&
          scene::IsInCollision(scene, without_target, robot, q_scratch, cdata, wrist_filter)) {
        hand_blocked = true;
        ++stats.wrist_blocked;
        return false;
      }
      if (!hand_link_ids.empty() && scene::IsInCollision(scene, without_target, robot, q_scratch, cdata, hand_filter)) {
        if (fingers.empty() || !FindPreshape(q_scratch)) {
          hand_blocked = true;
          ++stats.hand_blocked;
          return false;
        }
        ++stats.preshaped;
        return !scene::IsInCollision(scene, without_target, robot, q_scratch, cdata);
      }
      return false;
    };
    const robot::ReachResult reach = robot::FindReachingConfiguration(
        model, ik, X_WT, X_WO.translation(), q_hand_open, rdata, rng, reach_options,
        free_of_collision, inst.X_WM);
    if (!reach.found) {
      ++stats.unreachable;
      return FilterVerdict::kReject;
    }
    Eigen::VectorXd q = reach.q;
    OpenHand(q);
    if (spread_q) q[*spread_q] = q_hand_open[*spread_q];
    // Fingertip placement (thesis 3.6, eq. 3.18): each finger from open towards
    // closed until it collides, then bisection on mu to the last value free of
    // collision — the fingers end touching the object.
    if (scene::IsInCollision(scene, state, robot, q, cdata)) {
      ++stats.finger_collision;
      return FilterVerdict::kReject;
    }
    constexpr int kCloseSteps = 24;
    for (std::size_t i = 0; i < fingers.size(); ++i) {
      const RobotFingerJoint& f = fingers[i];
      const scene::CollisionFilter& finger_filter = finger_filters[i];
      const double start = finger_start[i];
      // The link poses of the last query, at q with this finger at its start value.
      const std::optional<double> expected =
          ExpectedContact(*g, f, start, finger_link_ids[i], cdata.robot_data(robot));
      double free_value = start;
      for (int k = 1; k <= kCloseSteps; ++k) {
        const double v = start + (f.closed - start) * k / kCloseSteps;
        q[f.q] = v;
        if (!scene::IsInCollision(scene, state, robot, q, cdata, finger_filter)) {
          free_value = v;
          continue;
        }
        double lo = free_value, hi = v;  // lo free, hi in collision
        // Split first just before and just past the expected contact: the same bisection
        // invariant (lo checked free, hi checked in collision), a much narrower interval when
        // the hand stage's tips are where the robot's touch; two checks lost when not.
        if (expected) {
          const double dir = hi < lo ? -1.0 : 1.0;  // closing direction
          for (const double split : {*expected - dir * kContactBracket, *expected + dir * kContactBracket}) {
            if ((split - lo) * dir <= 0.0 || (hi - split) * dir <= 0.0) continue;  // not strictly inside
            q[f.q] = split;
            if (scene::IsInCollision(scene, state, robot, q, cdata, finger_filter)) hi = split; else lo = split;
          }
        }
        while (std::abs(hi - lo) > kFingerTolerance) {
          const double mid = 0.5 * (lo + hi);
          q[f.q] = mid;
          if (scene::IsInCollision(scene, state, robot, q, cdata, finger_filter)) hi = mid; else lo = mid;
        }
        free_value = lo;
        break;
      }
      q[f.q] = free_value;
    }
    // The fingers must have closed onto the planned contacts: a finger whose other parts (a
    // finger plate, a link) touched something first stopped short, and the grasp's contacts and
    // quality would describe a grasp this configuration does not make. The hand models are the
    // robots' fingers (gripper3: its tips; multi-finger hands: FitMultiFingerHand), so the
    // robot's tips end on the planned ones unless a finger stopped short.
    robot::CalcForwardKinematics(model, q, tip_data, inst.X_WM);
    const double gap = CalcFingertipGap(model, fingertips, tip_data.X_WL, X_WO, g->fingertips);
    if (!(gap <= kFingertipTolerance)) {
      ++stats.fingers_short;
      return FilterVerdict::kReject;
    }
    RobotGrasp rg;
    rg.grasp = *g;
    rg.q = q;
    rg.X_WT = X_WT;
    rg.fingertip_gap = gap;
    rg.base_samples = reach.base_samples;
    rg.ik_solutions = reach.ik_solutions;
    grasps.push_back(std::move(rg));
    return FilterVerdict::kAccept;
  }
};

RobotGraspStage::RobotGraspStage(const scene::SceneModel& scene, const scene::SceneState& state, int robot,
                                 const SceneGraspTarget& target, const GraspPlannerOptions& options,
                                 const StopToken& stop) {
  IMAP_CHECK_ARG(robot >= 0 && robot < static_cast<int>(scene.robots().size()),
                 fmt::format("robot index {} out of range", robot));
  impl_ = std::make_unique<Impl>(scene, state, robot, target, options, stop);
}

RobotGraspStage::~RobotGraspStage() = default;

FilterVerdict RobotGraspStage::operator()(const Grasp& grasp) { return impl_->Try(grasp); }
GraspFilter RobotGraspStage::filter() {
  return [this](const Grasp& g) { return impl_->Try(g); };
}
const HandModel& RobotGraspStage::hand() const { return impl_->hand; }
const std::vector<RobotGrasp>& RobotGraspStage::grasps() const { return impl_->grasps; }
const RobotGraspStats& RobotGraspStage::stats() const { return impl_->stats; }
const RobotGrasp* RobotGraspStage::Find(const Grasp& grasp) const {
  for (const RobotGrasp& rg : impl_->grasps) {
    if (IsSameGrasp(rg.grasp, grasp)) return &rg;
  }
  return nullptr;
}

RobotGraspResult PlanRobotGrasps(const scene::SceneModel& scene, const scene::SceneState& state, int robot,
                                 const SceneGraspTarget& target, const GraspPlannerOptions& options,
                                 const StopToken& stop, const HandStage& hand_stage) {
  const auto t0 = Clock::now();
  RobotGraspStage stage(scene, state, robot, target, options, stop);
  const scene::RobotInstance& inst = scene.robots()[static_cast<std::size_t>(robot)];
  const GraspPlanResult hand_result = hand_stage(stage.hand(), stage.filter());
  RobotGraspResult result;
  result.grasps = stage.grasps();
  // The stage kept each grasp as it accepted it; the hand stage may fill the quality in after
  // (GraspPlannerOptions::quality_after_filter): take it from the hand stage's result.
  for (RobotGrasp& rg : result.grasps) {
    const auto same = std::find_if(hand_result.grasps.begin(), hand_result.grasps.end(),
                                   [&](const Grasp& g) { return IsSameGrasp(g, rg.grasp); });
    // (A hand stage that filters its own results further, like the non-convex planner's, may
    // drop one; it computes qualities before its filter, so the stage's copy has it already.)
    if (same != hand_result.grasps.end()) rg.grasp.quality = same->quality;
  }
  result.robot_stats = stage.stats();
  result.hand_stats = hand_result.stats;
  result.torque_scale = hand_result.torque_scale;
  const double ms_all = Ms(t0, Clock::now());
  result.robot_stats.ms_hand = ms_all - result.robot_stats.ms_robot;
  std::stable_sort(result.grasps.begin(), result.grasps.end(), [](const RobotGrasp& a, const RobotGrasp& b) {
    if (a.grasp.quality.total != b.grasp.quality.total) return a.grasp.quality.total > b.grasp.quality.total;
    return a.grasp.candidate < b.grasp.candidate;
  });
  if (!result.grasps.empty()) {
    result.status = GraspPlanStatus::kOk;
  } else if (stop.stop_requested()) {
    result.status = GraspPlanStatus::kStopped;
    result.reason = std::string(ToString(stop.reason()));
  } else {
    result.status = GraspPlanStatus::kNoGrasp;
    result.reason = result.robot_stats.hand_grasps == 0
                        ? hand_result.reason
                        : fmt::format("{} hand grasps tried, none reachable by robot '{}' without collision ({} "
                                      "unreachable, {} of them with the robot's open hand colliding, {} with its "
                                      "wrist colliding; {} finger collisions; {} with a finger stopped short of "
                                      "its contact)",
                                      result.robot_stats.hand_grasps, inst.name, result.robot_stats.unreachable,
                                      result.robot_stats.hand_blocked, result.robot_stats.wrist_blocked,
                                      result.robot_stats.finger_collision, result.robot_stats.fingers_short);
  }
  return result;
}

}  // namespace imap::grasp
