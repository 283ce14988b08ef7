#include "core/tasks/regrasp.h"

#include <fmt/format.h>

#include <deque>
#include <optional>

#include "core/common/check.h"
#include "core/common/rng.h"

namespace imap::tasks {

int RegraspResult::intermediate_placements() const {
  int n = 0;
  for (const RegraspStep& s : steps) {
    if (s.move == RegraspMove::kTransfer && s.placement >= 2) ++n;
  }
  return n;
}

RegraspResult PlanRegrasp(const scene::SceneModel& scene, const scene::SceneState& state, const RegraspProblem& problem,
                          HoldingData& data, const RegraspOptions& options, const StopToken& stop) {
  IMAP_CHECK_ARG(!problem.grasps.empty(), "PlanRegrasp: problem.grasps is empty");
  IMAP_CHECK_ARG(
      problem.object >= 0 && problem.object < static_cast<int>(scene.objects().size()),
      fmt::format("PlanRegrasp: object index {} out of range [0, {})", problem.object, scene.objects().size()));
  const int G = static_cast<int>(problem.grasps.size());
  const int P = 2 + static_cast<int>(problem.intermediate.size());
  auto pose_of = [&](int p) -> ObjectPose {
    if (p == 0) return problem.pick;
    if (p == 1) return problem.place;
    const Placement& pl = problem.intermediate[static_cast<std::size_t>(p - 2)];
    return {pl.X_WO, pl.support};
  };

  RegraspResult result;
  // Node (p, g) -> holding configuration, evaluated once.
  enum class Known : char { kUnknown, kValid, kInvalid };
  std::vector<Known> known(static_cast<std::size_t>(P * G), Known::kUnknown);
  std::vector<Eigen::VectorXd> config(static_cast<std::size_t>(P * G));
  HoldingOptions holding = options.holding;
  holding.stop = stop;
  bool stopped = false;
  auto valid = [&](int p, int g) {
    const std::size_t k = static_cast<std::size_t>(p * G + g);
    if (known[k] == Known::kUnknown) {
      if (stop.stop_requested()) {
        stopped = true;
        return false;
      }
      Rng rng(Rng::Derive(options.seed, k));
      const ObjectPose pose = pose_of(p);
      const HoldingResult h =
          FindHoldingConfiguration(scene, state, problem.object, problem.grasps[static_cast<std::size_t>(g)], pose.X_WO,
                                   SupportBody(scene, pose.support), data, rng, holding);
      ++result.nodes_tested;
      if (h.status.ok()) {
        ++result.nodes_valid;
        known[k] = Known::kValid;
        config[k] = h.q;
      } else if (h.status.flag == Flag::kStopped) {
        stopped = true;  // left unknown: a stop is no verdict
        return false;
      } else {
        known[k] = Known::kInvalid;
      }
    }
    return known[k] == Known::kValid;
  };

  // Breadth-first search; sources are the pick nodes, the goal any place node.
  std::vector<int> parent(static_cast<std::size_t>(P * G), -2);  // -2 unseen, -1 source
  std::vector<RegraspMove> how(static_cast<std::size_t>(P * G), RegraspMove::kStart);
  std::deque<int> queue;
  bool any_pick = false;
  for (int g = 0; g < G; ++g) {
    if (valid(0, g)) {
      parent[static_cast<std::size_t>(g)] = -1;
      queue.push_back(g);
      any_pick = true;
    }
  }
  std::optional<int> goal;
  while (!queue.empty() && !goal && !stopped) {
    const int node = queue.front();
    queue.pop_front();
    const int p = node / G;
    const int g = node % G;
    auto visit = [&](int np, int ng, RegraspMove move) {
      const int n = np * G + ng;
      if (goal || parent[static_cast<std::size_t>(n)] != -2 || !valid(np, ng)) return;
      parent[static_cast<std::size_t>(n)] = node;
      how[static_cast<std::size_t>(n)] = move;
      if (np == 1) {
        goal = n;
      } else {
        queue.push_back(n);
      }
    };
    // Transfer with the same grasp: the place pose first, then the intermediate placements.
    for (int np = 1; np < P && !goal; ++np) {
      if (np != p) visit(np, g, RegraspMove::kTransfer);
    }
    // Transit: regrasp while the object rests at p.
    for (int ng = 0; ng < G && !goal; ++ng) {
      if (ng != g) visit(p, ng, RegraspMove::kTransit);
    }
  }

  if (goal) {
    std::vector<int> chain;
    for (int n = *goal; n >= 0; n = parent[static_cast<std::size_t>(n)]) chain.push_back(n);
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const int n = *it;
      RegraspStep s;
      s.move = how[static_cast<std::size_t>(n)];
      s.placement = n / G;
      s.grasp = n % G;
      const ObjectPose pose = pose_of(s.placement);
      s.X_WO = pose.X_WO;
      s.support = pose.support;
      s.q = config[static_cast<std::size_t>(n)];
      result.steps.push_back(std::move(s));
    }
    return result;
  }
  if (stopped) {
    result.status = {Flag::kStopped, std::string(ToString(stop.reason()))};
    return result;
  }
  if (!any_pick) {
    result.status = {Flag::kUnreachable, fmt::format("none of the {} grasps can hold the object at the pick pose", G)};
    return result;
  }
  bool any_place = false;
  for (int g = 0; g < G && !any_place && !stopped; ++g) any_place = valid(1, g);
  if (!any_place) {
    result.status = {Flag::kUnreachable, fmt::format("none of the {} grasps can hold the object at the place pose", G)};
    return result;
  }
  result.status = {Flag::kNoSolution,
                   fmt::format("no regrasp sequence through {} intermediate placements and {} grasps ({} of {} "
                               "nodes valid)",
                               problem.intermediate.size(), G, result.nodes_valid, result.nodes_tested)};
  return result;
}

}  // namespace imap::tasks
