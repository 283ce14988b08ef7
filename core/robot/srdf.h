#pragma once
/// @file
/// MoveIt's Semantic Robot Description Format (SRDF): what a URDF does not say about a robot,
/// as the MoveIt setup assistant writes it. Read here: `<group>` (chains, links, joints,
/// subgroups), `<end_effector>`, `<group_state>` (named postures), `<disable_collisions>`,
/// `<virtual_joint>` and `<passive_joint>` (top-level, or inside a group as some generated files
/// have it). Other elements (`<link_sphere_approximation>`, ...) are ignored.
///
/// The document is hostile input: at most kMaxSrdfBytes of well-formed UTF-8, at most
/// kMaxSrdfElements elements, names of at most kMaxSrdfNameLength printable characters. Every
/// error names the document, the line, the element and the attribute
/// ("SRDF 'panda.srdf': line 12: <group_state> attribute 'group' is required"), never quotes more
/// of the document than a name.

#include <cstddef>
#include <filesystem>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace imap::robot {

/// Largest SRDF text read [bytes].
inline constexpr std::size_t kMaxSrdfBytes = std::size_t{4} << 20;
/// Most elements in one SRDF document.
inline constexpr std::size_t kMaxSrdfElements = 100000;
/// Longest name (group, link, joint, state, reason) [bytes].
inline constexpr std::size_t kMaxSrdfNameLength = 256;

/// A `<chain>` of a group: the serial chain of links from base_link to tip_link.
struct SrdfChain {
  std::string base_link;
  std::string tip_link;
};

/// A `<group>`: a set of links and joints, given by links, joints (a joint brings its child
/// link), chains and other groups.
struct SrdfGroup {
  std::string name;
  std::vector<std::string> links;
  std::vector<std::string> joints;
  std::vector<SrdfChain> chains;
  std::vector<std::string> subgroups;
  int line = 0;  ///< line of the element in the document
  /// Lines of the `<link>`, `<joint>` and `<chain>` elements, parallel to links, joints, chains.
  std::vector<int> link_lines, joint_lines, chain_lines;
};

/// A `<group_state>`: a named posture of a group, joint name -> value [rad or m].
struct SrdfGroupState {
  std::string name;
  std::string group;
  std::vector<std::pair<std::string, double>> values;
  int line = 0;
  std::vector<int> value_lines;  ///< lines of the `<joint>` elements, parallel to values
};

/// An `<end_effector>`: the group `group` (the hand) attached to `parent_link` of the arm.
struct SrdfEndEffector {
  std::string name;
  std::string parent_link;
  std::string group;
  std::string parent_group;  ///< may be empty
  int line = 0;
};

/// A `<disable_collisions>` pair: never checked against each other (reason as written:
/// "Adjacent", "Never", "Default", ...).
struct SrdfDisabledCollision {
  std::string link1;
  std::string link2;
  std::string reason;
  int line = 0;
};

/// How a `<virtual_joint>` attaches the robot's root to a fixed frame.
enum class VirtualJointType { kFixed, kPlanar, kFloating };

/// "fixed", "planar", "floating".
const char* VirtualJointTypeName(VirtualJointType type);

/// A `<virtual_joint>`: the root link `child_link` moves in `parent_frame` with `type`.
struct SrdfVirtualJoint {
  std::string name;
  VirtualJointType type = VirtualJointType::kFixed;
  std::string parent_frame;
  std::string child_link;
  int line = 0;
};

/// A `<passive_joint>`: a joint that is not actuated (never planned).
struct SrdfPassiveJoint {
  std::string name;
  int line = 0;
};

/// A parsed SRDF document. Names are unique per kind (groups, end-effectors, group states of
/// one group, virtual joints); subgroups name groups of the document and form no cycle.
struct Srdf {
  std::string source;      ///< the document's name in messages
  std::string robot_name;  ///< `<robot name>`
  std::vector<SrdfGroup> groups;
  std::vector<SrdfGroupState> group_states;
  std::vector<SrdfEndEffector> end_effectors;
  std::vector<SrdfDisabledCollision> disabled_collisions;
  std::vector<SrdfVirtualJoint> virtual_joints;
  std::vector<SrdfPassiveJoint> passive_joints;

  /// The group / end-effector named `name`, or null.
  const SrdfGroup* FindGroup(std::string_view name) const;
  const SrdfEndEffector* FindEndEffector(std::string_view name) const;
  /// The state `name` of group `group`, or null.
  const SrdfGroupState* FindGroupState(std::string_view group, std::string_view name) const;
};

/// Parses SRDF text; `source` names it in messages. Throws imap::IoError for text that is too
/// large, not UTF-8, not well-formed XML or has no `<robot>` root, and imap::InvalidArgument
/// naming the line, element and attribute for a missing or malformed attribute, a repeated
/// name, an unknown virtual joint type, a subgroup naming no group or a cycle of subgroups, a
/// group state of an unknown group, an end-effector naming an unknown group, or more than
/// kMaxSrdfElements elements.
Srdf ParseSrdf(std::string_view xml, const std::string& source);

/// Reads and parses the SRDF file `file` (`spec`: the path as written, for messages). With
/// `confine_root` non-empty the file must resolve inside it (core/common/confined_file.h).
/// Errors as ParseSrdf, plus those of ReadRegularFile / ConfineResolvedPath.
Srdf LoadSrdf(const std::filesystem::path& file, const std::string& spec, const std::filesystem::path& confine_root);

/// Checks every link and joint name of `srdf` against the robot's (the URDF's): throws
/// imap::InvalidArgument naming the line, element, attribute and the unknown name. A virtual
/// joint's child_link must be `root_link`.
void CheckSrdfNames(const Srdf& srdf, const std::set<std::string>& links, const std::set<std::string>& joints,
                    const std::string& root_link);

}  // namespace imap::robot
