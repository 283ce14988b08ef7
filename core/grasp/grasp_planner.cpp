#include "core/grasp/grasp_planner.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "core/common/check.h"
#include "core/grasp/force_closure.h"
#include "core/grasp/li_force_closure.h"
#include "core/grasp/quality.h"

namespace imap::grasp {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Clock = std::chrono::steady_clock;

const char* ToString(EndEffectorType type) {
  switch (type) {
    case EndEffectorType::kGripper3: return "gripper3";
    case EndEffectorType::kBarrett: return "barrett";
    case EndEffectorType::kHumanHand: return "human_hand";
  }
  return "unknown";
}

std::shared_ptr<const GraspObject> MakeGraspObject(geometry::Mesh mesh, bool closed, double density) {
  auto object = std::make_shared<GraspObject>();
  object->mass = geometry::CalcMassProperties(mesh, density);
  object->caster = std::make_unique<geometry::RayCaster>(mesh);
  object->extent = 2.0 * mesh.CalcBoundingBox().diagonal() + 1.0;
  object->closed = closed;
  object->mesh = std::move(mesh);
  return object;
}

namespace {

// Rejection reasons after the generators' own.
enum class Stage : int {
  kNotForceClosure = 0,
  kHandHitsObject,
  kHandHitsObstacle,
  kCount
};
constexpr const char* kStageReason[] = {"not_force_closure", "hand_hits_object", "hand_hits_obstacle"};

/// Candidates evaluated between two looks at the accepted count. Fixed (not a
/// function of the thread count) so that the statistics are thread-independent too.
constexpr int kChunk = 16;

struct Candidate {
  int frame;
  double spread;
  double standoff;
};

/// Per-thread scratch: nothing here is shared, and it is reused across candidates.
struct Scratch {
  QualityData quality;
  HandBody body;
  Gripper3Contacts g3;
  MultiFingerContacts mf;
  MultiFingerMemo mf_memo;  ///< one hand and one object per plan
  std::array<int, static_cast<int>(Gripper3Reject::kCount)> g3_rejects{};
  std::array<int, static_cast<int>(MultiFingerReject::kCount)> mf_rejects{};
  std::array<int, static_cast<int>(Stage::kCount)> stage_rejects{};
  int contacts_found = 0, force_closure = 0, collision_free = 0, evaluated = 0;
  double ms_generate = 0, ms_fc = 0, ms_collision = 0, ms_quality = 0;
};

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double MeanStabilityPenalty(const geometry::Mesh& mesh, const std::vector<Contact>& contacts,
                            const StabilityWeights& w) {
  double sum = 0.0;
  for (const Contact& c : contacts) {
    const Vector3d& a = mesh.corner(c.face, 0);
    const Vector3d& b = mesh.corner(c.face, 1);
    const Vector3d& d = mesh.corner(c.face, 2);
    if (!(mesh.FaceArea(c.face) > 0.0)) {
      sum += w.outer;
      continue;
    }
    const double rc = CalcIncircle(a, b, d).radius;
    sum += CalcStabilityPenalty(a, b, d, c.point, rc, w);
  }
  return contacts.empty() ? 0.0 : sum / static_cast<double>(contacts.size());
}

/// Quality (3.5) of a grasp that passed the filters: epsilon, stable-grasp penalty, optional
/// clearance (of its hand body g.body), and their total. Time added to s.ms_quality.
void CalcQualityTerms(const GraspObject& object, const GraspPlannerOptions& opt, const GraspCollisionWorld& world,
                      const WrenchSpaceParams& wparams, Grasp& g, Scratch& s) {
  const auto t0 = Clock::now();
  const HullMargin m = CalcEpsilonQuality(g.contacts, wparams, opt.quality_metric, s.quality);
  g.quality.epsilon = m.epsilon;
  g.quality.stability_penalty = MeanStabilityPenalty(object.mesh, g.contacts, opt.stability);
  // The clearance (a distance query per obstacle) is only computed when it is weighted.
  if (world.num_obstacles() > 0 && opt.clearance_weight > 0.0) {
    s.body.count = 0;
    for (const HandPrimitive& p : g.body) s.body.Add(p);
    g.quality.clearance = world.ObstacleClearance(s.body);
  } else {
    g.quality.clearance = std::numeric_limits<double>::infinity();
  }
  g.quality.clearance_term =
      opt.clearance_weight > 0.0 ? opt.clearance_weight * std::min(g.quality.clearance, opt.clearance_cap) : 0.0;
  g.quality.total = g.quality.epsilon * (1.0 - g.quality.stability_penalty) + g.quality.clearance_term;
  s.ms_quality += Ms(t0, Clock::now());
}

std::optional<Grasp> Evaluate(const GraspObject& object, const HandModel& hand, const GraspPlannerOptions& opt,
                              const GraspCollisionWorld& world, const WrenchSpaceParams& wparams,
                              const GraspFrame& frame, const Candidate& cand, bool compute_quality,
                              bool tips_certified, Scratch& s) {
  ++s.evaluated;
  const ObjectGeometry geom{*object.caster, object.extent};
  Grasp g;
  auto t0 = Clock::now();
  if (hand.type == EndEffectorType::kGripper3) {
    const Gripper3Reject r = CalcGripper3Contacts(hand.gripper3, geom, frame.X_OG, s.g3);
    if (r != Gripper3Reject::kNone) {
      ++s.g3_rejects[static_cast<int>(r)];
      s.ms_generate += Ms(t0, Clock::now());
      return std::nullopt;
    }
    g.contacts.assign(s.g3.contacts.begin(), s.g3.contacts.end());
    g.X_OG = s.g3.X_OG;
    g.X_OH = s.g3.X_OG;
    g.X_OH.translation() -= hand.gripper3_body.finger_length * s.g3.X_OG.linear().col(2);
    g.fingertips.assign(s.g3.tips.begin(), s.g3.tips.end());
    g.hand_joints = {{"opening", s.g3.opening}};
  } else {
    const MultiFingerReject r =
        CalcMultiFingerContacts(hand.multi, geom, frame.X_OG, cand.spread, s.mf, cand.standoff, &s.mf_memo);
    if (r != MultiFingerReject::kNone) {
      ++s.mf_rejects[static_cast<int>(r)];
      s.ms_generate += Ms(t0, Clock::now());
      return std::nullopt;
    }
    g.contacts.assign(s.mf.contacts.begin(), s.mf.contacts.begin() + s.mf.num_fingers);
    g.X_OG = frame.X_OG;
    g.X_OH = s.mf.X_OH;
    g.fingertips.assign(s.mf.tips.begin(), s.mf.tips.begin() + s.mf.num_fingers);
    for (int i = 0; i < s.mf.num_fingers; ++i) g.hand_joints.emplace_back(hand.multi.fingers[i].name, s.mf.theta[i]);
    if (hand.type == EndEffectorType::kBarrett) g.hand_joints.emplace_back("spread", cand.spread);
  }
  ++s.contacts_found;
  auto t1 = Clock::now();
  s.ms_generate += Ms(t0, t1);

  // Force closure: Li's geometric test for three contacts, the exact hull test otherwise.
  const bool fc = g.contacts.size() == 3 ? IsForceClosureLi(g.contacts, opt.friction, opt.cone_edges)
                                         : IsForceClosure(g.contacts, wparams, s.quality);
  auto t2 = Clock::now();
  s.ms_fc += Ms(t1, t2);
  if (!fc) {
    ++s.stage_rejects[static_cast<int>(Stage::kNotForceClosure)];
    return std::nullopt;
  }
  ++s.force_closure;

  // Collision: the hand body against the object, then the obstacles.
  if (hand.type == EndEffectorType::kGripper3) {
    BuildGripper3Body(hand.gripper3, hand.gripper3_body, s.g3, s.body);
  } else {
    BuildMultiFingerBody(hand.multi, s.mf, hand.palm_size, hand.palm_thickness, s.body);
  }
  if (world.HitsObject(s.body, opt.contact_tolerance, tips_certified)) {
    ++s.stage_rejects[static_cast<int>(Stage::kHandHitsObject)];
    s.ms_collision += Ms(t2, Clock::now());
    return std::nullopt;
  }
  if (world.HitsObstacles(s.body)) {
    ++s.stage_rejects[static_cast<int>(Stage::kHandHitsObstacle)];
    s.ms_collision += Ms(t2, Clock::now());
    return std::nullopt;
  }
  ++s.collision_free;
  s.ms_collision += Ms(t2, Clock::now());
  g.frame = frame;
  g.body.assign(s.body.primitives.begin(), s.body.primitives.begin() + s.body.count);
  if (compute_quality) CalcQualityTerms(object, opt, world, wparams, g, s);
  return g;
}

void CheckOptions(const GraspPlannerOptions& o) {
  IMAP_CHECK_ARG(o.max_grasps >= 1, fmt::format("max_grasps must be >= 1, got {}", o.max_grasps));
  IMAP_CHECK_ARG(o.friction > 0.0 && std::isfinite(o.friction),
                 fmt::format("friction must be > 0, got {}", o.friction));
  IMAP_CHECK_ARG(o.cone_edges >= 3 && o.cone_edges <= kMaxConeEdges,
                 fmt::format("cone_edges must be in [3, {}], got {}", kMaxConeEdges, o.cone_edges));
  IMAP_CHECK_ARG(o.threads >= 1 && o.threads <= 256, fmt::format("threads must be in [1, 256], got {}", o.threads));
  IMAP_CHECK_ARG(o.spread_steps >= 1, fmt::format("spread_steps must be >= 1, got {}", o.spread_steps));
  IMAP_CHECK_ARG(o.standoff_steps >= 1, fmt::format("standoff_steps must be >= 1, got {}", o.standoff_steps));
  IMAP_CHECK_ARG(o.robot_attempts >= 0, fmt::format("robot_attempts must be >= 0, got {}", o.robot_attempts));
  IMAP_CHECK_ARG(o.contact_tolerance >= 0.0, fmt::format("contact_tolerance must be >= 0, got {}", o.contact_tolerance));
}

}  // namespace

GraspPlanResult PlanGrasps(const GraspObject& object, const HandModel& hand, const GraspPlannerOptions& options,
                           const GraspCollisionWorld* world_in, const StopToken& stop, const GraspFilter& filter) {
  CheckOptions(options);
  const auto t_start = Clock::now();
  options.progress.Report("frames", 0.0, "generating candidate grasp frames");
  const std::vector<GraspFrame> frames = GenerateGraspFrames(object.mesh, object.mass, options.frames, stop);
  if (stop.stop_requested()) {
    GraspPlanResult stopped;
    stopped.status = GraspPlanStatus::kStopped;
    stopped.reason = std::string(ToString(stop.reason()));
    stopped.torque_scale = 1.0 / object.mass.max_radius;
    stopped.stats.ms_total = Ms(t_start, Clock::now());
    return stopped;
  }
  GraspPlanResult result = PlanGraspsOnFrames(object, hand, options, frames, world_in, stop, filter);
  result.stats.ms_frames = Ms(t_start, Clock::now()) - result.stats.ms_total + result.stats.ms_frames;
  result.stats.ms_total = Ms(t_start, Clock::now());
  return result;
}

GraspPlanResult PlanGraspsOnFrames(const GraspObject& object, const HandModel& hand,
                                   const GraspPlannerOptions& options, const std::vector<GraspFrame>& frames,
                                   const GraspCollisionWorld* world_in, const StopToken& stop,
                                   const GraspFilter& filter) {
  CheckOptions(options);
  IMAP_CHECK_ARG(!frames.empty(), "PlanGraspsOnFrames: no candidate frames");
  if (options.quality_metric == QualityMetric::kLInf) {
    // Checked here, not in the workers: (m + 1)^n Minkowski-sum points per grasp.
    const int n = hand.type == EndEffectorType::kGripper3 ? 3 : static_cast<int>(hand.multi.fingers.size());
    IMAP_CHECK_ARG(std::pow(options.cone_edges + 1.0, n) <= kMaxLInfPoints,
                   fmt::format("quality_metric linf with cone_edges {} and {} contacts needs {}^{} wrench sums, more "
                               "than {}; use fewer cone edges",
                               options.cone_edges, n, options.cone_edges + 1, n, kMaxLInfPoints));
  }
  const auto t_start = Clock::now();
  GraspPlanResult result;
  result.torque_scale = 1.0 / object.mass.max_radius;

  std::unique_ptr<GraspCollisionWorld> own_world;
  if (!world_in) own_world = std::make_unique<GraspCollisionWorld>(object.mesh, std::vector<geometry::Mesh>{});
  const GraspCollisionWorld& world = world_in ? *world_in : *own_world;

  WrenchSpaceParams wparams;
  wparams.friction = options.friction;
  wparams.num_edges = options.cone_edges;
  wparams.center_of_mass = object.mass.center_of_mass;
  wparams.torque_radius = object.mass.max_radius;
  CheckWrenchSpaceParams(wparams);

  std::vector<Candidate> candidates;
  const bool spreads = hand.type == EndEffectorType::kBarrett && hand.multi.spread_max > hand.multi.spread_min;
  const int n_spread = spreads ? options.spread_steps : 1;
  const bool multi = hand.type != EndEffectorType::kGripper3;
  const int n_standoff = multi ? options.standoff_steps + 1 : 1;
  // The fingers' reach in front of the palm plane (their knuckles may stand above it).
  double finger_length = 0.0;
  for (const CoupledFinger& f : hand.multi.fingers) {
    double l = std::max(0.0, f.p_HB.z());
    for (int k = 0; k < f.num_links; ++k) l += f.length[k];
    finger_length = std::max(finger_length, l);
  }
  candidates.reserve(frames.size() * n_spread * n_standoff);
  for (int f = 0; f < static_cast<int>(frames.size()); ++f) {
    for (int j = 0; j < n_standoff; ++j) {
      for (int k = 0; k < n_spread; ++k) {
        const double spread = n_spread == 1 ? hand.multi.spread_min
                                            : hand.multi.spread_min + (hand.multi.spread_max - hand.multi.spread_min) *
                                                                          k / (n_spread - 1);
        candidates.push_back({f, spread, finger_length * j / options.standoff_steps});
      }
    }
  }
  result.stats.candidates = static_cast<int>(candidates.size());
  result.stats.ms_frames = Ms(t_start, Clock::now());

  // The gripper3 generator ends each tip's trace with an exact closest-point query of the
  // tip centre over the whole mesh, which found it at most Gripper3TraceTolerance inside:
  // when that is below contact_tolerance / 2 and the world's object is the mesh traced,
  // the hand collision filter need not test the tips again.
  const bool tips_certified = hand.type == EndEffectorType::kGripper3 &&
                              Gripper3TraceTolerance(object.extent) <= 0.5 * options.contact_tolerance &&
                              world.HasObject(object.mesh);
  const int threads = std::min(options.threads, kChunk);
  const bool defer_quality = options.quality_after_filter && filter;
  std::vector<Scratch> scratch(threads);
  std::vector<std::optional<Grasp>> slot(kChunk);
  bool stopped = false;
  // Progress: candidates evaluated and grasps kept against their targets; the message is
  // built only when a report would be sent.
  const char* const progress_state = filter ? "reaching" : "evaluating";
  auto report = [&](int evaluated) {
    if (!options.progress.due()) return;
    const double n = std::max<double>(1.0, static_cast<double>(candidates.size()));
    const double f = std::max(evaluated / n, static_cast<double>(result.grasps.size()) / options.max_grasps);
    options.progress.Report(progress_state, f,
                            fmt::format("{} of {} candidates evaluated, {} of {} grasps kept", evaluated,
                                        candidates.size(), result.grasps.size(), options.max_grasps));
  };
  for (int begin = 0; begin < static_cast<int>(candidates.size()); begin += kChunk) {
    report(begin);
    if (stop.stop_requested()) {
      stopped = true;
      break;
    }
    const int end = std::min<int>(begin + kChunk, static_cast<int>(candidates.size()));
    for (auto& s : slot) s.reset();
    auto work = [&](int t) {
      for (int i = begin + t; i < end; i += threads) {
        if (stop.stop_requested()) return;
        const Candidate& c = candidates[i];
        slot[i - begin] = Evaluate(object, hand, options, world, wparams, frames[c.frame], c, !defer_quality,
                                   tips_certified, scratch[t]);
        if (slot[i - begin]) slot[i - begin]->candidate = i;
      }
    };
    if (threads == 1) {
      work(0);
    } else {
      std::vector<std::thread> pool;
      pool.reserve(threads);
      for (int t = 0; t < threads; ++t) pool.emplace_back(work, t);
      for (auto& th : pool) th.join();
    }
    if (stop.stop_requested()) {
      stopped = true;  // a partially evaluated chunk is dropped: the result stays deterministic
      break;
    }
    bool filter_stopped = false;
    const std::size_t kept_before = result.grasps.size();
    for (auto& s : slot) {
      if (!s || static_cast<int>(result.grasps.size()) >= options.max_grasps || filter_stopped) continue;
      if (filter && stop.stop_requested()) {  // a filter may be slow (the robot stage's IK)
        stopped = true;
        result.grasps.erase(result.grasps.begin() + static_cast<std::ptrdiff_t>(kept_before), result.grasps.end());
        break;
      }
      const FilterVerdict verdict = filter ? filter(*s) : FilterVerdict::kAccept;
      if (verdict == FilterVerdict::kAccept) {
        if (defer_quality) CalcQualityTerms(object, options, world, wparams, *s, scratch[0]);
        result.grasps.push_back(std::move(*s));
      }
      if (verdict == FilterVerdict::kStop) filter_stopped = true;
      if (filter) report(end);
    }
    if (stopped || filter_stopped || static_cast<int>(result.grasps.size()) >= options.max_grasps) break;
  }

  // Statistics, summed over threads.
  GraspPlanStats& st = result.stats;
  std::array<int, static_cast<int>(Gripper3Reject::kCount)> g3{};
  std::array<int, static_cast<int>(MultiFingerReject::kCount)> mf{};
  std::array<int, static_cast<int>(Stage::kCount)> sr{};
  for (const Scratch& s : scratch) {
    st.evaluated += s.evaluated;
    st.contacts_found += s.contacts_found;
    st.force_closure += s.force_closure;
    st.collision_free += s.collision_free;
    st.ms_generate += s.ms_generate;
    st.ms_force_closure += s.ms_fc;
    st.ms_collision += s.ms_collision;
    st.ms_quality += s.ms_quality;
    for (std::size_t i = 0; i < g3.size(); ++i) g3[i] += s.g3_rejects[i];
    for (std::size_t i = 0; i < mf.size(); ++i) mf[i] += s.mf_rejects[i];
    for (std::size_t i = 0; i < sr.size(); ++i) sr[i] += s.stage_rejects[i];
  }
  for (std::size_t i = 1; i < g3.size(); ++i)
    if (g3[i]) st.rejected.emplace_back(ToString(static_cast<Gripper3Reject>(i)), g3[i]);
  for (std::size_t i = 1; i < mf.size(); ++i)
    if (mf[i]) st.rejected.emplace_back(ToString(static_cast<MultiFingerReject>(i)), mf[i]);
  for (std::size_t i = 0; i < sr.size(); ++i)
    if (sr[i]) st.rejected.emplace_back(kStageReason[i], sr[i]);

  std::stable_sort(result.grasps.begin(), result.grasps.end(), [](const Grasp& a, const Grasp& b) {
    if (a.quality.total != b.quality.total) return a.quality.total > b.quality.total;
    return a.candidate < b.candidate;
  });
  st.ms_total = Ms(t_start, Clock::now());
  if (!result.grasps.empty()) {
    result.status = stopped ? GraspPlanStatus::kStopped : GraspPlanStatus::kOk;
    if (stopped) result.reason = std::string(ToString(stop.reason()));
  } else if (stopped) {
    result.status = GraspPlanStatus::kStopped;
    result.reason = std::string(ToString(stop.reason()));
  } else {
    result.status = GraspPlanStatus::kNoGrasp;
    result.reason = fmt::format("no force-closure, collision-free grasp among {} candidates", st.candidates);
  }
  return result;
}

}  // namespace imap::grasp
