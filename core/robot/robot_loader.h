#pragma once
/// @file
/// Loading robots: URDF through urdfdom (kinematic tree, limits, collision geometry with
/// meshes through geometry::LoadMesh) plus the JSON sidecar (robot_description.h).
///
/// Mesh URIs: `package://<pkg>/<rest>` resolves to packages[<pkg>]/<rest>, else to
/// root/<pkg>/<rest>; `file://<abs>` to <abs>; a relative path to the URDF's directory.
/// With PackageMap::confine_root set (a scene's robots: the models root), every file the loader
/// opens -- the sidecar, its "urdf", every mesh however referenced, package maps included --
/// must resolve (symlinks and ".." followed) to a regular file inside that folder
/// (core/common/confined_file.h); anything else is refused before it is read.
/// Files are read non-blocking as regular files only, with a size limit; error messages name
/// the file and the position of a syntax error, never the file's content.
///
/// Sidecar (deploy/models/robots/README.md documents every field):
/// ```json
/// { "name": "jido", "urdf": "jido.urdf",
///   "base": {"type": "differential", "x": [-10, 10], "y": [-10, 10], "yaw": [-3.1416, 3.1416]},
///   "arm": {"base_link": "arm_base", "tip_link": "arm_link6", "ik": "analytic"},
///   "tool_frame": {"link": "arm_link6", "xyz": [0, 0, 0.1], "rpy": [0, 0, 0]},
///   "end_effector": {"type": "gripper3", "links": ["gripper_palm"], "tip_radius": 0.01, ...},
///   "disabled_collisions": [["a", "b"]] }
/// ```
/// With `"srdf": "<file>"` (MoveIt SRDF, srdf.h; relative to the sidecar, confined like the
/// URDF) the arm may be `{"group": "<srdf group>"}`, end_effector.links may be left out (the
/// SRDF end-effector's group gives them), end_effector.open / closed may name group states, and
/// the SRDF's disable_collisions, virtual_joint (when the sidecar has no "base") and
/// passive_joint elements are taken (RobotDescription::srdf_disabled_collisions, base,
/// passive_joints).

#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "core/robot/robot_model.h"

namespace imap::robot {

/// Where `package://` and relative URIs point.
struct PackageMap {
  /// Fallback: package <pkg> is the folder root/<pkg>.
  std::filesystem::path root;
  /// Explicit package -> folder entries (checked first).
  std::map<std::string, std::filesystem::path> packages;
  /// When set, every file read must lie inside this folder (see the file comment); empty: no
  /// confinement (trusted callers: tools, tests).
  std::filesystem::path confine_root = {};
};

/// Resolves a URDF mesh URI to a file path (no existence check).
/// Throws imap::InvalidArgument for an empty URI or an unsupported scheme.
std::filesystem::path ResolveUri(const std::string& uri, const std::filesystem::path& urdf_dir,
                                 const PackageMap& packages);

/// Parses `urdf_file` and builds the model with `description`. Throws imap::IoError naming
/// the file when it is missing, not a regular file, larger than kMaxDocumentBytes (16 MiB), not
/// well-formed XML, rejected by urdfdom, or a mesh it
/// references is missing or unreadable (the message names the link and the mesh); and
/// imap::InvalidArgument naming the joint for a revolute/prismatic joint without <limit>,
/// or for sidecar names not in the URDF; imap::InvalidArgument when a file lies outside
/// packages.confine_root.
RobotModel LoadUrdf(const std::filesystem::path& urdf_file, const PackageMap& packages,
                    RobotDescription description = {});

/// As LoadUrdf from XML text; relative mesh paths resolve against `base_dir`; messages name
/// `source_name`. When description.srdf.srdf is set, its names are checked against the URDF and
/// what the sidecar takes from it is filled into the description (see LoadRobot).
RobotModel LoadUrdfFromString(const std::string& urdf_xml, const std::filesystem::path& base_dir,
                              const PackageMap& packages, RobotDescription description = {},
                              const std::string& source_name = "<string>");

/// Parses a sidecar document; `source` names it in messages. Throws imap::InvalidArgument
/// naming the field ("end_effector.tip_radius must be > 0, got -1").
RobotDescription ParseRobotDescription(const nlohmann::json& sidecar, const std::string& source);

/// Loads a robot from its sidecar file: reads the JSON, the "srdf" it may name and the "urdf"
/// it names (both relative to the sidecar's folder). Errors as LoadUrdf / ParseRobotDescription /
/// LoadSrdf; imap::IoError for an unreadable or malformed JSON file; imap::InvalidArgument naming
/// the sidecar field or the SRDF element for an SRDF name the URDF lacks, a sidecar name (group,
/// end-effector, group state) the SRDF lacks, an arm group that is not one serial chain, or a
/// floating virtual joint without a sidecar "base".
std::shared_ptr<const RobotModel> LoadRobot(const std::filesystem::path& sidecar_file,
                                            const PackageMap& packages);

}  // namespace imap::robot
