#include "core/geometry/raycast.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <type_traits>

#include "core/common/check.h"

namespace imap::geometry {
namespace {

using Eigen::Vector3d;

// ---------------------------------------------------------------------------
// Embree device and errors.

// Embree's error callback runs on the thread that made the failing call; the
// text is kept per thread until CheckEmbree turns it into an exception.
thread_local std::string t_embree_message;

void OnEmbreeError(void* /*user*/, RTCError /*code*/, const char* message) {
  t_embree_message = message != nullptr ? message : "";
}

const char* EmbreeErrorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "RTC_ERROR_NONE";
    case RTC_ERROR_UNKNOWN: return "RTC_ERROR_UNKNOWN";
    case RTC_ERROR_INVALID_ARGUMENT: return "RTC_ERROR_INVALID_ARGUMENT";
    case RTC_ERROR_INVALID_OPERATION: return "RTC_ERROR_INVALID_OPERATION";
    case RTC_ERROR_OUT_OF_MEMORY: return "RTC_ERROR_OUT_OF_MEMORY";
    case RTC_ERROR_UNSUPPORTED_CPU: return "RTC_ERROR_UNSUPPORTED_CPU";
    case RTC_ERROR_CANCELLED: return "RTC_ERROR_CANCELLED";
  }
  return "RTC_ERROR_<unrecognised>";
}

/// Throws EmbreeError if the last Embree call on this thread failed.
void CheckEmbree(RTCDevice device, const char* call) {
  const RTCError code = rtcGetDeviceError(device);
  if (code == RTC_ERROR_NONE) return;
  std::string text = std::move(t_embree_message);
  t_embree_message.clear();
  throw EmbreeError(fmt::format("Embree {} failed: {}{}{}", call, EmbreeErrorName(code),
                                text.empty() ? "" : ": ", text));
}

/// One Embree device for the whole process (creating one costs ~ms and a thread
/// pool; scenes on one device are independent and thread-safe to query).
/// Function-local static: thread-safe initialisation; each caster retains it, so
/// it outlives casters with static storage too.
class SharedDevice {
 public:
  static RTCDevice Get() {
    static const SharedDevice instance;
    return instance.device_;
  }

 private:
  SharedDevice() {
    device_ = rtcNewDevice("verbose=0");
    if (device_ == nullptr) {
      throw EmbreeError(fmt::format("Embree rtcNewDevice failed: {}",
                                    EmbreeErrorName(rtcGetDeviceError(nullptr))));
    }
    rtcSetDeviceErrorFunction(device_, &OnEmbreeError, nullptr);
  }
  ~SharedDevice() { rtcReleaseDevice(device_); }
  SharedDevice(const SharedDevice&) = delete;
  SharedDevice& operator=(const SharedDevice&) = delete;

  RTCDevice device_ = nullptr;
};

std::string Format(const Vector3d& v) { return fmt::format("({}, {}, {})", v.x(), v.y(), v.z()); }

// First ClosestPoint search radius, as a fraction of the half bbox diagonal.
constexpr double kInitialSearchFraction = 1.0 / 32.0;

// Coordinates whose float conversion is safe, relative to the BVH centre [m]: below Embree's
// FLT_LARGE (1.844e18), the bound its ray.valid() asserts on ray origins, so no ray we fill
// can trip that assertion (which aborts the process).
constexpr double kMaxFloatCoordinate = 1e18;

}  // namespace

// ---------------------------------------------------------------------------
// Triangle primitives in double.

namespace {

/// Möller–Trumbore without the parallel test: solves origin + t·d = a + u·e1 + v·e2.
inline void SolveRayPlane(const Vector3d& origin, const Vector3d& d, const Vector3d& a,
                          const Vector3d& e1, const Vector3d& e2, double& t, double& u,
                          double& v) {
  const Vector3d pvec = d.cross(e2);
  const double inv_det = 1.0 / e1.dot(pvec);
  const Vector3d s = origin - a;
  const Vector3d qvec = s.cross(e1);
  u = s.dot(pvec) * inv_det;
  v = d.dot(qvec) * inv_det;
  t = e2.dot(qvec) * inv_det;
}

// A ray is treated as parallel to a plane when the sine of their angle is
// below this: t would be dominated by rounding.
constexpr double kParallelSine = 1e-12;

}  // namespace

bool IntersectRayTrianglePlane(const Vector3d& origin, const Vector3d& direction, const Vector3d& a,
                               const Vector3d& b, const Vector3d& c, double& t, double& u,
                               double& v) {
  const Vector3d e1 = b - a;
  const Vector3d e2 = c - a;
  // det = -(e1 x e2)·direction = -|e1 x e2| |direction| sin(angle).
  const double det = e1.dot(direction.cross(e2));
  const double limit = kParallelSine * e1.cross(e2).norm() * direction.norm();
  if (!(std::abs(det) > limit)) return false;
  SolveRayPlane(origin, direction, a, e1, e2, t, u, v);
  return true;
}

Vector3d ClosestPointOnTriangle(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                                const Vector3d& c) {
  // Ericson, Real-Time Collision Detection, sec. 5.1.5 (ClosestPtPointTriangle).
  const Vector3d ab = b - a;
  const Vector3d ac = c - a;
  const Vector3d ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;  // vertex region A

  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;  // vertex region B

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {  // edge region AB
    const double w = d1 / (d1 - d3);
    return a + w * ab;
  }

  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;  // vertex region C

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {  // edge region AC
    const double w = d2 / (d2 - d6);
    return a + w * ac;
  }

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {  // edge region BC
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return b + w * (c - b);
  }

  // Face region. va + vb + vc > 0 here for a non-degenerate triangle; a
  // degenerate one always ends in a vertex or edge region above.
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom;
  const double w = vc * denom;
  return a + v * ab + w * ac;
}

// ---------------------------------------------------------------------------
// The model.

namespace internal {

/// The plane of one face in the BVH frame: all the fast refinement path reads
/// (32 bytes, one cache line; refinement right after a traversal is bound by
/// this one miss).
struct alignas(32) FacePlane {
  Vector3d n;  ///< unit outward normal (zero if degenerate)
  double w;    ///< n · (a − center) [m]
};

/// A face as the point queries read it (closest point, overlap, faces near),
/// all in one place: its corners (copies of the mesh's, so that distances are
/// the same bits as from the mesh), its plane in the BVH frame and how far the
/// corners lie off that plane: 0 up to rounding, more for slivers, whose unit
/// normal is rounded. Every point of the face lies within `slack` of the plane,
/// so |n · (p − center) − w| − slack bounds the face's distance to p from below.
/// (Two cache lines: the plane test reads only the first.)
struct alignas(64) PointFace {
  Vector3d n;        ///< unit outward normal (zero if degenerate)
  double w;          ///< n · (a − center) [m]
  double slack;      ///< max |n · (corner − a)| [m]
  Vector3d a, b, c;  ///< corners, mesh frame [m]
};

/// Everything a query reads. RayCaster::Impl derives from it only to have a
/// name the header can forward-declare; the helpers here take this type.
struct RayCasterData {
  Mesh mesh;
  std::vector<Vector3d> normals;
  std::vector<FacePlane> planes;
  /// Per face, in face order: what the point queries read.
  std::vector<PointFace> point_faces;
  /// 1 / (smallest altitude) of each face [1/m]: turns a float position error
  /// into a barycentric one (inf for degenerate faces).
  std::vector<float> inv_altitude;
  Aabb box;                            ///< bounding box of the vertices, mesh frame [m]
  Vector3d center = Vector3d::Zero();  ///< BVH frame origin, in the mesh frame [m]
  double half_diagonal = 0.0;          ///< half the bbox diagonal [m]
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;

  RayCasterData() = default;
  RayCasterData(const RayCasterData&) = delete;
  RayCasterData& operator=(const RayCasterData&) = delete;
  ~RayCasterData() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }
};

}  // namespace internal

struct RayCaster::Impl : internal::RayCasterData {};

namespace {

/// Unit direction of a ray and checked bounds; throws InvalidArgument.
Vector3d CheckRay(const char* query, const internal::RayCasterData& m, const Vector3d& origin,
                  const Vector3d& direction, double t_min, double t_max) {
  IMAP_CHECK_ARG(((origin - m.center).array().abs() < kMaxFloatCoordinate).all(),
                 fmt::format("{}: origin must be finite and within {} m of the mesh, got {}", query,
                             kMaxFloatCoordinate, Format(origin)));
  IMAP_CHECK_ARG(direction.allFinite(),
                 fmt::format("{}: direction must be finite, got {}", query, Format(direction)));
  IMAP_CHECK_ARG(t_min >= 0.0 && std::isfinite(t_min),
                 fmt::format("{}: t_min must be finite and >= 0, got {}", query, t_min));
  IMAP_CHECK_ARG(t_max >= t_min,
                 fmt::format("{}: t_max must be >= t_min = {}, got {}", query, t_min, t_max));
  const double norm2 = direction.squaredNorm();
  if (norm2 > 1e-200 && norm2 < 1e200) return direction / std::sqrt(norm2);
  // Rare: |direction| near under- or overflow of its square; pre-scale.
  const double max_abs = direction.cwiseAbs().maxCoeff();
  IMAP_CHECK_ARG(max_abs > 0.0,
                 fmt::format("{}: direction must be non-zero, got {}", query, Format(direction)));
  return (direction / max_abs).normalized();
}

void FillRay(const internal::RayCasterData& m, const Vector3d& origin, const Vector3d& d, double t_min,
             double t_max, RTCRay& ray) {
  const Vector3d o = origin - m.center;
  ray.org_x = static_cast<float>(o.x());
  ray.org_y = static_cast<float>(o.y());
  ray.org_z = static_cast<float>(o.z());
  ray.tnear = static_cast<float>(t_min);
  ray.dir_x = static_cast<float>(d.x());
  ray.dir_y = static_cast<float>(d.y());
  ray.dir_z = static_cast<float>(d.z());
  ray.time = 0.0f;
  ray.tfar = t_max >= static_cast<double>(std::numeric_limits<float>::max())
                 ? std::numeric_limits<float>::infinity()
                 : static_cast<float>(t_max);
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
}

/// Recomputes Embree's hit (face f, float t, u, v) in double on the original
/// triangle; d is the unit direction. Clamps barycentrics onto the triangle.
RayHit RefineHit(const internal::RayCasterData& m, int f, const Vector3d& origin, const Vector3d& d,
                 float t_f, float u_f, float v_f) {
  const internal::FacePlane& plane = m.planes[f];
  const double cos_angle = d.dot(plane.n);
  RayHit hit;
  hit.face = f;
  hit.normal = plane.n;
  hit.front_facing = cos_angle < 0.0;

  // Fast path: Embree's barycentrics are inside by more than their float error
  // bound (positions rounded to float in a frame of radius ~ half_diagonal +
  // |origin| + t), so the double hit is inside too: intersect the double plane.
  const double t0 = t_f;
  // (L1 norm: an upper bound of the Euclidean one without a square root.)
  const double bary_error = 16.0 * std::numeric_limits<float>::epsilon() *
                            (m.half_diagonal + (origin - m.center).lpNorm<1>() + t0) *
                            m.inv_altitude[f];
  const double margin = std::min({static_cast<double>(u_f), static_cast<double>(v_f),
                                  1.0 - static_cast<double>(u_f) - static_cast<double>(v_f)});
  if (std::abs(cos_angle) > kParallelSine && margin > bary_error) {
    const double t = (plane.w - plane.n.dot(origin - m.center)) / cos_angle;
    // Refinement only moves the hit by float rounding; if it would move it
    // more (ill-conditioned grazing ray), Embree's answer is kept below.
    if (std::abs(t - t0) <= 1e-4 * (t0 + m.half_diagonal)) {
      hit.point = origin + t * d;
      hit.distance = t;
      return hit;
    }
  }

  // Slow path, near an edge or vertex: Möller–Trumbore on the original corners,
  // barycentrics clamped onto the triangle.
  const Vector3d& a = m.mesh.corner(f, 0);
  const Vector3d e1 = m.mesh.corner(f, 1) - a;
  const Vector3d e2 = m.mesh.corner(f, 2) - a;
  double t = t0, u = u_f, v = v_f;
  if (std::abs(cos_angle) > kParallelSine) {
    double t_d, u_d, v_d;
    SolveRayPlane(origin, d, a, e1, e2, t_d, u_d, v_d);
    if (std::abs(t_d - t0) <= 1e-4 * (t0 + m.half_diagonal)) {
      t = t_d;
      u = u_d;
      v = v_d;
    }
  }
  u = std::max(u, 0.0);
  v = std::max(v, 0.0);
  if (u + v > 1.0) {
    const double s = u + v;
    u /= s;
    v /= s;
  }
  hit.point = a + u * e1 + v * e2;
  hit.distance = t;
  return hit;
}

/// Cheap rejection of faces before the exact point–triangle distance: the face's
/// plane distance minus its slack, |n · p − w| − plane_slack[f], is a lower bound
/// of its distance to p. A face is skipped only when that bound exceeds the limit
/// by `margin`, which is far above the rounding of both the bound and the exact
/// distance (~1e-15 of the coordinates), so a skipped face's computed distance is
/// surely above the limit: every query decides exactly as without the test.
struct PlaneBound {
  const internal::RayCasterData* model;
  Vector3d p_C;   ///< query point in the BVH frame [m]
  double margin;  ///< [m]
  double limit;   ///< faces whose bound exceeds limit + margin are skipped [m]

  PlaneBound(const internal::RayCasterData& m, const Vector3d& p, double limit_m)
      : model(&m),
        p_C(p - m.center),
        margin(1e-9 * (m.half_diagonal + (p - m.center).norm() + m.center.norm())),
        limit(limit_m + margin) {}
  /// Sets the limit [m] (the best distance so far, or the query radius).
  void SetLimit(double limit_m) { limit = limit_m + margin; }
  /// True when face f is surely farther from p than the limit.
  bool Beyond(int f) const {
    const internal::PointFace& pf = model->point_faces[static_cast<std::size_t>(f)];
    return std::abs(pf.n.dot(p_C) - pf.w) - pf.slack > limit;
  }
};

/// Context of CastRayAll's occlusion filter; the Embree context comes first so
/// that the filter can recover the whole struct from the pointer it is given.
struct CollectContext {
  RTCIntersectContext base;
  std::vector<RayHit>* hits;
  bool failed;
};
static_assert(std::is_standard_layout_v<CollectContext>);

/// Records every candidate hit and rejects it, so traversal visits them all.
/// A primitive may be reported more than once (spatial splits): deduplicated later.
void CollectFilter(const RTCFilterFunctionNArguments* args) {
  auto* ctx = reinterpret_cast<CollectContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    args->valid[i] = 0;
    RayHit hit;
    hit.face = static_cast<int>(RTCHitN_primID(args->hit, args->N, i));
    hit.distance = RTCRayN_tfar(args->ray, args->N, i);
    hit.point = Vector3d(RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i), 0.0);
    hit.normal = Vector3d::Zero();
    try {
      ctx->hits->push_back(hit);
    } catch (...) {  // no exception may cross Embree's C frames
      ctx->failed = true;
    }
  }
}

/// Context of ClosestPoint's point-query callback.
struct ClosestContext {
  const internal::RayCasterData* model;
  Vector3d p;       ///< query point, mesh frame [m]
  double margin;    ///< float rounding allowance of the BVH pruning [m]
  double best_d2;   ///< best squared distance so far [m^2]
  int best_face;
  Vector3d best_point;
  PlaneBound bound;  ///< skips the faces surely farther than sqrt(best_d2)
  /// The search stops (stopped = true) at a face whose distance d has
  /// d − stop_radius < −stop_tol; -inf: never [m].
  double stop_radius;
  double stop_tol;
  bool stopped;
};

/// Float query radius that surely contains every face at squared distance
/// <= d2 despite the BVH's float rounding.
float SearchRadius(const ClosestContext& ctx, double d2) {
  return std::nextafter(static_cast<float>(std::sqrt(d2) * (1.0 + 1e-6) + ctx.margin),
                        std::numeric_limits<float>::infinity());
}

/// Closest point to p on face f (exact, in double).
Vector3d ClosestOnFace(const internal::RayCasterData& m, int f, const Vector3d& p) {
  const internal::PointFace& pf = m.point_faces[static_cast<std::size_t>(f)];
  return ClosestPointOnTriangle(p, pf.a, pf.b, pf.c);
}

/// One Embree point query of `radius` round p_C (BVH frame) with `callback` and its context.
void RunPointQuery(RTCScene scene, const Vector3d& p_C, float radius, RTCPointQueryFunction callback,
                   void* context) {
  RTCPointQueryContext query_context;
  rtcInitPointQueryContext(&query_context);
  RTCPointQuery query;
  query.x = static_cast<float>(p_C.x());
  query.y = static_cast<float>(p_C.y());
  query.z = static_cast<float>(p_C.z());
  query.time = 0.0f;
  query.radius = radius;
  rtcPointQuery(scene, &query, &query_context, callback, context);
}

/// Exact point–triangle distance in double; shrinks the query sphere to the
/// best distance plus a float-rounding margin, so pruning never loses the answer.
/// A face whose plane alone is farther than the best distance is skipped (it
/// could neither beat nor tie it).
bool ClosestCallback(RTCPointQueryFunctionArguments* args) {
  auto* ctx = static_cast<ClosestContext*>(args->userPtr);
  const int f = static_cast<int>(args->primID);
  if (ctx->stopped || ctx->bound.Beyond(f)) return false;
  const Vector3d q = ClosestOnFace(*ctx->model, f, ctx->p);
  const double d2 = (q - ctx->p).squaredNorm();
  if (d2 < ctx->best_d2 || (d2 == ctx->best_d2 && f < ctx->best_face)) {
    ctx->best_d2 = d2;
    ctx->best_face = f;
    ctx->best_point = q;
    const double d = std::sqrt(d2);
    // (A face deeper than the stop depth need not be the closest: the closest is deeper still.)
    if (d - ctx->stop_radius < -ctx->stop_tol) {
      ctx->stopped = true;
      args->query->radius = 0.0f;
      return true;
    }
    ctx->bound.SetLimit(d);
    const float radius = SearchRadius(*ctx, d2);
    if (radius < args->query->radius) {
      args->query->radius = radius;
      return true;
    }
  }
  return false;
}

/// Context of IsWithinDistance's point-query callback.
struct WithinContext {
  const internal::RayCasterData* model;
  Vector3d p;     ///< query point, mesh frame [m]
  double radius;  ///< [m]
  bool found;
  PlaneBound bound;  ///< skips the faces surely farther than radius
};

/// Exact point–triangle distance in double, as ClosestCallback; on the first face
/// within the radius, records it and shrinks the query to a point so that the
/// traversal ends.
bool WithinCallback(RTCPointQueryFunctionArguments* args) {
  auto* ctx = static_cast<WithinContext*>(args->userPtr);
  if (ctx->found) return false;
  const int f = static_cast<int>(args->primID);
  if (ctx->bound.Beyond(f)) return false;
  const Vector3d q = ClosestOnFace(*ctx->model, f, ctx->p);
  if (std::sqrt((q - ctx->p).squaredNorm()) <= ctx->radius) {
    ctx->found = true;
    args->query->radius = 0.0f;
    return true;
  }
  return false;
}

/// Context of CollectFacesNear's point-query callback.
struct NearContext {
  const internal::RayCasterData* model;
  Vector3d p;     ///< query point, mesh frame [m]
  double radius;  ///< [m]
  std::vector<int>* faces;
  PlaneBound bound;  ///< skips the faces surely farther than radius
};

/// Keeps every face within the radius (exact distance in double, as ClosestCallback).
bool NearCallback(RTCPointQueryFunctionArguments* args) {
  auto* ctx = static_cast<NearContext*>(args->userPtr);
  const int f = static_cast<int>(args->primID);
  if (ctx->bound.Beyond(f)) return false;
  const Vector3d q = ClosestOnFace(*ctx->model, f, ctx->p);
  if (std::sqrt((q - ctx->p).squaredNorm()) <= ctx->radius) ctx->faces->push_back(f);
  return false;
}

// Meshes of at most this many faces are scanned face by face by the point
// queries (a box, a book: the BVH traversal would cost more than the faces).
constexpr int kScanFaces = 32;

/// ClosestPoint by a scan of every face, from a known candidate (best_face -1
/// and best_d2 = inf: none): the same (distance, index) minimum as the BVH search.
/// With a stop depth (ClosestContext::stop_radius, stop_tol), returns false as
/// soon as a face is found deeper.
bool ClosestByScan(const internal::RayCasterData& m, const Vector3d& p, int best_face, double best_d2,
                   Vector3d best_point, double stop_radius, double stop_tol, ClosestPointResult& out) {
  PlaneBound bound(m, p, std::sqrt(best_d2));
  const int n = static_cast<int>(m.point_faces.size());
  for (int f = 0; f < n; ++f) {
    if (bound.Beyond(f)) continue;
    const Vector3d q = ClosestOnFace(m, f, p);
    const double d2 = (q - p).squaredNorm();
    if (d2 < best_d2 || (d2 == best_d2 && f < best_face)) {
      best_d2 = d2;
      best_face = f;
      best_point = q;
      const double d = std::sqrt(d2);
      if (d - stop_radius < -stop_tol) return false;
      bound.SetLimit(d);
    }
  }
  out = {best_point, best_face, std::sqrt(best_d2)};
  return true;
}

/// The seeded closest-point search of ClosestPoint(p, hint) and ClosestPointIfClear:
/// false when stopped at a face deeper than the stop depth (the hint included).
bool ClosestSeeded(const internal::RayCasterData& m, const Vector3d& p, int hint, double stop_radius,
                   double stop_tol, ClosestPointResult& out) {
  const Vector3d p_C = p - m.center;  // in the BVH frame
  IMAP_CHECK_ARG((p_C.array().abs() < kMaxFloatCoordinate).all(),
                 fmt::format("ClosestPoint: p must be finite and within {} m of the mesh, got {}",
                             kMaxFloatCoordinate, Format(p)));
  IMAP_CHECK_ARG(hint >= 0 && hint < m.mesh.num_triangles(),
                 fmt::format("ClosestPoint: hint face {} out of range [0, {})", hint, m.mesh.num_triangles()));
  // The hint is one face of the search, examined first: the result is the
  // (distance, index) minimum over all faces either way. Its distance bounds the
  // answer, so the one sphere of that radius (plus the float margin) contains
  // every face that can be closer or tie, and the traversal is conclusive.
  const Vector3d q = ClosestOnFace(m, hint, p);
  const double d2 = (q - p).squaredNorm();
  if (std::sqrt(d2) - stop_radius < -stop_tol) return false;
  if (m.mesh.num_triangles() <= kScanFaces) return ClosestByScan(m, p, hint, d2, q, stop_radius, stop_tol, out);
  ClosestContext context{&m,
                         p,
                         1e-6 * (m.half_diagonal + p_C.norm()),
                         d2,
                         hint,
                         q,
                         PlaneBound(m, p, std::sqrt(d2)),
                         stop_radius,
                         stop_tol,
                         false};
  RunPointQuery(m.scene, p_C, SearchRadius(context, context.best_d2), &ClosestCallback, &context);
  if (context.stopped) return false;
  out = {context.best_point, context.best_face, std::sqrt(context.best_d2)};
  return true;
}

// Three fixed, generic unit directions for Contains (not aligned with axes,
// diagonals or each other), so that a point rarely sees an edge on all three.
const Vector3d kContainsDirections[3] = {
    Vector3d(1.0, 0.7548776662466927, 0.5698402909980532).normalized(),
    Vector3d(-0.4142135623730950, 1.0, 0.8164965809277260).normalized(),
    Vector3d(0.2360679774997897, -0.5857864376269049, -1.0).normalized(),
};

}  // namespace

RayCaster::RayCaster(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  IMAP_CHECK_ARG(!mesh.empty(), fmt::format("RayCaster: mesh must have at least one triangle, got "
                                            "0 triangles and {} vertices",
                                            mesh.num_vertices()));
  const int nv = mesh.num_vertices();
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Mesh::Triangle& tri = mesh.triangles[f];
    IMAP_CHECK_ARG((tri.array() >= 0).all() && (tri.array() < nv).all(),
                   fmt::format("RayCaster: triangle {} has vertex indices ({}, {}, {}) out of "
                               "range [0, {})",
                               f, tri[0], tri[1], tri[2], nv));
  }
  for (int i = 0; i < nv; ++i) {
    IMAP_CHECK_ARG(mesh.vertices[i].allFinite(),
                   fmt::format("RayCaster: vertex {} must be finite, got {}", i,
                               Format(mesh.vertices[i])));
  }
  Impl& m = *impl_;
  m.mesh = mesh;
  m.normals = mesh.CalcFaceNormals();
  const Aabb box = mesh.CalcBoundingBox();
  m.center = box.center();
  m.half_diagonal = 0.5 * box.diagonal();
  m.box = box;
  m.planes.resize(mesh.triangles.size());
  m.point_faces.resize(mesh.triangles.size());
  m.inv_altitude.resize(mesh.triangles.size());
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Vector3d& n = m.normals[f];
    m.planes[f] = {n, n.dot(mesh.corner(f, 0) - m.center)};
    m.point_faces[f] = {n,
                        m.planes[f].w,
                        std::max(std::abs(n.dot(mesh.corner(f, 1) - mesh.corner(f, 0))),
                                 std::abs(n.dot(mesh.corner(f, 2) - mesh.corner(f, 0)))),
                        mesh.corner(f, 0),
                        mesh.corner(f, 1),
                        mesh.corner(f, 2)};
    // Smallest altitude = 2·area / longest edge.
    const double longest = std::max({(mesh.corner(f, 1) - mesh.corner(f, 0)).norm(),
                                     (mesh.corner(f, 2) - mesh.corner(f, 1)).norm(),
                                     (mesh.corner(f, 0) - mesh.corner(f, 2)).norm()});
    const double altitude = mesh.FaceCross(f).norm() / longest;
    m.inv_altitude[f] = altitude > 0.0 ? static_cast<float>(1.0 / altitude)
                                       : std::numeric_limits<float>::infinity();
  }
  IMAP_CHECK_ARG(box.size().maxCoeff() < kMaxFloatCoordinate,
                 fmt::format("RayCaster: mesh extent must be below {} m, got {}",
                             kMaxFloatCoordinate, Format(box.size())));

  m.device = SharedDevice::Get();
  rtcRetainDevice(m.device);
  m.scene = rtcNewScene(m.device);
  CheckEmbree(m.device, "rtcNewScene");
  // ROBUST: watertight traversal and intersection (no ray slips between
  // triangles sharing an edge). CONTEXT_FILTER_FUNCTION: CastRayAll's filter;
  // measured free for first-hit rays (tests/bench/raycast_bench.cpp).
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_HIGH);

  RTCGeometry geometry = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  CheckEmbree(m.device, "rtcNewGeometry");
  struct GeometryGuard {
    RTCGeometry g;
    ~GeometryGuard() { rtcReleaseGeometry(g); }
  } guard{geometry};
  rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_HIGH);
  // Embree's own buffers are padded for its 16-byte vector loads.
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
  CheckEmbree(m.device, "rtcSetNewGeometryBuffer(vertex)");
  auto* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), mesh.num_triangles()));
  CheckEmbree(m.device, "rtcSetNewGeometryBuffer(index)");
  for (int i = 0; i < nv; ++i) {
    const Vector3d p = mesh.vertices[i] - m.center;
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = static_cast<float>(p[k]);
  }
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) indices[3 * f + k] = static_cast<unsigned>(mesh.triangles[f][k]);
  }
  rtcCommitGeometry(geometry);
  CheckEmbree(m.device, "rtcCommitGeometry");
  rtcAttachGeometryByID(m.scene, geometry, 0);
  CheckEmbree(m.device, "rtcAttachGeometryByID");
  rtcCommitScene(m.scene);
  CheckEmbree(m.device, "rtcCommitScene");
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&& other) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&& other) noexcept = default;

const Mesh& RayCaster::mesh() const {
  IMAP_DEMAND(impl_ != nullptr);
  return impl_->mesh;
}

const Aabb& RayCaster::bounding_box() const {
  IMAP_DEMAND(impl_ != nullptr);
  return impl_->box;
}

const std::vector<Vector3d>& RayCaster::face_normals() const {
  IMAP_DEMAND(impl_ != nullptr);
  return impl_->normals;
}

std::optional<RayHit> RayCaster::CastRay(const Vector3d& origin, const Vector3d& direction,
                                         double t_min, double t_max) const {
  IMAP_DEMAND(impl_ != nullptr);
  const Impl& m = *impl_;
  const Vector3d d = CheckRay("CastRay", m, origin, direction, t_min, t_max);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit ray_hit;
  FillRay(m, origin, d, t_min, t_max, ray_hit.ray);
  ray_hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  ray_hit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(m.scene, &context, &ray_hit);
  if (ray_hit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return RefineHit(m, static_cast<int>(ray_hit.hit.primID), origin, d, ray_hit.ray.tfar,
                   ray_hit.hit.u, ray_hit.hit.v);
}

int RayCaster::CastRayAll(const Vector3d& origin, const Vector3d& direction,
                          std::vector<RayHit>& hits, double t_min, double t_max) const {
  IMAP_DEMAND(impl_ != nullptr);
  const Impl& m = *impl_;
  const Vector3d d = CheckRay("CastRayAll", m, origin, direction, t_min, t_max);
  hits.clear();
  CollectContext context;
  rtcInitIntersectContext(&context.base);
  context.base.filter = &CollectFilter;
  context.hits = &hits;
  context.failed = false;
  RTCRay ray;
  FillRay(m, origin, d, t_min, t_max, ray);
  rtcOccluded1(m.scene, &context.base, &ray);
  if (context.failed) throw std::bad_alloc();

  // Each face once (spatial splits may report a face twice), then refine.
  std::sort(hits.begin(), hits.end(), [](const RayHit& x, const RayHit& y) { return x.face < y.face; });
  hits.erase(std::unique(hits.begin(), hits.end(),
                         [](const RayHit& x, const RayHit& y) { return x.face == y.face; }),
             hits.end());
  for (RayHit& hit : hits) {
    hit = RefineHit(m, hit.face, origin, d, static_cast<float>(hit.distance),
                    static_cast<float>(hit.point.x()), static_cast<float>(hit.point.y()));
  }
  std::sort(hits.begin(), hits.end(), [](const RayHit& x, const RayHit& y) {
    return x.distance < y.distance || (x.distance == y.distance && x.face < y.face);
  });
  return static_cast<int>(hits.size());
}

bool RayCaster::Occluded(const Vector3d& origin, const Vector3d& direction, double t_max) const {
  IMAP_DEMAND(impl_ != nullptr);
  const Impl& m = *impl_;
  const Vector3d d = CheckRay("Occluded", m, origin, direction, 0.0, t_max);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  FillRay(m, origin, d, 0.0, t_max, ray);
  rtcOccluded1(m.scene, &context, &ray);
  // Embree marks an occluded ray by setting tfar to -inf.
  return ray.tfar == -std::numeric_limits<float>::infinity();
}

ClosestPointResult RayCaster::ClosestPoint(const Vector3d& p) const {
  IMAP_DEMAND(impl_ != nullptr);
  const Impl& m = *impl_;
  const Vector3d p_C = p - m.center;  // in the BVH frame
  IMAP_CHECK_ARG((p_C.array().abs() < kMaxFloatCoordinate).all(),
                 fmt::format("ClosestPoint: p must be finite and within {} m of the mesh, got {}",
                             kMaxFloatCoordinate, Format(p)));
  if (m.mesh.num_triangles() <= kScanFaces) {
    ClosestPointResult out;
    ClosestByScan(m, p, -1, std::numeric_limits<double>::infinity(), Vector3d::Zero(),
                  -std::numeric_limits<double>::infinity(), 0.0, out);
    return out;
  }
  ClosestContext context{&m,
                         p,
                         1e-6 * (m.half_diagonal + p_C.norm()),
                         std::numeric_limits<double>::infinity(),
                         -1,
                         Vector3d::Zero(),
                         PlaneBound(m, p, std::numeric_limits<double>::infinity()),
                         -std::numeric_limits<double>::infinity(),
                         0.0,
                         false};
  // Growing search spheres: Embree visits nodes in no distance order, so one
  // query of infinite radius tests many faces before the radius shrinks. A
  // round is conclusive once the best face found lies inside its sphere;
  // otherwise the next round uses that face's distance, or 4x the radius.
  constexpr float kMaxRadius = 1e30f;
  float radius = static_cast<float>(kInitialSearchFraction * m.half_diagonal);
  radius = std::max(radius, std::numeric_limits<float>::min());
  for (;;) {
    RunPointQuery(m.scene, p_C, radius, &ClosestCallback, &context);
    if (context.best_face >= 0) {
      const float needed = SearchRadius(context, context.best_d2);
      if (needed <= radius) break;
      radius = needed;
    } else {
      IMAP_DEMAND(radius < std::numeric_limits<float>::infinity());  // the mesh is not empty
      radius = radius < kMaxRadius ? 4.0f * radius : std::numeric_limits<float>::infinity();
    }
  }
  return {context.best_point, context.best_face, std::sqrt(context.best_d2)};
}

ClosestPointResult RayCaster::ClosestPoint(const Vector3d& p, int hint) const {
  IMAP_DEMAND(impl_ != nullptr);
  ClosestPointResult out;
  ClosestSeeded(*impl_, p, hint, -std::numeric_limits<double>::infinity(), 0.0, out);
  return out;
}

std::optional<ClosestPointResult> RayCaster::ClosestPointIfClear(const Vector3d& p, int hint, double radius,
                                                                 double tol) const {
  IMAP_DEMAND(impl_ != nullptr);
  IMAP_CHECK_ARG(std::isfinite(radius) && std::isfinite(tol) && tol >= 0.0,
                 fmt::format("ClosestPointIfClear: radius and tol must be finite, tol >= 0, got {} and {}", radius,
                             tol));
  ClosestPointResult out;
  if (!ClosestSeeded(*impl_, p, hint, radius, tol, out)) return std::nullopt;
  return out;
}

bool RayCaster::IsWithinDistance(const Vector3d& p, double radius) const {
  IMAP_DEMAND(impl_ != nullptr);
  const Impl& m = *impl_;
  const Vector3d p_C = p - m.center;  // in the BVH frame
  IMAP_CHECK_ARG((p_C.array().abs() < kMaxFloatCoordinate).all(),
                 fmt::format("IsWithinDistance: p must be finite and within {} m of the mesh, got {}",
                             kMaxFloatCoordinate, Format(p)));
  IMAP_CHECK_ARG(radius >= 0.0 && radius < kMaxFloatCoordinate,
                 fmt::format("IsWithinDistance: radius must be finite and >= 0, got {}", radius));
  if (m.mesh.num_triangles() <= kScanFaces) {
    const PlaneBound bound(m, p, radius);
    for (int f = 0; f < m.mesh.num_triangles(); ++f) {
      if (!bound.Beyond(f) && std::sqrt((ClosestOnFace(m, f, p) - p).squaredNorm()) <= radius) return true;
    }
    return false;
  }
  // The float sphere surely contains every face within `radius` despite the
  // BVH's float rounding (the margin of ClosestPoint's search radius).
  ClosestContext bounds{&m, p, 1e-6 * (m.half_diagonal + p_C.norm()), 0.0, -1, Vector3d::Zero(),
                        PlaneBound(m, p, radius), 0.0, 0.0, false};
  WithinContext context{&m, p, radius, false, PlaneBound(m, p, radius)};
  RunPointQuery(m.scene, p_C, SearchRadius(bounds, radius * radius), &WithinCallback, &context);
  return context.found;
}

void RayCaster::CollectFacesNear(const Vector3d& p, double radius, std::vector<int>& faces) const {
  IMAP_DEMAND(impl_ != nullptr);
  const Impl& m = *impl_;
  const Vector3d p_C = p - m.center;  // in the BVH frame
  IMAP_CHECK_ARG((p_C.array().abs() < kMaxFloatCoordinate).all(),
                 fmt::format("CollectFacesNear: p must be finite and within {} m of the mesh, got {}",
                             kMaxFloatCoordinate, Format(p)));
  IMAP_CHECK_ARG(radius >= 0.0 && radius < kMaxFloatCoordinate,
                 fmt::format("CollectFacesNear: radius must be finite and >= 0, got {}", radius));
  faces.clear();
  if (m.mesh.num_triangles() <= kScanFaces) {
    const PlaneBound bound(m, p, radius);
    for (int f = 0; f < m.mesh.num_triangles(); ++f) {
      if (!bound.Beyond(f) && std::sqrt((ClosestOnFace(m, f, p) - p).squaredNorm()) <= radius) faces.push_back(f);
    }
    return;
  }
  ClosestContext bounds{&m, p, 1e-6 * (m.half_diagonal + p_C.norm()), 0.0, -1, Vector3d::Zero(),
                        PlaneBound(m, p, radius), 0.0, 0.0, false};
  NearContext context{&m, p, radius, &faces, PlaneBound(m, p, radius)};
  RunPointQuery(m.scene, p_C, SearchRadius(bounds, radius * radius), &NearCallback, &context);
}

bool RayCaster::IsWithinDistance(const Vector3d& p, double radius, std::span<const int> faces) const {
  IMAP_DEMAND(impl_ != nullptr);
  const Mesh& mesh = impl_->mesh;
  const int num_faces = mesh.num_triangles();
  const PlaneBound bound(*impl_, p, radius);
  for (const int f : faces) {
    IMAP_CHECK_ARG(f >= 0 && f < num_faces,
                   fmt::format("IsWithinDistance: face {} out of range [0, {})", f, num_faces));
    if (bound.Beyond(f)) continue;
    const Vector3d q = ClosestOnFace(*impl_, f, p);
    if (std::sqrt((q - p).squaredNorm()) <= radius) return true;
  }
  return false;
}

bool RayCaster::IsWithinDistancePruning(const Vector3d& p, double radius, double keep_radius,
                                        std::vector<int>& faces) const {
  IMAP_DEMAND(impl_ != nullptr);
  const Mesh& mesh = impl_->mesh;
  const int num_faces = mesh.num_triangles();
  const std::size_t n = faces.size();
  // A face surely farther than both radii is neither an answer nor kept.
  const PlaneBound bound(*impl_, p, std::max(radius, keep_radius));
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int f = faces[i];
    IMAP_CHECK_ARG(f >= 0 && f < num_faces,
                   fmt::format("IsWithinDistancePruning: face {} out of range [0, {})", f, num_faces));
    if (bound.Beyond(f)) continue;
    const Vector3d q = ClosestOnFace(*impl_, f, p);
    const double d = std::sqrt((q - p).squaredNorm());
    if (d <= radius) {
      // Keep the unexamined tail, and this face first: the next query point is
      // near, so it is the likeliest to answer again at once.
      const std::size_t tail = n - i - 1;
      std::copy(faces.begin() + static_cast<std::ptrdiff_t>(i) + 1, faces.end(),
                faces.begin() + static_cast<std::ptrdiff_t>(kept));
      faces.resize(kept + tail);
      faces.push_back(f);
      std::swap(faces.front(), faces.back());
      return true;
    }
    if (d <= keep_radius) faces[kept++] = f;
  }
  faces.resize(kept);
  return false;
}

bool RayCaster::Contains(const Vector3d& p, std::vector<RayHit>& scratch) const {
  IMAP_DEMAND(impl_ != nullptr);
  // Coincident crossings of the same sense (a ray through an edge or vertex
  // shared by faces facing alike) are one crossing; a tangential touch (one
  // front, one back face) stays two, which keeps the parity right.
  const double tolerance = 1e-7 * (2.0 * impl_->half_diagonal);
  int inside_votes = 0;
  for (const Vector3d& d : kContainsDirections) {
    CastRayAll(p, d, scratch);
    int crossings = 0;
    for (std::size_t i = 0; i < scratch.size(); ++i) {
      const bool same_as_previous =
          i > 0 && scratch[i].front_facing == scratch[i - 1].front_facing &&
          scratch[i].distance - scratch[i - 1].distance <= tolerance;
      if (!same_as_previous) ++crossings;
    }
    inside_votes += crossings % 2;
  }
  return inside_votes >= 2;
}

bool RayCaster::Contains(const Vector3d& p) const {
  std::vector<RayHit> scratch;
  scratch.reserve(16);
  return Contains(p, scratch);
}

}  // namespace imap::geometry
