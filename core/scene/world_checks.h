#pragma once
/// @file
/// Plausibility checks of a world (a SceneModel with a SceneState): what a supervisor that
/// describes the world as it believes it is should be told instead of failing later — a robot
/// in collision, a joint outside its limits, an object floating above, penetrating or off its
/// support or colliding with something, an attached object not touching the hand. The checks
/// never throw for a bad world; they describe it.

#include <string>
#include <vector>

#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"

namespace imap::scene {

/// One finding. `kind` is one of "robot_in_collision", "joint_outside_limits",
/// "object_floating", "object_penetrating", "object_off_support", "object_in_collision",
/// "attached_not_touching"; `message` says it in words, naming the bodies as FindCollisions
/// does ("jido/arm_link_3 - environment/table, depth 3.0 mm").
struct WorldWarning {
  std::string kind;
  std::string message;
};

/// Tolerances of CheckWorld [m].
struct WorldCheckOptions {
  /// An object's lowest point within this of its support's height rests on it.
  double support_tolerance = 0.005;
  /// An attached object farther than this from every link of the holding hand (the link and
  /// the links below it) is not touching it.
  double attach_tolerance = 0.01;
  /// Pairs reported per robot at most.
  int max_pairs = 8;
};

/// Which parts CheckWorld looks at. A robot in scope is checked whole (limits, collisions
/// with everything); an object in scope is checked against its support, the environment, the
/// other free objects and the robots not in scope, and its attachment. An empty list means
/// all unless `exact`.
struct WorldCheckScope {
  std::vector<int> robots;   ///< scene robot indices
  std::vector<int> objects;  ///< scene object indices (attached or not)
  /// True for "only what is listed": an empty list then means none, not all.
  bool exact = false;
};

/// The warnings of `state` in `scene`, robots first (limits, then collisions with everything:
/// itself, the environment, the objects, the other robots, through what it holds), then the
/// objects not attached (support, collisions with the environment and the other free objects),
/// then the attachments. A pair between two robots or two objects is reported once.
/// Deterministic order. Throws imap::InvalidArgument only for a state of another scene (sizes).
std::vector<WorldWarning> CheckWorld(const SceneModel& scene, const SceneState& state,
                                     const WorldCheckOptions& options = {}, const WorldCheckScope& scope = {});

/// The colliding pairs of robot `robot` at its state configuration as "a - b, depth D mm"
/// (depth when FCL reports one), for the -32002 start_in_collision message; empty when free.
std::vector<std::string> DescribeRobotCollisions(const SceneModel& scene, const SceneState& state, int robot,
                                                 int max_pairs = 8);

}  // namespace imap::scene
