#include "core/grasp/fingertips.h"

#include <algorithm>
#include <cmath>
#include <variant>
#include <limits>

namespace imap::grasp {

RobotHandJoints FindRobotHandJoints(const robot::RobotModel& model) {
  RobotHandJoints out;
  const robot::EndEffectorDescription& ee = model.description().end_effector;
  auto joint_of_q = [&](int q) {
    for (int j = 0; j < static_cast<int>(model.joints().size()); ++j) {
      if (model.joints()[static_cast<std::size_t>(j)].q_index == q) return j;
    }
    return -1;
  };
  if (const auto* gp = std::get_if<robot::Gripper3Params>(&ee.params)) {
    if (!gp->opening_joint.empty()) {
      if (const auto qi = model.FindQ(gp->opening_joint)) {
        out.fingers.push_back({joint_of_q(*qi), *qi, model.q_upper()[*qi], model.q_lower()[*qi]});
      }
    }
    return out;
  }
  const std::vector<int> tool_q = model.QIndicesMoving(model.GetLink(model.description().tool.link, "tool_frame.link"));
  for (int ji = 0; ji < static_cast<int>(model.joints().size()); ++ji) {
    const robot::Joint& j = model.joints()[static_cast<std::size_t>(ji)];
    if (j.q_index < 0 || j.num_q != 1 || j.mimic_q_index >= 0) continue;
    if (std::find(tool_q.begin(), tool_q.end(), j.q_index) != tool_q.end()) continue;
    const std::string& child = model.links()[static_cast<std::size_t>(j.child_link)].name;
    if (std::find(ee.links.begin(), ee.links.end(), child) == ee.links.end()) continue;
    if (j.name.find("spread") != std::string::npos) {
      out.spread_joint = ji;
      out.spread_q = j.q_index;
      continue;
    }
    const bool lower_is_open = std::abs(j.lower) <= std::abs(j.upper);
    out.fingers.push_back({ji, j.q_index, lower_is_open ? j.lower : j.upper, lower_is_open ? j.upper : j.lower});
  }
  return out;
}

std::vector<RobotFingertip> FindRobotFingertips(const robot::RobotModel& model, std::span<const int> finger_q) {
  std::vector<RobotFingertip> out;
  for (int l = 0; l < model.num_links(); ++l) {
    const std::vector<int> moving = model.QIndicesMoving(l);
    const bool on_finger = std::any_of(finger_q.begin(), finger_q.end(), [&](int q) {
      return std::find(moving.begin(), moving.end(), q) != moving.end();
    });
    if (!on_finger) continue;
    const auto& shapes = model.links()[static_cast<std::size_t>(l)].collisions;
    for (int s = 0; s < static_cast<int>(shapes.size()); ++s) {
      if (shapes[static_cast<std::size_t>(s)].type == robot::ShapeType::kSphere) out.push_back({l, s});
    }
  }
  return out;
}

double CalcFingertipGap(const robot::RobotModel& model, std::span<const RobotFingertip> fingertips,
                        std::span<const Eigen::Isometry3d> X_WL, const Eigen::Isometry3d& X_WO,
                        std::span<const Eigen::Vector3d> tips_O) {
  double worst = 0.0;
  for (const Eigen::Vector3d& t_O : tips_O) {
    const Eigen::Vector3d t_W = X_WO * t_O;
    double best = std::numeric_limits<double>::infinity();
    for (const RobotFingertip& f : fingertips) {
      const auto& shape = model.links()[static_cast<std::size_t>(f.link)].collisions[static_cast<std::size_t>(f.shape)];
      const Eigen::Vector3d c_W = X_WL[static_cast<std::size_t>(f.link)] * shape.X_LG.translation();
      best = std::min(best, (c_W - t_W).norm());
    }
    worst = std::max(worst, best);
  }
  return worst;
}

}  // namespace imap::grasp
