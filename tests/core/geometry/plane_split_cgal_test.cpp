// Oracle test: SplitMeshByPlane against CGAL's Polygon_mesh_processing::clip
// (clip_volume = true keeps the clipped part closed). The only file of the
// plane split that includes CGAL; slow to compile (~90 s), kept to one TU.
//
// GCC 12 at -O2 with the sanitizers (IMAP_SANITIZE) reports a false
// -Wmaybe-uninitialized inside CGAL's Epic_converter and Point_inside_vertical_ray_cast
// (as in core/decomposition/exact_cgal.cpp); the code is CGAL's, so the warning is silenced
// for this file only, before every include (it is attributed to <bits/stl_pair.h>).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/clip.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Surface_mesh.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/common/rng.h"
#include "core/geometry/plane_split.h"
#include "core/geometry/shapes.h"

namespace imap::geometry {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<K::Point_3>;
using Eigen::Vector3d;
using Clock = std::chrono::steady_clock;

SurfaceMesh ToCgal(const Mesh& m) {
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> v;
  v.reserve(m.vertices.size());
  for (const auto& p : m.vertices) v.push_back(sm.add_vertex(K::Point_3(p.x(), p.y(), p.z())));
  for (const auto& t : m.triangles) sm.add_face(v[t[0]], v[t[1]], v[t[2]]);
  return sm;
}

/// Volume of the part of `mesh` on the negative side of normal·x = offset, by CGAL.
double CgalClipVolume(const Mesh& mesh, const Vector3d& normal, double offset, double* seconds) {
  SurfaceMesh sm = ToCgal(mesh);
  const auto start = Clock::now();
  const bool ok = PMP::clip(sm, K::Plane_3(normal.x(), normal.y(), normal.z(), -offset),
                            CGAL::parameters::clip_volume(true));
  *seconds += std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_TRUE(ok);
  return sm.number_of_faces() == 0 ? 0.0 : CGAL::to_double(PMP::volume(sm));
}

double Volume(const Mesh& m) {
  double v6 = 0.0;
  for (const auto& t : m.triangles) v6 += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]]));
  return v6 / 6.0;
}

void CompareWithClip(const std::string& name, const Mesh& mesh, const Vector3d& center, int planes,
                     std::uint64_t seed) {
  Rng rng(seed);
  const double v = Volume(mesh);
  double cgal_seconds = 0.0, our_seconds = 0.0;
  for (int i = 0; i < planes; ++i) {
    SCOPED_TRACE(name + " plane " + std::to_string(i));
    const Vector3d n = Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
    const Plane plane = Plane::Through(center + 0.01 * Vector3d(rng.Normal(), rng.Normal(), rng.Normal()), n);
    const auto start = Clock::now();
    const PlaneSplitResult r = SplitMeshByPlane(mesh, plane);
    our_seconds += std::chrono::duration<double>(Clock::now() - start).count();
    ASSERT_EQ(r.outcome, PlaneSplitResult::Outcome::kSplit);
    const double below = CgalClipVolume(mesh, plane.normal, plane.offset, &cgal_seconds);
    const double above = CgalClipVolume(mesh, -plane.normal, -plane.offset, &cgal_seconds);
    EXPECT_NEAR(Volume(r.below), below, 1e-9 * v);
    EXPECT_NEAR(Volume(r.above), above, 1e-9 * v);
    EXPECT_NEAR(below + above, v, 1e-9 * v);
  }
  std::printf("[ timing ] %s (%d triangles): SplitMeshByPlane %.3f ms, CGAL clip %.3f ms per side\n", name.c_str(),
              mesh.num_triangles(), 1e3 * our_seconds / planes, 1e3 * cgal_seconds / (2 * planes));
}

TEST(PlaneSplitCgalTest, CubeVolumesMatchClip) {
  CompareWithClip("cube", MakeCube(0.1), Vector3d::Zero(), 20, 1);
}

TEST(PlaneSplitCgalTest, IcosphereVolumesMatchClip) {
  CompareWithClip("icosphere", MakeIcosphere(0.05, 4), Vector3d::Zero(), 15, 2);
}

TEST(PlaneSplitCgalTest, TorusVolumesMatchClip) {
  CompareWithClip("torus", MakeTorus(0.1, 0.03, 64, 32), Vector3d::Zero(), 15, 3);
}

TEST(PlaneSplitCgalTest, MugVolumesMatchClip) {
  CompareWithClip("mug", MakeMug(), Vector3d(0.0, 0.0, 0.05), 15, 4);
}

}  // namespace
}  // namespace imap::geometry
