#include "core/robot/robot_loader.h"

#include <fmt/format.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <map>
#include <set>
#include <string_view>
#include <tuple>
#include <nlohmann/json.hpp>

#include "core/common/check.h"
#include "core/common/confined_file.h"
#include "core/common/rejected_texts.h"
#include "core/geometry/mesh_io.h"
#include "core/robot/json_fields.h"
#include "core/robot/srdf.h"
#include "core/robot/utf8.h"

namespace imap::robot {
namespace {

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  Eigen::Quaterniond quat(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  X.linear() = quat.normalized().toRotationMatrix();
  return X;
}

JointType ToJointType(int urdf_type) {
  switch (urdf_type) {
    case urdf::Joint::REVOLUTE: return JointType::kRevolute;
    case urdf::Joint::CONTINUOUS: return JointType::kContinuous;
    case urdf::Joint::PRISMATIC: return JointType::kPrismatic;
    case urdf::Joint::PLANAR: return JointType::kPlanar;
    case urdf::Joint::FLOATING: return JointType::kFloating;
    default: return JointType::kFixed;
  }
}

/// urdfdom rejects these silently (to its log); say which joint and why.
/// The numeric attributes urdfdom reads, by element: vectors of `n` numbers and scalars. A
/// malformed one makes urdfdom drop the element it is in (a collision shape silently lost) or
/// the whole model, leaking what it parsed before it: checked here first.
struct NumericAttribute {
  const char* element;
  const char* attribute;
  int count;  ///< numbers expected
};
constexpr NumericAttribute kNumericAttributes[] = {
    {"origin", "xyz", 3},       {"origin", "rpy", 3},         {"axis", "xyz", 3},
    {"box", "size", 3},         {"mesh", "scale", 3},         {"color", "rgba", 4},
    {"cylinder", "radius", 1},  {"cylinder", "length", 1},    {"sphere", "radius", 1},
    {"capsule", "radius", 1},   {"capsule", "length", 1},     {"limit", "lower", 1},
    {"limit", "upper", 1},      {"limit", "effort", 1},       {"limit", "velocity", 1},
    {"mimic", "multiplier", 1}, {"mimic", "offset", 1},       {"dynamics", "damping", 1},
    {"dynamics", "friction", 1}, {"mass", "value", 1},        {"inertia", "ixx", 1},
    {"inertia", "ixy", 1},      {"inertia", "ixz", 1},        {"inertia", "iyy", 1},
    {"inertia", "iyz", 1},      {"inertia", "izz", 1},        {"safety_controller", "soft_lower_limit", 1},
    {"safety_controller", "soft_upper_limit", 1}, {"safety_controller", "k_position", 1},
    {"safety_controller", "k_velocity", 1}, {"calibration", "rising", 1}, {"calibration", "falling", 1},
};

/// True when `text` is exactly `count` finite numbers separated by white space.
bool IsNumbers(const char* text, int count) {
  const char* p = text;
  for (int i = 0; i < count; ++i) {
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') ++p;
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end == p || !std::isfinite(v)) return false;
    p = end;
  }
  while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') ++p;
  return *p == '\0';
}

void CheckNumericAttributes(const TiXmlElement& e, const std::string& source) {
  for (const NumericAttribute& a : kNumericAttributes) {
    if (e.ValueStr() != a.element) continue;
    const char* v = e.Attribute(a.attribute);
    if (v != nullptr && !IsNumbers(v, a.count)) {
      throw InvalidArgument(fmt::format("URDF '{}': line {}: <{} {}> must be {} finite number{}", source, e.Row(),
                                        a.element, a.attribute, a.count, a.count == 1 ? "" : "s"));
    }
  }
  for (const TiXmlElement* c = e.FirstChildElement(); c != nullptr; c = c->NextSiblingElement())
    CheckNumericAttributes(*c, source);
}

/// Checks `xml` before urdfdom reads it; returns the number of <collision> elements of each
/// link by name (urdfdom skips a collision it cannot read without failing: compared after).
std::map<std::string, int> PrecheckXml(const std::string& xml, const std::string& source) {
  if (const std::size_t bad = FirstInvalidUtf8(xml); bad != std::string_view::npos)
    throw IoError(fmt::format("URDF '{}': not UTF-8 text (malformed byte at offset {})", source, bad));
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    // TinyXML's own description is left out: messages never quote the document.
    throw IoError(fmt::format("URDF '{}': not well-formed XML (row {}, column {})", source, doc.ErrorRow(),
                              doc.ErrorCol()));
  }
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) throw IoError(fmt::format("URDF '{}': no <robot> element", source));
  CheckNumericAttributes(*robot, source);
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    const char* type = j->Attribute("type");
    const char* name = j->Attribute("name");
    const std::string t = type ? type : "";
    if ((t == "revolute" || t == "prismatic") && j->FirstChildElement("limit") == nullptr) {
      throw InvalidArgument(fmt::format("URDF '{}': joint '{}' is {} but has no <limit>", source,
                                        name ? name : "?", t));
    }
  }
  std::map<std::string, int> collisions;
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l != nullptr; l = l->NextSiblingElement("link")) {
    const char* name = l->Attribute("name");
    int n = 0;
    for (const TiXmlElement* c = l->FirstChildElement("collision"); c != nullptr; c = c->NextSiblingElement("collision")) ++n;
    if (name != nullptr) collisions[name] += n;
  }
  return collisions;
}

class MeshCache {
 public:
  std::shared_ptr<const geometry::Mesh> Get(const std::filesystem::path& file, const Eigen::Vector3d& scale,
                                            const std::string& source, const std::string& link) {
    const std::string key = fmt::format("{}|{}|{}|{}", file.string(), scale.x(), scale.y(), scale.z());
    if (auto it = cache_.find(key); it != cache_.end()) return it->second;
    if (!std::filesystem::is_regular_file(file)) {
      throw IoError(fmt::format("URDF '{}': link '{}': mesh file '{}' not found", source, link, file.string()));
    }
    geometry::Mesh mesh;
    try {
      mesh = geometry::LoadMesh(file);
    } catch (const IoError& e) {
      throw IoError(fmt::format("URDF '{}': link '{}': {}", source, link, e.what()));
    }
    for (Eigen::Vector3d& v : mesh.vertices) v = v.cwiseProduct(scale);
    if (scale.x() * scale.y() * scale.z() < 0.0) mesh.FlipOrientation();
    auto ptr = std::make_shared<const geometry::Mesh>(std::move(mesh));
    cache_.emplace(key, ptr);
    return ptr;
  }

 private:
  std::map<std::string, std::shared_ptr<const geometry::Mesh>> cache_;
};

CollisionShape ToShape(const urdf::Collision& c, const std::filesystem::path& base_dir,
                       const PackageMap& packages, MeshCache& meshes, const std::string& source,
                       const std::string& link) {
  CollisionShape s;
  s.X_LG = ToIsometry(c.origin);
  const urdf::Geometry& g = *c.geometry;
  switch (g.type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(g);
      s.type = ShapeType::kBox;
      s.size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cy = static_cast<const urdf::Cylinder&>(g);
      s.type = ShapeType::kCylinder;
      s.size = Eigen::Vector3d(cy.radius, cy.length, 0.0);
      break;
    }
    case urdf::Geometry::SPHERE: {
      s.type = ShapeType::kSphere;
      s.size = Eigen::Vector3d(static_cast<const urdf::Sphere&>(g).radius, 0.0, 0.0);
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(g);
      s.type = ShapeType::kMesh;
      s.size = Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z);
      std::filesystem::path file = ResolveUri(m.filename, base_dir, packages);
      if (!packages.confine_root.empty()) {
        file = ConfineResolvedPath(packages.confine_root, file, m.filename,
                                   fmt::format("URDF '{}': link '{}': mesh", source, link));
      }
      s.mesh_file = file.string();
      s.mesh = meshes.Get(file, s.size, source, link);
      break;
    }
  }
  if (s.type != ShapeType::kMesh) {
    IMAP_CHECK_ARG((s.size.array() >= 0.0).all() && s.size.allFinite(),
                   fmt::format("URDF '{}': link '{}': negative or non-finite primitive size", source, link));
  }
  return s;
}

RobotModel Build(const urdf::ModelInterface& urdf_model, const std::filesystem::path& base_dir,
                 const PackageMap& packages, RobotDescription description, const std::string& source) {
  const urdf::LinkConstSharedPtr root = urdf_model.getRoot();
  if (!root) throw IoError(fmt::format("URDF '{}': no root link", source));
  std::vector<Link> links;
  std::vector<Joint> joints;
  std::map<std::string, int> link_index;
  std::vector<std::string> mimic_names;  // per joint
  MeshCache meshes;
  std::deque<std::pair<urdf::LinkConstSharedPtr, int>> queue{{root, -1}};  // (link, parent joint in urdf)
  std::vector<urdf::JointConstSharedPtr> urdf_joints;
  while (!queue.empty()) {
    const auto [ul, _] = queue.front();
    queue.pop_front();
    Link link;
    link.name = ul->name;
    for (const urdf::CollisionSharedPtr& c : ul->collision_array) {
      if (c && c->geometry) link.collisions.push_back(ToShape(*c, base_dir, packages, meshes, source, ul->name));
    }
    if (link.collisions.empty() && ul->collision && ul->collision->geometry) {
      link.collisions.push_back(ToShape(*ul->collision, base_dir, packages, meshes, source, ul->name));
    }
    const int index = static_cast<int>(links.size());
    link_index[link.name] = index;
    links.push_back(std::move(link));
    for (const urdf::JointSharedPtr& uj : ul->child_joints) {
      const urdf::LinkConstSharedPtr child = urdf_model.getLink(uj->child_link_name);
      if (!child) throw IoError(fmt::format("URDF '{}': joint '{}' has unknown child", source, uj->name));
      Joint j;
      j.name = uj->name;
      j.type = ToJointType(uj->type);
      j.parent_link = index;
      j.X_PJ = ToIsometry(uj->parent_to_joint_origin_transform);
      Eigen::Vector3d axis(uj->axis.x, uj->axis.y, uj->axis.z);
      if (j.type != JointType::kFixed) {
        IMAP_CHECK_ARG(axis.norm() > 1e-12,
                       fmt::format("URDF '{}': joint '{}' has a zero axis", source, uj->name));
        j.axis_J = axis.normalized();
      }
      if (j.type == JointType::kRevolute || j.type == JointType::kPrismatic) {
        IMAP_CHECK_ARG(uj->limits != nullptr,
                       fmt::format("URDF '{}': joint '{}' is {} but has no <limit>", source, uj->name,
                                   JointTypeName(j.type)));
        j.lower = uj->limits->lower;
        j.upper = uj->limits->upper;
        IMAP_CHECK_ARG(j.lower <= j.upper,
                       fmt::format("URDF '{}': joint '{}' has lower limit {} > upper limit {}", source,
                                   uj->name, j.lower, j.upper));
      }
      if (uj->mimic) {
        j.mimic_multiplier = uj->mimic->multiplier;
        j.mimic_offset = uj->mimic->offset;
        mimic_names.push_back(uj->mimic->joint_name);
      } else {
        mimic_names.emplace_back();
      }
      joints.push_back(j);
      queue.emplace_back(child, static_cast<int>(joints.size()) - 1);
    }
  }
  // BFS pushes each link's joints in the order its child is enqueued, so the k-th joint's
  // child is link k + 1.
  std::map<std::string, int> joint_index;
  for (std::size_t k = 0; k < joints.size(); ++k) {
    joints[k].child_link = static_cast<int>(k) + 1;
    joint_index[joints[k].name] = static_cast<int>(k);
  }
  for (std::size_t k = 0; k < joints.size(); ++k) {
    if (mimic_names[k].empty()) continue;
    const auto it = joint_index.find(mimic_names[k]);
    IMAP_CHECK_ARG(it != joint_index.end(), fmt::format("URDF '{}': joint '{}' mimics unknown joint '{}'",
                                                        source, joints[k].name, mimic_names[k]));
    joints[k].mimic_joint = it->second;
  }
  std::string name = description.name.empty() ? urdf_model.getName() : description.name;
  return RobotModel(std::move(name), std::move(links), std::move(joints), std::move(description));
}

/// "a, b, c" (at most 20 names), for messages listing what exists.
template <typename Range, typename Name>
std::string NameList(const Range& range, Name name) {
  std::string out;
  std::size_t n = 0;
  for (const auto& x : range) {
    if (n == 20) {
      out += ", ...";
      break;
    }
    out += (n++ == 0 ? "" : ", ") + fmt::format("'{}'", name(x));
  }
  return out.empty() ? "none" : out;
}

/// Links of SRDF group `name` (its links, its joints' child links, its chains' links from base
/// to tip, its subgroups'), in document order without repeats.
void CollectGroupLinks(const std::map<std::string, const SrdfGroup*>& groups, const std::string& name,
                       const urdf::ModelInterface& urdf_model, const std::string& source,
                       std::vector<std::string>& links, std::set<std::string>& have, std::set<std::string>& visited) {
  if (!visited.insert(name).second) return;
  const SrdfGroup& g = *groups.at(name);  // ParseSrdf checked every group reference
  auto add = [&](const std::string& l) {
    if (have.insert(l).second) links.push_back(l);
  };
  for (const std::string& l : g.links) add(l);
  for (const std::string& j : g.joints) add(urdf_model.getJoint(j)->child_link_name);
  for (std::size_t c = 0; c < g.chains.size(); ++c) {
    std::vector<std::string> path;
    urdf::LinkConstSharedPtr l = urdf_model.getLink(g.chains[c].tip_link);
    while (l && l->name != g.chains[c].base_link) {
      path.push_back(l->name);
      l = l->getParent();
    }
    if (!l) {
      throw InvalidArgument(fmt::format("SRDF '{}': line {}: <chain> base_link '{}' is not an ancestor of tip_link '{}'",
                                        source, g.chain_lines[c], g.chains[c].base_link, g.chains[c].tip_link));
    }
    path.push_back(l->name);
    for (auto it = path.rbegin(); it != path.rend(); ++it) add(*it);
  }
  for (const std::string& sub : g.subgroups) CollectGroupLinks(groups, sub, urdf_model, source, links, have, visited);
}

/// The serial chain (base_link, tip_link) SRDF group `g` describes: its one `<chain>`, or, without
/// chains, the path through all its links (its links, its joints' child links, its subgroups')
/// from the shallowest of them or of its joints' parent links to the deepest. Throws
/// imap::InvalidArgument naming the group when it has several chains or its links are not on
/// one path from the root.
std::pair<std::string, std::string> ArmChainOf(const std::map<std::string, const SrdfGroup*>& groups,
                                               const SrdfGroup& g, const urdf::ModelInterface& urdf_model,
                                               const std::string& source) {
  const std::string where = fmt::format("SRDF '{}': line {}: <group name=\"{}\">", source, g.line, g.name);
  IMAP_CHECK_ARG(g.chains.size() <= 1,
                 fmt::format("{} has {} <chain> elements: the arm is one serial chain", where, g.chains.size()));
  if (g.chains.size() == 1) return {g.chains[0].base_link, g.chains[0].tip_link};
  std::vector<std::string> links;
  std::set<std::string> have, visited;
  CollectGroupLinks(groups, g.name, urdf_model, source, links, have, visited);
  IMAP_CHECK_ARG(!links.empty(), fmt::format("{} has no link, joint or chain to make the arm of", where));
  auto depth = [&](const std::string& name) {
    int n = 0;
    for (urdf::LinkConstSharedPtr l = urdf_model.getLink(name); l && l->getParent(); l = l->getParent()) ++n;
    return n;
  };
  std::string tip = links.front();
  for (const std::string& l : links) {
    if (depth(l) > depth(tip)) tip = l;
  }
  std::set<std::string> path;
  for (urdf::LinkConstSharedPtr l = urdf_model.getLink(tip); l; l = l->getParent()) path.insert(l->name);
  std::string base = tip;
  auto consider = [&](const std::string& l) {
    IMAP_CHECK_ARG(path.count(l) != 0, fmt::format("{} is not a serial chain: link '{}' is not on the path from the "
                                                   "root to '{}'",
                                                   where, l, tip));
    if (depth(l) < depth(base)) base = l;
  };
  for (const std::string& l : links) consider(l);
  for (const std::string& j : g.joints) consider(urdf_model.getJoint(j)->parent_link_name);
  IMAP_CHECK_ARG(base != tip, fmt::format("{} spans a single link ('{}'): the arm needs a chain of joints", where, tip));
  return {base, tip};
}

/// Fills what the sidecar takes from its SRDF (description.srdf) into the description: the arm
/// chain, the end-effector's links, the open / closed postures, the disabled pairs, the base
/// type and the passive joints. Throws imap::InvalidArgument naming the sidecar field or the
/// SRDF element.
void ApplySrdf(const urdf::ModelInterface& urdf_model, RobotDescription& d) {
  const Srdf& srdf = *d.srdf.srdf;
  std::set<std::string> link_names, joint_names;
  for (const auto& [name, _] : urdf_model.links_) link_names.insert(name);
  for (const auto& [name, _] : urdf_model.joints_) joint_names.insert(name);
  CheckSrdfNames(srdf, link_names, joint_names, urdf_model.getRoot()->name);
  const std::string src = fmt::format("SRDF '{}'", srdf.source);
  const auto group_name = [](const SrdfGroup& g) { return g.name; };
  std::map<std::string, const SrdfGroup*> groups;
  for (const SrdfGroup& g : srdf.groups) groups.emplace(g.name, &g);
  if (!d.srdf.arm_group.empty()) {
    const SrdfGroup* g = srdf.FindGroup(d.srdf.arm_group);
    IMAP_CHECK_ARG(g != nullptr, fmt::format("{}: sidecar arm.group '{}' is not a group of it (groups: {})", src,
                                             d.srdf.arm_group, NameList(srdf.groups, group_name)));
    const auto [base, tip] = ArmChainOf(groups, *g, urdf_model, srdf.source);
    d.arm.base_link = base;
    d.arm.tip_link = tip;
  }
  const SrdfEndEffector* ee = nullptr;
  const auto ee_name = [](const SrdfEndEffector& e) { return e.name; };
  if (!d.srdf.end_effector.empty()) {
    ee = srdf.FindEndEffector(d.srdf.end_effector);
    IMAP_CHECK_ARG(ee != nullptr,
                   fmt::format("{}: sidecar end_effector.srdf_end_effector '{}' is not an end-effector of it "
                               "(end-effectors: {})",
                               src, d.srdf.end_effector, NameList(srdf.end_effectors, ee_name)));
  } else if (srdf.end_effectors.size() == 1) {
    ee = &srdf.end_effectors.front();
  } else {
    // Several: the one on the arm (its parent group the arm group, or its parent link the arm tip).
    std::vector<const SrdfEndEffector*> on_arm;
    for (const SrdfEndEffector& e : srdf.end_effectors) {
      if ((!d.srdf.arm_group.empty() && e.parent_group == d.srdf.arm_group) ||
          (!d.arm.tip_link.empty() && e.parent_link == d.arm.tip_link))
        on_arm.push_back(&e);
    }
    if (on_arm.size() == 1) ee = on_arm.front();
  }
  const bool needs_ee = (d.srdf.end_effector_given && !d.srdf.end_effector_links_given) ||
                        !d.srdf.open_state.empty() || !d.srdf.closed_state.empty();
  IMAP_CHECK_ARG(ee != nullptr || !needs_ee,
                 fmt::format("{}: no end-effector to take the hand from ({} in it: {}); name one with sidecar "
                             "end_effector.srdf_end_effector",
                             src, srdf.end_effectors.size(), NameList(srdf.end_effectors, ee_name)));
  if (ee != nullptr && d.srdf.end_effector_given && !d.srdf.end_effector_links_given) {
    std::set<std::string> have, visited;
    CollectGroupLinks(groups, ee->group, urdf_model, srdf.source, d.end_effector.links, have, visited);
  }
  for (const auto& [state_name, posture, key] :
       {std::tuple{d.srdf.open_state, &d.end_effector.open, "open"},
        std::tuple{d.srdf.closed_state, &d.end_effector.closed, "closed"}}) {
    if (state_name.empty()) continue;
    const SrdfGroupState* state = srdf.FindGroupState(ee->group, state_name);
    if (state == nullptr) {
      std::vector<std::string> names;
      for (const SrdfGroupState& s : srdf.group_states) {
        if (s.group == ee->group) names.push_back(s.name);
      }
      throw InvalidArgument(fmt::format("{}: sidecar end_effector.{} '{}' is not a group state of group '{}' (its "
                                        "states: {})",
                                        src, key, state_name, ee->group,
                                        NameList(names, [](const std::string& n) { return n; })));
    }
    *posture = state->values;
  }
  for (const SrdfDisabledCollision& p : srdf.disabled_collisions) d.srdf_disabled_collisions.emplace_back(p.link1, p.link2);
  if (!d.srdf.base_given && !srdf.virtual_joints.empty()) {
    const SrdfVirtualJoint& v = srdf.virtual_joints.front();
    IMAP_CHECK_ARG(srdf.virtual_joints.size() == 1,
                   fmt::format("{}: line {}: <virtual_joint> '{}' is one of {} at the root: give the sidecar a \"base\"",
                               src, srdf.virtual_joints[1].line, srdf.virtual_joints[1].name,
                               srdf.virtual_joints.size()));
    switch (v.type) {
      case VirtualJointType::kFixed: d.base.type = BaseType::kFixed; break;
      case VirtualJointType::kPlanar: d.base.type = BaseType::kHolonomic; break;
      case VirtualJointType::kFloating:
        throw InvalidArgument(fmt::format("{}: line {}: <virtual_joint> '{}' is floating: IMAP bases are fixed or "
                                          "planar (x, y, yaw); give the sidecar a \"base\"",
                                          src, v.line, v.name));
    }
  }
  std::set<std::string> passive(d.passive_joints.begin(), d.passive_joints.end());
  for (const SrdfPassiveJoint& p : srdf.passive_joints) {
    if (passive.insert(p.name).second) d.passive_joints.push_back(p.name);
  }
}

/// URDF texts urdfdom rejected (it leaks what it parsed of them: core/common/rejected_texts.h).
RejectedTexts& Rejected() {
  static RejectedTexts rejected;
  return rejected;
}

}  // namespace

std::filesystem::path ResolveUri(const std::string& uri, const std::filesystem::path& urdf_dir,
                                 const PackageMap& packages) {
  IMAP_CHECK_ARG(!uri.empty(), "mesh URI is empty");
  constexpr std::string_view kPackage = "package://";
  constexpr std::string_view kFile = "file://";
  if (uri.rfind(kPackage, 0) == 0) {
    const std::string rest = uri.substr(kPackage.size());
    const std::size_t slash = rest.find('/');
    IMAP_CHECK_ARG(slash != std::string::npos && slash > 0,
                   fmt::format("mesh URI '{}' has no package name", uri));
    const std::string pkg = rest.substr(0, slash);
    const std::string path = rest.substr(slash + 1);
    if (const auto it = packages.packages.find(pkg); it != packages.packages.end()) return it->second / path;
    return packages.root / pkg / path;
  }
  if (uri.rfind(kFile, 0) == 0) return std::filesystem::path(uri.substr(kFile.size()));
  IMAP_CHECK_ARG(uri.find("://") == std::string::npos, fmt::format("mesh URI '{}' has an unsupported scheme", uri));
  const std::filesystem::path p(uri);
  return p.is_absolute() ? p : urdf_dir / p;
}

RobotModel LoadUrdfFromString(const std::string& urdf_xml, const std::filesystem::path& base_dir,
                              const PackageMap& packages, RobotDescription description,
                              const std::string& source_name) {
  const std::map<std::string, int> collisions = PrecheckXml(urdf_xml, source_name);
  const std::uint64_t key = RejectedTexts::Key(urdf_xml);
  if (Rejected().Contains(key))
    throw IoError(fmt::format("URDF '{}': rejected by urdfdom (as before; see its log then for the element)", source_name));
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model) {
    Rejected().Add(key);
    throw IoError(fmt::format("URDF '{}': rejected by urdfdom (see its log for the element)", source_name));
  }
  // urdfdom skips a <collision> it cannot read (a misspelt <geometry>, an unknown shape):
  // a robot missing collision geometry must not load.
  for (const auto& [name, link] : model->links_) {
    const auto it = collisions.find(name);
    const int expected = it == collisions.end() ? 0 : it->second;
    const int read = static_cast<int>(link->collision_array.size());
    if (read < expected) {
      Rejected().Add(key);
      throw InvalidArgument(fmt::format("URDF '{}': link '{}': {} of its {} <collision> elements cannot be read (a "
                                        "missing or misspelt <geometry>, or an unknown shape; urdfdom's log names it)",
                                        source_name, name, expected - read, expected));
    }
  }
  if (description.srdf.srdf) ApplySrdf(*model, description);
  return Build(*model, base_dir, packages, std::move(description), source_name);
}

RobotModel LoadUrdf(const std::filesystem::path& urdf_file, const PackageMap& packages,
                    RobotDescription description) {
  std::filesystem::path file = urdf_file;
  const std::string field = fmt::format("URDF '{}'", urdf_file.string());
  if (!packages.confine_root.empty()) file = ConfineResolvedPath(packages.confine_root, file, urdf_file.string(), field);
  const std::string xml = ReadRegularFile(file, field);
  return LoadUrdfFromString(xml, file.parent_path(), packages, std::move(description), urdf_file.string());
}

std::shared_ptr<const RobotModel> LoadRobot(const std::filesystem::path& sidecar_file,
                                            const PackageMap& packages) {
  const std::string source = sidecar_file.string();
  const std::string field = fmt::format("robot sidecar '{}'", source);
  std::filesystem::path file = sidecar_file;
  if (!packages.confine_root.empty()) file = ConfineResolvedPath(packages.confine_root, file, source, field);
  const std::string text = ReadRegularFile(file, field);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann's message quotes the text it read: name the position only.
    throw IoError(fmt::format("{}: malformed JSON at byte {}", field, e.byte));
  } catch (const nlohmann::json::exception&) {
    throw IoError(fmt::format("{}: malformed JSON", field));
  }
  RobotDescription description = ParseRobotDescription(j, source);
  IMAP_CHECK_ARG(j.contains("urdf") && j["urdf"].is_string(),
                 fmt::format("robot sidecar '{}': field 'urdf' (string) is required", source));
  if (j.contains("srdf")) {
    const std::string spec = j["srdf"].get<std::string>();  // a string: ParseRobotDescription checked
    description.srdf.srdf =
        std::make_shared<const Srdf>(LoadSrdf(file.parent_path() / spec, spec, packages.confine_root));
  }
  const std::filesystem::path urdf = file.parent_path() / j["urdf"].get<std::string>();
  return std::make_shared<const RobotModel>(LoadUrdf(urdf, packages, std::move(description)));
}

}  // namespace imap::robot
