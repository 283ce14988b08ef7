#pragma once
/// @file
/// Internal to the mesh loaders (mesh_io.cpp): the bounds-checked format parsers and what
/// they share. Not part of the geometry API.
///
/// A parser turns the bytes of one file into a RawMesh through a MeshBuilder, which enforces
/// MeshLoadOptions' limits and polls its stop token; FinishMesh turns the RawMesh into the
/// Mesh LoadMesh returns. Every parser reads only inside the bytes it is given and checks a
/// declared count against the bytes present before reserving memory for it.

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/geometry/mesh_io.h"

namespace imap::geometry::mesh_parse {

/// A mesh as a parser produces it: positions as read (float32 values, node transforms
/// applied), triangles indexing them (polygons fanned, mirrored instances swapped). Indices
/// are not yet checked against the vertex count.
struct RawMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Mesh::Triangle> triangles;
  long long skipped_primitives = 0;  ///< points, lines and faces of fewer than 3 corners
};

/// How a parser obtains a file the mesh references (a glTF buffer or image): given the uri
/// as written in the file and what it is ("buffer 2"), returns its bytes (empty when
/// `read` is false: the reference is only checked) or throws IoError. Empty function: the
/// data may reference nothing outside itself.
using ResolveReference =
    std::function<std::string(std::string_view uri, std::string_view what, bool read)>;

/// What a parser works under.
struct ParseContext {
  std::string name;               ///< for messages: the file name or "<memory>.fmt"
  const MeshLoadOptions* options;  ///< limits and stop token; never null
  ResolveReference resolve;        ///< empty: external references refused
};

/// Throws IoError "cannot load 'NAME': reason".
[[noreturn]] void Fail(const ParseContext& ctx, std::string_view reason);

/// Throws IoError "cannot load 'NAME': stopped (reason)" when the context's stop token has
/// fired.
void CheckStop(const ParseContext& ctx);

/// Appends to a RawMesh under the context's limits; polls the stop token every 65536 calls.
class MeshBuilder {
 public:
  MeshBuilder(const ParseContext& ctx, RawMesh& out) : ctx_(ctx), out_(out) {}

  /// Refuses (IoError) `n` more vertices when they would pass max_vertices; reserves them
  /// when `reserve` (call it only once `n` has been checked against the bytes present).
  void ExpectVertices(long long n, bool reserve);
  /// Refuses `n` more triangles when they would pass max_triangles; reserves likewise.
  void ExpectTriangles(long long n, bool reserve);

  /// Appends a vertex; refuses the one past max_vertices.
  void AddVertex(const Eigen::Vector3d& p) {
    if (static_cast<long long>(out_.vertices.size()) >= ctx_.options->max_vertices) ExpectVertices(1, false);
    out_.vertices.push_back(p);
    Tick();
  }
  /// Appends a triangle (indices unchecked); refuses the one past max_triangles.
  void AddTriangle(int a, int b, int c) {
    if (static_cast<long long>(out_.triangles.size()) >= ctx_.options->max_triangles) ExpectTriangles(1, false);
    out_.triangles.emplace_back(a, b, c);
    Tick();
  }
  /// Appends a triangle whose corners are new vertices (an STL facet); counts against
  /// max_triangles only.
  void AddSoupTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    if (static_cast<long long>(out_.triangles.size()) >= ctx_.options->max_triangles) ExpectTriangles(1, false);
    const int i = static_cast<int>(out_.vertices.size());
    out_.vertices.push_back(a);
    out_.vertices.push_back(b);
    out_.vertices.push_back(c);
    out_.triangles.emplace_back(i, i + 1, i + 2);
    Tick();
  }
  /// Reserves room for `n` soup triangles (call it once `n` is checked).
  void ReserveSoup(long long n) {
    ExpectTriangles(n, true);
    out_.vertices.reserve(out_.vertices.size() + 3 * static_cast<std::size_t>(n));
  }
  /// Fans a polygon from its first corner; fewer than 3 corners count as a skipped
  /// primitive. `mirrored` swaps the last two corners of every triangle.
  void AddPolygon(std::span<const int> corners, bool mirrored = false);
  /// Counts a point, line or face of fewer than 3 corners that is not a triangle.
  void SkipPrimitive() { ++out_.skipped_primitives; }
  /// Polls the stop token every 65536 calls.
  void Tick() {
    if ((++ticks_ & 0xFFFF) == 0) CheckStop(ctx_);
  }

  int num_vertices() const { return static_cast<int>(out_.vertices.size()); }
  long long num_triangles() const { return static_cast<long long>(out_.triangles.size()); }
  const ParseContext& ctx() const { return ctx_; }

 private:
  const ParseContext& ctx_;
  RawMesh& out_;
  unsigned ticks_ = 0;
};

/// `value` rounded to float32 then widened; beyond the float range it is ±inf (the finite
/// check reports it), never undefined behaviour.
double ToFloat32(double value);

/// Parses a number written in text ("1", "-2.5e3", "+.5", "nan", "inf") as float32 widened
/// to double; false when `token` is not entirely a number. Values beyond the float range
/// give ±inf, values below its smallest subnormal 0.
bool ParseFloatToken(std::string_view token, double& value);
/// Parses a decimal integer ("-12", "+3"); false when `token` is not entirely one or does
/// not fit in long long.
bool ParseIntToken(std::string_view token, long long& value);

/// Binary STL (little endian) or ASCII STL; every facet corner becomes its own vertex.
void ParseStl(std::string_view data, MeshBuilder& b);
/// Wavefront OBJ: `v` and `f` lines only (v, v/vt, v//vn, v/vt/vn, negative indices).
void ParseObj(std::string_view data, MeshBuilder& b);
/// OFF with the optional ST/C/N prefixes ("OFF", "COFF", "NOFF", "STCNOFF"), `#` comments.
void ParseOff(std::string_view data, MeshBuilder& b);
/// PLY ascii, binary_little_endian and binary_big_endian with any property layout.
void ParsePly(std::string_view data, MeshBuilder& b);
/// glTF 2.0 JSON (`binary` false) or GLB container (`binary` true).
void ParseGltf(std::string_view data, bool binary, MeshBuilder& b);

/// The Mesh LoadMesh returns: indices checked, no triangles refused, unreferenced vertices
/// dropped (the rest in order of first use), scaled, finite-checked and, when
/// `options.weld`, welded.
Mesh FinishMesh(RawMesh raw, const ParseContext& ctx);

}  // namespace imap::geometry::mesh_parse
