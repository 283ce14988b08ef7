#include "server/scene_edits.h"

#include <fmt/format.h>

#include <algorithm>
#include <set>

#include "core/common/check.h"
#include "core/geometry/shapes.h"
#include "core/scene/collision_checker.h"
#include "core/scene/collision_geometry.h"
#include "core/scene/scene_model.h"
#include "core/tasks/exchange_cache.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "server/handlers/object_resolver.h"
#include "server/roadmaps.h"
#include "server/rpc_error.h"
#include "server/scene_loading.h"
#include "server/world_state.h"

namespace imap::server {

namespace {

using protocol::SceneEdit;
using Op = SceneEdit::Op;

/// The scene being edited: its model so far and its world in that model.
struct Work {
  std::shared_ptr<const scene::SceneModel> model;
  scene::SceneState state;
  bool model_changed = false;
  bool static_changed = false;
  /// What the edits touched, by name, for the world checks (all when `check_all`).
  std::set<std::string> robots, objects;
  bool check_all = false;
  bool check_all_objects = false;
  /// Triangles of the bodies the edits added so far (at most the server's mesh limit).
  long long added_triangles = 0;
};

/// The parts of a model, to change and rebuild from.
struct Parts {
  std::vector<scene::Body> environment, objects;
  std::vector<scene::Support> supports;
  std::vector<scene::Place> places;
};

Parts PartsOf(const scene::SceneModel& m) { return {m.environment(), m.objects(), m.supports(), m.places()}; }

/// Replaces the model by one built from `parts`; the world follows by name (objects keep their
/// poses and attachments, new ones stand at their X_WB; configurations are kept).
void Rebuild(Work& w, Parts parts, bool static_change) {
  auto next = std::make_shared<const scene::SceneModel>(w.model->name(), std::move(parts.environment),
                                                        std::move(parts.objects), std::move(parts.supports),
                                                        std::move(parts.places), w.model->robots());
  scene::SceneState s(*next);
  for (std::size_t o = 0; o < next->objects().size(); ++o) {
    if (const auto old = w.model->FindObject(next->objects()[o].name)) s.X_WO[o] = w.state.X_WO[static_cast<std::size_t>(*old)];
  }
  s.q = w.state.q;
  for (const scene::Attachment& a : w.state.attachments) {
    if (const auto o = next->FindObject(w.model->objects()[static_cast<std::size_t>(a.object)].name)) {
      scene::Attachment b = a;
      b.object = *o;
      s.attachments.push_back(b);
    }
  }
  w.model = std::move(next);
  w.state = std::move(s);
  w.model_changed = true;
  w.static_changed = w.static_changed || static_change;
}

void CheckNewName(const scene::SceneModel& m, const std::string& name, const std::string& field) {
  if (name.empty()) throw protocol::ParamError(field + ".name must not be empty");
  const char* kind = m.FindObject(name)               ? "a movable object"
                     : m.FindEnvironmentBody(name)    ? "an obstacle (environment body)"
                                                      : nullptr;
  if (kind != nullptr)
    throw protocol::ParamError(fmt::format("{}.name: the scene already has {} named '{}'", field, kind, name));
}

/// The body of an add_object / add_obstacle edit: the resolved mesh back in its own frame.
scene::Body MakeBody(const SceneEdit& e, const ServerState& server, const std::string& field, const StopToken& stop) {
  protocol::ObjectSpec spec = *e.object;
  if (e.pose) spec.pose = *e.pose;
  const std::string of = field + ".object";
  ResolvedObject r = ResolveObject(spec, server, of, &stop);
  geometry::Mesh mesh = std::move(r.mesh_W);
  mesh.Transform(r.X_WO.inverse());
  scene::Body b;
  b.name = e.name;
  b.X_WB = r.X_WO;
  try {
    b.shapes.push_back({scene::MakeMeshGeometry(mesh, of), Eigen::Isometry3d::Identity()});
  } catch (const InvalidArgument& ex) {
    throw protocol::ParamError(ex.what());
  }
  b.mesh = std::make_shared<const geometry::Mesh>(std::move(mesh));
  b.source = r.source;
  return b;
}

/// A box obstacle of size `size` at `X_WB` (an analytic box, so its top can be a support).
scene::Body MakeBoxBody(const std::string& name, const protocol::Vec3& size, const Eigen::Isometry3d& X_WB,
                        const std::string& field) {
  robot::CollisionShape s;
  s.type = robot::ShapeType::kBox;
  s.size = Eigen::Vector3d(size[0], size[1], size[2]);
  scene::Body b;
  b.name = name;
  b.X_WB = X_WB;
  b.shapes.push_back({scene::MakeShapeGeometry(s, field + ".box"), Eigen::Isometry3d::Identity()});
  b.mesh = std::make_shared<const geometry::Mesh>(geometry::MakeBox(size[0], size[1], size[2]));
  b.source = "primitive box";
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1)}) {
    const Eigen::Vector3d p = X_WB * (0.5 * s.size.cwiseProduct(c));
    if (!(p.array().abs() <= protocol::kMaxCoordinate).all())
      throw protocol::ParamError(field + ".box: the box reaches beyond the working range (|x|, |y|, |z| <= 1e4 m)");
  }
  return b;
}

int ObjectIndex(const Work& w, const std::string& name, const std::string& field) {
  const auto o = w.model->FindObject(name);
  if (!o) throw RpcError(protocol::kNotFound, fmt::format("{}: no movable object '{}' in scene '{}'", field, name, w.model->name()));
  return *o;
}

const scene::Attachment* AttachmentOf(const Work& w, int object) {
  for (const scene::Attachment& a : w.state.attachments)
    if (a.object == object) return &a;
  return nullptr;
}

/// Records what `e` changes for the world checks of the result.
void Touch(Work& w, const SceneEdit& e) {
  switch (e.op) {
    case Op::kAddObject:
      if (e.movable) w.objects.insert(e.name);
      else w.check_all = true;
      return;
    case Op::kMoveObject: w.objects.insert(e.name); return;
    case Op::kSetConfiguration: w.robots.insert(e.robot); return;
    case Op::kAttach: w.robots.insert(e.robot); w.objects.insert(e.object_name); return;
    case Op::kDetach: w.objects.insert(e.object_name); return;
    case Op::kRemoveObject:
    case Op::kAddSupport:
    case Op::kRemoveSupport: w.check_all_objects = true; return;
    case Op::kAddObstacle:
    case Op::kRemoveObstacle: w.check_all = true; return;
    case Op::kSetWorld:
      for (const auto& [name, r] : e.world.robots) w.robots.insert(name);
      for (const auto& [name, o] : e.world.objects) w.objects.insert(name);
      for (const auto& [name, a] : e.world.attached) {
        w.objects.insert(name);
        if (a) w.robots.insert(a->robot);
      }
      return;
  }
}

void Apply(Work& w, const SceneEdit& e, const std::string& field, const ServerState& server, const StopToken& stop) {
  Touch(w, e);
  switch (e.op) {
    case Op::kAddObject:
    case Op::kAddObstacle: {
      CheckNewName(*w.model, e.name, field);
      scene::Body body = MakeBody(e, server, field, stop);
      // One request adds at most one mesh limit of geometry, whatever its number of edits.
      w.added_triangles += static_cast<long long>(body.mesh->triangles.size());
      if (w.added_triangles > server.config().max_mesh_triangles) {
        throw protocol::ParamError(fmt::format("{}: the edits add more than {} triangles in all (the triangle limit)",
                                               field, server.config().max_mesh_triangles));
      }
      Parts p = PartsOf(*w.model);
      const bool movable = e.op == Op::kAddObject && e.movable;
      (movable ? p.objects : p.environment).push_back(std::move(body));
      Rebuild(w, std::move(p), !movable);
      return;
    }
    case Op::kRemoveObject: {
      const int o = ObjectIndex(w, e.name, field + ".name");
      Parts p = PartsOf(*w.model);
      p.objects.erase(p.objects.begin() + o);
      Rebuild(w, std::move(p), false);
      return;
    }
    case Op::kMoveObject: {
      const int o = ObjectIndex(w, e.name, field + ".name");
      if (const scene::Attachment* a = AttachmentOf(w, o)) {
        throw protocol::ParamError(fmt::format("{}.name: '{}' is attached to robot '{}'; detach it (with a pose) first",
                                               field, e.name, w.model->robots()[static_cast<std::size_t>(a->robot)].name));
      }
      w.state.X_WO[static_cast<std::size_t>(o)] = ToIsometry(*e.pose);
      return;
    }
    case Op::kSetConfiguration: {
      ApplyConfiguration(*w.model, w.state, e.robot, e.configuration, field + ".robot", field + ".configuration");
      return;
    }
    case Op::kAttach: {
      ApplyAttachment(*w.model, w.state, e.object_name, protocol::WorldAttachment{e.robot, e.link, e.X_LO}, false,
                      field + ".object", field);
      return;
    }
    case Op::kDetach: {
      const int o = ObjectIndex(w, e.object_name, field + ".object");
      if (AttachmentOf(w, o) == nullptr)
        throw protocol::ParamError(fmt::format("{}.object: '{}' is not attached", field, e.object_name));
      ApplyAttachment(*w.model, w.state, e.object_name, std::nullopt, false, field + ".object", field);
      if (e.pose) w.state.X_WO[static_cast<std::size_t>(o)] = ToIsometry(*e.pose);
      return;
    }
    case Op::kAddSupport: {
      if (e.name.empty()) throw protocol::ParamError(field + ".name must not be empty");
      if (w.model->FindSupport(e.name))
        throw protocol::ParamError(fmt::format("{}.name: the scene already has a support named '{}'", field, e.name));
      Parts p = PartsOf(*w.model);
      scene::Support s;
      bool static_change = false;
      if (e.top_of) {
        const auto b = w.model->FindEnvironmentBody(*e.top_of);
        if (!b) throw RpcError(protocol::kNotFound, fmt::format("{}.top_of: no obstacle (environment body) '{}'", field, *e.top_of));
        std::optional<scene::Support> top = scene::SupportOnTopOf(w.model->environment()[static_cast<std::size_t>(*b)]);
        if (!top)
          throw protocol::ParamError(fmt::format("{}.top_of: obstacle '{}' has no upright box to take a top from; give a "
                                                 "\"polygon\" and \"height\"", field, *e.top_of));
        s = std::move(*top);
      } else if (e.box) {
        CheckNewName(*w.model, e.name, field);
        const Eigen::Isometry3d X_WB = e.pose ? ToIsometry(*e.pose) : Eigen::Isometry3d::Identity();
        scene::Body body = MakeBoxBody(e.name, *e.box, X_WB, field);
        std::optional<scene::Support> top = scene::SupportOnTopOf(body);
        if (!top) throw protocol::ParamError(field + ".pose: the box must be upright to carry a support");
        s = std::move(*top);
        p.environment.push_back(std::move(body));
        static_change = true;
      } else {
        if (e.body && !w.model->FindEnvironmentBody(*e.body))
          throw RpcError(protocol::kNotFound, fmt::format("{}.body: no obstacle (environment body) '{}'", field, *e.body));
        for (const auto& v : e.polygon) s.polygon_W.emplace_back(v[0], v[1]);
        double area2 = 0.0;  // twice the signed area: counter-clockwise when positive
        for (std::size_t i = 0; i < s.polygon_W.size(); ++i) {
          const Eigen::Vector2d& a = s.polygon_W[i];
          const Eigen::Vector2d& b = s.polygon_W[(i + 1) % s.polygon_W.size()];
          area2 += a.x() * b.y() - a.y() * b.x();
        }
        if (!(std::abs(area2) > 1e-12)) throw protocol::ParamError(field + ".polygon must enclose a non-zero area");
        if (area2 < 0.0) std::reverse(s.polygon_W.begin(), s.polygon_W.end());
        s.height = *e.height;
        s.body = e.body.value_or("");
      }
      s.name = e.name;
      p.supports.push_back(std::move(s));
      Rebuild(w, std::move(p), static_change);
      return;
    }
    case Op::kRemoveSupport: {
      const auto s = w.model->FindSupport(e.name);
      if (!s) throw RpcError(protocol::kNotFound, fmt::format("{}.name: no support '{}' in scene '{}'", field, e.name, w.model->name()));
      Parts p = PartsOf(*w.model);
      p.supports.erase(p.supports.begin() + *s);
      std::erase_if(p.places, [&](const scene::Place& pl) { return pl.support == e.name; });
      Rebuild(w, std::move(p), false);
      return;
    }
    case Op::kRemoveObstacle: {
      const auto b = w.model->FindEnvironmentBody(e.name);
      if (!b) {
        throw RpcError(protocol::kNotFound,
                       fmt::format("{}.name: no obstacle (environment body) '{}' in scene '{}'", field, e.name, w.model->name()));
      }
      for (const scene::Support& s : w.model->supports()) {
        if (s.body == e.name)
          throw protocol::ParamError(fmt::format("{}.name: support '{}' is on obstacle '{}'; remove_support it first", field,
                                                 s.name, e.name));
      }
      Parts p = PartsOf(*w.model);
      p.environment.erase(p.environment.begin() + *b);
      Rebuild(w, std::move(p), true);
      return;
    }
    case Op::kSetWorld:
      ApplyWorld(*w.model, w.state, e.world, field + ".world");
      return;
  }
}

}  // namespace

std::shared_ptr<const LoadedScene> ApplySceneEdits(const std::shared_ptr<const LoadedScene>& current,
                                                   const std::vector<SceneEdit>& edits, const ServerState& server,
                                                   const StopToken& stop, bool* rebuild,
                                                   std::vector<scene::WorldWarning>* warnings) {
  IMAP_CHECK_ARG(current && current->model && current->world, "ApplySceneEdits: no scene");
  Work w{current->model, *current->world, false, false, {}, {}, false, false, 0};
  for (std::size_t i = 0; i < edits.size(); ++i) {
    ThrowIfStopped(stop);  // a long list of edits ends at the deadline, changing nothing
    const std::string field = protocol::IndexField("params.edits", i);
    try {
      Apply(w, edits[i], field, server, stop);
    } catch (const InvalidArgument& e) {
      // The scene model refuses what the checks above let through (e.g. the working range).
      throw protocol::ParamError(fmt::format("{}: {}", field, e.what()));
    }
  }
  auto next = std::make_shared<LoadedScene>(*current);
  next->version = current->version + 1;
  next->model = w.model;
  next->world = std::make_shared<const scene::SceneState>(w.state);
  if (w.model_changed) {
    next->robots.clear();
    next->objects.clear();
    next->supports.clear();
    for (const auto& r : w.model->robots()) next->robots.push_back(r.name);
    for (const auto& o : w.model->objects()) next->objects.push_back(o.name);
    for (const auto& s : w.model->supports()) next->supports.push_back(s.name);
  }
  if (w.static_changed) {
    next->roadmaps = std::make_shared<SceneRoadmaps>(w.model, MakeRoadmapConfig(server));
    next->exchanges = std::make_shared<tasks::ExchangeCache>();
  } else if (w.model_changed && current->roadmaps) {
    next->roadmaps = std::make_shared<SceneRoadmaps>(w.model, current->roadmaps);
  }
  *rebuild = w.static_changed;
  // The warnings of what the edits touched (of everything after a static edit).
  scene::WorldCheckScope scope;
  if (!w.check_all) {
    scope.exact = true;
    for (const std::string& r : w.robots)
      if (const auto i = w.model->FindRobot(r)) scope.robots.push_back(*i);
    for (int o = 0; o < static_cast<int>(w.model->objects().size()); ++o) {
      if (w.check_all_objects || w.objects.contains(w.model->objects()[static_cast<std::size_t>(o)].name))
        scope.objects.push_back(o);
    }
  }
  *warnings = scene::CheckWorld(*w.model, *next->world, {}, scope);
  return next;
}

}  // namespace imap::server
