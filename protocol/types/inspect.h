#pragma once
/// @file
/// Inspect (PROTOCOL.md, "Inspect"): validation, mass properties (Mirtich 1996) and convex hull
/// of an object, all in the world frame W (the spec's scale and pose applied), SI units.
/// Request decoding is strict (unknown members refused, every member type- and range-checked);
/// result decoding checks the type of every member it knows and ignores the others, which a
/// newer server may add.

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "protocol/wire_types.h"

namespace imap::protocol {

/// A 3x3 matrix by rows.
using Mat3 = std::array<Vec3, 3>;

/// Params of Inspect.
struct InspectRequest {
  ObjectSpec object;               ///< the object, posed in W by its spec
  std::optional<double> density;   ///< [kg/m^3] in (0, kMaxDensity]; the server's default 1 when absent
  bool operator==(const InspectRequest&) const = default;
};

/// The reply of Inspect. The mass properties (volume ... principal_axes) are all set for a
/// closed, outward-oriented solid and all absent (null on the wire) otherwise, with an issue.
struct InspectResult {
  /// Axis-aligned bounding box in W [m].
  struct Bbox {
    Vec3 min{};
    Vec3 max{};
    bool operator==(const Bbox&) const = default;
  };
  /// Wall-clock times of the stages [ms].
  struct Stats {
    double elapsed_ms = 0.0;   ///< the whole request
    double load_ms = 0.0;      ///< resolving and loading the object
    double validate_ms = 0.0;  ///< mesh validation
    double mass_ms = 0.0;      ///< mass properties
    double hull_ms = 0.0;      ///< convex hull
    bool operator==(const Stats&) const = default;
  };

  bool closed = false;       ///< every edge has two faces
  bool oriented = false;     ///< the faces agree on their orientation
  bool outward = false;      ///< the normals point out (positive signed volume)
  int64_t components = 0;    ///< connected components
  std::optional<int64_t> genus;  ///< set only for a closed, oriented mesh
  int64_t triangles = 0;    ///< of the mesh as loaded
  int64_t vertices = 0;     ///< of the mesh as loaded
  Bbox bbox;                ///< of the posed mesh
  double signed_volume = 0.0;  ///< [m^3], negative for an inward-oriented mesh
  double density = 0.0;        ///< the density used [kg/m^3]
  std::optional<double> volume;             ///< [m^3]
  std::optional<double> mass;               ///< [kg]
  std::optional<Vec3> center_of_mass;       ///< in W [m]
  std::optional<Mat3> inertia;              ///< about the centre of mass, in W [kg m^2]
  std::optional<Vec3> principal_moments;    ///< ascending [kg m^2]
  std::optional<Mat3> principal_axes;       ///< columns: the unit axes of principal_moments, in W
  double hull_volume = 0.0;                 ///< [m^3]; 0 for a flat point set (with an issue)
  std::vector<std::string> issues;          ///< what is wrong with the mesh, in words
  std::string source;                       ///< where the mesh came from ("shape:box", a file path, ...)
  Stats stats;              ///< stage times
  /// The version of the active scene the request used (PROTOCOL.md, "Scene versions"); the
  /// dispatcher adds it to every reply, null when no scene is loaded.
  std::optional<int64_t> scene_version;
  bool operator==(const InspectResult&) const = default;
};

/// Strict: `object` (object spec, required) and `density` ((0, kMaxDensity] kg/m^3); other members
/// refused with the closest name; throws ParamError naming the field ("params.density must be a
/// number in (0, 100000], got \"x\"").
InspectRequest DecodeInspectRequest(const nlohmann::json& params);
/// {"object": spec, "density": d} (density only when set).
nlohmann::json Encode(const InspectRequest& request);
/// The reply's `result`; throws ParamError naming the path ("result.bbox.min[2]") of a missing
/// member or one of the wrong type; members it does not know are ignored.
InspectResult DecodeInspectResult(const nlohmann::json& result);
/// The reply's `result` as the server sends it (unset mass properties and genus as null).
nlohmann::json Encode(const InspectResult& result);

}  // namespace imap::protocol
