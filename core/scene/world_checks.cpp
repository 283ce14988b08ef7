#include "core/scene/world_checks.h"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <utility>

#include "core/common/check.h"
#include "core/robot/kinematics.h"

namespace imap::scene {

namespace {

/// A shape placed in W.
struct PlacedInWorld {
  FclGeometryPtr geometry;
  Eigen::Isometry3d X_WG;
};

fcl::CollisionObjectd MakeObject(const PlacedInWorld& p) {
  fcl::CollisionObjectd o(std::const_pointer_cast<fcl::CollisionGeometryd>(p.geometry), p.X_WG);
  o.computeAABB();
  return o;
}

/// Largest penetration depth FCL reports between two shape sets [m]; nullopt when they do
/// not touch, 0 when they touch without a depth.
std::optional<double> Penetration(const std::vector<PlacedInWorld>& a, const std::vector<PlacedInWorld>& b) {
  std::optional<double> depth;
  fcl::CollisionRequestd request(1, true);
  for (const PlacedInWorld& pa : a) {
    const fcl::CollisionObjectd oa = MakeObject(pa);
    for (const PlacedInWorld& pb : b) {
      const fcl::CollisionObjectd ob = MakeObject(pb);
      if (!oa.getAABB().overlap(ob.getAABB())) continue;
      fcl::CollisionResultd result;
      if (fcl::collide(&oa, &ob, request, result) == 0) continue;
      const double d = result.numContacts() > 0 ? std::max(0.0, result.getContact(0).penetration_depth) : 0.0;
      depth = std::max(depth.value_or(0.0), d);
    }
  }
  return depth;
}

/// Smallest distance between two shape sets [m] (<= 0 when they touch).
double Distance(const std::vector<PlacedInWorld>& a, const std::vector<PlacedInWorld>& b) {
  double best = std::numeric_limits<double>::infinity();
  fcl::DistanceRequestd request;
  for (const PlacedInWorld& pa : a) {
    const fcl::CollisionObjectd oa = MakeObject(pa);
    for (const PlacedInWorld& pb : b) {
      const fcl::CollisionObjectd ob = MakeObject(pb);
      fcl::DistanceResultd result;
      fcl::distance(&oa, &ob, request, result);
      best = std::min(best, result.min_distance);
    }
  }
  return best;
}

std::vector<PlacedInWorld> BodyShapes(const Body& body, const Eigen::Isometry3d& X_WB) {
  std::vector<PlacedInWorld> out;
  for (const PlacedGeometry& g : body.shapes) out.push_back({g.geometry, X_WB * g.X_BG});
  return out;
}

std::vector<PlacedInWorld> LinkShapes(const RobotInstance& r, const robot::RobotData& data, int link) {
  std::vector<PlacedInWorld> out;
  for (const PlacedGeometry& g : r.collision->link_geometry[static_cast<std::size_t>(link)])
    out.push_back({g.geometry, data.X_WL[static_cast<std::size_t>(link)] * g.X_BG});
  return out;
}

/// The shapes of a part named as FindCollisions names it ("environment/table",
/// "object/glass", "jido/arm_link_3"); empty when the name is not resolvable.
std::vector<PlacedInWorld> PartShapes(const SceneModel& scene, const SceneState& state, const std::string& name) {
  const std::size_t slash = name.find('/');
  if (slash == std::string::npos) return {};
  const std::string kind = name.substr(0, slash), rest = name.substr(slash + 1);
  if (kind == "environment") {
    if (const auto e = scene.FindEnvironmentBody(rest)) {
      const Body& b = scene.environment()[static_cast<std::size_t>(*e)];
      return BodyShapes(b, b.X_WB);
    }
    return {};
  }
  if (kind == "object") {
    if (const auto o = scene.FindObject(rest))
      return BodyShapes(scene.objects()[static_cast<std::size_t>(*o)], CalcObjectPose(scene, state, *o));
    return {};
  }
  const auto r = scene.FindRobot(kind);
  if (!r) return {};
  const RobotInstance& ri = scene.robots()[static_cast<std::size_t>(*r)];
  const auto link = ri.model().FindLink(rest);
  if (!link) return {};
  robot::RobotData data(ri.model());
  robot::CalcForwardKinematics(ri.model(), state.q[static_cast<std::size_t>(*r)], data, ri.X_WM);
  return LinkShapes(ri, data, *link);
}

std::string Millimetres(double metres) { return fmt::format("{:.1f} mm", 1e3 * metres); }

bool InScope(const std::vector<int>& scope, int i, bool exact) {
  return (!exact && scope.empty()) || std::find(scope.begin(), scope.end(), i) != scope.end();
}

std::string DescribePair(const SceneModel& scene, const SceneState& state, const CollisionPair& p) {
  const std::optional<double> depth = Penetration(PartShapes(scene, state, p.a), PartShapes(scene, state, p.b));
  if (depth && *depth > 0.0) return fmt::format("{} - {}, depth {}", p.a, p.b, Millimetres(*depth));
  return fmt::format("{} - {}", p.a, p.b);
}

/// Links of the hand holding at `link`: the link and every link below it.
std::vector<int> HandLinks(const robot::RobotModel& model, int link) {
  std::vector<int> out{link};
  for (int l = 0; l < model.num_links(); ++l) {
    for (int p = model.links()[static_cast<std::size_t>(l)].parent_link; p >= 0;
         p = model.links()[static_cast<std::size_t>(p)].parent_link) {
      if (p == link) {
        out.push_back(l);
        break;
      }
    }
  }
  return out;
}

}  // namespace

std::vector<std::string> DescribeRobotCollisions(const SceneModel& scene, const SceneState& state, int robot,
                                                 int max_pairs) {
  IMAP_CHECK_ARG(robot >= 0 && robot < static_cast<int>(scene.robots().size()),
                 fmt::format("DescribeRobotCollisions: robot index {} out of range", robot));
  CollisionData data(scene);
  std::vector<std::string> out;
  for (const CollisionPair& p :
       FindCollisions(scene, state, robot, state.q[static_cast<std::size_t>(robot)], data, {}, max_pairs))
    out.push_back(DescribePair(scene, state, p));
  return out;
}

std::vector<WorldWarning> CheckWorld(const SceneModel& scene, const SceneState& state,
                                     const WorldCheckOptions& options, const WorldCheckScope& scope) {
  IMAP_CHECK_ARG(state.q.size() == scene.robots().size() && state.X_WO.size() == scene.objects().size(),
                 "CheckWorld: the state is not one of this scene");
  std::vector<WorldWarning> out;
  std::optional<CollisionData> data;
  std::set<std::pair<std::string, std::string>> reported;

  // Robots: limits, then every collision of the robot and what it holds.
  for (int r = 0; r < static_cast<int>(scene.robots().size()); ++r) {
    if (!InScope(scope.robots, r, scope.exact)) continue;
    const RobotInstance& ri = scene.robots()[static_cast<std::size_t>(r)];
    const robot::RobotModel& m = ri.model();
    const Eigen::VectorXd& q = state.q[static_cast<std::size_t>(r)];
    bool within = q.size() == m.num_q();
    for (int i = 0; within && i < m.num_q(); ++i) {
      if (std::isfinite(q[i]) && q[i] >= m.q_lower()[i] && q[i] <= m.q_upper()[i]) continue;
      out.push_back({"joint_outside_limits", fmt::format("{} joint '{}' = {} is outside its limits [{}, {}]", ri.name,
                                                         m.q_name(i), q[i], m.q_lower()[i], m.q_upper()[i])});
    }
    if (q.size() != m.num_q()) continue;
    if (!data) data.emplace(scene);
    for (const CollisionPair& p : FindCollisions(scene, state, r, q, *data, {}, options.max_pairs)) {
      const auto key = std::minmax(p.a, p.b);
      if (!reported.insert({key.first, key.second}).second) continue;
      out.push_back({"robot_in_collision", fmt::format("{} is in collision: {}", ri.name, DescribePair(scene, state, p))});
    }
  }

  // Free objects: resting on a support, touching nothing else.
  std::vector<bool> attached(scene.objects().size(), false);
  for (const Attachment& a : state.attachments) attached[static_cast<std::size_t>(a.object)] = true;
  for (int o = 0; o < static_cast<int>(scene.objects().size()); ++o) {
    if (attached[static_cast<std::size_t>(o)] || !InScope(scope.objects, o, scope.exact)) continue;
    const Body& body = scene.objects()[static_cast<std::size_t>(o)];
    const Eigen::Isometry3d& X_WO = state.X_WO[static_cast<std::size_t>(o)];
    double min_z = std::numeric_limits<double>::infinity(), max_z = -min_z;
    if (body.mesh) {
      for (const Eigen::Vector3d& v : body.mesh->vertices) {
        const double z = (X_WO * v).z();
        min_z = std::min(min_z, z);
        max_z = std::max(max_z, z);
      }
    }
    const Eigen::Vector2d xy = X_WO.translation().head<2>();
    const Support* support = nullptr;
    if (std::isfinite(min_z)) {
      // The support under the object nearest its lowest point (among those below its top).
      for (const Support& s : scene.supports()) {
        if (!s.Contains(xy) || s.height > max_z + options.support_tolerance) continue;
        if (support == nullptr || std::abs(s.height - min_z) < std::abs(support->height - min_z)) support = &s;
      }
      // Resting on something else (a bowl, a tray, a box it is stacked on) is standing too.
      auto rests_on_another = [&] {
        const std::vector<PlacedInWorld> own = BodyShapes(body, X_WO);
        for (std::size_t k = 0; k < scene.objects().size(); ++k) {
          if (static_cast<int>(k) == o || attached[k]) continue;
          if (Distance(own, BodyShapes(scene.objects()[k], state.X_WO[k])) <= options.support_tolerance) return true;
        }
        for (const Body& env : scene.environment()) {
          if (Distance(own, BodyShapes(env, env.X_WB)) <= options.support_tolerance) return true;
        }
        return false;
      };
      if (support != nullptr) {
        const double gap = min_z - support->height;
        if (gap > options.support_tolerance && rests_on_another()) {
          // stands on another object or body above the support
        } else if (gap > options.support_tolerance)
          out.push_back({"object_floating", fmt::format("{} floats {} above support '{}'", body.name, Millimetres(gap),
                                                        support->name)});
        else if (gap < -options.support_tolerance)
          out.push_back({"object_penetrating", fmt::format("{} penetrates support '{}' by {}", body.name,
                                                           support->name, Millimetres(-gap))});
      } else if (min_z > options.support_tolerance && !rests_on_another()) {
        out.push_back({"object_off_support",
                       fmt::format("{} stands on no support: its lowest point is {} above the floor, at ({:.3f}, {:.3f})",
                                   body.name, Millimetres(min_z), xy.x(), xy.y())});
      }
    }
    const std::vector<PlacedInWorld> shapes = BodyShapes(body, X_WO);
    // A scoped object against the robots not in scope (those in scope were checked whole).
    {
      for (int r = 0; r < static_cast<int>(scene.robots().size()); ++r) {
        if (InScope(scope.robots, r, scope.exact)) continue;
        const RobotInstance& ri = scene.robots()[static_cast<std::size_t>(r)];
        if (state.q[static_cast<std::size_t>(r)].size() != ri.model().num_q()) continue;
        robot::RobotData rd(ri.model());
        robot::CalcForwardKinematics(ri.model(), state.q[static_cast<std::size_t>(r)], rd, ri.X_WM);
        for (int l = 0; l < ri.model().num_links(); ++l) {
          if (const auto depth = Penetration(shapes, LinkShapes(ri, rd, l))) {
            out.push_back({"robot_in_collision",
                           fmt::format("{} is in collision: {}/{} - object/{}{}", ri.name, ri.name,
                                       ri.model().links()[static_cast<std::size_t>(l)].name, body.name,
                                       *depth > 0.0 ? ", depth " + Millimetres(*depth) : "")});
          }
        }
      }
    }
    for (int e = 0; e < static_cast<int>(scene.environment().size()); ++e) {
      const Body& env = scene.environment()[static_cast<std::size_t>(e)];
      if (support != nullptr && !support->body.empty() && env.name == support->body) continue;
      if (const auto depth = Penetration(shapes, BodyShapes(env, env.X_WB))) {
        out.push_back({"object_in_collision",
                       fmt::format("{} is in collision: object/{} - environment/{}{}", body.name, body.name, env.name,
                                   *depth > 0.0 ? ", depth " + Millimetres(*depth) : "")});
      }
    }
    for (int k = o + 1; k < static_cast<int>(scene.objects().size()); ++k) {
      if (attached[static_cast<std::size_t>(k)]) continue;
      const Body& other = scene.objects()[static_cast<std::size_t>(k)];
      if (const auto depth = Penetration(shapes, BodyShapes(other, state.X_WO[static_cast<std::size_t>(k)]))) {
        out.push_back({"object_in_collision",
                       fmt::format("{} is in collision: object/{} - object/{}{}", body.name, body.name, other.name,
                                   *depth > 0.0 ? ", depth " + Millimetres(*depth) : "")});
      }
    }
  }

  // Attachments: the object touches the hand holding it.
  for (const Attachment& a : state.attachments) {
    if (!InScope(scope.objects, a.object, scope.exact) && !InScope(scope.robots, a.robot, scope.exact)) continue;
    const RobotInstance& ri = scene.robots()[static_cast<std::size_t>(a.robot)];
    const Body& body = scene.objects()[static_cast<std::size_t>(a.object)];
    if (state.q[static_cast<std::size_t>(a.robot)].size() != ri.model().num_q()) continue;
    robot::RobotData rd(ri.model());
    robot::CalcForwardKinematics(ri.model(), state.q[static_cast<std::size_t>(a.robot)], rd, ri.X_WM);
    std::vector<PlacedInWorld> hand;
    for (int l : HandLinks(ri.model(), a.link)) {
      const auto s = LinkShapes(ri, rd, l);
      hand.insert(hand.end(), s.begin(), s.end());
    }
    if (hand.empty()) continue;
    const double d = Distance(BodyShapes(body, rd.X_WL[static_cast<std::size_t>(a.link)] * a.X_LO), hand);
    if (d > options.attach_tolerance) {
      out.push_back({"attached_not_touching",
                     fmt::format("{} is attached to {}/{} but {} away from its hand", body.name, ri.name,
                                 ri.model().links()[static_cast<std::size_t>(a.link)].name, Millimetres(d))});
    }
  }
  return out;
}

}  // namespace imap::scene
