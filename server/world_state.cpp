#include "server/world_state.h"

#include <fmt/format.h>

#include <string_view>

#include "core/common/check.h"
#include "core/robot/kinematics.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "server/handlers/object_resolver.h"
#include "server/rpc_error.h"

namespace imap::server {

using nlohmann::json;

namespace {

protocol::Pose ToWire(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  protocol::Pose p;
  p.position = {X.translation().x(), X.translation().y(), X.translation().z()};
  p.orientation = {q.x(), q.y(), q.z(), q.w()};
  return p;
}

/// "robot 'jido' has no joint 'arm_1'; did you mean arm_joint_1?"
[[noreturn]] void ThrowUnknownName(const std::string& field, const std::string& what, const std::string& name,
                                   const std::vector<std::string>& known) {
  std::vector<std::string_view> views(known.begin(), known.end());
  const auto close = protocol::ClosestName(name, views);
  std::string list;
  for (std::size_t i = 0; i < known.size() && i < 24; ++i) list += (i ? ", " : "") + known[i];
  throw protocol::ParamError(fmt::format("{}: {} '{}'{}", field, what, name,
                                         close ? fmt::format("; did you mean {}?", *close)
                                               : fmt::format(" (known: {}{})", list, known.size() > 24 ? ", ..." : "")));
}

int FindRobotOrThrow(const scene::SceneModel& scene, const std::string& name, const std::string& field) {
  const auto r = scene.FindRobot(name);
  if (!r) throw RpcError(protocol::kNotFound, fmt::format("{}: no robot '{}' in scene '{}'", field, name, scene.name()));
  return *r;
}

int FindObjectOrThrow(const scene::SceneModel& scene, const std::string& name, const std::string& field) {
  const auto o = scene.FindObject(name);
  if (!o) {
    throw RpcError(protocol::kNotFound,
                   fmt::format("{}: no movable object '{}' in scene '{}'", field, name, scene.name()));
  }
  return *o;
}

int LinkIndex(const robot::RobotModel& model, const std::optional<std::string>& link, const std::string& field) {
  const std::string name = link.value_or(model.description().tool.link);
  if (name.empty()) throw protocol::ParamError(fmt::format("{}: robot '{}' has no tool link; give \"link\"", field, model.name()));
  if (const auto l = model.FindLink(name)) return *l;
  std::vector<std::string> known;
  for (const auto& l : model.links()) known.push_back(l.name);
  ThrowUnknownName(link ? field + ".link" : field, fmt::format("robot '{}' has no link", model.name()), name, known);
}

void Detach(scene::SceneState& state, int object) {
  std::erase_if(state.attachments, [&](const scene::Attachment& a) { return a.object == object; });
}

}  // namespace

void ApplyConfiguration(const scene::SceneModel& scene, scene::SceneState& state, const std::string& robot,
                        const protocol::Configuration& configuration, const std::string& robot_field,
                        const std::string& field) {
  const int r = FindRobotOrThrow(scene, robot, robot_field);
  const robot::RobotModel& model = scene.robots()[static_cast<std::size_t>(r)].model();
  Eigen::VectorXd& q = state.q[static_cast<std::size_t>(r)];
  for (const auto& [joint, value] : configuration) {
    const auto i = model.FindQ(joint);
    if (!i) ThrowUnknownName(field, fmt::format("robot '{}' has no joint", robot), joint, model.q_names());
    q[*i] = value;
  }
}

void ApplyAttachment(const scene::SceneModel& scene, scene::SceneState& state, const std::string& object,
                     const std::optional<protocol::WorldAttachment>& attachment, bool posed,
                     const std::string& object_field, const std::string& field) {
  const int o = FindObjectOrThrow(scene, object, object_field);
  // Where it is now (its world pose, held or not), before any re-attachment.
  const Eigen::Isometry3d X_WO = posed ? state.X_WO[static_cast<std::size_t>(o)] : scene::CalcObjectPose(scene, state, o);
  Detach(state, o);
  state.X_WO[static_cast<std::size_t>(o)] = X_WO;
  if (!attachment) return;
  const int r = FindRobotOrThrow(scene, attachment->robot, field + ".robot");
  const scene::RobotInstance& ri = scene.robots()[static_cast<std::size_t>(r)];
  const int link = LinkIndex(ri.model(), attachment->link, field);
  scene::Attachment a;
  a.object = o;
  a.robot = r;
  a.link = link;
  if (attachment->X_LO) {
    a.X_LO = ToIsometry(*attachment->X_LO);
  } else {
    robot::RobotData data(ri.model());
    const Eigen::VectorXd& q = state.q[static_cast<std::size_t>(r)];
    if (q.size() != ri.model().num_q()) throw protocol::ParamError(field + ": the robot's configuration is malformed");
    robot::CalcForwardKinematics(ri.model(), q, data, ri.X_WM);
    a.X_LO = data.X_WL[static_cast<std::size_t>(link)].inverse() * X_WO;
  }
  state.attachments.push_back(a);
}

void ApplyWorld(const scene::SceneModel& scene, scene::SceneState& state, const protocol::World& world,
                const std::string& field) {
  for (const auto& [name, robot] : world.robots) {
    const std::string rf = protocol::JoinField(protocol::JoinField(field, "robots"), name);
    ApplyConfiguration(scene, state, name, robot.configuration, protocol::JoinField(field, "robots"),
                       protocol::JoinField(rf, "configuration"));
  }
  for (const auto& [name, object] : world.objects) {
    const int o = FindObjectOrThrow(scene, name, protocol::JoinField(field, "objects"));
    if (!world.attached.contains(name)) Detach(state, o);  // given a pose: it stands there
    state.X_WO[static_cast<std::size_t>(o)] = ToIsometry(object.pose);
  }
  for (const auto& [name, attachment] : world.attached) {
    const std::string af = protocol::JoinField(protocol::JoinField(field, "attached"), name);
    ApplyAttachment(scene, state, name, attachment, world.objects.contains(name), protocol::JoinField(field, "attached"),
                    af);
  }
}

protocol::World DescribeWorld(const scene::SceneModel& scene, const scene::SceneState& state) {
  protocol::World w;
  for (std::size_t r = 0; r < scene.robots().size(); ++r) {
    const robot::RobotModel& model = scene.robots()[r].model();
    protocol::WorldRobot robot;
    for (int i = 0; i < model.num_q() && i < state.q[r].size(); ++i) robot.configuration[model.q_name(i)] = state.q[r][i];
    w.robots.emplace(scene.robots()[r].name, std::move(robot));
  }
  for (std::size_t o = 0; o < scene.objects().size(); ++o) {
    w.objects.emplace(scene.objects()[o].name,
                      protocol::WorldObject{ToWire(scene::CalcObjectPose(scene, state, static_cast<int>(o)))});
  }
  for (const scene::Attachment& a : state.attachments) {
    const scene::RobotInstance& ri = scene.robots()[static_cast<std::size_t>(a.robot)];
    protocol::WorldAttachment wa;
    wa.robot = ri.name;
    wa.link = ri.model().links()[static_cast<std::size_t>(a.link)].name;
    wa.X_LO = ToWire(a.X_LO);
    w.attached.emplace(scene.objects()[static_cast<std::size_t>(a.object)].name, std::move(wa));
  }
  return w;
}

json WarningsJson(const std::vector<scene::WorldWarning>& warnings) {
  json out = json::array();
  for (const scene::WorldWarning& w : warnings) out.push_back(protocol::Encode(protocol::Warning{w.kind, w.message}));
  return out;
}

void CheckStartFree(const scene::SceneModel& scene, const scene::SceneState& state, int robot, const std::string& field) {
  const scene::RobotInstance& ri = scene.robots()[static_cast<std::size_t>(robot)];
  const robot::RobotModel& m = ri.model();
  const Eigen::VectorXd& q = state.q[static_cast<std::size_t>(robot)];
  for (int i = 0; i < m.num_q(); ++i) {
    if (q[i] >= m.q_lower()[i] && q[i] <= m.q_upper()[i]) continue;
    throw protocol::ParamError(fmt::format("{}: robot '{}' joint '{}' = {} is outside its limits [{}, {}]", field,
                                           ri.name, m.q_name(i), q[i], m.q_lower()[i], m.q_upper()[i]));
  }
  const std::vector<std::string> pairs = scene::DescribeRobotCollisions(scene, state, robot);
  if (pairs.empty()) return;
  std::string list;
  for (const std::string& p : pairs) list += (list.empty() ? "" : "; ") + p;
  throw RpcError(protocol::kStartInCollision,
                 fmt::format("the start configuration of robot '{}' is in collision: {}", ri.name, list),
                 json{{"robot", ri.name}, {"pairs", pairs}});
}

}  // namespace imap::server
