#include "core/tasks/compatibility.h"

#include "core/common/rng.h"

namespace imap::tasks {

CompatibilityResult CheckCompatibility(const scene::SceneModel& scene, const scene::SceneState& state, int object,
                                       const HeldGrasp& grasp, const ObjectPose& pick, const ObjectPose& place,
                                       HoldingData& data, const CompatibilityOptions& options) {
  CompatibilityResult result;
  Rng rng_pick(Rng::Derive(options.seed, 0));
  const HoldingResult at_pick = FindHoldingConfiguration(
      scene, state, object, grasp, pick.X_WO, SupportBody(scene, pick.support), data, rng_pick, options.holding);
  if (!at_pick.status.ok()) {
    result.status = {at_pick.status.flag, "at the pick pose: " + at_pick.status.reason};
    result.failed = FailedPose::kPick;
    return result;
  }
  result.q_pick = at_pick.q;
  Rng rng_place(Rng::Derive(options.seed, 1));
  const HoldingResult at_place = FindHoldingConfiguration(
      scene, state, object, grasp, place.X_WO, SupportBody(scene, place.support), data, rng_place, options.holding);
  if (!at_place.status.ok()) {
    result.status = {at_place.status.flag, "at the place pose: " + at_place.status.reason};
    result.failed = FailedPose::kPlace;
    return result;
  }
  result.q_place = at_place.q;
  return result;
}

}  // namespace imap::tasks
