#include "core/robot/srdf.h"

#include <fmt/format.h>
#include <tinyxml.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include "core/common/check.h"
#include "core/common/confined_file.h"
#include "core/robot/utf8.h"

namespace imap::robot {
namespace {

/// Deepest element nesting accepted (an SRDF needs 3; TinyXML parses recursively).
constexpr int kMaxDepth = 32;

/// Element count and nesting depth of `xml` by a scan of its tags (comments, CDATA,
/// processing instructions and quoted attribute values skipped), before TinyXML parses it.
/// Throws imap::InvalidArgument / imap::IoError past the limits.
void CheckStructure(std::string_view xml, const std::string& source) {
  std::size_t elements = 0;
  int depth = 0;
  auto skip_to = [&](std::size_t from, std::string_view end) {
    const std::size_t k = xml.find(end, from);
    return k == std::string_view::npos ? xml.size() : k + end.size();
  };
  for (std::size_t i = 0; i < xml.size();) {
    if (xml[i] != '<') {
      ++i;
      continue;
    }
    const std::string_view rest = xml.substr(i);
    if (rest.substr(0, 4) == "<!--") {
      i = skip_to(i + 4, "-->");
    } else if (rest.substr(0, 9) == "<![CDATA[") {
      i = skip_to(i + 9, "]]>");
    } else if (rest.substr(0, 2) == "<?") {
      i = skip_to(i + 2, "?>");
    } else if (rest.substr(0, 2) == "<!") {
      i = skip_to(i + 2, ">");
    } else if (rest.substr(0, 2) == "</") {
      --depth;
      i = skip_to(i + 2, ">");
    } else {
      ++elements;
      ++depth;
      if (elements > kMaxSrdfElements)
        throw InvalidArgument(fmt::format("SRDF '{}': more than {} elements", source, kMaxSrdfElements));
      if (depth > kMaxDepth)
        throw InvalidArgument(fmt::format("SRDF '{}': elements nested deeper than {}", source, kMaxDepth));
      char quote = 0;
      std::size_t k = i + 1;
      for (; k < xml.size(); ++k) {
        const char c = xml[k];
        if (quote != 0) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          break;
        }
      }
      if (k < xml.size() && xml[k - 1] == '/') --depth;
      i = k + 1;
    }
  }
}

/// Reads the attributes of one element, with messages naming the line, element and attribute.
class Element {
 public:
  Element(const TiXmlElement& e, const std::string& source) : e_(e), source_(source) {}

  int line() const { return e_.Row(); }

  [[noreturn]] void Fail(const char* attribute, const std::string& what) const {
    throw InvalidArgument(
        fmt::format("SRDF '{}': line {}: <{}> attribute '{}' {}", source_, e_.Row(), e_.ValueStr(), attribute, what));
  }
  [[noreturn]] void FailElement(const std::string& what) const {
    throw InvalidArgument(fmt::format("SRDF '{}': line {}: <{}> {}", source_, e_.Row(), e_.ValueStr(), what));
  }

  /// Required name attribute: non-empty, at most kMaxSrdfNameLength bytes, no control characters.
  std::string Name(const char* attribute) const {
    const char* v = e_.Attribute(attribute);
    if (v == nullptr) Fail(attribute, "is required");
    const std::string s = v;
    if (s.empty()) Fail(attribute, "must not be empty");
    if (s.size() > kMaxSrdfNameLength) Fail(attribute, fmt::format("is longer than {} bytes", kMaxSrdfNameLength));
    for (const char c : s) {
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) Fail(attribute, "must not contain control characters");
    }
    return s;
  }

  /// Optional name attribute: empty when absent.
  std::string OptionalName(const char* attribute) const {
    return e_.Attribute(attribute) == nullptr ? std::string() : Name(attribute);
  }

  /// Required attribute holding one finite number.
  double Number(const char* attribute) const {
    const char* v = e_.Attribute(attribute);
    if (v == nullptr) Fail(attribute, "is required");
    const char* p = v;
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') ++p;
    char* end = nullptr;
    const double x = std::strtod(p, &end);
    if (end == p || !std::isfinite(x)) Fail(attribute, "must be a finite number");
    while (*end == ' ' || *end == '\t' || *end == '\n' || *end == '\r') ++end;
    if (*end != '\0') Fail(attribute, "must be one finite number (joints of several values are not supported)");
    return x;
  }

 private:
  const TiXmlElement& e_;
  const std::string& source_;
};

SrdfGroup ParseGroup(const TiXmlElement& g, const std::string& source, std::vector<SrdfPassiveJoint>& passive) {
  const Element ge(g, source);
  SrdfGroup group;
  group.name = ge.Name("name");
  group.line = ge.line();
  for (const TiXmlElement* c = g.FirstChildElement(); c != nullptr; c = c->NextSiblingElement()) {
    const Element ce(*c, source);
    const std::string& tag = c->ValueStr();
    if (tag == "link") {
      group.links.push_back(ce.Name("name"));
      group.link_lines.push_back(ce.line());
    } else if (tag == "joint") {
      group.joints.push_back(ce.Name("name"));
      group.joint_lines.push_back(ce.line());
    } else if (tag == "chain") {
      group.chains.push_back({ce.Name("base_link"), ce.Name("tip_link")});
      group.chain_lines.push_back(ce.line());
    } else if (tag == "group") {
      group.subgroups.push_back(ce.Name("name"));
    } else if (tag == "passive_joint") {
      // Generated files put it in the group: the joint is the group's and passive.
      group.joints.push_back(ce.Name("name"));
      group.joint_lines.push_back(ce.line());
      passive.push_back({group.joints.back(), ce.line()});
    }
  }
  return group;
}

SrdfGroupState ParseGroupState(const TiXmlElement& s, const std::string& source) {
  const Element se(s, source);
  SrdfGroupState state;
  state.name = se.Name("name");
  state.group = se.Name("group");
  state.line = se.line();
  std::set<std::string> seen;
  for (const TiXmlElement* j = s.FirstChildElement("joint"); j != nullptr; j = j->NextSiblingElement("joint")) {
    const Element je(*j, source);
    std::string joint = je.Name("name");
    if (!seen.insert(joint).second)
      je.Fail("name", fmt::format("repeats joint '{}' in group state '{}'", joint, state.name));
    state.values.emplace_back(std::move(joint), je.Number("value"));
    state.value_lines.push_back(je.line());
  }
  if (state.values.empty()) se.FailElement(fmt::format("'{}' has no <joint> value", state.name));
  return state;
}

/// Throws when subgroups name unknown groups or form a cycle.
void CheckSubgroups(const Srdf& srdf) {
  std::map<std::string, const SrdfGroup*> by_name;
  for (const SrdfGroup& g : srdf.groups) by_name[g.name] = &g;
  auto fail = [&](const SrdfGroup& g, const std::string& what) {
    throw InvalidArgument(fmt::format("SRDF '{}': line {}: <group name=\"{}\"> {}", srdf.source, g.line, g.name, what));
  };
  for (const SrdfGroup& g : srdf.groups) {
    for (const std::string& s : g.subgroups) {
      if (by_name.count(s) == 0) fail(g, fmt::format("includes unknown group '{}'", s));
    }
  }
  // Depth-first search, 0 unvisited / 1 on the stack / 2 done.
  std::map<std::string, int> mark;
  std::vector<std::pair<const SrdfGroup*, std::size_t>> stack;
  for (const SrdfGroup& root : srdf.groups) {
    if (mark[root.name] != 0) continue;
    stack.emplace_back(&root, 0);
    mark[root.name] = 1;
    while (!stack.empty()) {
      auto& [g, next] = stack.back();
      if (next == g->subgroups.size()) {
        mark[g->name] = 2;
        stack.pop_back();
        continue;
      }
      const std::string& s = g->subgroups[next++];
      const int m = mark[s];
      if (m == 1) fail(*g, fmt::format("includes group '{}', which includes it (a cycle of subgroups)", s));
      if (m == 0) {
        mark[s] = 1;
        stack.emplace_back(by_name[s], 0);
      }
    }
  }
}

}  // namespace

const char* VirtualJointTypeName(VirtualJointType type) {
  switch (type) {
    case VirtualJointType::kFixed: return "fixed";
    case VirtualJointType::kPlanar: return "planar";
    case VirtualJointType::kFloating: return "floating";
  }
  return "?";
}

const SrdfGroup* Srdf::FindGroup(std::string_view name) const {
  for (const SrdfGroup& g : groups) {
    if (g.name == name) return &g;
  }
  return nullptr;
}

const SrdfEndEffector* Srdf::FindEndEffector(std::string_view name) const {
  for (const SrdfEndEffector& e : end_effectors) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

const SrdfGroupState* Srdf::FindGroupState(std::string_view group, std::string_view name) const {
  for (const SrdfGroupState& s : group_states) {
    if (s.group == group && s.name == name) return &s;
  }
  return nullptr;
}

Srdf ParseSrdf(std::string_view xml, const std::string& source) {
  if (xml.size() > kMaxSrdfBytes)
    throw IoError(fmt::format("SRDF '{}': larger than {} bytes", source, kMaxSrdfBytes));
  if (const std::size_t bad = FirstInvalidUtf8(xml); bad != std::string_view::npos)
    throw IoError(fmt::format("SRDF '{}': not UTF-8 text (malformed byte at offset {})", source, bad));
  if (const std::size_t nul = xml.find('\0'); nul != std::string_view::npos)
    throw IoError(fmt::format("SRDF '{}': NUL byte at offset {}", source, nul));
  CheckStructure(xml, source);
  TiXmlDocument doc;
  const std::string text(xml);
  doc.Parse(text.c_str());
  if (doc.Error()) {
    // TinyXML's own description is left out: messages never quote the document.
    throw IoError(
        fmt::format("SRDF '{}': not well-formed XML (row {}, column {})", source, doc.ErrorRow(), doc.ErrorCol()));
  }
  const TiXmlElement* robot = doc.RootElement();
  if (robot == nullptr || robot->ValueStr() != "robot") throw IoError(fmt::format("SRDF '{}': no <robot> root element", source));
  Srdf srdf;
  srdf.source = source;
  // Names seen per kind (the document may hold kMaxSrdfElements of them: no quadratic search).
  std::set<std::string> groups, end_effectors, virtual_joints;
  srdf.robot_name = Element(*robot, source).OptionalName("name");
  for (const TiXmlElement* e = robot->FirstChildElement(); e != nullptr; e = e->NextSiblingElement()) {
    const Element el(*e, source);
    const std::string& tag = e->ValueStr();
    if (tag == "group") {
      SrdfGroup g = ParseGroup(*e, source, srdf.passive_joints);
      if (!groups.insert(g.name).second) el.Fail("name", fmt::format("repeats group '{}'", g.name));
      srdf.groups.push_back(std::move(g));
    } else if (tag == "group_state") {
      srdf.group_states.push_back(ParseGroupState(*e, source));
    } else if (tag == "end_effector") {
      SrdfEndEffector ee{el.Name("name"), el.Name("parent_link"), el.Name("group"), el.OptionalName("parent_group"),
                         el.line()};
      if (!end_effectors.insert(ee.name).second) el.Fail("name", fmt::format("repeats end-effector '{}'", ee.name));
      srdf.end_effectors.push_back(std::move(ee));
    } else if (tag == "disable_collisions") {
      SrdfDisabledCollision d{el.Name("link1"), el.Name("link2"), el.OptionalName("reason"), el.line()};
      if (d.link1 == d.link2) el.Fail("link2", fmt::format("names the same link as link1 ('{}')", d.link1));
      srdf.disabled_collisions.push_back(std::move(d));
    } else if (tag == "virtual_joint") {
      SrdfVirtualJoint v;
      v.name = el.Name("name");
      const std::string type = el.Name("type");
      if (type == "fixed") {
        v.type = VirtualJointType::kFixed;
      } else if (type == "planar") {
        v.type = VirtualJointType::kPlanar;
      } else if (type == "floating") {
        v.type = VirtualJointType::kFloating;
      } else {
        el.Fail("type", fmt::format("must be fixed, planar or floating; got '{}'", type));
      }
      v.parent_frame = el.Name("parent_frame");
      v.child_link = el.Name("child_link");
      v.line = el.line();
      if (!virtual_joints.insert(v.name).second) el.Fail("name", fmt::format("repeats virtual joint '{}'", v.name));
      srdf.virtual_joints.push_back(std::move(v));
    } else if (tag == "passive_joint") {
      srdf.passive_joints.push_back({el.Name("name"), el.line()});
    }
  }
  CheckSubgroups(srdf);
  std::set<std::pair<std::string, std::string>> states;
  for (const SrdfGroupState& s : srdf.group_states) {
    auto fail = [&](const char* attribute, const std::string& what) {
      throw InvalidArgument(
          fmt::format("SRDF '{}': line {}: <group_state> attribute '{}' {}", source, s.line, attribute, what));
    };
    if (groups.count(s.group) == 0) fail("group", fmt::format("names unknown group '{}'", s.group));
    if (!states.emplace(s.group, s.name).second)
      fail("name", fmt::format("repeats state '{}' of group '{}'", s.name, s.group));
  }
  for (const SrdfEndEffector& ee : srdf.end_effectors) {
    auto fail = [&](const char* attribute, const std::string& what) {
      throw InvalidArgument(
          fmt::format("SRDF '{}': line {}: <end_effector> attribute '{}' {}", source, ee.line, attribute, what));
    };
    if (groups.count(ee.group) == 0) fail("group", fmt::format("names unknown group '{}'", ee.group));
    if (!ee.parent_group.empty() && groups.count(ee.parent_group) == 0)
      fail("parent_group", fmt::format("names unknown group '{}'", ee.parent_group));
  }
  return srdf;
}

Srdf LoadSrdf(const std::filesystem::path& file, const std::string& spec, const std::filesystem::path& confine_root) {
  const std::string field = fmt::format("SRDF '{}'", spec);
  std::filesystem::path path = file;
  if (!confine_root.empty()) path = ConfineResolvedPath(confine_root, path, spec, field, kMaxSrdfBytes);
  const std::string text = ReadRegularFile(path, field, kMaxSrdfBytes);
  return ParseSrdf(text, spec);
}

void CheckSrdfNames(const Srdf& srdf, const std::set<std::string>& links, const std::set<std::string>& joints,
                    const std::string& root_link) {
  auto check = [&](const std::set<std::string>& known, const char* kind, const std::string& name, int line,
                   const char* element, const char* attribute) {
    if (known.count(name) == 0) {
      throw InvalidArgument(fmt::format("SRDF '{}': line {}: <{}> attribute '{}' names {} '{}', not in the URDF",
                                        srdf.source, line, element, attribute, kind, name));
    }
  };
  for (const SrdfGroup& g : srdf.groups) {
    for (std::size_t i = 0; i < g.links.size(); ++i) check(links, "link", g.links[i], g.link_lines[i], "link", "name");
    for (std::size_t i = 0; i < g.joints.size(); ++i)
      check(joints, "joint", g.joints[i], g.joint_lines[i], "joint", "name");
    for (std::size_t i = 0; i < g.chains.size(); ++i) {
      check(links, "link", g.chains[i].base_link, g.chain_lines[i], "chain", "base_link");
      check(links, "link", g.chains[i].tip_link, g.chain_lines[i], "chain", "tip_link");
    }
  }
  for (const SrdfGroupState& s : srdf.group_states) {
    for (std::size_t i = 0; i < s.values.size(); ++i)
      check(joints, "joint", s.values[i].first, s.value_lines[i], "joint", "name");
  }
  for (const SrdfEndEffector& ee : srdf.end_effectors)
    check(links, "link", ee.parent_link, ee.line, "end_effector", "parent_link");
  for (const SrdfDisabledCollision& d : srdf.disabled_collisions) {
    check(links, "link", d.link1, d.line, "disable_collisions", "link1");
    check(links, "link", d.link2, d.line, "disable_collisions", "link2");
  }
  for (const SrdfPassiveJoint& p : srdf.passive_joints) check(joints, "joint", p.name, p.line, "passive_joint", "name");
  for (const SrdfVirtualJoint& v : srdf.virtual_joints) {
    if (v.child_link != root_link) {
      throw InvalidArgument(fmt::format(
          "SRDF '{}': line {}: <virtual_joint> attribute 'child_link' names '{}', not the URDF's root link '{}'",
          srdf.source, v.line, v.child_link, root_link));
    }
  }
}

}  // namespace imap::robot
