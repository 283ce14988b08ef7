#include "core/grasp/nonconvex_planner.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

#include "core/common/check.h"
#include "core/geometry/mass_properties.h"

namespace imap::grasp {

using Clock = std::chrono::steady_clock;

namespace {

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

void CheckNode(const decomposition::DecompositionResult& d, int node) {
  IMAP_CHECK_ARG(node >= 0 && node < static_cast<int>(d.tree.size()),
                 fmt::format("decomposition node {} out of range [0, {})", node, d.tree.size()));
}

void AppendLeaves(const decomposition::DecompositionResult& d, int node, geometry::Mesh& out) {
  const decomposition::TreeNode& n = d.tree[static_cast<std::size_t>(node)];
  if (n.part >= 0) {
    out.Append(d.parts[static_cast<std::size_t>(n.part)].mesh);
    return;
  }
  for (int c : n.children) AppendLeaves(d, c, out);
}

/// The component's candidate frames: its own inertial axes and extent.
std::vector<GraspFrame> ComponentFrames(const geometry::Mesh& component, const GraspFrameOptions& options) {
  const geometry::MassProperties mass = geometry::CalcMassProperties(component);
  return GenerateGraspFrames(component, mass, options);
}

/// Plans on one component; records the attempt.
GraspPlanResult PlanOnComponent(const GraspObject& whole, const decomposition::DecompositionResult& d, int node,
                                const HandModel& hand, const GraspPlannerOptions& options,
                                const GraspCollisionWorld* world, const StopToken& stop, const GraspFilter& filter,
                                std::vector<ComponentAttempt>& attempts) {
  const auto t0 = Clock::now();
  ComponentAttempt a;
  a.node = node;
  GraspPlanResult r;
  if (node == 0) {
    a.num_triangles = whole.mesh.num_triangles();
    a.volume = whole.mass.volume;
    r = PlanGrasps(whole, hand, options, world, stop, filter);
  } else {
    const geometry::Mesh component = ComponentMesh(d, node);
    a.num_triangles = component.num_triangles();
    a.volume = d.tree[static_cast<std::size_t>(node)].volume;
    r = PlanGraspsOnFrames(whole, hand, options, ComponentFrames(component, options.frames), world, stop, filter);
  }
  a.grasps = static_cast<int>(r.grasps.size());
  a.evaluated = r.stats.evaluated;
  a.ms = Ms(t0, Clock::now());
  attempts.push_back(a);
  return r;
}

/// IAD per-axis trees (fig. 4.5) hang one whole copy of the object per partition below the
/// root: such a node's children are alternatives, not components of one another.
bool ChildrenArePartitions(const decomposition::DecompositionResult& d, int node) {
  const decomposition::TreeNode& n = d.tree[static_cast<std::size_t>(node)];
  for (int c : n.children) {
    if (d.tree[static_cast<std::size_t>(c)].partition != d.tree[static_cast<std::size_t>(n.children[0])].partition) {
      return true;
    }
  }
  return false;
}

bool BetterGrasp(const Grasp& a, const Grasp& b) {
  if (a.quality.total != b.quality.total) return a.quality.total > b.quality.total;
  return a.candidate < b.candidate;
}

}  // namespace

const char* ToString(DecompositionStrategy strategy) {
  return strategy == DecompositionStrategy::kComplete ? "complete" : "iterative";
}

geometry::Mesh ComponentMesh(const decomposition::DecompositionResult& decomposition, int node) {
  CheckNode(decomposition, node);
  geometry::Mesh mesh;
  AppendLeaves(decomposition, node, mesh);
  return mesh;
}

NonConvexGraspResult PlanNonConvexGrasps(const GraspObject& whole,
                                         const decomposition::DecompositionResult& decomposition,
                                         const HandModel& hand, const NonConvexOptions& options,
                                         const GraspCollisionWorld* world, const StopToken& stop,
                                         const GraspFilter& filter) {
  IMAP_CHECK_ARG(!decomposition.tree.empty(), "decomposition has no tree");
  IMAP_CHECK_ARG(options.grasp.max_grasps >= 1,
                 fmt::format("max_grasps must be >= 1, got {}", options.grasp.max_grasps));
  NonConvexGraspResult result;
  result.torque_scale = 1.0 / whole.mass.max_radius;

  std::vector<int> order;
  if (options.try_whole_first) order.push_back(0);
  if (options.strategy == DecompositionStrategy::kIterative) {
    for (int n = 1; n < static_cast<int>(decomposition.tree.size()); ++n) {
      const int parent = decomposition.tree[static_cast<std::size_t>(n)].parent;
      if (parent >= 0 && ChildrenArePartitions(decomposition, parent)) continue;  // a whole copy
      order.push_back(n);
    }
  } else {
    for (const decomposition::Part& p : decomposition.parts) order.push_back(p.node);
  }
  if (order.empty()) order.push_back(0);  // nothing was cut: the object is its only component

  std::vector<std::pair<Grasp, int>> found;
  for (int node : order) {
    if (stop.stop_requested()) break;
    GraspPlannerOptions o = options.grasp;
    if (options.strategy == DecompositionStrategy::kIterative) {
      o.max_grasps = options.grasp.max_grasps - static_cast<int>(found.size());
    }
    GraspPlanResult r = PlanOnComponent(whole, decomposition, node, hand, o, world, stop, filter, result.attempts);
    for (Grasp& g : r.grasps) found.emplace_back(std::move(g), node);
    if (options.strategy == DecompositionStrategy::kIterative &&
        static_cast<int>(found.size()) >= options.grasp.max_grasps) {
      break;
    }
  }
  std::stable_sort(found.begin(), found.end(),
                   [](const auto& a, const auto& b) { return BetterGrasp(a.first, b.first); });
  if (static_cast<int>(found.size()) > options.grasp.max_grasps) found.resize(options.grasp.max_grasps);
  for (auto& [g, node] : found) {
    result.grasps.push_back(std::move(g));
    result.grasp_node.push_back(node);
  }
  if (!result.grasps.empty()) {
    result.status = GraspPlanStatus::kOk;
  } else if (stop.stop_requested()) {
    result.status = GraspPlanStatus::kStopped;
    result.reason = std::string(ToString(stop.reason()));
  } else {
    result.reason = fmt::format("no force-closure, collision-free grasp on any of {} components tried",
                                result.attempts.size());
  }
  return result;
}

DoubleGraspResult PlanDoubleGrasps(const GraspObject& whole, const decomposition::DecompositionResult& decomposition,
                                   const HandModel& first, const HandModel& second,
                                   const DoubleGraspOptions& options, const GraspCollisionWorld* world,
                                   const StopToken& stop, const GraspFilter& first_filter,
                                   const GraspFilter& second_filter, const GraspPairFilter& pair_filter) {
  IMAP_CHECK_ARG(options.max_tries >= 1, fmt::format("max_tries must be >= 1, got {}", options.max_tries));
  IMAP_CHECK_ARG(!decomposition.tree.empty(), "decomposition has no tree");
  DoubleGraspResult result;
  bool exhausted = true;
  for (int n = 0; n < static_cast<int>(decomposition.tree.size()); ++n) {
    const decomposition::TreeNode& cut = decomposition.tree[static_cast<std::size_t>(n)];
    if (cut.children.size() < 2 || ChildrenArePartitions(decomposition, n)) continue;
    if (result.tries >= options.max_tries || stop.stop_requested()) {
      exhausted = false;
      break;
    }
    ++result.tries;
    // Every ordered pair of distinct children: the first hand on one, the second on the other.
    std::optional<DoubleGrasp> best;
    for (int a : cut.children) {
      for (int b : cut.children) {
        if (a == b) continue;
        const GraspPlanResult g1 =
            PlanOnComponent(whole, decomposition, a, first, options.grasp, world, stop, first_filter, result.attempts);
        if (g1.grasps.empty()) continue;
        const GraspPlanResult g2 = PlanOnComponent(whole, decomposition, b, second, options.grasp, world, stop,
                                                   second_filter, result.attempts);
        for (const Grasp& x : g1.grasps) {
          for (const Grasp& y : g2.grasps) {
            const double q = std::min(x.quality.total, y.quality.total);
            if (best && q <= best->quality) continue;  // cannot improve: skip the collision tests
            ++result.pairs_checked;
            if (HandBodiesIntersect(x.body, y.body)) {
              ++result.pairs_colliding;
              continue;
            }
            if (pair_filter && !pair_filter(x, y)) continue;
            best = DoubleGrasp{x, y, a, b, q};
          }
        }
      }
    }
    if (best) {
      result.grasp = std::move(best);
      result.status = GraspPlanStatus::kOk;
      return result;
    }
  }
  if (stop.stop_requested()) {
    result.status = GraspPlanStatus::kStopped;
    result.reason = std::string(ToString(stop.reason()));
  } else if (result.tries == 0) {
    result.reason = "the decomposition made no cut: a double grasp needs two components";
  } else {
    result.reason = fmt::format("no pair of collision-free grasps on two components after {} cuts ({}; {} pairs "
                                "tested, {} with intersecting hands)",
                                result.tries, exhausted ? "decomposition exhausted" : "try limit reached",
                                result.pairs_checked, result.pairs_colliding);
  }
  return result;
}

}  // namespace imap::grasp
