#include "core/grasp/robot_double_grasp.h"

#include <fmt/format.h>

#include "core/common/check.h"
#include "core/scene/collision_checker.h"

namespace imap::grasp {

RobotDoubleGraspResult PlanRobotDoubleGrasps(const scene::SceneModel& scene, const scene::SceneState& state,
                                             int first, int second, const SceneGraspTarget& target,
                                             const decomposition::DecompositionResult& decomposition,
                                             const DoubleGraspOptions& options, const StopToken& stop) {
  const int n = static_cast<int>(scene.robots().size());
  IMAP_CHECK_ARG(first >= 0 && first < n && second >= 0 && second < n,
                 fmt::format("robot indices {} and {} must be in [0, {})", first, second, n));
  IMAP_CHECK_ARG(first != second, "a double grasp needs two different robots");
  RobotGraspStage stage1(scene, state, first, target, options.grasp, stop);
  RobotGraspStage stage2(scene, state, second, target, options.grasp, stop);
  RobotDoubleGraspResult result;
  scene::CollisionData cdata(scene);
  scene::SceneState both = state;
  scene::CollisionFilter robots_only;
  robots_only.self = false;
  robots_only.environment = false;
  robots_only.objects = false;
  robots_only.attached = false;
  const GraspPairFilter robots_apart = [&](const Grasp& a, const Grasp& b) {
    const RobotGrasp* ra = stage1.Find(a);
    const RobotGrasp* rb = stage2.Find(b);
    if (!ra || !rb) return false;
    both.q[static_cast<std::size_t>(second)] = rb->q;
    if (scene::IsInCollision(scene, both, first, ra->q, cdata, robots_only)) {
      ++result.robots_colliding;
      return false;
    }
    return true;
  };
  result.hands = PlanDoubleGrasps(*target.grasp_object, decomposition, stage1.hand(), stage2.hand(), options,
                                  target.world.get(), stop, stage1.filter(), stage2.filter(), robots_apart);
  result.first_stats = stage1.stats();
  result.second_stats = stage2.stats();
  result.status = result.hands.status;
  result.reason = result.hands.reason;
  if (result.hands.grasp) {
    const DoubleGrasp& d = *result.hands.grasp;
    result.grasp = RobotDoubleGrasp{*stage1.Find(d.first), *stage2.Find(d.second), d.first_node, d.second_node,
                                    d.quality};
  } else if (result.status == GraspPlanStatus::kNoGrasp && result.robots_colliding > 0) {
    result.reason += fmt::format("; {} pairs had the two robots colliding", result.robots_colliding);
  }
  return result;
}

}  // namespace imap::grasp
