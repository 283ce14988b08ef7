#include "server/handlers/shape_factory.h"

#include <functional>
#include <algorithm>
#include <map>

#include "core/geometry/shapes.h"
#include "protocol/params.h"
#include "protocol/wire_types.h"

namespace imap::server {

namespace {

using protocol::JoinField;
using nlohmann::json;

// Reads a shape's params, remembering which keys were used so unknown ones are refused.
class ShapeParams {
 public:
  ShapeParams(const json& params, std::string field, long long max_triangles)
      : params_(params), field_(std::move(field)), max_triangles_(max_triangles) {}
  double Length(const char* key, double def) {
    used_.push_back(key);
    return protocol::GetNumberInOr(params_, field_, key, protocol::kMinShapeLength, protocol::kMaxCoordinate, def);
  }
  int Count(const char* key, int def, int lo, int hi) {
    used_.push_back(key);
    return static_cast<int>(protocol::GetIntegerOr(params_, field_, key, lo, hi, def));
  }
  /// Refuses a shape of more than the caller's limit of triangles, `triangles` counted from its
  /// params before it is built; names `key`, the count that most often is too large.
  void CheckTriangles(const char* key, long long triangles) const;
  protocol::Vec3 Point(const char* key, protocol::Vec3 def) {
    used_.push_back(key);
    const json* m = protocol::FindMember(params_, key);
    return m ? protocol::ParsePoint(*m, JoinField(field_, key)) : def;
  }
  /// Refuses a key no builder call read: every builder reads all of its keys.
  void RefuseUnknown(const std::string& shape) const {
    const std::vector<std::string_view> known(used_.begin(), used_.end());
    protocol::CheckMembers(params_, field_, known, "shape " + shape);
  }

 private:
  const json& params_;
  std::string field_;
  std::vector<std::string> used_;
  long long max_triangles_;
};

constexpr int kMaxSegments = 2048;
constexpr int kMaxSubdivisions = 8;  // 20 * 4^8 = 1.3 M triangles
void ShapeParams::CheckTriangles(const char* key, long long triangles) const {
  if (triangles > max_triangles_) {
    const json* value = protocol::FindMember(params_, key);
    protocol::ThrowParamError(JoinField(field_, key),
                              "gives a shape of " + std::to_string(triangles) + " triangles, more than the limit of " +
                                  std::to_string(max_triangles_),
                              value != nullptr ? *value : json());
  }
}

Eigen::Vector3d E(const protocol::Vec3& v) { return {v[0], v[1], v[2]}; }

using Builder = std::function<geometry::Mesh(ShapeParams&)>;

const std::map<std::string, Builder>& Builders() {
  static const std::map<std::string, Builder> kBuilders = {
      {"box", [](ShapeParams& p) { return geometry::MakeBox(p.Length("sx", 0.1), p.Length("sy", 0.1), p.Length("sz", 0.1)); }},
      {"cube", [](ShapeParams& p) { return geometry::MakeCube(p.Length("side", 0.1)); }},
      {"tetrahedron",
       [](ShapeParams& p) {
         return geometry::MakeTetrahedron(E(p.Point("a", {0, 0, 0})), E(p.Point("b", {0.1, 0, 0})),
                                          E(p.Point("c", {0, 0.1, 0})), E(p.Point("d", {0, 0, 0.1})));
       }},
      {"cylinder",
       [](ShapeParams& p) {
         return geometry::MakeCylinder(p.Length("radius", 0.03), p.Length("height", 0.1),
                                       p.Count("segments", 32, 3, kMaxSegments));
       }},
      {"icosphere",
       [](ShapeParams& p) {
         return geometry::MakeIcosphere(p.Length("radius", 0.05), p.Count("subdivisions", 3, 0, kMaxSubdivisions));
       }},
      {"torus",
       [](ShapeParams& p) {
         const double major_radius = p.Length("major_radius", 0.05);
         const double minor_radius = p.Length("minor_radius", 0.015);
         const int major_segments = p.Count("major_segments", 32, 3, kMaxSegments);
         const int minor_segments = p.Count("minor_segments", 16, 3, kMaxSegments);
         p.CheckTriangles("major_segments", 2LL * major_segments * minor_segments);
         return geometry::MakeTorus(major_radius, minor_radius, major_segments, minor_segments);
       }},
      {"bottle",
       [](ShapeParams& p) {
         return geometry::MakeBottle(p.Length("body_radius", 0.035), p.Length("height", 0.25),
                                     p.Count("segments", 32, 3, kMaxSegments));
       }},
      {"drinking_glass",
       [](ShapeParams& p) {
         return geometry::MakeDrinkingGlass(p.Length("radius", 0.035), p.Length("height", 0.15),
                                            p.Count("segments", 32, 3, kMaxSegments));
       }},
      {"bowl",
       [](ShapeParams& p) {
         return geometry::MakeBowl(p.Length("radius", 0.08), p.Length("height", 0.055), p.Length("wall", 0.006),
                                   p.Count("segments", 32, 3, kMaxSegments));
       }},
      {"mug",
       [](ShapeParams& p) {
         return geometry::MakeMug(p.Length("radius", 0.04), p.Length("height", 0.1), p.Length("wall", 0.005),
                                  p.Count("segments", 32, 3, kMaxSegments));
       }},
      {"banana",
       [](ShapeParams& p) {
         const double length = p.Length("length", 0.18);
         const double radius = p.Length("radius", 0.018);
         const int segments = p.Count("segments", 24, 3, kMaxSegments);
         const int rings = p.Count("rings", 32, 2, kMaxSegments);
         p.CheckTriangles("rings", 2LL * segments * rings);
         return geometry::MakeBanana(length, radius, segments, rings);
       }},
      {"lshape",
       [](ShapeParams& p) {
         return geometry::MakeLShape(p.Length("a", 0.1), p.Length("b", 0.06), p.Length("t", 0.03), p.Length("h", 0.03));
       }},
  };
  return kBuilders;
}

}  // namespace

std::vector<std::string> ShapeNames() {
  std::vector<std::string> names;
  for (const auto& [name, builder] : Builders()) names.push_back(name);
  return names;
}

geometry::Mesh MakeShape(const std::string& name, const json& params, const std::string& field,
                         long long max_triangles) {
  const auto it = Builders().find(name);
  if (it == Builders().end()) {
    std::string known;
    for (const std::string& n : ShapeNames()) known += (known.empty() ? "" : ", ") + n;
    protocol::ThrowParamError(JoinField(field, "shape"), "must be one of " + known, name);
  }
  ShapeParams reader(params, JoinField(field, "params"), max_triangles);
  geometry::Mesh mesh = it->second(reader);
  reader.RefuseUnknown(name);
  // The shapes whose params bound them to a few thousand triangles are counted once built.
  if (mesh.num_triangles() > max_triangles)
    protocol::ThrowParamError(JoinField(field, "params"),
                              "gives a " + name + " of " + std::to_string(mesh.num_triangles()) +
                                  " triangles, more than the limit of " + std::to_string(max_triangles),
                              params);
  return mesh;
}

}  // namespace imap::server
