#include "core/geometry/mesh_parse.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <system_error>
#include <unordered_map>

#include "core/common/check.h"

namespace imap::geometry::mesh_parse {
namespace {

/// Hash of a position's bit pattern; -0 has been normalised to +0 by the caller.
struct PositionHash {
  std::size_t operator()(const std::array<std::uint64_t, 3>& k) const noexcept {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (const std::uint64_t w : k) {
      h ^= w + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    }
    return static_cast<std::size_t>(h ^ (h >> 31));
  }
};

/// Merges vertices with equal coordinates; triangles are re-indexed, order of first
/// occurrence kept (deterministic).
void WeldIdentical(Mesh& mesh, const ParseContext& ctx) {
  std::unordered_map<std::array<std::uint64_t, 3>, int, PositionHash> index;
  index.reserve(mesh.vertices.size());
  std::vector<int> remap(mesh.vertices.size());
  std::vector<Eigen::Vector3d> welded;
  welded.reserve(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if ((i & 0xFFFF) == 0xFFFF) CheckStop(ctx);
    const Eigen::Vector3d p = mesh.vertices[i] + Eigen::Vector3d::Zero();  // -0 -> +0
    const std::array<std::uint64_t, 3> key = {std::bit_cast<std::uint64_t>(p.x()),
                                              std::bit_cast<std::uint64_t>(p.y()),
                                              std::bit_cast<std::uint64_t>(p.z())};
    const auto [it, inserted] = index.try_emplace(key, static_cast<int>(welded.size()));
    if (inserted) welded.push_back(p);
    remap[i] = it->second;
  }
  for (auto& t : mesh.triangles) t = Mesh::Triangle(remap[t[0]], remap[t[1]], remap[t[2]]);
  mesh.vertices = std::move(welded);
}

}  // namespace

void Fail(const ParseContext& ctx, std::string_view reason) {
  throw IoError(fmt::format("cannot load '{}': {}", ctx.name, reason));
}

void CheckStop(const ParseContext& ctx) {
  const StopToken* stop = ctx.options->stop;
  if (stop != nullptr && stop->stop_requested()) {
    Fail(ctx, fmt::format("stopped ({}) while loading", ToString(stop->reason())));
  }
}

void MeshBuilder::ExpectVertices(long long n, bool reserve) {
  const long long have = static_cast<long long>(out_.vertices.size());
  if (n < 0 || n > ctx_.options->max_vertices - have) {
    Fail(ctx_, fmt::format("more than {} vertices (the vertex limit); the "
                           "file stores {} and {} more",
                           ctx_.options->max_vertices, have, n));
  }
  if (reserve) out_.vertices.reserve(static_cast<std::size_t>(have + n));
}

void MeshBuilder::ExpectTriangles(long long n, bool reserve) {
  const long long have = static_cast<long long>(out_.triangles.size());
  if (n < 0 || n > ctx_.options->max_triangles - have) {
    Fail(ctx_, fmt::format("more than {} triangles (the triangle limit); "
                           "{} read and {} more",
                           ctx_.options->max_triangles, have, n));
  }
  if (reserve) out_.triangles.reserve(static_cast<std::size_t>(have + n));
}

void MeshBuilder::AddPolygon(std::span<const int> corners, bool mirrored) {
  if (corners.size() < 3) {
    SkipPrimitive();
    return;
  }
  ExpectTriangles(static_cast<long long>(corners.size()) - 2, false);
  for (std::size_t c = 1; c + 1 < corners.size(); ++c) {
    if (mirrored) {
      AddTriangle(corners[0], corners[c + 1], corners[c]);
    } else {
      AddTriangle(corners[0], corners[c], corners[c + 1]);
    }
  }
}

double ToFloat32(double value) {
  if (std::isnan(value)) return value;
  if (std::abs(value) > static_cast<double>(std::numeric_limits<float>::max())) {
    return std::copysign(std::numeric_limits<double>::infinity(), value);
  }
  return static_cast<double>(static_cast<float>(value));
}

bool ParseFloatToken(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* first = token.data();
  const char* last = first + token.size();
  float f = 0.0f;
  const auto [ptr, ec] = std::from_chars(first, last, f);
  if (ptr != last) return false;
  if (ec == std::errc()) {
    value = static_cast<double>(f);
    return true;
  }
  if (ec != std::errc::result_out_of_range) return false;
  double d = 0.0;
  const auto [dptr, dec] = std::from_chars(first, last, d);
  if (dptr != last) return false;
  if (dec == std::errc()) {
    value = ToFloat32(d);
    return true;
  }
  // Beyond double: the exponent's sign tells overflow (inf) from underflow (0).
  const std::size_t e = token.find_first_of("eE");
  const bool negative = token.front() == '-';
  const bool tiny = e != std::string_view::npos && e + 1 < token.size() && token[e + 1] == '-';
  value = tiny ? (negative ? -0.0 : 0.0)
               : std::copysign(std::numeric_limits<double>::infinity(), negative ? -1.0 : 1.0);
  return true;
}

bool ParseIntToken(std::string_view token, long long& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* last = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), last, value);
  return ec == std::errc() && ptr == last;
}

Mesh FinishMesh(RawMesh raw, const ParseContext& ctx) {
  const std::size_t n = raw.vertices.size();
  for (std::size_t f = 0; f < raw.triangles.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int i = raw.triangles[f][c];
      if (i < 0 || static_cast<std::size_t>(i) >= n) {
        Fail(ctx, fmt::format("file is corrupt (triangle {} has vertex index {}, the file has {} "
                              "vertices)",
                              f, i, n));
      }
    }
  }
  if (raw.triangles.empty()) {
    Fail(ctx, raw.skipped_primitives > 0
                  ? fmt::format("file contains no triangles (only {} points/lines)", raw.skipped_primitives)
                  : std::string("file contains no triangles"));
  }
  CheckStop(ctx);
  // Keep the vertices some triangle uses, in order of first use.
  const double scale = ctx.options->scale;
  Mesh mesh;
  std::vector<int> remap(n, -1);
  mesh.vertices.reserve(std::min(n, 3 * raw.triangles.size()));
  for (std::size_t f = 0; f < raw.triangles.size(); ++f) {
    if ((f & 0xFFFF) == 0xFFFF) CheckStop(ctx);
    Mesh::Triangle& t = raw.triangles[f];
    for (int c = 0; c < 3; ++c) {
      int& r = remap[static_cast<std::size_t>(t[c])];
      if (r < 0) {
        r = static_cast<int>(mesh.vertices.size());
        mesh.vertices.push_back(scale == 1.0 ? raw.vertices[static_cast<std::size_t>(t[c])]
                                             : Eigen::Vector3d(raw.vertices[static_cast<std::size_t>(t[c])] * scale));
      }
      t[c] = r;
    }
  }
  raw.vertices = {};
  mesh.triangles = std::move(raw.triangles);
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    if (!mesh.vertices[v].allFinite()) {
      Fail(ctx, fmt::format("vertex {} has a non-finite coordinate ({}, {}, {})", v, mesh.vertices[v].x(),
                            mesh.vertices[v].y(), mesh.vertices[v].z()));
    }
  }
  if (ctx.options->weld) WeldIdentical(mesh, ctx);
  return mesh;
}

}  // namespace imap::geometry::mesh_parse
