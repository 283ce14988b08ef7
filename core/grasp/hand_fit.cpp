#include "core/grasp/hand_fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/common/check.h"
#include "core/geometry/mesh.h"
#include "core/grasp/hand_body.h"
#include "core/robot/kinematics.h"

namespace imap::grasp {

using Eigen::Isometry3d;
using Eigen::Vector3d;

namespace {

/// Axes closer than this (|cross|, |dot| of unit vectors) count as parallel or perpendicular.
constexpr double kAxisTolerance = 1e-9;

/// The fitted fingertips and shapes must be the robot's to this distance [m].
constexpr double kFitTolerance = 1e-9;

bool Drives(const robot::Joint& j, int q) { return q >= 0 && (j.q_index == q || j.mimic_q_index == q); }

bool Contains(const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); }

/// A robot shape the fit keeps, for the check against the robot.
struct ShapeSource {
  int link;
  Isometry3d X_LS;  ///< the hand shape's frame in the link frame
};

/// Hand shape of robot collision shape `c` (on hand link `link` of robot `robot`), and the
/// shape's frame in the link frame: cylinders and meshes become the boxes round them (a little
/// larger, never smaller).
HandShape ToHandShape(const robot::CollisionShape& c, const std::string& robot, const std::string& link,
                      Isometry3d& X_LS) {
  HandShape hs;
  X_LS = c.X_LG;
  switch (c.type) {
    case robot::ShapeType::kBox:
      hs.kind = HandShape::Kind::kBox;
      hs.size = c.size;
      break;
    case robot::ShapeType::kSphere:
      hs.kind = HandShape::Kind::kSphere;
      hs.radius = c.size.x();
      break;
    case robot::ShapeType::kCylinder:  // the box round it: exact along its axis, where knuckles meet the palm face
      hs.kind = HandShape::Kind::kBox;
      hs.size = Vector3d(2 * c.size.x(), 2 * c.size.x(), c.size.y());
      break;
    case robot::ShapeType::kMesh: {
      IMAP_CHECK_ARG(c.mesh != nullptr && !c.mesh->vertices.empty(),
                     fmt::format("robot '{}': hand link '{}' has an empty mesh", robot, link));
      Eigen::AlignedBox3d box;
      for (const Vector3d& v : c.mesh->vertices) box.extend(v);
      hs.kind = HandShape::Kind::kBox;
      hs.size = box.sizes();
      X_LS = c.X_LG * Eigen::Translation3d(box.center());
      break;
    }
  }
  return hs;
}

}  // namespace

std::vector<HandShape> FitGripper3Shapes(const robot::RobotModel& model) {
  const RobotHandJoints hj = FindRobotHandJoints(model);
  IMAP_CHECK_ARG(hj.fingers.size() == 1,
                 fmt::format("robot '{}': a gripper3 hand needs its opening joint", model.name()));
  const RobotFingerJoint& opening = hj.fingers[0];
  const auto& links = model.links();
  robot::RobotData data(model);
  Eigen::VectorXd q = model.NeutralConfiguration();
  // Each shape's pose relative to its anchor (the palm's tool frame, or a finger's tip
  // midpoint), at the open and the closed opening: a finger slides without turning.
  std::vector<HandShape> shapes[2];
  for (int pass = 0; pass < 2; ++pass) {
    q[opening.q] = pass == 0 ? opening.open : opening.closed;
    robot::CalcForwardKinematics(model, q, data);
    const Isometry3d X_TW = robot::CalcToolPose(model, data).inverse();
    int tips_on_fingers[2] = {0, 0};
    for (const std::string& name : model.description().end_effector.links) {
      const int l = model.GetLink(name, "end_effector.links");
      const Isometry3d X_TL = X_TW * data.X_WL[static_cast<std::size_t>(l)];
      const auto& collisions = links[static_cast<std::size_t>(l)].collisions;
      const bool on_finger = Contains(model.QIndicesMoving(l), opening.q);
      int finger = -1;
      Vector3d anchor = Vector3d::Zero();
      if (on_finger) {
        int spheres = 0;
        for (const robot::CollisionShape& c : collisions) {
          if (c.type != robot::ShapeType::kSphere) continue;
          anchor += X_TL * c.X_LG.translation();
          ++spheres;
        }
        IMAP_CHECK_ARG(spheres == 1 || spheres == 2,
                       fmt::format("robot '{}': gripper3 finger link '{}' has {} fingertip spheres, not 1 or 2",
                                   model.name(), name, spheres));
        anchor /= spheres;
        finger = spheres == 2 ? 0 : 2;
        ++tips_on_fingers[spheres - 1];
      }
      for (const robot::CollisionShape& c : collisions) {
        if (on_finger && c.type == robot::ShapeType::kSphere) continue;
        Isometry3d X_LS;
        HandShape hs = ToHandShape(c, model.name(), name, X_LS);
        hs.finger = finger;
        hs.X_HS_open = Eigen::Translation3d(-anchor) * X_TL * X_LS;
        shapes[pass].push_back(hs);
      }
    }
    IMAP_CHECK_ARG(tips_on_fingers[0] == 1 && tips_on_fingers[1] == 1,
                   fmt::format("robot '{}': a gripper3 hand needs one finger link with two fingertip spheres and "
                               "one with one",
                               model.name()));
  }
  for (std::size_t s = 0; s < shapes[0].size(); ++s) {
    const Isometry3d& a = shapes[0][s].X_HS_open;
    const Isometry3d& b = shapes[1][s].X_HS_open;
    IMAP_CHECK_ARG((a.translation() - b.translation()).norm() + 0.1 * (a.linear() - b.linear()).norm() <= kFitTolerance,
                   fmt::format("robot '{}': a gripper3 finger shape moves relative to its fingertips as the "
                               "gripper opens",
                               model.name()));
  }
  return shapes[0];
}

MultiFingerHandModel FitMultiFingerHand(const robot::RobotModel& model, const MultiFingerHandModel& nominal) {
  const RobotHandJoints hj = FindRobotHandJoints(model);
  IMAP_CHECK_ARG(!hj.fingers.empty() && static_cast<int>(hj.fingers.size()) <= MultiFingerContacts::kMaxFingers,
                 fmt::format("robot '{}': a multi-finger hand needs 1..{} finger joints, found {}", model.name(),
                             MultiFingerContacts::kMaxFingers, hj.fingers.size()));
  const auto& joints = model.joints();
  const auto& links = model.links();
  const int tool_link = model.GetLink(model.description().tool.link, "tool_frame.link");
  const std::vector<int> tool_q = model.QIndicesMoving(tool_link);

  MultiFingerHandModel hand = nominal;
  hand.fingers.clear();
  hand.shapes.clear();
  hand.spread_min = hand.spread_max = 0.0;
  if (hj.spread_joint >= 0) {
    hand.spread_min = joints[static_cast<std::size_t>(hj.spread_joint)].lower;
    hand.spread_max = joints[static_cast<std::size_t>(hj.spread_joint)].upper;
  }

  // The hand is read at the fingers' open values and zero spread, in the tool frame.
  robot::RobotData data(model);
  Eigen::VectorXd q0 = model.NeutralConfiguration();
  for (const RobotFingerJoint& f : hj.fingers) q0[f.q] = f.open;
  if (hj.spread_q >= 0) q0[hj.spread_q] = 0.0;
  robot::CalcForwardKinematics(model, q0, data);
  const Isometry3d X_TW = robot::CalcToolPose(model, data).inverse();
  auto joint_position = [&](int j) -> Vector3d { return X_TW * data.X_WJ[static_cast<std::size_t>(j)].translation(); };
  auto joint_axis = [&](int j) -> Vector3d {
    return (X_TW.linear() * data.X_WJ[static_cast<std::size_t>(j)].linear() * joints[static_cast<std::size_t>(j)].axis_J)
        .normalized();
  };
  const Vector3d z = Vector3d::UnitZ();

  // The spread joint above `link` (up to the joints that also move the tool), or -1; sets the
  // spread's sign and pivot.
  auto find_spread = [&](int link, const std::string& what, int& sign, Vector3d& pivot) {
    int found = -1;
    for (int l = link; l >= 0;) {
      const int j = links[static_cast<std::size_t>(l)].parent_joint;
      if (j < 0) break;
      const robot::Joint& J = joints[static_cast<std::size_t>(j)];
      if (J.type != robot::JointType::kFixed) {
        const int jq = J.q_index >= 0 ? J.q_index : J.mimic_q_index;
        if (Contains(tool_q, jq)) break;  // the arm: moves the tool too
        IMAP_CHECK_ARG(Drives(J, hj.spread_q) && found < 0,
                       fmt::format("robot '{}': joint '{}' between the palm and {} is neither the hand's spread nor "
                                   "the arm's",
                                   model.name(), J.name, what));
        found = j;
      }
      l = J.parent_link;
    }
    sign = 0;
    pivot.setZero();
    if (found < 0) return;
    const robot::Joint& J = joints[static_cast<std::size_t>(found)];
    const Vector3d b = joint_axis(found);
    const double m = J.q_index == hj.spread_q ? 1.0 : J.mimic_multiplier;
    IMAP_CHECK_ARG(b.cross(z).norm() < kAxisTolerance && std::abs(std::abs(m) - 1.0) < 1e-12,
                   fmt::format("robot '{}': spread joint '{}' must turn {} about the tool frame's Z axis, one for one",
                               model.name(), J.name, what));
    sign = b.dot(z) * m > 0 ? 1 : -1;
    pivot = joint_position(found);
  };

  // Fingers.
  std::vector<std::vector<int>> chains;  // per finger: its revolute joints, base to tip
  std::vector<RobotFingertip> tips;
  for (const RobotFingerJoint& f : hj.fingers) {
    const robot::Joint& J1 = joints[static_cast<std::size_t>(f.joint)];
    const std::vector<RobotFingertip> t = FindRobotFingertips(model, std::vector<int>{f.q});
    IMAP_CHECK_ARG(t.size() == 1, fmt::format("robot '{}': finger joint '{}' moves {} sphere shapes; a multi-finger "
                                              "hand needs exactly one fingertip sphere per finger",
                                              model.name(), J1.name, t.size()));
    std::vector<int> chain;
    for (int l = t[0].link;;) {
      const int j = links[static_cast<std::size_t>(l)].parent_joint;
      IMAP_CHECK_ARG(j >= 0, fmt::format("robot '{}': the fingertip of '{}' is not below it", model.name(), J1.name));
      const robot::Joint& J = joints[static_cast<std::size_t>(j)];
      if (J.type != robot::JointType::kFixed) {
        IMAP_CHECK_ARG(Drives(J, f.q) &&
                           (J.type == robot::JointType::kRevolute || J.type == robot::JointType::kContinuous),
                       fmt::format("robot '{}': joint '{}' between finger joint '{}' and its fingertip is not a "
                                   "revolute joint driven by it",
                                   model.name(), J.name, J1.name));
        chain.push_back(j);
      }
      if (j == f.joint) break;
      l = J.parent_link;
    }
    std::reverse(chain.begin(), chain.end());
    IMAP_CHECK_ARG(static_cast<int>(chain.size()) <= CoupledFinger::kMaxLinks,
                   fmt::format("robot '{}': finger '{}' has {} joints, at most {} are modelled", model.name(), J1.name,
                               chain.size(), CoupledFinger::kMaxLinks));
    CoupledFinger cf;
    cf.name = J1.name;
    cf.num_links = static_cast<int>(chain.size());
    const Vector3d a = joint_axis(f.joint);
    IMAP_CHECK_ARG(std::abs(a.dot(z)) < kAxisTolerance,
                   fmt::format("robot '{}': finger joint '{}' must turn about an axis in the tool frame's XY plane",
                               model.name(), J1.name));
    // theta = dir * q grows as the finger closes; the links tilt from Z_H towards d.
    const double dir = f.closed > f.open ? 1.0 : -1.0;
    const Vector3d d = (dir * a.cross(z)).normalized();
    cf.closing_angle = std::atan2(d.y(), d.x());
    cf.theta_open = dir * f.open;
    cf.theta_closed = dir * f.closed;
    std::vector<Vector3d> p;
    double gain = 0.0;
    for (std::size_t k = 0; k < chain.size(); ++k) {
      const robot::Joint& J = joints[static_cast<std::size_t>(chain[k])];
      const Vector3d ak = joint_axis(chain[k]);
      IMAP_CHECK_ARG(ak.cross(a).norm() < kAxisTolerance,
                     fmt::format("robot '{}': joint '{}' is not parallel to finger joint '{}' (a planar finger)",
                                 model.name(), J.name, J1.name));
      gain += ak.dot(a) * (J.q_index == f.q ? 1.0 : J.mimic_multiplier);
      cf.gain[k] = gain;
      p.push_back(joint_position(chain[k]));
    }
    const robot::CollisionShape& tip_shape =
        links[static_cast<std::size_t>(t[0].link)].collisions[static_cast<std::size_t>(t[0].shape)];
    p.push_back(X_TW * (data.X_WL[static_cast<std::size_t>(t[0].link)] * tip_shape.X_LG).translation());
    cf.tip_radius = tip_shape.size.x();
    // The chain is planar: every point keeps its offset along the axis, which goes to the base.
    cf.p_HB = p[0] + (p.back() - p[0]).dot(a) * a;
    for (std::size_t k = 0; k < chain.size(); ++k) {
      Vector3d v = p[k + 1] - p[k];
      v -= v.dot(a) * a;
      cf.length[k] = v.norm();
      cf.offset[k] = std::atan2(v.dot(d), v.dot(z)) - cf.gain[k] * cf.theta_open;
    }
    find_spread(J1.parent_link, fmt::format("finger '{}'", J1.name), cf.spread_sign, cf.p_HS);
    hand.fingers.push_back(cf);
    chains.push_back(std::move(chain));
    tips.push_back(t[0]);
  }

  // Shapes: every collision shape of the end-effector links but the fingertip spheres.
  std::vector<ShapeSource> sources;
  for (const std::string& name : model.description().end_effector.links) {
    const int l = model.GetLink(name, "end_effector.links");
    const std::vector<int> moving = model.QIndicesMoving(l);
    HandShape base;
    for (std::size_t i = 0; i < hj.fingers.size(); ++i) {
      if (!Contains(moving, hj.fingers[i].q)) continue;
      IMAP_CHECK_ARG(base.finger < 0, fmt::format("robot '{}': hand link '{}' is moved by two finger joints",
                                                  model.name(), name));
      base.finger = static_cast<int>(i);
      // The chain link carrying it: its nearest chain joint above.
      int j = links[static_cast<std::size_t>(l)].parent_joint;
      while (j >= 0 && !Contains(chains[i], j)) {
        j = links[static_cast<std::size_t>(joints[static_cast<std::size_t>(j)].parent_link)].parent_joint;
      }
      IMAP_CHECK_ARG(j >= 0, fmt::format("robot '{}': hand link '{}' is moved by finger joint '{}' but is not on "
                                         "its chain", model.name(), name, hand.fingers[i].name));
      base.link = static_cast<int>(std::find(chains[i].begin(), chains[i].end(), j) - chains[i].begin());
    }
    if (base.finger < 0) find_spread(l, fmt::format("hand link '{}'", name), base.spread_sign, base.p_HS);
    const auto& collisions = links[static_cast<std::size_t>(l)].collisions;
    for (int s = 0; s < static_cast<int>(collisions.size()); ++s) {
      if (base.finger >= 0 && tips[static_cast<std::size_t>(base.finger)].link == l &&
          tips[static_cast<std::size_t>(base.finger)].shape == s) {
        continue;
      }
      const robot::CollisionShape& c = collisions[static_cast<std::size_t>(s)];
      Isometry3d X_LS;
      HandShape hs = ToHandShape(c, model.name(), name, X_LS);
      hs.finger = base.finger;
      hs.link = base.link;
      hs.spread_sign = base.spread_sign;
      hs.p_HS = base.p_HS;
      hs.X_HS_open = X_TW * data.X_WL[static_cast<std::size_t>(l)] * X_LS;
      hand.shapes.push_back(hs);
      sources.push_back({l, X_LS});
    }
  }
  IMAP_CHECK_ARG(static_cast<int>(hand.shapes.size() + hand.fingers.size()) <= HandBody::kMaxPrimitives,
                 fmt::format("robot '{}': the hand has {} collision shapes, at most {} are modelled", model.name(),
                             hand.shapes.size() + hand.fingers.size(), HandBody::kMaxPrimitives));

  // The fit must be the robot, at sampled finger and spread values.
  const double spreads[] = {hand.spread_min, 0.5 * (hand.spread_min + hand.spread_max), hand.spread_max};
  for (const double a : {0.0, 0.3, 0.7, 1.0}) {
    for (const double spread : spreads) {
      Eigen::VectorXd q = q0;
      for (const RobotFingerJoint& f : hj.fingers) q[f.q] = f.open + a * (f.closed - f.open);
      if (hj.spread_q >= 0) q[hj.spread_q] = spread;
      robot::CalcForwardKinematics(model, q, data);
      const Isometry3d X_T = robot::CalcToolPose(model, data).inverse();
      std::vector<double> theta(hand.fingers.size());
      for (std::size_t i = 0; i < hand.fingers.size(); ++i) {
        const RobotFingerJoint& f = hj.fingers[i];
        theta[i] = (f.closed > f.open ? 1.0 : -1.0) * q[f.q];
        const robot::CollisionShape& c =
            links[static_cast<std::size_t>(tips[i].link)].collisions[static_cast<std::size_t>(tips[i].shape)];
        const Vector3d robot_tip = X_T * (data.X_WL[static_cast<std::size_t>(tips[i].link)] * c.X_LG).translation();
        const double err = (CalcFingertip(hand.fingers[i], theta[i], spread) - robot_tip).norm();
        IMAP_CHECK_ARG(err <= kFitTolerance,
                       fmt::format("robot '{}': finger '{}' is not a planar coupled chain (the fitted fingertip is "
                                   "{:.3g} m from the robot's)",
                                   model.name(), hand.fingers[i].name, err));
      }
      for (std::size_t s = 0; s < hand.shapes.size(); ++s) {
        const HandShape& hs = hand.shapes[s];
        const Isometry3d robot_pose = X_T * data.X_WL[static_cast<std::size_t>(sources[s].link)] * sources[s].X_LS;
        const Isometry3d fit_pose =
            CalcHandShapePose(hand, hs, hs.finger >= 0 ? theta[static_cast<std::size_t>(hs.finger)] : 0.0, spread);
        const double err = (robot_pose.translation() - fit_pose.translation()).norm() +
                           0.1 * (robot_pose.linear() - fit_pose.linear()).norm();
        IMAP_CHECK_ARG(err <= kFitTolerance,
                       fmt::format("robot '{}': a shape of hand link '{}' does not follow the fitted fingers ({:.3g})",
                                   model.name(), links[static_cast<std::size_t>(sources[s].link)].name, err));
      }
    }
  }
  return hand;
}

}  // namespace imap::grasp
