#pragma once
/// @file
/// Wire types shared by every method: vectors, poses, configurations keyed by joint name,
/// and the object spec. Plain values (no Eigen: the protocol depends on nlohmann_json only);
/// the server converts them to core types. Parsers throw ParamError naming the field.

#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace imap::protocol {

/// The working range of request geometry (PROTOCOL.md, "Working range"): beyond it float
/// ray casting and collision checking lose every digit, so requests outside are refused.
/// |x|, |y|, |z| of a pose position, a point, or any object vertex after scale and pose [m].
inline constexpr double kMaxCoordinate = 1e4;
/// An object spec's scale is in [kMinScale, kMaxScale].
inline constexpr double kMinScale = 1e-6;
inline constexpr double kMaxScale = 1e6;
/// A procedural shape's lengths are in [kMinShapeLength, kMaxCoordinate] [m].
inline constexpr double kMinShapeLength = 1e-6;
/// |q| of a configuration entry [m or rad]; joint limits narrow it further.
inline constexpr double kMaxJointValue = 1e4;

/// A density is in (0, kMaxDensity] [kg/m^3] (osmium: 22 590).
inline constexpr double kMaxDensity = 1e5;

/// A 3-vector on the wire: [x, y, z] (SI units, metres for points).
using Vec3 = std::array<double, 3>;

/// A unit quaternion {"x","y","z","w"}.
struct Quaternion {
  double x = 0.0, y = 0.0, z = 0.0, w = 1.0;
  bool operator==(const Quaternion&) const = default;
};

/// {"position":[x,y,z],"orientation":{"x":..,"y":..,"z":..,"w":..}}: X_WB, the pose of a
/// body B in the world W; position [m]. Missing members default to the identity.
struct Pose {
  Vec3 position{0.0, 0.0, 0.0};
  Quaternion orientation;
  bool operator==(const Pose&) const = default;
};

/// A robot configuration keyed by joint name (base joints included) [m or rad].
using Configuration = std::map<std::string, double>;

/// An inline mesh {"vertices":[[x,y,z],...],"triangles":[[i,j,k],...]}.
struct MeshData {
  std::vector<Vec3> vertices;
  std::vector<std::array<int32_t, 3>> triangles;
  bool operator==(const MeshData&) const = default;
};

/// The object spec, the same in every method (PROTOCOL.md, "Object spec").
struct ObjectSpec {
  enum class Kind { kSceneObject, kFile, kMesh, kData, kShape };
  Kind kind = Kind::kMesh;
  std::string name;     ///< kSceneObject: the object's name in the loaded scene
  std::string file;     ///< kFile: path relative to the models root (no "..", not absolute)
  MeshData mesh;        ///< kMesh
  std::string data;     ///< kData: the decoded file bytes
  std::string format;   ///< kData: "stl" | "obj" | "ply" | "off" | "glb"
  std::string shape;    ///< kShape: procedural shape name
  nlohmann::json shape_params = nlohmann::json::object();  ///< kShape: its parameters
  std::optional<Pose> pose;  ///< X_WO; identity when absent
  double scale = 1.0;        ///< uniform scale applied before the pose (> 0)
  bool operator==(const ObjectSpec&) const = default;
};

/// Parsers; `field` is the JSON path used in error messages ("params.object").
Vec3 ParseVec3(const nlohmann::json& j, std::string_view field);
/// A point [m]: ParseVec3 with every coordinate within kMaxCoordinate.
Vec3 ParsePoint(const nlohmann::json& j, std::string_view field);
/// The orientation is normalised; a zero or non-finite quaternion is refused; the position is
/// a ParsePoint; unknown members are refused.
Pose ParsePose(const nlohmann::json& j, std::string_view field);
/// Values finite and within kMaxJointValue.
Configuration ParseConfiguration(const nlohmann::json& j, std::string_view field);
/// Vertices must be finite (the error names the first bad vertex index); triangle indices
/// must be in [0, vertices).
MeshData ParseMeshData(const nlohmann::json& j, std::string_view field);
/// Exactly one of scene_object | file | mesh | data (+format) | shape (+params), with
/// optional pose and scale (in [kMinScale, kMaxScale]); unknown members are refused. Vertex
/// magnitudes after scale and pose are the resolver's to check (files and shapes have their
/// vertices only once loaded).
ObjectSpec ParseObjectSpec(const nlohmann::json& j, std::string_view field);

/// True when `path` is relative, non-empty and has no "." / ".." / empty components other
/// than a leading "./"; the server additionally checks the resolved path stays in the root.
bool IsSafeRelativePath(std::string_view path);

nlohmann::json ToJson(const Vec3& v);
nlohmann::json ToJson(const Pose& pose);
nlohmann::json ToJson(const Configuration& q);
nlohmann::json ToJson(const MeshData& mesh);
nlohmann::json ToJson(const ObjectSpec& spec);

}  // namespace imap::protocol
