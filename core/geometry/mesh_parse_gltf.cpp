// glTF 2.0 and GLB parser (mesh_parse.h), after the Khronos glTF 2.0 specification:
// triangle primitives (modes 4, 5, 6) with FLOAT VEC3 positions and u8/u16/u32 indices,
// buffers from data: URIs, the GLB BIN chunk or (files only) referenced files, the node
// tree with matrix or TRS transforms. Sparse accessors and required extensions (Draco,
// meshopt, quantization) are refused.

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/geometry/mesh_parse.h"

namespace imap::geometry::mesh_parse {
namespace {

using Json = nlohmann::json;

/// Deepest nesting of JSON objects and arrays accepted (a glTF needs about 8).
constexpr int kMaxJsonDepth = 64;

/// SAX pass that only checks the nesting depth, so that no DOM deeper than kMaxJsonDepth
/// is ever built (building or destroying one recurses once per level); polls the stop token
/// every 65536 values.
class DepthCheck : public nlohmann::json_sax<Json> {
 public:
  explicit DepthCheck(const ParseContext& ctx) : ctx_(ctx) {}
  bool null() override { return Tick(); }
  bool boolean(bool) override { return Tick(); }
  bool number_integer(number_integer_t) override { return Tick(); }
  bool number_unsigned(number_unsigned_t) override { return Tick(); }
  bool number_float(number_float_t, const string_t&) override { return Tick(); }
  bool string(string_t&) override { return Tick(); }
  bool binary(binary_t&) override { return Tick(); }
  bool start_object(std::size_t) override { return ++depth_ <= kMaxJsonDepth || (too_deep_ = true, false); }
  bool key(string_t&) override { return Tick(); }
  bool end_object() override { return --depth_, true; }
  bool start_array(std::size_t) override { return ++depth_ <= kMaxJsonDepth || (too_deep_ = true, false); }
  bool end_array() override { return --depth_, true; }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception&) override {
    error_at_ = position;
    return false;
  }
  bool too_deep() const { return too_deep_; }
  std::size_t error_at() const { return error_at_; }

 private:
  bool Tick() {
    if ((++values_ & 0xFFFF) == 0) CheckStop(ctx_);
    return true;
  }

  const ParseContext& ctx_;
  int depth_ = 0;
  bool too_deep_ = false;
  std::size_t error_at_ = 0;
  unsigned values_ = 0;
};

Json ParseJson(std::string_view text, const ParseContext& ctx) {
  DepthCheck check(ctx);
  if (!Json::sax_parse(text.begin(), text.end(), &check)) {
    if (check.too_deep()) Fail(ctx, fmt::format("file is corrupt (glTF JSON nests deeper than {} levels)", kMaxJsonDepth));
    Fail(ctx, fmt::format("file is corrupt (glTF JSON is invalid at byte {})", check.error_at()));
  }
  try {
    // Polls the stop token every 65536 parse events (a large glTF takes seconds to parse).
    unsigned events = 0;
    const auto poll = [&ctx, &events](int, nlohmann::json::parse_event_t, Json&) {
      if ((++events & 0xFFFF) == 0) CheckStop(ctx);
      return true;
    };
    return Json::parse(text.begin(), text.end(), poll);
  } catch (const Json::exception&) {
    Fail(ctx, "file is corrupt (glTF JSON is invalid)");
  }
}

/// Decodes standard base64 (RFC 4648, '=' padding optional); nullopt on any other byte.
std::optional<std::string> DecodeBase64(std::string_view in) {
  static constexpr auto kTable = [] {
    std::array<signed char, 256> t{};
    t.fill(-1);
    const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(a[i])] = static_cast<signed char>(i);
    return t;
  }();
  while (!in.empty() && in.back() == '=') in.remove_suffix(1);
  if (in.size() % 4 == 1) return std::nullopt;
  std::string out;
  out.reserve(in.size() / 4 * 3 + 2);
  std::uint32_t acc = 0;
  int bits = 0;
  for (const char c : in) {
    const int v = kTable[static_cast<unsigned char>(c)];
    if (v < 0) return std::nullopt;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

/// At most 200 characters of a uri, for messages.
std::string ShortUri(std::string_view uri) {
  return uri.size() <= 200 ? std::string(uri) : std::string(uri.substr(0, 200)) + "...";
}

/// A glTF document being read: checked accessors into its JSON.
class Gltf {
 public:
  Gltf(Json doc, std::optional<std::string_view> bin, MeshBuilder& b)
      : doc_(std::move(doc)), bin_(bin), b_(b), ctx_(b.ctx()) {}

  void Load();

 private:
  /// One decoded primitive, positions in the mesh frame.
  struct Primitive {
    std::vector<Eigen::Vector3d> positions;
    std::vector<std::array<std::uint32_t, 3>> triangles;
    long long skipped = 0;  ///< 1 for a point or line primitive
  };

  [[noreturn]] void Corrupt(const std::string& what) const { Fail(ctx_, "file is corrupt (" + what + ")"); }

  const Json& Array(const char* key) const {
    static const Json kEmpty = Json::array();
    const auto it = doc_.find(key);
    if (it == doc_.end()) return kEmpty;
    if (!it->is_array()) Corrupt(fmt::format("glTF '{}' is not an array", key));
    return *it;
  }
  const Json& Object(const Json& array, std::uint64_t i, const char* what) const {
    if (i >= array.size() || !array[i].is_object()) Corrupt(fmt::format("{} {} does not exist", what, i));
    return array[i];
  }
  /// A non-negative integer member; `fallback` when absent (nullopt: required).
  std::uint64_t Index(const Json& obj, const char* key, const std::string& where,
                      std::optional<std::uint64_t> fallback = std::nullopt) const {
    const auto it = obj.find(key);
    if (it == obj.end()) {
      if (!fallback) Corrupt(fmt::format("{} has no '{}'", where, key));
      return *fallback;
    }
    if (it->is_number_unsigned()) {
      const std::uint64_t v = it->get<std::uint64_t>();
      if (v < (std::uint64_t{1} << 53)) return v;
    } else if (it->is_number_float()) {
      const double d = it->get<double>();
      if (d >= 0.0 && d < 9007199254740992.0 && std::floor(d) == d) return static_cast<std::uint64_t>(d);
    }
    Corrupt(fmt::format("{} '{}' is not a non-negative integer", where, key));
  }
  /// `n` finite numbers of an array member, or nullopt when absent.
  template <int n>
  std::optional<std::array<double, n>> Numbers(const Json& obj, const char* key, const std::string& where) const {
    const auto it = obj.find(key);
    if (it == obj.end()) return std::nullopt;
    if (!it->is_array() || it->size() != n) Corrupt(fmt::format("{} '{}' is not an array of {} numbers", where, key, n));
    std::array<double, n> out;
    for (int i = 0; i < n; ++i) {
      const Json& v = (*it)[static_cast<std::size_t>(i)];
      if (!v.is_number() || !std::isfinite(v.get<double>())) {
        Corrupt(fmt::format("{} '{}' is not an array of {} finite numbers", where, key, n));
      }
      out[static_cast<std::size_t>(i)] = v.get<double>();
    }
    return out;
  }

  void CheckExtensions() const;
  std::string_view Buffer(std::uint64_t index);
  /// The bytes an accessor covers: `count` elements of `element_size` bytes every `stride`.
  struct View {
    const char* data;
    std::uint64_t count;
    std::uint64_t stride;
  };
  View Accessor(std::uint64_t index, std::uint64_t max_count, std::uint64_t element_size,
                const std::function<bool(const Json&)>& type_ok, const char* expected, int* component_type);
  const Primitive& DecodePrimitive(std::uint64_t mesh, std::uint64_t p);
  Eigen::Matrix4d LocalTransform(const Json& node, std::uint64_t index) const;
  void AppendMesh(std::uint64_t mesh, const Eigen::Matrix4d& X_WN);

  Json doc_;
  std::optional<std::string_view> bin_;
  MeshBuilder& b_;
  const ParseContext& ctx_;
  std::vector<std::optional<std::string>> buffers_;
  std::vector<std::vector<std::optional<Primitive>>> primitives_;
};

void Gltf::CheckExtensions() const {
  if (const auto it = doc_.find("extensionsRequired"); it != doc_.end()) {
    if (!it->is_array()) Corrupt("glTF 'extensionsRequired' is not an array");
    for (const Json& e : *it) {
      Fail(ctx_, fmt::format("glTF requires extension '{}', which is not supported",
                             e.is_string() ? ShortUri(e.get<std::string>()) : std::string("?")));
    }
  }
}

std::string_view Gltf::Buffer(std::uint64_t index) {
  const Json& buffers = Array("buffers");
  const Json& buffer = Object(buffers, index, "buffer");
  if (buffers_.size() < buffers.size()) buffers_.resize(buffers.size());
  const std::string where = fmt::format("buffer {}", index);
  const std::uint64_t length = Index(buffer, "byteLength", where);
  std::string_view bytes;
  const auto uri = buffer.find("uri");
  if (uri == buffer.end()) {
    if (index != 0 || !bin_) Corrupt(where + " has no uri and there is no GLB BIN chunk");
    bytes = *bin_;
  } else {
    if (!uri->is_string()) Corrupt(where + " uri is not a string");
    if (!buffers_[index]) {
      const std::string& u = uri->get_ref<const std::string&>();
      if (u.rfind("data:", 0) == 0) {
        const std::size_t comma = u.find(',');
        if (comma == std::string::npos || std::string_view(u).substr(0, comma).find(";base64") == std::string_view::npos) {
          Corrupt(where + " data: uri is not base64");
        }
        std::optional<std::string> decoded = DecodeBase64(std::string_view(u).substr(comma + 1));
        if (!decoded) Corrupt(where + " data: uri is not valid base64");
        buffers_[index] = std::move(*decoded);
      } else if (!ctx_.resolve) {
        Fail(ctx_, fmt::format("{} uri '{}' references data outside the mesh; inline glTF must embed its buffers "
                               "(a data: uri or the GLB BIN chunk)",
                               where, ShortUri(u)));
      } else {
        buffers_[index] = ctx_.resolve(u, where, true);
      }
    }
    bytes = *buffers_[index];
  }
  if (bytes.size() < length) {
    Fail(ctx_, fmt::format("file is truncated or corrupt ({} declares {} bytes, {} are present)", where, length,
                           bytes.size()));
  }
  return bytes.substr(0, length);
}

Gltf::View Gltf::Accessor(std::uint64_t index, std::uint64_t max_count, std::uint64_t element_size,
                          const std::function<bool(const Json&)>& type_ok, const char* expected,
                          int* component_type) {
  const Json& a = Object(Array("accessors"), index, "accessor");
  const std::string where = fmt::format("accessor {}", index);
  if (a.contains("sparse")) Fail(ctx_, where + " is sparse, which is not supported");
  if (!a.contains("bufferView")) Fail(ctx_, where + " has no bufferView (compressed or sparse data is not supported)");
  const auto type = a.find("type");
  const auto ct = a.find("componentType");
  if (type == a.end() || ct == a.end() || !type_ok(a)) Fail(ctx_, fmt::format("{} is not {}", where, expected));
  if (component_type != nullptr) *component_type = static_cast<int>(Index(a, "componentType", where));
  if (a.value("normalized", false) == true && component_type == nullptr) Fail(ctx_, where + " is normalized, which is not supported");
  const std::uint64_t count = Index(a, "count", where);
  if (count > max_count) {
    Fail(ctx_, fmt::format("{} declares {} elements, more than the limit of {} ({})", where, count, max_count,
                           component_type == nullptr ? "the vertex limit" : "the triangle limit"));
  }
  const std::uint64_t offset = Index(a, "byteOffset", where, 0);
  const std::uint64_t view_index = Index(a, "bufferView", where);
  const Json& view = Object(Array("bufferViews"), view_index, "bufferView");
  const std::string vwhere = fmt::format("bufferView {}", view_index);
  const std::string_view buffer = Buffer(Index(view, "buffer", vwhere));
  const std::uint64_t view_offset = Index(view, "byteOffset", vwhere, 0);
  const std::uint64_t view_length = Index(view, "byteLength", vwhere);
  const std::uint64_t stride = Index(view, "byteStride", vwhere, element_size);
  if (stride < element_size || stride > 256) Corrupt(fmt::format("{} byteStride {} is invalid", vwhere, stride));
  if (view_offset > buffer.size() || view_length > buffer.size() - view_offset) {
    Corrupt(fmt::format("{} lies outside its buffer", vwhere));
  }
  // All values are below 2^53 and count below 2^32, so nothing here overflows.
  if (count > 0 && (offset > view_length || (count - 1) * stride + element_size > view_length - offset)) {
    Corrupt(fmt::format("{} lies outside its bufferView", where));
  }
  return View{buffer.data() + view_offset + offset, count, stride};
}

const Gltf::Primitive& Gltf::DecodePrimitive(std::uint64_t mesh, std::uint64_t p) {
  std::optional<Primitive>& slot = primitives_[mesh][p];
  if (slot) return *slot;
  const Json& m = Object(Array("meshes"), mesh, "mesh");
  const auto prims = m.find("primitives");
  if (prims == m.end() || !prims->is_array()) Corrupt(fmt::format("mesh {} has no primitives", mesh));
  const Json& prim = Object(*prims, p, "primitive");
  const std::string where = fmt::format("mesh {} primitive {}", mesh, p);
  if (const auto ext = prim.find("extensions"); ext != prim.end() && ext->is_object() &&
                                                ext->contains("KHR_draco_mesh_compression")) {
    Fail(ctx_, where + " is Draco-compressed (KHR_draco_mesh_compression), which is not supported");
  }
  Primitive out;
  const std::uint64_t mode = Index(prim, "mode", where, 4);
  if (mode > 6) Corrupt(fmt::format("{} mode {} is unknown", where, mode));
  const auto attributes = prim.find("attributes");
  if (attributes == prim.end() || !attributes->is_object()) Corrupt(where + " has no attributes");
  if (mode < 4 || !attributes->contains("POSITION")) {
    out.skipped = 1;
    return slot.emplace(std::move(out));
  }
  const MeshLoadOptions& o = *ctx_.options;
  const View pos = Accessor(
      Index(*attributes, "POSITION", where), static_cast<std::uint64_t>(o.max_vertices), 12,
      [](const Json& a) { return a["type"] == "VEC3" && a["componentType"] == 5126; }, "a FLOAT VEC3 accessor (POSITION)",
      nullptr);
  // Checked against what the mesh holds so far before decoding: a primitive that cannot fit
  // is refused before its copy is made.
  b_.ExpectVertices(static_cast<long long>(pos.count), false);
  out.positions.reserve(pos.count);
  for (std::uint64_t i = 0; i < pos.count; ++i) {
    float v[3];
    std::memcpy(v, pos.data + i * pos.stride, sizeof v);
    out.positions.emplace_back(v[0], v[1], v[2]);
    b_.Tick();
  }
  std::vector<std::uint32_t> idx;
  if (prim.contains("indices")) {
    int ct = 0;
    const std::uint64_t index = Index(prim, "indices", where);
    const Json& a = Object(Array("accessors"), index, "accessor");
    const std::uint64_t size = a.value("componentType", 0) == 5121 ? 1 : a.value("componentType", 0) == 5123 ? 2 : 4;
    const View iv = Accessor(
        index, 3 * static_cast<std::uint64_t>(o.max_triangles) + 2, size,
        [](const Json& x) {
          return x["type"] == "SCALAR" && (x["componentType"] == 5121 || x["componentType"] == 5123 || x["componentType"] == 5125);
        },
        "an UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT SCALAR accessor (indices)", &ct);
    idx.reserve(iv.count);
    for (std::uint64_t i = 0; i < iv.count; ++i) {
      const char* q = iv.data + i * iv.stride;
      std::uint32_t v = 0;
      if (size == 1) {
        v = static_cast<unsigned char>(*q);
      } else if (size == 2) {
        std::uint16_t s;
        std::memcpy(&s, q, 2);
        v = s;
      } else {
        std::memcpy(&v, q, 4);
      }
      if (v >= pos.count) Corrupt(fmt::format("{} has index {} but {} positions", where, v, pos.count));
      idx.push_back(v);
      b_.Tick();
    }
  } else {
    idx.resize(pos.count);
    for (std::uint64_t i = 0; i < pos.count; ++i) idx[i] = static_cast<std::uint32_t>(i);
  }
  const std::size_t n = idx.size();
  const std::size_t triangles = mode == 4 ? n / 3 : n >= 3 ? n - 2 : 0;
  b_.ExpectTriangles(static_cast<long long>(triangles), false);
  out.triangles.reserve(triangles);
  if (mode == 4) {
    for (std::size_t i = 0; i + 2 < n; i += 3) out.triangles.push_back({idx[i], idx[i + 1], idx[i + 2]});
  } else if (mode == 5) {  // strip: p_i = (v_i, v_{i+1+i%2}, v_{i+2-i%2})
    for (std::size_t i = 0; i + 2 < n; ++i) {
      out.triangles.push_back(i % 2 == 0 ? std::array{idx[i], idx[i + 1], idx[i + 2]}
                                         : std::array{idx[i], idx[i + 2], idx[i + 1]});
    }
  } else {  // fan: p_i = (v_{i+1}, v_{i+2}, v_0)
    for (std::size_t i = 0; i + 2 < n; ++i) out.triangles.push_back({idx[i + 1], idx[i + 2], idx[0]});
  }
  return slot.emplace(std::move(out));
}

Eigen::Matrix4d Gltf::LocalTransform(const Json& node, std::uint64_t index) const {
  const std::string where = fmt::format("node {}", index);
  Eigen::Matrix4d X = Eigen::Matrix4d::Identity();
  if (const auto m = Numbers<16>(node, "matrix", where)) {
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r) X(r, c) = (*m)[static_cast<std::size_t>(4 * c + r)];  // column-major
    }
    return X;
  }
  const auto t = Numbers<3>(node, "translation", where);
  const auto q = Numbers<4>(node, "rotation", where);  // x, y, z, w
  const auto s = Numbers<3>(node, "scale", where);
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  if (q) {
    Eigen::Quaterniond r((*q)[3], (*q)[0], (*q)[1], (*q)[2]);
    if (r.norm() == 0.0) Corrupt(where + " rotation is a zero quaternion");
    A = r.normalized().toRotationMatrix();
  }
  if (s) A = A * Eigen::Vector3d((*s)[0], (*s)[1], (*s)[2]).asDiagonal();
  X.topLeftCorner<3, 3>() = A;
  if (t) X.topRightCorner<3, 1>() = Eigen::Vector3d((*t)[0], (*t)[1], (*t)[2]);
  return X;
}

void Gltf::AppendMesh(std::uint64_t mesh, const Eigen::Matrix4d& X_WN) {
  const Json& m = Object(Array("meshes"), mesh, "mesh");
  const auto prims = m.find("primitives");
  if (prims == m.end() || !prims->is_array()) Corrupt(fmt::format("mesh {} has no primitives", mesh));
  if (primitives_[mesh].size() < prims->size()) primitives_[mesh].resize(prims->size());
  const Eigen::Matrix3d A = X_WN.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = X_WN.topRightCorner<3, 1>();
  // A mirroring transform turns counter-clockwise faces clockwise; swapping two corners
  // keeps the stored orientation.
  const bool mirrored = A.determinant() < 0.0;
  for (std::uint64_t p = 0; p < prims->size(); ++p) {
    const Primitive& prim = DecodePrimitive(mesh, p);
    if (prim.skipped > 0) {
      b_.SkipPrimitive();
      continue;
    }
    // Instancing is capped by the limits before anything is copied.
    b_.ExpectVertices(static_cast<long long>(prim.positions.size()), false);
    b_.ExpectTriangles(static_cast<long long>(prim.triangles.size()), false);
    const int offset = b_.num_vertices();
    for (const Eigen::Vector3d& v : prim.positions) b_.AddVertex(A * v + t);
    for (const auto& tri : prim.triangles) {
      const int a = offset + static_cast<int>(tri[0]);
      const int bb = offset + static_cast<int>(tri[1]);
      const int c = offset + static_cast<int>(tri[2]);
      if (mirrored) {
        b_.AddTriangle(a, c, bb);
      } else {
        b_.AddTriangle(a, bb, c);
      }
    }
  }
}

void Gltf::Load() {
  if (!doc_.is_object()) Corrupt("glTF JSON is not an object");
  const auto asset = doc_.find("asset");
  if (asset == doc_.end() || !asset->is_object() || !asset->contains("version") || !(*asset)["version"].is_string()) {
    Corrupt("glTF has no asset.version");
  }
  const std::string& version = (*asset)["version"].get_ref<const std::string&>();
  if (version.rfind("2.", 0) != 0) Fail(ctx_, fmt::format("glTF version '{}' is not supported (2.0 only)", ShortUri(version)));
  CheckExtensions();

  // Images are never read; a uri that is not data: must still be allowed (checked only).
  const Json& images = Array("images");
  for (std::size_t i = 0; i < images.size(); ++i) {
    if (!images[i].is_object()) continue;
    const auto uri = images[i].find("uri");
    if (uri == images[i].end() || !uri->is_string()) continue;
    const std::string& u = uri->get_ref<const std::string&>();
    if (u.rfind("data:", 0) == 0) continue;
    if (!ctx_.resolve) {
      Fail(ctx_, fmt::format("image {} uri '{}' references data outside the mesh; inline glTF must embed it", i,
                             ShortUri(u)));
    }
    ctx_.resolve(u, fmt::format("image {}", i), false);
  }

  const Json& meshes = Array("meshes");
  primitives_.resize(meshes.size());
  const Json& nodes = Array("nodes");
  // Nodes form disjoint strict trees (spec 3.5.3): every node has at most one parent, so
  // the walk below visits each node at most once.
  std::vector<std::int64_t> parent(nodes.size(), -1);
  for (std::uint64_t n = 0; n < nodes.size(); ++n) {
    const Json& node = Object(nodes, n, "node");
    const auto children = node.find("children");
    if (children == node.end()) continue;
    if (!children->is_array()) Corrupt(fmt::format("node {} children is not an array", n));
    for (const Json& c : *children) {
      if (!c.is_number_unsigned() || c.get<std::uint64_t>() >= nodes.size()) {
        Corrupt(fmt::format("node {} has a child that is not a node", n));
      }
      const std::uint64_t ci = c.get<std::uint64_t>();
      if (parent[ci] >= 0 || ci == n) Corrupt(fmt::format("node {} has more than one parent (glTF nodes form trees)", ci));
      parent[ci] = static_cast<std::int64_t>(n);
    }
    b_.Tick();
  }
  std::vector<std::uint64_t> roots;
  const Json& scenes = Array("scenes");
  if (!scenes.empty()) {
    const Json& scene = Object(scenes, Index(doc_, "scene", "glTF", 0), "scene");
    if (const auto list = scene.find("nodes"); list != scene.end()) {
      if (!list->is_array()) Corrupt("scene nodes is not an array");
      // Roots are unique (spec: scene.nodes has unique items), so every node is visited at
      // most once and the walk is linear in the number of nodes.
      std::vector<bool> listed(nodes.size(), false);
      for (const Json& r : *list) {
        if (!r.is_number_unsigned() || r.get<std::uint64_t>() >= nodes.size()) Corrupt("a scene root is not a node");
        const std::uint64_t root = r.get<std::uint64_t>();
        if (parent[root] >= 0) Corrupt(fmt::format("scene root node {} has a parent", root));
        if (listed[root]) Corrupt(fmt::format("scene lists root node {} more than once", root));
        listed[root] = true;
        roots.push_back(root);
      }
    }
  } else {
    for (std::uint64_t n = 0; n < nodes.size(); ++n) {
      if (parent[n] < 0) roots.push_back(n);
    }
  }
  // A node whose ancestors form a cycle never hangs from a root, so the walk ends.
  struct Item {
    std::uint64_t node;
    Eigen::Matrix4d X_WP;
  };
  std::vector<Item> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, Eigen::Matrix4d::Identity()});
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    b_.Tick();
    const Json& node = nodes[item.node];
    const Eigen::Matrix4d X_WN = item.X_WP * LocalTransform(node, item.node);
    if (node.contains("mesh")) {
      const std::uint64_t mesh = Index(node, "mesh", fmt::format("node {}", item.node));
      if (mesh >= meshes.size()) Corrupt(fmt::format("node {} references missing mesh {}", item.node, mesh));
      AppendMesh(mesh, X_WN);
    }
    if (const auto children = node.find("children"); children != node.end()) {
      for (auto c = children->rbegin(); c != children->rend(); ++c) stack.push_back({c->get<std::uint64_t>(), X_WN});
    }
  }
}

}  // namespace

void ParseGltf(std::string_view data, bool binary, MeshBuilder& b) {
  const ParseContext& ctx = b.ctx();
  if (!binary) {
    try {
      Gltf(ParseJson(data, ctx), std::nullopt, b).Load();
    } catch (const Json::exception&) {
      Fail(ctx, "file is corrupt (a glTF value has the wrong JSON type)");
    }
    return;
  }
  const auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, data.data() + at, 4);
    return v;
  };
  if (data.size() < 20 || u32(0) != 0x46546C67) Fail(ctx, "file is corrupt or not a valid glb file (no GLB header)");
  if (u32(4) != 2) Fail(ctx, fmt::format("GLB version {} is not supported (2 only)", u32(4)));
  const std::uint64_t length = u32(8);
  if (length < 20) Fail(ctx, "file is corrupt (GLB header declares fewer than 20 bytes)");
  if (length > data.size()) {
    Fail(ctx, fmt::format("file is truncated (GLB header declares {} bytes, {} are present)", length, data.size()));
  }
  data = data.substr(0, static_cast<std::size_t>(length));
  const std::uint64_t json_length = u32(12);
  if (u32(16) != 0x4E4F534A || json_length > data.size() - 20) Fail(ctx, "file is truncated or corrupt (GLB JSON chunk)");
  const std::string_view json = data.substr(20, static_cast<std::size_t>(json_length));
  std::optional<std::string_view> bin;
  const std::size_t next = 20 + static_cast<std::size_t>(json_length);
  if (data.size() - next >= 8) {
    const std::uint64_t bin_length = u32(next);
    if (u32(next + 4) == 0x004E4942) {
      if (bin_length > data.size() - next - 8) Fail(ctx, "file is truncated (GLB BIN chunk is longer than the file)");
      bin = data.substr(next + 8, static_cast<std::size_t>(bin_length));
    }
  }
  try {
    Gltf(ParseJson(json, ctx), bin, b).Load();
  } catch (const Json::exception&) {
    Fail(ctx, "file is corrupt (a glTF value has the wrong JSON type)");
  }
}

}  // namespace imap::geometry::mesh_parse
