#pragma once
/// @file
/// Decompose (PROTOCOL.md, "Decompose"): object decomposition of thesis chapter 4 (ACD, IAD,
/// exact), parts and cut planes in the world frame W, SI units. The options and the
/// decomposition itself are shared with GraspPlan's "decomposition" member. Request decoding is
/// strict (unknown members refused, every member type- and range-checked); result decoding checks
/// the type of every member it knows and ignores the others, which a newer server may add.

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/wire_types.h"

namespace imap::protocol {

/// "method": which decomposition.
enum class DecompositionMethod {
  kAcd,    ///< "acd": approximate convex decomposition (thesis 4.4)
  kIad,    ///< "iad": inertial-axis decomposition (thesis 4.3)
  kExact,  ///< "exact": exact convex decomposition (CGAL Nef polyhedra)
};

/// "lambda_mode": how the ACD tolerance is given.
enum class LambdaMode {
  kRelative,  ///< "relative": a fraction of the bounding-box diagonal
  kAbsolute,  ///< "absolute": metres
};

/// "iad.mode".
enum class IadMode {
  kPerAxis,    ///< "per_axis": one two-part partition per axis (thesis fig. 4.5)
  kRecursive,  ///< "recursive": cut the parts again, one partition
};

/// "iad": IAD options; every member optional (the server's default when absent).
struct IadOptions {
  std::optional<IadMode> mode;           ///< per_axis when absent
  std::optional<std::vector<int>> axes;  ///< principal axes, each 0, 1 or 2 (0 = least moment)
  std::optional<int> max_depth;          ///< levels of cuts, 1..16
  std::optional<int> max_parts;          ///< 1..4096
  bool operator==(const IadOptions&) const = default;
};

/// Decomposition options (Decompose's params, GraspPlan's "decomposition"); every member optional
/// (the core's default when absent: core/decomposition/decomposition.h).
struct DecompositionOptions {
  std::optional<DecompositionMethod> method;  ///< acd when absent
  std::optional<double> lambda;               ///< ACD tolerance, (0, kMaxCoordinate] (see lambda_mode)
  std::optional<LambdaMode> lambda_mode;      ///< relative when absent
  std::optional<int> max_parts;               ///< ACD part limit, 1..4096
  std::optional<double> min_part_volume;      ///< [m^3] or a fraction of the volume, [0, 1e13]
  std::optional<bool> relative_min_volume;    ///< min_part_volume is a fraction of the object's volume
  std::optional<int> fan_steps;               ///< ACD candidate planes per side of a notch, 0..32
  std::optional<IadOptions> iad;
  std::optional<int> max_triangles;           ///< exact: larger inputs refused, 4..1000000
  std::optional<bool> repair;                 ///< repair a mesh that is not a closed outward solid first
  bool operator==(const DecompositionOptions&) const = default;
};

/// The member names of DecompositionOptions; a caller that embeds them refuses the others.
inline constexpr std::array<std::string_view, 10> kDecompositionOptionNames = {
    "method", "lambda", "lambda_mode", "max_parts", "min_part_volume", "relative_min_volume",
    "fan_steps", "iad", "max_triangles", "repair"};

/// The options among the members of object `obj` at path `field`: each type- and range-checked,
/// ParamError naming the field; `iad`'s unknown members are refused; members of `obj` that are
/// not options are the caller's to refuse (with its own members added to kDecompositionOptionNames).
DecompositionOptions DecodeDecompositionOptions(const nlohmann::json& obj, std::string_view field);
/// Adds the set options to object `obj`.
void EncodeInto(const DecompositionOptions& options, nlohmann::json& obj);

/// "output": what a part carries.
enum class DecomposeOutput {
  kInline,   ///< "inline": each part's mesh
  kSummary,  ///< "summary": no meshes
};

/// Params of Decompose.
struct DecomposeRequest {
  /// "export": the parts as mesh files, base64 in the reply (the server writes nothing).
  struct Export {
    /// "obj", "stl", "ply" or "glb" (ASCII case ignored); the file names end in it as given.
    std::string format;
    std::optional<bool> single_file;  ///< one GLB with every part as a node; only with "glb"
    bool operator==(const Export&) const = default;
  };
  ObjectSpec object;                      ///< the object, posed in W by its spec
  DecompositionOptions options;           ///< at the top level of params on the wire
  std::optional<DecomposeOutput> output;  ///< inline when absent
  std::optional<Export> export_;          ///< "export" on the wire
  bool operator==(const DecomposeRequest&) const = default;
};

/// A decomposition in W (Decompose's result, GraspPlan's "decomposition" summary).
struct Decomposition {
  /// One part: a closed outward mesh.
  struct Part {
    double volume = 0.0;       ///< [m^3]
    double hull_volume = 0.0;  ///< of its convex hull [m^3]
    double concavity = 0.0;    ///< largest notch concavity [m]; 0 when convex
    int64_t triangles = 0;     ///< of its mesh
    int64_t node = -1;         ///< its leaf in `tree`
    int64_t partition = 0;     ///< its partition (> 0 only for IAD per axis)
    std::optional<MeshData> mesh;  ///< in W; with output "inline" only
    bool operator==(const Part&) const = default;
  };
  /// The notch edge a cut went through (ACD).
  struct Notch {
    Vec3 a{};                 ///< one end, in W [m]
    Vec3 b{};                 ///< the other end, in W [m]
    double concavity = 0.0;   ///< [m]
    bool operator==(const Notch&) const = default;
  };
  /// How a node was cut. Wire: {"plane": {"normal", "point"}, "section_area", "notch"?}.
  struct Cut {
    Vec3 normal{};             ///< plane normal, unit, in W
    Vec3 point{};              ///< a point of the plane, in W [m]
    double section_area = 0.0; ///< of the cut polygons [m^2]
    std::optional<Notch> notch;
    bool operator==(const Cut&) const = default;
  };
  /// A node of the decomposition tree: the input (root), a piece that was cut, or a part.
  struct Node {
    int64_t parent = -1;            ///< -1 for the root
    std::vector<int64_t> children;  ///< nodes made by cutting this one
    int64_t part = -1;              ///< index into `parts` for a leaf, else -1
    int64_t partition = 0;          ///< as Part::partition
    int64_t depth = 0;              ///< cuts from the root
    double volume = 0.0;            ///< [m^3]
    double concavity = 0.0;         ///< [m]; 0 when not measured (IAD)
    int64_t triangles = 0;          ///< of its mesh
    std::optional<Cut> cut;         ///< set when the node was cut by a plane
    bool operator==(const Node&) const = default;
  };
  /// Counters and times.
  struct Stats {
    int64_t cuts = 0;               ///< plane cuts made
    int64_t candidate_planes = 0;   ///< ACD: candidate planes scored
    int64_t rejected_cuts = 0;      ///< ACD: cuts tried and rejected
    int64_t hulls = 0;              ///< convex hulls computed
    double max_concavity = 0.0;     ///< largest part concavity [m]
    double lambda = 0.0;            ///< ACD: the absolute tolerance used [m]
    double input_volume = 0.0;      ///< of the (repaired) input [m^3]
    double decompose_ms = 0.0;      ///< the decomposition itself [ms]
    std::optional<double> elapsed_ms;  ///< the whole request [ms]; Decompose only
    bool operator==(const Stats&) const = default;
  };
  std::string method;        ///< "acd", "iad" or "exact"
  std::string stop_reason;   ///< why it stopped ("converged", "max_parts", ...)
  int64_t partitions = 1;    ///< > 1 only for IAD per axis
  std::vector<Part> parts;   ///< the final parts (the leaves of `tree`)
  std::vector<Node> tree;    ///< node 0 is the input
  Stats stats;               ///< counters and times
  std::optional<std::vector<std::string>> repaired;  ///< the repairs made when the input was repaired
  bool operator==(const Decomposition&) const = default;
};

/// The reply of Decompose: the decomposition's members at the top level, plus source and files.
struct DecomposeResult {
  /// An exported file.
  struct File {
    std::string name;             ///< "part_<i>.<format>" or "parts.glb"
    std::optional<int64_t> part;  ///< the part it holds (one file per part)
    std::optional<int64_t> parts; ///< how many parts it holds (single_file)
    std::string data;             ///< the file bytes; base64 on the wire ("base64")
    bool operator==(const File&) const = default;
  };
  Decomposition decomposition;            ///< at the top level of result on the wire
  std::string source;                     ///< where the mesh came from ("shape:bottle", ...)
  std::optional<std::vector<File>> files; ///< with "export" only
  /// The version of the active scene the request used (PROTOCOL.md, "Scene versions"); the
  /// dispatcher adds it to every reply, null when no scene is loaded.
  std::optional<int64_t> scene_version;
  bool operator==(const DecomposeResult&) const = default;
};

/// Strict: `object` (object spec, required), the options, `output`, `export` {format,
/// single_file}; unknown members refused with the closest name; throws ParamError naming the
/// field ("params.export.single_file needs format \"glb\"").
DecomposeRequest DecodeDecomposeRequest(const nlohmann::json& params);
/// Params as a client sends them (set members only).
nlohmann::json Encode(const DecomposeRequest& request);

/// A decomposition at path `field` ("result", "result.decomposition"); throws ParamError naming
/// the path of a missing member or one of the wrong type; unknown members are ignored.
Decomposition DecodeDecomposition(const nlohmann::json& value, std::string_view field);
/// A decomposition as the server sends it (mesh, cut, notch, elapsed_ms, repaired when set).
nlohmann::json Encode(const Decomposition& decomposition);

/// The reply's `result`; throws ParamError naming the path ("result.stats.elapsed_ms") of a
/// missing member or one of the wrong type (or base64 that does not decode); members it does not
/// know are ignored.
DecomposeResult DecodeDecomposeResult(const nlohmann::json& result);
/// The reply's `result` as the server sends it.
nlohmann::json Encode(const DecomposeResult& result);

}  // namespace imap::protocol
