#include "core/grasp/fingertips.h"

#include <algorithm>
#include <limits>

namespace imap::grasp {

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
