#pragma once
/// @file
/// Object decomposition (thesis ch. 4) behind one interface: inertial-axis
/// decomposition (IAD, 4.3, alg. 12), approximate convex decomposition (ACD, 4.4,
/// alg. 13-14, after Lien & Amato 2004/2006) and exact convex decomposition (4.1,
/// CGAL Nef polyhedra, for comparison). The per-method entry points are in
/// iad.h, acd.h and exact.h; they all return a DecompositionResult.
///
/// Every part is a closed, outward-oriented triangle mesh in the frame of the
/// input mesh (usually the object frame O) [m]. Cuts never move coordinates, so
/// the parts of one partition together are exactly the input solid: their
/// volumes add up to the input's to rounding (~1e-12 relative).

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/common/progress.h"
#include "core/common/stop_token.h"
#include "core/geometry/mesh.h"
#include "core/geometry/plane_split.h"
#include "core/geometry/repair.h"

namespace imap::decomposition {

/// Which decomposition to run.
enum class Method {
  kInertialAxis,       ///< IAD: cuts through the COM normal to principal axes (thesis 4.3)
  kApproximateConvex,  ///< ACD: cut the deepest notch until concavity <= lambda (thesis 4.4)
  kExact,              ///< exact convex pieces, CGAL convex_decomposition_3 (thesis 4.1)
};

/// How IAD uses the three principal axes.
enum class IadMode {
  /// Thesis fig. 4.5: the plane of each axis splits the whole object on its own,
  /// giving one two-part partition per axis (3 axes -> 6 parts); with max_depth > 1
  /// every part of partition k is split again through its own COM normal to its
  /// own k-th principal axis. Parts carry the partition index (`Part::partition`).
  kPerAxis,
  /// One partition: every part is cut through its COM normal to its axis of least
  /// inertia (its longest direction), level by level, up to max_depth / max_parts.
  kRecursive,
};

/// Options of the inertial-axis decomposition (thesis 4.3, alg. 12).
struct IadOptions {
  IadMode mode = IadMode::kPerAxis;
  /// Principal axes used by kPerAxis, indices into MassProperties::principal_axes
  /// (0 = least moment = longest direction); each in [0, 2], no repeats, non-empty.
  std::vector<int> axes = {0, 1, 2};
  /// Levels of cuts: 1 = each part of the object cut once (per axis for kPerAxis). >= 1.
  int max_depth = 1;
  /// kRecursive: stop cutting once the partition has this many parts (>= 1). kPerAxis:
  /// stop deepening a partition once it has this many parts.
  int max_parts = 64;
};

/// How the ACD tolerance lambda is given.
enum class LambdaMode {
  kAbsolute,  ///< lambda in metres
  kRelative,  ///< lambda as a fraction of the input's bounding-box diagonal
};

/// Options of the approximate convex decomposition (thesis 4.4, alg. 13-14).
struct AcdOptions {
  /// Concavity tolerance: parts whose concavity is <= lambda are not cut. > 0.
  double lambda = 0.05;
  LambdaMode lambda_mode = LambdaMode::kRelative;
  /// Stop once this many parts exist (>= 1); remaining concave parts are reported.
  int max_parts = 64;
  /// A cut is rejected when it would produce a part smaller than this [m^3] (>= 0);
  /// with relative_min_volume the value is a fraction of the input's volume.
  double min_part_volume = 1e-4;
  bool relative_min_volume = true;
  /// Planes of the fan about the notch edge on each side of the bisector (thesis
  /// 4.4.2); the fan ends at the two face planes of the notch. In [0, 32].
  int fan_steps = 6;
  /// Only notches whose dihedral bend exceeds this angle [rad] count (filters the
  /// rounding noise of flat regions). In [0, pi).
  double notch_min_angle = 1e-6;
  /// Hull facets are merged when closer to coplanar than this fraction of the bbox
  /// diagonal; mesh faces within it of a facet are on the hull (not pockets). > 0.
  double hull_tolerance = 1e-7;
};

/// Options of the exact convex decomposition (CGAL Nef polyhedra).
struct ExactOptions {
  /// Inputs with more triangles are refused with InvalidArgument: the Nef
  /// construction and convex_decomposition_3 take exact-arithmetic minutes there. >= 4.
  int max_triangles = 2000;
};

/// Options of Decompose.
struct DecompositionOptions {
  Method method = Method::kApproximateConvex;
  IadOptions iad;
  AcdOptions acd;
  ExactOptions exact;
  /// When the input is not a closed outward solid (ValidateMesh().IsSolid()), repair
  /// it first with these repairs (repair.h); when false such an input is refused.
  bool repair = true;
  geometry::RepairOptions repair_options;
  /// Progress reports: "repairing" (when the input needs it), then ACD "analysing" (the
  /// input's concavity) and "cutting" before each cut, fraction max(parts / max_parts, lambda / largest concavity left); IAD "cutting" per
  /// partition and "analysing" per part; exact "exact" once. Results do not depend on it.
  Progress progress;
};

/// One part of the decomposition.
struct Part {
  geometry::Mesh mesh;       ///< closed, outward; frame of the input [m]
  double volume = 0.0;       ///< enclosed volume [m^3] (> 0)
  double hull_volume = 0.0;  ///< volume of its convex hull [m^3] (>= volume)
  /// Concavity [m]: largest notch concavity (acd.h says how it is measured); 0 for a
  /// convex part. Computed for every method.
  double concavity = 0.0;
  int num_triangles = 0;  ///< mesh.num_triangles()
  int node = -1;          ///< its leaf in DecompositionResult::tree
  /// Index of the partition it belongs to: always 0 except IAD kPerAxis, where
  /// partition k is the one made by the k-th entry of IadOptions::axes.
  int partition = 0;
};

/// A node of the decomposition tree: the input (root, parent -1), an intermediate
/// piece that was cut, or a leaf (a returned part).
struct TreeNode {
  int parent = -1;                ///< parent node, -1 for a root
  std::vector<int> children;      ///< nodes made by cutting this one
  int part = -1;                  ///< index into parts for a leaf, else -1
  int partition = 0;              ///< as Part::partition
  int depth = 0;                  ///< number of cuts from the root
  double volume = 0.0;            ///< [m^3]
  double concavity = 0.0;         ///< [m]; as Part::concavity (0 when not measured, IAD)
  int num_triangles = 0;
  /// How this node was cut, when it has children: the plane, the section area of
  /// the cut polygons [m^2] and, for ACD, the notch edge (end points) and its
  /// concavity. A node split into its connected components has cut == false.
  bool cut = false;
  geometry::Plane plane;
  double section_area = 0.0;
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> notch;
  double notch_concavity = 0.0;  ///< [m]
};

/// Why the decomposition stopped.
enum class StopReason {
  kConverged,      ///< ACD: every part has concavity <= lambda; IAD: depth reached; exact: done
  kMaxParts,       ///< the part limit was reached with parts left to cut
  kNoValidCut,     ///< some concave part could not be cut (every candidate failed)
  kMinPartVolume,  ///< a concave part was left whole because every cut made a part too small
  /// The caller's StopToken fired: the parts cover the input but may still be concave (ACD)
  /// or uncut (IAD), and their concavity may be unmeasured (0); not a result to use.
  kStopped,
};

/// Human-readable name of a stop reason ("converged", "max_parts", ...).
const char* StopReasonName(StopReason reason);
/// Human-readable name of a method ("iad", "acd", "exact").
const char* MethodName(Method method);

/// Statistics of one run.
struct DecompositionStats {
  int cuts = 0;                ///< plane cuts made (nodes with cut == true)
  int candidate_planes = 0;    ///< ACD: candidate planes scored
  int rejected_cuts = 0;       ///< ACD: splits tried and rejected (not separating, too small)
  int hulls = 0;               ///< convex hulls computed
  double max_concavity = 0.0;  ///< largest part concavity [m]
  double lambda = 0.0;         ///< ACD: the absolute tolerance used [m]
  double input_volume = 0.0;   ///< volume of the (repaired) input [m^3]
  double seconds = 0.0;        ///< wall-clock time of the whole call [s]
};

/// The decomposition: parts, tree and statistics.
struct DecompositionResult {
  Method method = Method::kApproximateConvex;
  std::vector<Part> parts;
  std::vector<TreeNode> tree;  ///< node 0 is the input
  int num_partitions = 1;      ///< > 1 only for IAD kPerAxis
  StopReason stop_reason = StopReason::kConverged;
  DecompositionStats stats;
  /// Set when the input was repaired before decomposing: what RepairMesh did.
  std::optional<geometry::RepairReport> repair;
};

/// Decomposes `mesh` with options.method. A mesh that is not a closed outward solid
/// is repaired first (options.repair) and the result says what was repaired.
/// Throws imap::InvalidArgument for an empty mesh, out-of-range indices, non-finite
/// vertices, bad options (each message names the field and value), an input that is
/// not solid and cannot be made solid (or repair == false), and for kExact an input
/// above options.exact.max_triangles. Polls `stop` in the repair (geometry::RepairMesh),
/// between cuts, candidate planes and part analyses and, once it fires, returns at once with
/// stop_reason kStopped (stopped in the repair: no parts and no tree; kExact runs to the
/// end: its input is small). Results do not depend on `stop` when it does not fire.
DecompositionResult Decompose(const geometry::Mesh& mesh, const DecompositionOptions& options = {},
                              const StopToken& stop = {});

}  // namespace imap::decomposition
