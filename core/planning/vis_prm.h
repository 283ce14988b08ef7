#pragma once
/// @file
/// Visibility-PRM as an OMPL planner (thesis 1.1.2, algorithm 2; Simeon, Laumond, Nissoux,
/// "Visibility-based probabilistic roadmaps for motion planning", Advanced Robotics 2000).
/// The start and goal are the first guards; guards and connectors are added until the start
/// and goal share a component, M consecutive samples added no guard (coverage probably
/// > 1 - 1/M: the query then fails) or the termination condition fires. The path is the
/// shortest one in the roadmap (A*).
///
/// Parameters (OMPL names): "max_failures" (M, [1, 100000]), "max_nodes".

#include <memory>
#include <ompl/base/Planner.h>

#include "core/planning/roadmap_graph.h"
#include "core/planning/robot_space.h"
#include "core/planning/validity.h"

namespace imap::planning {

/// OMPL planner running GrowVisibilityPrm. The RobotSpace and RobotValidity must outlive it and
/// be the ones `si` was made from (MakeSpaceInformation).
class VisibilityPrm : public ompl::base::Planner {
 public:
  VisibilityPrm(const ompl::base::SpaceInformationPtr& si, const RobotSpace& space, const RobotValidity& validity,
                std::uint64_t seed);
  ~VisibilityPrm() override;

  ompl::base::PlannerStatus solve(const ompl::base::PlannerTerminationCondition& ptc) override;
  void clear() override;
  void getPlannerData(ompl::base::PlannerData& data) const override;

  const VisPrmParams& vis_params() const { return vis_params_; }
  void set_vis_params(const VisPrmParams& p) { vis_params_ = p; }
  const RoadmapGraph& graph() const { return graph_; }
  /// Statistics of the last solve.
  const GrowStats& stats() const { return stats_; }

 private:
  const RobotSpace& robot_space_;
  const RobotValidity& validity_;
  std::uint64_t seed_;
  VisPrmParams vis_params_;
  RoadmapGraph graph_;
  GrowStats stats_;
};

}  // namespace imap::planning
