#include "core/tasks/loop_generator.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/robot/ik_numeric.h"
#include "core/robot/reach.h"

namespace imap::tasks {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {

/// Far enough that a parked robot's bounding box meets nothing [m].
constexpr double kParkOffset = 1e5;

/// What one passive chain needs, computed once per call.
struct Chain {
  int robot = -1;
  const HeldGrasp* grasp = nullptr;
  const robot::RobotModel* model = nullptr;
  Isometry3d X_WM = Isometry3d::Identity();
  HoldingData* data = nullptr;
  robot::IkChain ik_chain;
  robot::ArmReach reach;
  Vector3d p_RC = Vector3d::Zero();  ///< reach centre in the root frame at zero base entries
  VectorXd q_start;                  ///< state configuration with the grasp's hand entries
  scene::SceneState held;            ///< object attached to this robot, both holders parked
  /// The point whose shell the base is drawn in, in T: the wrist point when the arm has one
  /// (robot::ArmReach::has_wrist; numeric arms), else the tool origin; and its shell radii.
  Vector3d p_TP = Vector3d::Zero();
  double shell_min = 0.0, shell_max = 0.0;
  /// Links no arm entry moves (base, torso), with geometry: tested before a numeric IK.
  std::vector<int> base_links;
  scene::CollisionFilter base_only;
};

Chain MakeChain(const scene::SceneModel& scene, const scene::SceneState& state, int r, const HeldGrasp& grasp,
                HoldingData& data, const std::string& which) {
  IMAP_CHECK_ARG(
      r >= 0 && r < static_cast<int>(scene.robots().size()),
      fmt::format("SampleExchangeConfigurations: {} index {} out of range [0, {})", which, r, scene.robots().size()));
  IMAP_CHECK_ARG(data.robot == r,
                 fmt::format("SampleExchangeConfigurations: HoldingData for {} was built for robot {}, "
                             "not {}",
                             which, data.robot, r));
  const scene::RobotInstance& inst = scene.robots()[static_cast<std::size_t>(r)];
  IMAP_CHECK_ARG(inst.model().num_base_q() == 3,
                 fmt::format("SampleExchangeConfigurations: {} '{}' has a fixed base; the loop generator needs "
                             "mobile bases",
                             which, inst.name));
  Chain c{.robot = r,
          .grasp = &grasp,
          .model = &inst.model(),
          .X_WM = inst.X_WM,
          .data = &data,
          .ik_chain = robot::MakeArmChain(inst.model()),
          .reach = {},
          .p_RC = Vector3d::Zero(),
          .q_start = state.q[static_cast<std::size_t>(r)],
          .held = state,
          .p_TP = Vector3d::Zero(),
          .shell_min = 0.0,
          .shell_max = 0.0,
          .base_links = {},
          .base_only = {}};
  // Exact shell for an analytic arm; sampled extremes (fixed seed) otherwise.
  Rng reach_rng(Rng::Derive(0x5eed, static_cast<std::uint64_t>(r)));
  c.reach = robot::CalcArmReach(inst.model(), reach_rng);
  ApplyHand(grasp, c.q_start);
  VectorXd q0 = c.q_start;
  q0.head<3>().setZero();
  robot::CalcForwardKinematics(inst.model(), q0, data.kinematics);
  c.p_RC = data.kinematics.X_WL[static_cast<std::size_t>(c.ik_chain.base_link)] * c.reach.p_BC;
  if (c.reach.has_wrist) {
    c.p_TP = c.reach.p_TW;
    c.shell_min = c.reach.wrist_min;
    c.shell_max = c.reach.wrist_max;
  } else {
    c.shell_min = c.reach.min;
    c.shell_max = c.reach.max;
  }
  if (!data.ik) {
    for (int l = 0; l < inst.model().num_links(); ++l) {
      const std::vector<int> moving = inst.model().QIndicesMoving(l);
      const bool arm_moves = std::any_of(moving.begin(), moving.end(), [&](int i) {
        return std::find(c.ik_chain.q_indices.begin(), c.ik_chain.q_indices.end(), i) != c.ik_chain.q_indices.end();
      });
      if (!arm_moves && !inst.model().links()[static_cast<std::size_t>(l)].collisions.empty()) c.base_links.push_back(l);
    }
  }
  c.base_only.self = false;
  c.base_only.attached = false;
  return c;
}

VectorXd Parked(const VectorXd& q) {
  VectorXd p = q;
  p[0] += kParkOffset;
  return p;
}

/// Collision-free arm solutions of one chain for the object at X_WO (algorithm 4's
/// COMPUTE_q_p over base samples), appended to `out`.
void SolveChain(const scene::SceneModel& scene, Chain& c, const Isometry3d& X_WO, const LoopOptions& options, Rng& rng,
                std::vector<VectorXd>& out) {
  const Isometry3d X_WT = X_WO * c.grasp->X_OT;
  // The shell's point (wrist or tool) in the mount frame; the shoulder must lie in its shell.
  const Vector3d p_MP = c.X_WM.inverse() * (X_WT * c.p_TP);
  const double dz = p_MP.z() - c.p_RC.z();
  if (std::abs(dz) >= c.shell_max) return;
  const double r_max = std::sqrt(c.shell_max * c.shell_max - dz * dz);
  const double r_min = std::sqrt(std::max(0.0, c.shell_min * c.shell_min - dz * dz));
  const robot::BaseDescription& b = c.model->description().base;
  robot::RobotData& kin = c.data->kinematics;
  VectorXd q = c.q_start;   // scratch, sized once
  VectorXd qn = c.q_start;
  for (int s = 0; s < options.base_samples && static_cast<int>(out.size()) < options.max_chain_solutions; ++s) {
    const double phi = rng.Uniform(0.0, 2.0 * M_PI);
    const double r = std::sqrt(rng.Uniform(r_min * r_min, r_max * r_max));
    const double yaw = std::remainder(phi + M_PI + rng.Uniform(-options.yaw_spread, options.yaw_spread), 2.0 * M_PI);
    const Vector2d centre(p_MP.x() + r * std::cos(phi), p_MP.y() + r * std::sin(phi));
    const Vector2d root = centre - Eigen::Rotation2Dd(yaw) * c.p_RC.head<2>();
    if (root.x() < b.x_bounds[0] || root.x() > b.x_bounds[1] || root.y() < b.y_bounds[0] || root.y() > b.y_bounds[1] ||
        yaw < b.yaw_bounds[0] || yaw > b.yaw_bounds[1]) {
      continue;
    }
    q = c.q_start;
    q[0] = root.x();
    q[1] = root.y();
    q[2] = yaw;
    auto keep = [&](const VectorXd& qq) {
      if (static_cast<int>(out.size()) >= options.max_chain_solutions) return;
      if (!IsHoldingInCollision(scene, c.held, c.robot, qq, c.data->collision)) out.push_back(qq);
    };
    if (c.data->ik) {
      const robot::SphericalWristIk& ik = *c.data->ik;
      robot::CalcForwardKinematics(*c.model, q, kin, c.X_WM);
      const Isometry3d X_BT = kin.X_WL[static_cast<std::size_t>(ik.base_link())].inverse() * X_WT;
      robot::IkSolutions sols;
      const int n = ik.Solve(X_BT, sols);
      for (int k = 0; k < n; ++k) {
        for (int j = 0; j < 6; ++j) {
          q[ik.q_indices()[static_cast<std::size_t>(j)]] = sols.q[static_cast<std::size_t>(k)][j];
        }
        keep(q);
      }
    } else {
      // The base's own links first: one collision query instead of numeric solves.
      if (!c.base_links.empty()) {
        c.base_only.links = c.base_links;
        if (scene::IsInCollision(scene, c.held, c.robot, q, c.data->collision, c.base_only)) continue;
      }
      for (int t = 0; t < options.numeric_restarts; ++t) {
        qn = q;
        if (t > 0) {
          for (int i : c.ik_chain.q_indices) {
            const double lo = std::isfinite(c.model->q_lower()[i]) ? c.model->q_lower()[i] : -M_PI;
            const double hi = std::isfinite(c.model->q_upper()[i]) ? c.model->q_upper()[i] : M_PI;
            qn[i] = rng.Uniform(lo, hi);
          }
        }
        const robot::NumericIkResult res =
            robot::SolveIkNumeric(*c.model, c.ik_chain, X_WT, qn, kin, rng, options.numeric, c.X_WM);
        if (!res.solved) continue;
        bool distinct = true;
        for (const VectorXd& o : out) distinct = distinct && (o - qn).lpNorm<Eigen::Infinity>() > 1e-6;
        if (distinct) keep(qn);
      }
    }
  }
}

Matrix3d RandomRotation(Rng& rng) {
  Eigen::Quaterniond q(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal());
  if (q.norm() < 1e-12) return Matrix3d::Identity();
  q.normalize();
  return q.toRotationMatrix();
}

}  // namespace

LoopResult SampleExchangeConfigurations(const scene::SceneModel& scene, const scene::SceneState& state,
                                        const LoopProblem& problem, HoldingData& data_a, HoldingData& data_b,
                                        const LoopOptions& options, const StopToken& stop) {
  IMAP_CHECK_ARG(problem.object >= 0 && problem.object < static_cast<int>(scene.objects().size()),
                 fmt::format("SampleExchangeConfigurations: object index {} out of range [0, {})", problem.object,
                             scene.objects().size()));
  IMAP_CHECK_ARG(problem.robot_a != problem.robot_b,
                 fmt::format("SampleExchangeConfigurations: robot_a and robot_b are both {}", problem.robot_a));
  IMAP_CHECK_ARG(
      (problem.xy_upper.array() >= problem.xy_lower.array()).all() && problem.z_bounds[1] > problem.z_bounds[0],
      "SampleExchangeConfigurations: empty xy or z bounds");
  IMAP_CHECK_ARG(options.count >= 1 && options.max_object_samples >= 1 && options.base_samples >= 1 &&
                     options.max_chain_solutions >= 1 && options.numeric_restarts >= 1,
                 "SampleExchangeConfigurations: count, max_object_samples, base_samples, max_chain_solutions and "
                 "numeric_restarts must be >= 1");
  for (const scene::Attachment& a : state.attachments) {
    IMAP_CHECK_ARG(a.object != problem.object, "SampleExchangeConfigurations: the object is attached in the state");
  }
  Chain a = MakeChain(scene, state, problem.robot_a, problem.grasp_a, data_a, "robot_a");
  Chain b = MakeChain(scene, state, problem.robot_b, problem.grasp_b, data_b, "robot_b");
  // Both holders parked: the object alone against the world, each robot without its partner.
  scene::SceneState parked = state;
  parked.q[static_cast<std::size_t>(a.robot)] = Parked(a.q_start);
  parked.q[static_cast<std::size_t>(b.robot)] = Parked(b.q_start);
  a.held = parked;
  b.held = parked;
  AttachHeld(scene, a.held, a.robot, problem.object, *a.grasp);
  AttachHeld(scene, b.held, b.robot, problem.object, *b.grasp);
  const double z_Ca = (a.X_WM * a.p_RC).z();
  const double z_Cb = (b.X_WM * b.p_RC).z();

  LoopResult result;
  std::vector<VectorXd> sols_a, sols_b;
  scene::CollisionFilter between;  // robot a's links against robot b's (and any third robot)
  between.self = between.environment = between.objects = between.attached = false;
  for (int s = 0; s < options.max_object_samples && static_cast<int>(result.configurations.size()) < options.count;
       ++s) {
    if (stop.stop_requested()) {
      result.status = {Flag::kStopped, std::string(ToString(stop.reason()))};
      return result;
    }
    ++result.object_samples;
    Rng rng(Rng::Derive(options.seed, static_cast<std::uint64_t>(s)));
    // SAMPLE_q_P: orientation, then (x, y), then z in the closure interval of both shells.
    Isometry3d X_WO = Isometry3d::Identity();
    X_WO.linear() = problem.keep_upright
                        ? Matrix3d(Eigen::AngleAxisd(rng.Uniform(-M_PI, M_PI), Vector3d::UnitZ()) * problem.R_upright)
                        : RandomRotation(rng);
    const double x = rng.Uniform(problem.xy_lower.x(), problem.xy_upper.x());
    const double y = rng.Uniform(problem.xy_lower.y(), problem.xy_upper.y());
    double lo = problem.z_bounds[0], hi = problem.z_bounds[1];
    for (const auto& [c, z_C] : {std::pair<const Chain*, double>{&a, z_Ca}, {&b, z_Cb}}) {
      const double off = (X_WO.linear() * (c->grasp->X_OT * c->p_TP)).z();
      lo = std::max(lo, z_C - c->shell_max - off);
      hi = std::min(hi, z_C + c->shell_max - off);
    }
    if (lo >= hi) {
      ++result.closure_empty;
      continue;
    }
    X_WO.translation() = Vector3d(x, y, rng.Uniform(lo, hi));
    if (scene::IsObjectInCollision(scene, parked, problem.object, X_WO, data_a.collision, -1)) {
      ++result.object_collisions;
      continue;
    }
    // Single-loop RLG for each passive chain (algorithm 6's loop), then the compound.
    a.held.X_WO[static_cast<std::size_t>(problem.object)] = X_WO;
    b.held.X_WO[static_cast<std::size_t>(problem.object)] = X_WO;
    sols_a.clear();
    sols_b.clear();
    SolveChain(scene, a, X_WO, options, rng, sols_a);
    if (!sols_a.empty()) SolveChain(scene, b, X_WO, options, rng, sols_b);
    if (sols_a.empty() || sols_b.empty()) {
      ++result.no_chain_solution;
      continue;
    }
    bool found = false;
    for (const VectorXd& qa : sols_a) {
      for (const VectorXd& qb : sols_b) {
        a.held.q[static_cast<std::size_t>(b.robot)] = qb;
        const bool hit = scene::IsInCollision(scene, a.held, a.robot, qa, data_a.collision, between);
        a.held.q[static_cast<std::size_t>(b.robot)] = parked.q[static_cast<std::size_t>(b.robot)];
        if (hit) {
          ++result.pair_collisions;
          continue;
        }
        result.configurations.push_back({X_WO, qa, qb});
        found = true;
        break;
      }
      if (found) break;
    }
  }
  if (result.configurations.empty()) {
    result.status = {Flag::kNoSolution,
                     fmt::format("no exchange configuration in {} object poses ({} empty closure intervals, {} object "
                                 "collisions, {} without arm solutions, {} robot-robot collisions)",
                                 result.object_samples, result.closure_empty, result.object_collisions,
                                 result.no_chain_solution, result.pair_collisions)};
  }
  return result;
}

bool IsExchangeValid(const scene::SceneModel& scene, const scene::SceneState& state, const LoopProblem& problem,
                     const ExchangeConfiguration& x, HoldingData& data_a, HoldingData& data_b) {
  const int a = problem.robot_a, b = problem.robot_b, o = problem.object;
  scene::SceneState parked = state;
  parked.q[static_cast<std::size_t>(a)] = Parked(state.q[static_cast<std::size_t>(a)]);
  parked.q[static_cast<std::size_t>(b)] = Parked(state.q[static_cast<std::size_t>(b)]);
  if (scene::IsObjectInCollision(scene, parked, o, x.X_WO, data_a.collision, -1)) return false;
  scene::SceneState held_a = parked;
  held_a.X_WO[static_cast<std::size_t>(o)] = x.X_WO;
  AttachHeld(scene, held_a, a, o, problem.grasp_a);
  if (IsHoldingInCollision(scene, held_a, a, x.q_a, data_a.collision)) return false;
  scene::SceneState held_b = parked;
  held_b.X_WO[static_cast<std::size_t>(o)] = x.X_WO;
  AttachHeld(scene, held_b, b, o, problem.grasp_b);
  if (IsHoldingInCollision(scene, held_b, b, x.q_b, data_b.collision)) return false;
  scene::CollisionFilter between;
  between.self = between.environment = between.objects = between.attached = false;
  held_a.q[static_cast<std::size_t>(b)] = x.q_b;
  return !scene::IsInCollision(scene, held_a, a, x.q_a, data_a.collision, between);
}

}  // namespace imap::tasks
