#include "core/scene/scene_file.h"

#include <fmt/format.h>

#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>

#include <fcl/geometry/shape/box.h>

#include "core/common/check.h"
#include "core/common/confined_file.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/shapes.h"
#include "core/robot/json_fields.h"
#include "core/robot/kinematics.h"
#include "core/robot/robot_loader.h"

namespace imap::scene {
namespace {

using robot::json::Field;

/// Parameters of a procedural shape with their defaults (shapes.h); NaN = required.
struct Param {
  const char* name;
  double value;
};

/// Reads params of `spec` against `defaults`; unknown names are errors.
std::vector<double> ReadParams(const Field& spec, std::vector<Param> defaults) {
  if (spec.has("params")) {
    const Field p = spec["params"];
    if (!p.value.is_object()) p.Fail("must be an object of named numbers");
    for (auto it = p.value.begin(); it != p.value.end(); ++it) {
      bool known = false;
      for (Param& d : defaults) {
        if (it.key() == d.name) {
          d.value = p[it.key()].number();
          known = true;
        }
      }
      if (!known) {
        std::string names;
        for (const Param& d : defaults) names += std::string(names.empty() ? "" : ", ") + d.name;
        p.Fail(fmt::format("has unknown parameter '{}' (known: {})", it.key(), names));
      }
    }
  }
  std::vector<double> out;
  for (const Param& d : defaults) {
    if (std::isnan(d.value)) spec.Fail(fmt::format("needs params.{}", d.name));
    out.push_back(d.value);
  }
  return out;
}

int Int(double v, const Field& spec, const char* name) {
  if (v != std::floor(v) || v < 0 || v > 1e6) spec.Fail(fmt::format("params.{} must be a non-negative integer", name));
  return static_cast<int>(v);
}

/// Procedural shape by name (core/geometry/shapes.h).
geometry::Mesh MakeProcedural(const Field& spec) {
  const std::string name = spec["procedural"].string();
  const double kReq = std::nan("");
  try {
    if (name == "box") {
      const auto p = ReadParams(spec, {{"sx", kReq}, {"sy", kReq}, {"sz", kReq}});
      return geometry::MakeBox(p[0], p[1], p[2]);
    }
    if (name == "cylinder") {
      const auto p = ReadParams(spec, {{"radius", kReq}, {"height", kReq}, {"segments", 32}});
      return geometry::MakeCylinder(p[0], p[1], Int(p[2], spec, "segments"));
    }
    if (name == "icosphere") {
      const auto p = ReadParams(spec, {{"radius", kReq}, {"subdivisions", 3}});
      return geometry::MakeIcosphere(p[0], Int(p[1], spec, "subdivisions"));
    }
    if (name == "torus") {
      const auto p = ReadParams(spec, {{"major_radius", kReq}, {"minor_radius", kReq}, {"major_segments", 48},
                                       {"minor_segments", 24}});
      return geometry::MakeTorus(p[0], p[1], Int(p[2], spec, "major_segments"), Int(p[3], spec, "minor_segments"));
    }
    if (name == "bottle") {
      const auto p = ReadParams(spec, {{"body_radius", 0.035}, {"height", 0.25}, {"segments", 32}});
      return geometry::MakeBottle(p[0], p[1], Int(p[2], spec, "segments"));
    }
    if (name == "drinking_glass") {
      const auto p = ReadParams(spec, {{"radius", 0.035}, {"height", 0.15}, {"segments", 32}});
      return geometry::MakeDrinkingGlass(p[0], p[1], Int(p[2], spec, "segments"));
    }
    if (name == "bowl") {
      const auto p = ReadParams(spec, {{"radius", 0.08}, {"height", 0.055}, {"wall", 0.006}, {"segments", 32}});
      return geometry::MakeBowl(p[0], p[1], p[2], Int(p[3], spec, "segments"));
    }
    if (name == "mug") {
      const auto p = ReadParams(spec, {{"radius", 0.04}, {"height", 0.1}, {"wall", 0.005}, {"segments", 32}});
      return geometry::MakeMug(p[0], p[1], p[2], Int(p[3], spec, "segments"));
    }
    if (name == "banana") {
      const auto p = ReadParams(spec, {{"length", 0.18}, {"radius", 0.018}, {"segments", 24}, {"rings", 32}});
      return geometry::MakeBanana(p[0], p[1], Int(p[2], spec, "segments"), Int(p[3], spec, "rings"));
    }
    if (name == "l_shape") {
      const auto p = ReadParams(spec, {{"a", 0.1}, {"b", 0.06}, {"t", 0.03}, {"h", 0.03}});
      return geometry::MakeLShape(p[0], p[1], p[2], p[3]);
    }
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(fmt::format("{}: {}", spec.where(), e.what()));
  }
  spec["procedural"].Fail(fmt::format("'{}' is not one of box, cylinder, icosphere, torus, bottle, drinking_glass, "
                                      "bowl, mug, banana, l_shape", name));
}

/// One shape of a body: collision geometry in the body frame plus its surface mesh.
void AddShape(const Field& spec, const std::filesystem::path& models_root, Body& body) {
  const Eigen::Isometry3d X_BG = spec.has("pose") ? spec["pose"].pose() : Eigen::Isometry3d::Identity();
  const int kinds = spec.has("box") + spec.has("cylinder") + spec.has("sphere") + spec.has("mesh") + spec.has("procedural");
  if (kinds != 1) spec.Fail("must have exactly one of box, cylinder, sphere, mesh, procedural");
  const std::string what = spec.where();
  geometry::Mesh surface;
  FclGeometryPtr geometry;
  std::string source;
  if (spec.has("box") || spec.has("cylinder") || spec.has("sphere")) {
    robot::CollisionShape s;
    if (spec.has("box")) {
      s.type = robot::ShapeType::kBox;
      s.size = spec["box"].vec3();
      if ((s.size.array() <= 0.0).any()) spec["box"].Fail("sizes must be > 0");
      surface = geometry::MakeBox(s.size.x(), s.size.y(), s.size.z());
      source = "primitive box";
    } else if (spec.has("cylinder")) {
      s.type = robot::ShapeType::kCylinder;
      const std::vector<double> rh = spec["cylinder"].numbers(2);
      if (rh[0] <= 0.0 || rh[1] <= 0.0) spec["cylinder"].Fail("[radius, length] must be > 0");
      s.size = Eigen::Vector3d(rh[0], rh[1], 0.0);
      surface = geometry::MakeCylinder(rh[0], rh[1], 32);
      source = "primitive cylinder";
    } else {
      s.type = robot::ShapeType::kSphere;
      s.size = Eigen::Vector3d(spec["sphere"].positive(), 0.0, 0.0);
      surface = geometry::MakeIcosphere(s.size.x(), 3);
      source = "primitive sphere";
    }
    geometry = MakeShapeGeometry(s, what);
  } else {
    if (spec.has("mesh")) {
      const std::string rel = spec["mesh"].string();
      const double scale = spec.has("scale") ? spec["scale"].positive() : 1.0;
      geometry::MeshLoadOptions mo;
      mo.scale = scale;
      const std::filesystem::path file = ResolveConfinedFile(models_root, rel, spec["mesh"].where());
      try {
        surface = geometry::LoadMesh(file, mo);
      } catch (const IoError& e) {
        throw IoError(fmt::format("{}: {}", spec["mesh"].where(), e.what()));
      }
      source = "mesh " + rel;
    } else {
      surface = MakeProcedural(spec);
      source = "shape " + spec["procedural"].string();
    }
    geometry = MakeMeshGeometry(surface, what);
  }
  body.shapes.push_back({geometry, X_BG});
  surface.Transform(X_BG);
  geometry::Mesh merged = body.mesh ? *body.mesh : geometry::Mesh{};
  merged.Append(surface);
  body.mesh = std::make_shared<const geometry::Mesh>(std::move(merged));
  body.source += (body.source.empty() ? "" : ", ") + source;
}

Body ParseBody(const Field& b, const std::filesystem::path& models_root) {
  Body body;
  body.name = b["name"].string();
  if (b.has("pose")) body.X_WB = b["pose"].pose();
  if (b.has("shapes")) {
    const Field shapes = b["shapes"];
    if (shapes.size() == 0) shapes.Fail("must not be empty");
    for (std::size_t i = 0; i < shapes.size(); ++i) AddShape(shapes.at(i), models_root, body);
  } else {
    // A single shape given inline on the body; its "pose" is the body's, so place it at identity.
    nlohmann::json inline_spec = b.value;
    inline_spec.erase("pose");
    inline_spec.erase("name");
    inline_spec.erase("on");
    inline_spec.erase("xy");
    inline_spec.erase("yaw");
    AddShape(Field{inline_spec, b.source, b.path}, models_root, body);
  }
  return body;
}

}  // namespace

std::filesystem::path DefaultCacheDir() {
  if (const char* d = std::getenv("IMAP_CACHE_DIR"); d && *d) return d;
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return std::filesystem::path(d) / "imap";
  if (const char* d = std::getenv("HOME"); d && *d) return std::filesystem::path(d) / ".cache" / "imap";
  return std::filesystem::temp_directory_path() / "imap-cache";
}

AcmOptions DefaultAcmOptions() {
  AcmOptions o;
  o.cache_dir = DefaultCacheDir();
  return o;
}

std::shared_ptr<const SceneModel> LoadSceneFromJson(const nlohmann::json& doc, const std::string& source,
                                                    const std::filesystem::path& models_root,
                                                    const SceneLoadOptions& options) {
  const Field root{doc, source, ""};
  if (!doc.is_object()) root.Fail("must be a JSON object");
  const std::string name = root.has("name") ? root["name"].string() : std::filesystem::path(source).stem().string();

  std::vector<Body> environment;
  if (root.has("environment")) {
    const Field env = root["environment"];
    for (std::size_t i = 0; i < env.size(); ++i) environment.push_back(ParseBody(env.at(i), models_root));
  }
  std::vector<Support> supports;
  if (root.has("supports")) {
    const Field sup = root["supports"];
    for (std::size_t i = 0; i < sup.size(); ++i) {
      const Field f = sup.at(i);
      Support s;
      if (f.has("top_of")) {
        const std::string body = f["top_of"].string();
        const auto it = std::find_if(environment.begin(), environment.end(), [&](const Body& b) { return b.name == body; });
        if (it == environment.end()) f["top_of"].Fail(fmt::format("names no environment body '{}'", body));
        std::optional<Support> top = SupportOnTopOf(*it);
        if (!top) f.Fail(fmt::format("body '{}' has no upright box to take a top from", body));
        s = std::move(*top);
      } else {
        const Field poly = f["polygon"];
        if (poly.size() < 3) poly.Fail("needs at least 3 [x, y] vertices");
        for (std::size_t k = 0; k < poly.size(); ++k) {
          const std::vector<double> xy = poly.at(k).numbers(2);
          s.polygon_W.emplace_back(xy[0], xy[1]);
        }
        s.height = f["height"].number();
        if (f.has("body")) s.body = f["body"].string();
      }
      s.name = f["name"].string();
      supports.push_back(std::move(s));
    }
  }
  auto find_support = [&](const Field& f) -> const Support& {
    const std::string n = f.string();
    for (const Support& s : supports) {
      if (s.name == n) return s;
    }
    f.Fail(fmt::format("names no support '{}'", n));
  };
  // Pose of something standing on a support: xy in the polygon, yaw, z from the lowest point.
  auto on_support = [&](const Field& f, const geometry::Mesh* mesh) {
    const Support& s = find_support(f["on"]);
    const std::vector<double> xy = f["xy"].numbers(2);
    const double yaw = f.has("yaw") ? f["yaw"].number() : 0.0;
    if (!s.Contains(Eigen::Vector2d(xy[0], xy[1]))) {
      f["xy"].Fail(fmt::format("({}, {}) is outside support '{}'", xy[0], xy[1], s.name));
    }
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    double min_z = 0.0;
    if (mesh != nullptr) {
      min_z = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector3d& v : mesh->vertices) min_z = std::min(min_z, v.z());
    }
    X.translation() = Eigen::Vector3d(xy[0], xy[1], s.height - min_z);
    return std::make_pair(X, s.name);
  };
  std::vector<Body> objects;
  if (root.has("objects")) {
    const Field objs = root["objects"];
    for (std::size_t i = 0; i < objs.size(); ++i) {
      const Field f = objs.at(i);
      Body b = ParseBody(f, models_root);
      if (f.has("on")) {
        if (f.has("pose")) f.Fail("must not have both 'on' and 'pose'");
        b.X_WB = on_support(f, b.mesh.get()).first;
      }
      objects.push_back(std::move(b));
    }
  }
  std::vector<Place> places;
  if (root.has("places")) {
    const Field pl = root["places"];
    for (std::size_t i = 0; i < pl.size(); ++i) {
      const Field f = pl.at(i);
      Place p;
      p.name = f["name"].string();
      if (f.has("on")) {
        const auto [X, s] = on_support(f, nullptr);
        p.X_WP = X;
        p.support = s;
      } else {
        p.X_WP = f["pose"].pose();
      }
      places.push_back(std::move(p));
    }
  }
  std::vector<RobotInstance> robots;
  std::map<std::string, std::shared_ptr<const RobotCollisionModel>> loaded;
  if (root.has("robots")) {
    const Field rs = root["robots"];
    for (std::size_t i = 0; i < rs.size(); ++i) {
      const Field f = rs.at(i);
      RobotInstance inst;
      inst.name = f["name"].string();
      const std::string model_file = f["model"].string();
      auto& cm = loaded[model_file];
      if (!cm) {
        std::shared_ptr<const robot::RobotModel> model;
        const std::filesystem::path sidecar =
            ResolveConfinedFile(models_root, model_file, f["model"].where(), kMaxDocumentBytes);
        try {
          model = robot::LoadRobot(sidecar, robot::PackageMap{models_root, {}, models_root});
        } catch (const IoError& e) {
          throw IoError(fmt::format("{}: {}", f["model"].where(), e.what()));
        } catch (const InvalidArgument& e) {
          throw InvalidArgument(fmt::format("{}: {}", f["model"].where(), e.what()));
        }
        cm = MakeRobotCollisionModel(model, options.acm);
      }
      inst.collision = cm;
      const robot::RobotModel& m = *cm->robot;
      if (f.has("mount")) inst.X_WM = f["mount"].pose();
      inst.q_start = m.NeutralConfiguration();
      if (f.has("base")) {
        const std::vector<double> b = f["base"].numbers(3);
        if (m.num_base_q() == 3) {
          for (int k = 0; k < 3; ++k) inst.q_start[k] = b[static_cast<std::size_t>(k)];
        } else {
          inst.X_WM = inst.X_WM * robot::PlanarPose(b[0], b[1], b[2]);
        }
      }
      if (f.has("configuration")) {
        const Field c = f["configuration"];
        if (!c.value.is_object()) c.Fail("must be an object {joint name: value}");
        for (auto it = c.value.begin(); it != c.value.end(); ++it) {
          const std::optional<int> k = m.FindQ(it.key());
          if (!k) c.Fail(fmt::format("names no configuration entry '{}' of robot model '{}'", it.key(), m.name()));
          inst.q_start[*k] = c[it.key()].number();
        }
      }
      for (int k = 0; k < m.num_q(); ++k) {
        if (inst.q_start[k] < m.q_lower()[k] - 1e-12 || inst.q_start[k] > m.q_upper()[k] + 1e-12) {
          f.Fail(fmt::format("start configuration entry '{}' = {} is outside [{}, {}]", m.q_name(k), inst.q_start[k],
                             m.q_lower()[k], m.q_upper()[k]));
        }
      }
      robots.push_back(std::move(inst));
    }
  }
  return std::make_shared<const SceneModel>(name, std::move(environment), std::move(objects), std::move(supports),
                                            std::move(places), std::move(robots));
}

std::shared_ptr<const SceneModel> LoadScene(const std::filesystem::path& file, const std::filesystem::path& models_root,
                                            const SceneLoadOptions& options) {
  const std::string field = fmt::format("scene '{}'", file.string());
  const std::string text = ReadRegularFile(file, field, kMaxDocumentBytes);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann's message quotes the text it read: name the position only.
    throw IoError(fmt::format("{}: malformed JSON at byte {}", field, e.byte));
  } catch (const nlohmann::json::exception&) {
    throw IoError(fmt::format("{}: malformed JSON", field));
  }
  return LoadSceneFromJson(doc, file.filename().string(), models_root, options);
}

}  // namespace imap::scene
