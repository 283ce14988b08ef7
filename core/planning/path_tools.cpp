#include "core/planning/path_tools.h"

#include <cmath>

namespace imap::planning {

namespace ob = ompl::base;
namespace og = ompl::geometric;

void ShortcutPath(og::PathGeometric& path, const RobotValidity& validity, Rng& rng, int attempts,
                  const StopToken& stop) {
  std::vector<ob::State*>& states = path.getStates();
  const ob::SpaceInformationPtr& si = path.getSpaceInformation();
  auto erase_range = [&](std::size_t i, std::size_t j) {  // removes states (i, j)
    for (std::size_t k = i + 1; k < j; ++k) si->freeState(states[k]);
    states.erase(states.begin() + static_cast<std::ptrdiff_t>(i + 1), states.begin() + static_cast<std::ptrdiff_t>(j));
  };
  for (int a = 0; a < attempts && states.size() > 2; ++a) {
    if (stop.stop_requested()) return;
    std::size_t i = rng.UniformIndex(states.size());
    std::size_t j = rng.UniformIndex(states.size());
    if (i > j) std::swap(i, j);
    if (j < i + 2) continue;
    if (validity.CheckMotionCertified(states[i], states[j])) erase_range(i, j);
  }
  // Final pass: drop a waypoint whose neighbours see each other.
  for (std::size_t i = 0; i + 2 < states.size();) {
    if (stop.stop_requested()) return;
    if (validity.CheckMotionCertified(states[i], states[i + 2])) {
      erase_range(i, i + 2);
    } else {
      ++i;
    }
  }
}

bool ValidatePath(const og::PathGeometric& path, const RobotValidity& validity, double resolution, int* bad_segment) {
  if (bad_segment) *bad_segment = -1;
  const std::size_t n = path.getStateCount();
  if (n == 0) return false;
  if (!validity.IsValid(path.getState(0))) {
    if (bad_segment) *bad_segment = 0;
    return false;
  }
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (!validity.CheckMotion(path.getState(i), path.getState(i + 1), resolution)) {
      if (bad_segment) *bad_segment = static_cast<int>(i);
      return false;
    }
  }
  return true;
}

std::vector<Eigen::VectorXd> PathToConfigurations(const og::PathGeometric& path, const RobotSpace& space,
                                                  const Eigen::VectorXd& q_start, const Eigen::VectorXd& q_goal) {
  std::vector<Eigen::VectorXd> out;
  const std::size_t n = path.getStateCount();
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 0) {
      out.push_back(q_start);
      continue;
    }
    if (i + 1 == n) {
      out.push_back(q_goal);
      continue;
    }
    Eigen::VectorXd q = space.q_template();
    space.FromState(path.getState(i), q);
    const Eigen::VectorXd& prev = out.back();
    for (std::size_t k = 0; k < space.planned().size(); ++k) {
      if (space.kinds()[k] != EntryKind::kContinuous) continue;
      const int e = space.planned()[k];
      q[e] = prev[e] + std::remainder(q[e] - prev[e], 2.0 * M_PI);
    }
    out.push_back(std::move(q));
  }
  return out;
}

double CalcPathLength(const og::PathGeometric& path) {
  double length = 0.0;
  for (std::size_t i = 0; i + 1 < path.getStateCount(); ++i)
    length += path.getSpaceInformation()->distance(path.getState(i), path.getState(i + 1));
  return length;
}

}  // namespace imap::planning
