#pragma once
/// @file
/// Whole-robot collision queries in a scene (thesis 3.4.2: a grasp is kept only if the whole
/// robot reaching it is collision-free; 2.3.1: a grasped object becomes part of the robot).
///
/// SceneModel is shared; SceneState (what changed since the scene was loaded: object poses,
/// attachments, robots' configurations) and CollisionData (FCL objects with per-thread poses,
/// FK scratch) belong to one thread. Queries never allocate after CollisionData is built,
/// except FindCollisions' result strings.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/robot/kinematics.h"
#include "core/scene/scene_model.h"

namespace imap::scene {

/// A movable object rigidly attached to a robot link (the grasped object).
struct Attachment {
  int object = -1;
  int robot = -1;
  int link = -1;
  Eigen::Isometry3d X_LO = Eigen::Isometry3d::Identity();  ///< object frame O in the link frame L
};

/// The mutable part of a world: start values from the SceneModel, then changed by the caller.
struct SceneState {
  explicit SceneState(const SceneModel& scene);
  std::vector<Eigen::Isometry3d> X_WO;  ///< per movable object (ignored while attached)
  std::vector<Eigen::VectorXd> q;       ///< per robot: its current configuration
  std::vector<Attachment> attachments;
};

/// Attaches `object` to `link` of `robot` with X_LO. Throws imap::InvalidArgument for bad
/// indices, an unknown link or an object already attached.
void Attach(const SceneModel& scene, SceneState& state, int object, int robot, const std::string& link,
            const Eigen::Isometry3d& X_LO);
/// Attaches keeping the object where it is now: X_LO = X_WL(state.q[robot])^-1 * X_WO.
void AttachInPlace(const SceneModel& scene, SceneState& state, int object, int robot, const std::string& link);
/// Detaches `object`, leaving it at its current world pose (state.X_WO updated).
/// Throws imap::InvalidArgument when it is not attached.
void Detach(const SceneModel& scene, SceneState& state, int object);
/// Current world pose of `object` (following its attachment if any).
Eigen::Isometry3d CalcObjectPose(const SceneModel& scene, const SceneState& state, int object);

/// Which parts of a collision query run.
struct CollisionFilter {
  bool self = true;         ///< robot links against each other (allowed-collision matrix applies)
  bool environment = true;  ///< robot (and attached objects) against environment bodies
  bool objects = true;      ///< robot (and attached objects) against movable objects
  bool other_robots = true; ///< against the other robots at their state configurations
  bool attached = true;     ///< include objects attached to the robot
  /// When non-empty, only these links of the robot are tested: self pairs with at least
  /// one of them, and these links against the world (e.g. the fingers while they close).
  std::span<const int> links;
};

/// Per-thread FCL objects and FK scratch for one SceneModel. Not thread-safe; one per thread.
/// It remembers what the last queries computed, so that a query only redoes what changed:
/// forward kinematics of the joints whose value (or parent link's pose) changed, revolute
/// rotations only at new values, shapes only of links and objects whose pose changed, and, for a
/// query with CollisionFilter::links, shapes only of the tested links and their self-pair
/// partners. Answers are those of a fresh CollisionData.
class CollisionData {
 public:
  explicit CollisionData(const SceneModel& scene);
  ~CollisionData();
  CollisionData(const CollisionData&) = delete;
  CollisionData& operator=(const CollisionData&) = delete;

  /// FK scratch of robot r (valid after a query: link and joint poses at the queried
  /// configuration, as robot::CalcForwardKinematics gives them). Read it, never write it: the
  /// next query's forward kinematics continues from it.
  robot::RobotData& robot_data(int r) { return robot_data_[static_cast<std::size_t>(r)]; }

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::vector<robot::RobotData> robot_data_;
  std::unique_ptr<Impl> impl_;
};

/// True when robot `robot` at configuration q (its own state.q entry is ignored) is in
/// collision with itself, the environment, movable objects, the other robots or through an
/// attached object, as selected by `filter`. Stops at the first contact.
/// Throws imap::InvalidArgument for a bad robot index or configuration.
bool IsInCollision(const SceneModel& scene, const SceneState& state, int robot, const Eigen::VectorXd& q,
                   CollisionData& data, const CollisionFilter& filter = {});

/// A colliding pair, each side named "<robot>/<link>", "environment/<body>", "object/<name>".
struct CollisionPair {
  std::string a;
  std::string b;
};

/// Every colliding pair (up to max_pairs) for error messages; same inputs as IsInCollision.
std::vector<CollisionPair> FindCollisions(const SceneModel& scene, const SceneState& state, int robot,
                                          const Eigen::VectorXd& q, CollisionData& data,
                                          const CollisionFilter& filter = {}, int max_pairs = 64);

/// Nearest obstacle to the robot (environment, movable objects, other robots; not self).
struct Clearance {
  double distance = std::numeric_limits<double>::infinity();  ///< [m]; <= 0 in contact
  std::string robot_part;  ///< "<robot>/<link>" or "object/<name>" for an attached object
  std::string obstacle;
  Eigen::Vector3d p_W_robot = Eigen::Vector3d::Zero();     ///< nearest point on the robot
  Eigen::Vector3d p_W_obstacle = Eigen::Vector3d::Zero();  ///< nearest point on the obstacle
};

/// Distance from robot `robot` at q to the nearest obstacle selected by `filter`.
Clearance CalcClearance(const SceneModel& scene, const SceneState& state, int robot, const Eigen::VectorXd& q,
                        CollisionData& data, const CollisionFilter& filter = {});

/// True when movable `object` at X_WO touches an environment body other than `ignore_body`
/// (e.g. the support it stands on; -1 for none), another movable object or a robot at its state
/// configuration. For checking placements.
bool IsObjectInCollision(const SceneModel& scene, const SceneState& state, int object, const Eigen::Isometry3d& X_WO,
                         CollisionData& data, int ignore_body = -1);

}  // namespace imap::scene
