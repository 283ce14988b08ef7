#include "core/planning/vis_prm.h"

#include <ompl/base/PlannerData.h>
#include <ompl/geometric/PathGeometric.h>

namespace imap::planning {

namespace ob = ompl::base;
namespace og = ompl::geometric;

VisibilityPrm::VisibilityPrm(const ob::SpaceInformationPtr& si, const RobotSpace& space,
                             const RobotValidity& validity, std::uint64_t seed)
    : ob::Planner(si, "VisibilityPRM"), robot_space_(space), validity_(validity), seed_(seed), graph_(space) {
  specs_.approximateSolutions = false;
  specs_.optimizingPaths = false;
  Planner::params().declareParam<int>(
      "max_failures", [this](int m) { vis_params_.max_failures = m; }, [this] { return vis_params_.max_failures; });
  Planner::params().declareParam<int>(
      "max_nodes", [this](int m) { vis_params_.max_nodes = m; }, [this] { return vis_params_.max_nodes; });
  Planner::params()["max_failures"].setRangeSuggestion("1:1:100000");
  Planner::params()["max_nodes"].setRangeSuggestion("1:1:1000000");
}

VisibilityPrm::~VisibilityPrm() = default;

void VisibilityPrm::clear() {
  Planner::clear();
  graph_.Clear();
  stats_ = {};
}

ob::PlannerStatus VisibilityPrm::solve(const ob::PlannerTerminationCondition& ptc) {
  checkValidity();
  const ob::State* start = pis_.nextStart();
  const ob::State* goal = pis_.nextGoal(ptc);
  if (start == nullptr || goal == nullptr) return ob::PlannerStatus::INVALID_START;
  graph_.Clear();
  const int s = graph_.AddNode(start, /*guard=*/true);
  const int g = graph_.AddNode(goal, /*guard=*/true);
  // The goal may be visible from the start: then it is a connector-free roadmap of one edge.
  if (validity_.CheckMotion(start, goal)) graph_.AddEdge(s, g);
  SeededStateSampler sampler(robot_space_, seed_);
  const StopTest stop = [&] { return ptc() || graph_.Component(s) == graph_.Component(g); };
  if (graph_.Component(s) != graph_.Component(g)) stats_ = GrowVisibilityPrm(graph_, validity_, sampler, vis_params_, stop);
  const std::vector<int> nodes = FindGraphPath(graph_, s, g);
  if (nodes.empty()) return ptc() ? ob::PlannerStatus::TIMEOUT : ob::PlannerStatus::ABORT;
  auto path = std::make_shared<og::PathGeometric>(si_);
  for (int n : nodes) path->append(graph_.state(n));
  pdef_->addSolutionPath(path, false, 0.0, getName());
  return ob::PlannerStatus::EXACT_SOLUTION;
}

void VisibilityPrm::getPlannerData(ob::PlannerData& data) const {
  Planner::getPlannerData(data);
  for (int i = 0; i < graph_.num_nodes(); ++i) data.addVertex(ob::PlannerDataVertex(graph_.state(i), graph_.is_guard(i) ? 1 : 0));
  for (int e = 0; e < graph_.num_edges(); ++e) {
    data.addEdge(ob::PlannerDataVertex(graph_.state(graph_.edge(e).a)),
                 ob::PlannerDataVertex(graph_.state(graph_.edge(e).b)));
  }
}

}  // namespace imap::planning
