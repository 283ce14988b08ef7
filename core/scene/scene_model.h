#pragma once
/// @file
/// The immutable scene: environment bodies, movable objects, supports, named places and
/// robots, each with a pose, plus the static environment's FCL broad phase. Shared read-only
/// by every worker (std::shared_ptr<const SceneModel>); what changes per query (object poses,
/// attachments, other robots' configurations) lives in SceneState (collision_checker.h).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/robot/robot_model.h"
#include "core/scene/collision_geometry.h"
#include "core/scene/self_collision.h"

namespace fcl {
template <typename S>
class DynamicAABBTreeCollisionManager;
template <typename S>
class CollisionObject;
}  // namespace fcl

namespace imap::scene {

/// A rigid body: static environment (walls, furniture) or a movable object.
struct Body {
  std::string name;
  /// Pose of the body frame B in W (for movable objects: the start pose).
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  /// Collision shapes in B.
  std::vector<PlacedGeometry> shapes;
  /// The body's surface as one triangle mesh in B (grasp planning, display).
  std::shared_ptr<const geometry::Mesh> mesh;
  /// Where the geometry came from ("primitive box", "shape mug", "mesh objects/x.obj").
  std::string source;
};

/// A surface objects can stand on: a convex or simple polygon in the horizontal plane z = height.
struct Support {
  std::string name;
  std::vector<Eigen::Vector2d> polygon_W;  ///< counter-clockwise vertices (x, y) in W [m]
  double height = 0.0;                     ///< z of the surface in W [m]
  std::string body;                        ///< environment body carrying it (may be empty)

  /// True when (x, y) is inside the polygon (boundary included).
  bool Contains(const Eigen::Vector2d& p_W) const;
};

/// The support on top of `body` (at its pose X_WB): the top face of its highest upright box
/// shape, `body` named as its carrier (the name is left for the caller to set); nullopt when
/// the body has no upright box.
std::optional<Support> SupportOnTopOf(const Body& body);

/// A named pose in the world, optionally on a support.
struct Place {
  std::string name;
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  std::string support;
};

/// A robot in the scene.
struct RobotInstance {
  std::string name;
  std::shared_ptr<const RobotCollisionModel> collision;  ///< model + link geometry + ACM
  Eigen::Isometry3d X_WM = Eigen::Isometry3d::Identity(); ///< mount (the base's world frame)
  Eigen::VectorXd q_start;                               ///< start configuration
  const robot::RobotModel& model() const { return *collision->robot; }
};

/// Immutable scene, built once (LoadScene in scene_file.h, or the constructor).
class SceneModel {
 public:
  /// Builds the broad phase over the environment bodies. Names must be unique within each
  /// kind; throws imap::InvalidArgument naming the duplicate.
  SceneModel(std::string name, std::vector<Body> environment, std::vector<Body> objects,
             std::vector<Support> supports, std::vector<Place> places, std::vector<RobotInstance> robots);
  ~SceneModel();
  SceneModel(const SceneModel&) = delete;
  SceneModel& operator=(const SceneModel&) = delete;

  const std::string& name() const { return name_; }
  const std::vector<Body>& environment() const { return environment_; }
  const std::vector<Body>& objects() const { return objects_; }
  const std::vector<Support>& supports() const { return supports_; }
  const std::vector<Place>& places() const { return places_; }
  const std::vector<RobotInstance>& robots() const { return robots_; }

  std::optional<int> FindObject(const std::string& n) const;
  std::optional<int> FindEnvironmentBody(const std::string& n) const;
  std::optional<int> FindSupport(const std::string& n) const;
  std::optional<int> FindPlace(const std::string& n) const;
  std::optional<int> FindRobot(const std::string& n) const;
  /// As Find*, throwing imap::InvalidArgument "scene 'x' has no robot named 'y'".
  int GetObject(const std::string& n) const;
  int GetRobot(const std::string& n) const;

  /// Broad phase over the environment (read-only; its collide/distance are const).
  const fcl::DynamicAABBTreeCollisionManager<double>& environment_manager() const { return *env_manager_; }
  /// Index into environment() of a CollisionObject registered in environment_manager().
  static int EnvironmentBodyOf(const fcl::CollisionObject<double>& object);

 private:
  std::string name_;
  std::vector<Body> environment_;
  std::vector<Body> objects_;
  std::vector<Support> supports_;
  std::vector<Place> places_;
  std::vector<RobotInstance> robots_;
  std::vector<std::unique_ptr<fcl::CollisionObject<double>>> env_objects_;
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManager<double>> env_manager_;
  std::unique_ptr<int[]> env_body_index_;  ///< per env object; its address is the FCL user data
};

}  // namespace imap::scene
