#include "core/scene/self_collision.h"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <sstream>
#include <string_view>

#include "core/common/atomic_file.h"
#include "core/common/check.h"
#include "core/common/confined_file.h"
#include "core/common/rng.h"
#include "core/robot/kinematics.h"

namespace imap::scene {
namespace {

/// True when any shape of link a touches any shape of link b at the FK poses.
bool LinksCollide(const std::vector<PlacedGeometry>& ga, const std::vector<PlacedGeometry>& gb,
                  const Eigen::Isometry3d& X_WA, const Eigen::Isometry3d& X_WB) {
  const fcl::CollisionRequestd request;
  for (const PlacedGeometry& a : ga) {
    const fcl::CollisionObjectd oa(std::const_pointer_cast<fcl::CollisionGeometryd>(a.geometry), X_WA * a.X_BG);
    for (const PlacedGeometry& b : gb) {
      const fcl::CollisionObjectd ob(std::const_pointer_cast<fcl::CollisionGeometryd>(b.geometry), X_WB * b.X_BG);
      fcl::CollisionResultd result;
      if (fcl::collide(&oa, &ob, request, result) > 0) return true;
    }
  }
  return false;
}

}  // namespace

const char* AcmReasonName(AcmReason reason) {
  switch (reason) {
    case AcmReason::kChecked: return "checked";
    case AcmReason::kAdjacent: return "adjacent";
    case AcmReason::kAlways: return "always";
    case AcmReason::kNever: return "never";
    case AcmReason::kNoGeometry: return "no_geometry";
    case AcmReason::kUser: return "user";
  }
  return "?";
}

std::vector<std::pair<int, int>> AllowedCollisionMatrix::CheckedPairs() const {
  std::vector<std::pair<int, int>> out;
  for (int a = 0; a < n_; ++a) {
    for (int b = a + 1; b < n_; ++b) {
      if (!allowed(a, b)) out.emplace_back(a, b);
    }
  }
  return out;
}

std::vector<std::vector<PlacedGeometry>> MakeLinkGeometry(const robot::RobotModel& robot) {
  std::vector<std::vector<PlacedGeometry>> out(static_cast<std::size_t>(robot.num_links()));
  for (int l = 0; l < robot.num_links(); ++l) {
    const robot::Link& link = robot.links()[static_cast<std::size_t>(l)];
    for (const robot::CollisionShape& s : link.collisions) {
      out[static_cast<std::size_t>(l)].push_back(
          {MakeShapeGeometry(s, fmt::format("robot '{}' link '{}'", robot.name(), link.name)), s.X_LG});
    }
  }
  return out;
}

namespace {

/// The pairs decided by the model alone: no geometry, adjacent, disabled by the sidecar or (with
/// `with_srdf`) by the SRDF; every other pair kChecked.
AllowedCollisionMatrix StructuralMatrix(const robot::RobotModel& robot,
                                        const std::vector<std::vector<PlacedGeometry>>& link_geometry,
                                        bool with_srdf = true) {
  const int n = robot.num_links();
  AllowedCollisionMatrix acm(n);
  auto has_geometry = [&](int l) { return !link_geometry[static_cast<std::size_t>(l)].empty(); };
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!has_geometry(a) || !has_geometry(b)) acm.Set(a, b, AcmReason::kNoGeometry);
    }
  }
  // Adjacent: a link and its nearest ancestor with geometry (links without geometry are seen through).
  for (int l = 1; l < n; ++l) {
    if (!has_geometry(l)) continue;
    int p = robot.links()[static_cast<std::size_t>(l)].parent_link;
    while (p >= 0 && !has_geometry(p)) p = robot.links()[static_cast<std::size_t>(p)].parent_link;
    if (p >= 0) acm.Set(l, p, AcmReason::kAdjacent);
  }
  for (const auto& [a, b] : robot.description().disabled_collisions) {
    acm.Set(*robot.FindLink(a), *robot.FindLink(b), AcmReason::kUser);
  }
  if (with_srdf) {
    for (const auto& [a, b] : robot.description().srdf_disabled_collisions) {
      acm.Set(*robot.FindLink(a), *robot.FindLink(b), AcmReason::kUser);
    }
  }
  return acm;
}

/// "a - b, c - d, ..." for at most 20 pairs of link indices.
std::string PairList(const robot::RobotModel& robot, const std::vector<std::pair<int, int>>& pairs) {
  std::string out;
  for (std::size_t k = 0; k < pairs.size() && k < 20; ++k) {
    out += fmt::format("{}{} - {}", k == 0 ? "" : ", ", robot.links()[static_cast<std::size_t>(pairs[k].first)].name,
                       robot.links()[static_cast<std::size_t>(pairs[k].second)].name);
  }
  if (pairs.size() > 20) out += ", ...";
  return out;
}

}  // namespace

AllowedCollisionMatrix ComputeAllowedCollisionMatrix(const robot::RobotModel& robot,
                                                     const std::vector<std::vector<PlacedGeometry>>& link_geometry,
                                                     const AcmOptions& options, std::string* srdf_disagreement) {
  IMAP_CHECK_ARG(options.samples > 0, fmt::format("AcmOptions.samples must be > 0, got {}", options.samples));
  IMAP_CHECK_ARG(static_cast<int>(link_geometry.size()) == robot.num_links(),
                 "ComputeAllowedCollisionMatrix: link_geometry must have one entry per link");
  // The automatic matrix leaves the SRDF's pairs out so that they are sampled too, to compare.
  AllowedCollisionMatrix acm = StructuralMatrix(robot, link_geometry, /*with_srdf=*/false);
  const std::vector<std::pair<int, int>> candidates = acm.CheckedPairs();
  std::vector<int> hits(candidates.size(), 0);
  robot::RobotData data(robot);
  Rng rng(options.seed);
  Eigen::VectorXd q(robot.num_q());
  for (int s = 0; s < options.samples; ++s) {
    for (int i = 0; i < robot.num_q(); ++i) {
      const double lo = std::isfinite(robot.q_lower()[i]) ? robot.q_lower()[i] : -M_PI;
      const double hi = std::isfinite(robot.q_upper()[i]) ? robot.q_upper()[i] : M_PI;
      q[i] = i < robot.num_base_q() ? 0.0 : rng.Uniform(lo, hi);
    }
    robot::CalcForwardKinematics(robot, q, data);
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      const auto [a, b] = candidates[k];
      hits[k] += LinksCollide(link_geometry[static_cast<std::size_t>(a)], link_geometry[static_cast<std::size_t>(b)],
                              data.X_WL[static_cast<std::size_t>(a)], data.X_WL[static_cast<std::size_t>(b)]);
    }
  }
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const auto [a, b] = candidates[k];
    if (hits[k] == 0) {
      acm.Set(a, b, AcmReason::kNever);
    } else if (hits[k] >= options.always_fraction * options.samples) {
      acm.Set(a, b, AcmReason::kAlways);
    }
  }
  // The union: every SRDF pair disabled; where the two disagree, say which pairs.
  const AllowedCollisionMatrix automatic = acm;
  const int n = robot.num_links();
  std::vector<char> in_srdf(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
  for (const auto& [la, lb] : robot.description().srdf_disabled_collisions) {
    const int a = *robot.FindLink(la), b = *robot.FindLink(lb);
    in_srdf[static_cast<std::size_t>(std::min(a, b) * n + std::max(a, b))] = 1;
    acm.Set(a, b, AcmReason::kUser);
  }
  if (srdf_disagreement != nullptr && robot.description().srdf.srdf != nullptr) {
    std::vector<std::pair<int, int>> srdf_only, automatic_only;
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        const AcmReason r = automatic.reason(a, b);
        const bool listed = in_srdf[static_cast<std::size_t>(a * n + b)] != 0;
        if (listed && r == AcmReason::kChecked) srdf_only.emplace_back(a, b);
        if (!listed && (r == AcmReason::kAdjacent || r == AcmReason::kAlways || r == AcmReason::kNever))
          automatic_only.emplace_back(a, b);
      }
    }
    srdf_disagreement->clear();
    if (!srdf_only.empty()) {
      *srdf_disagreement += fmt::format("{} pair(s) the SRDF disables were in contact in some of {} samples (not "
                                        "checked, as the SRDF says): {}",
                                        srdf_only.size(), options.samples, PairList(robot, srdf_only));
    }
    if (!automatic_only.empty()) {
      *srdf_disagreement += fmt::format("{}{} pair(s) the SRDF does not list are adjacent, always or never in "
                                        "contact (not checked): {}",
                                        srdf_disagreement->empty() ? "" : "; ", automatic_only.size(),
                                        PairList(robot, automatic_only));
    }
  }
  return acm;
}

std::filesystem::path AcmCacheFile(const robot::RobotModel& robot, const AcmOptions& options) {
  return options.cache_dir /
         fmt::format("acm_{}_{:016x}_{}_{}.txt", robot.name(), robot.hash(), options.samples, options.seed);
}

namespace {

constexpr std::string_view kAcmMagic = "imap-acm";
constexpr int kAcmVersion = 2;

/// The matrix in `file`, or the reason it is not trusted. Every link pair (a < b) must appear
/// exactly once with a known reason, a checked pair must have geometry on both links, and the
/// "end <pairs>" line must close the file.
std::optional<AllowedCollisionMatrix> ReadCache(const std::filesystem::path& file, const robot::RobotModel& robot,
                                                const std::vector<std::vector<PlacedGeometry>>& link_geometry,
                                                std::string& reason) {
  std::string text;
  try {
    text = ReadRegularFile(file, "self-collision cache");
  } catch (const std::exception& e) {
    reason = e.what();
    return std::nullopt;
  }
  const int n = robot.num_links();
  const std::size_t expected = static_cast<std::size_t>(n) * static_cast<std::size_t>(n > 0 ? n - 1 : 0) / 2;
  std::istringstream in(text);
  std::string line;
  auto fail = [&](std::string why) {
    reason = std::move(why);
    return std::nullopt;
  };
  if (!std::getline(in, line)) return fail("empty file");
  {
    std::istringstream header(line);
    std::string magic, extra;
    int version = 0, links = -1;
    if (!(header >> magic >> version >> links) || (header >> extra) || magic != kAcmMagic)
      return fail("no \"imap-acm <version> <links>\" header");
    if (version != kAcmVersion) return fail(fmt::format("version {} (expected {})", version, kAcmVersion));
    if (links != n) return fail(fmt::format("{} links (the model has {})", links, n));
  }
  const AllowedCollisionMatrix structural = StructuralMatrix(robot, link_geometry);
  AllowedCollisionMatrix m(n);
  std::vector<char> seen(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
  std::size_t pairs = 0;
  int line_no = 1;
  while (pairs < expected) {
    ++line_no;
    if (!std::getline(in, line)) return fail(fmt::format("truncated: {} of {} link pairs", pairs, expected));
    std::istringstream fields(line);
    std::string a, b, name, extra;
    if (!(fields >> a >> b >> name) || (fields >> extra))
      return fail(fmt::format("line {}: expected \"<link> <link> <reason>\"", line_no));
    const std::optional<int> la = robot.FindLink(a), lb = robot.FindLink(b);
    if (!la || !lb || *la == *lb) return fail(fmt::format("line {}: not a pair of two links of the model", line_no));
    char& mark = seen[static_cast<std::size_t>(std::min(*la, *lb) * n + std::max(*la, *lb))];
    if (mark) return fail(fmt::format("line {}: pair {} - {} repeated", line_no, a, b));
    mark = 1;
    std::optional<AcmReason> r;
    for (AcmReason c : {AcmReason::kChecked, AcmReason::kAdjacent, AcmReason::kAlways, AcmReason::kNever,
                        AcmReason::kNoGeometry, AcmReason::kUser}) {
      if (name == AcmReasonName(c)) r = c;
    }
    if (!r) return fail(fmt::format("line {}: unknown reason", line_no));
    // What the model decides must agree; only the sampled verdicts come from the file.
    const AcmReason model_reason = structural.reason(*la, *lb);
    const bool sampled = *r == AcmReason::kChecked || *r == AcmReason::kAlways || *r == AcmReason::kNever;
    if (model_reason != AcmReason::kChecked ? *r != model_reason : !sampled)
      return fail(fmt::format("line {}: pair {} - {} is '{}', the model says '{}'", line_no, a, b, name,
                              AcmReasonName(model_reason)));
    m.Set(*la, *lb, *r);
    ++pairs;
  }
  std::string end_tag, extra;
  std::size_t count = 0;
  if (!std::getline(in, line)) return fail("truncated: no end line");
  std::istringstream end_line(line);
  if (!(end_line >> end_tag >> count) || (end_line >> extra) || end_tag != "end" || count != expected)
    return fail(fmt::format("line {}: expected \"end {}\"", line_no + 1, expected));
  if (in >> extra) return fail("content after the end line");
  return m;
}

/// Writes the matrix (every pair); returns the reason when it could not.
std::string WriteCache(const std::filesystem::path& file, const robot::RobotModel& robot,
                       const AllowedCollisionMatrix& acm) {
  std::string text = fmt::format("{} {} {}\n", kAcmMagic, kAcmVersion, robot.num_links());
  std::size_t pairs = 0;
  for (int x = 0; x < robot.num_links(); ++x) {
    for (int y = x + 1; y < robot.num_links(); ++y) {
      text += fmt::format("{} {} {}\n", robot.links()[static_cast<std::size_t>(x)].name,
                          robot.links()[static_cast<std::size_t>(y)].name, AcmReasonName(acm.reason(x, y)));
      ++pairs;
    }
  }
  text += fmt::format("end {}\n", pairs);
  RemoveStaleTempFiles(file.parent_path());
  return WriteFileAtomically(file, text);
}

}  // namespace

std::shared_ptr<const RobotCollisionModel> MakeRobotCollisionModel(std::shared_ptr<const robot::RobotModel> robot,
                                                                   const AcmOptions& options) {
  IMAP_CHECK_ARG(robot != nullptr, "MakeRobotCollisionModel: robot is null");
  auto model = std::make_shared<RobotCollisionModel>();
  model->robot = robot;
  model->link_geometry = MakeLinkGeometry(*robot);
  const std::filesystem::path file = options.cache_dir.empty() ? std::filesystem::path() : AcmCacheFile(*robot, options);
  std::optional<AllowedCollisionMatrix> cached;
  std::error_code ec;
  if (!file.empty() && std::filesystem::exists(file, ec)) {
    std::string reason;
    cached = ReadCache(file, *robot, model->link_geometry, reason);
    if (!cached) model->cache_warning = fmt::format("ignored self-collision cache {}: {}; recomputed", file.string(), reason);
  }
  if (cached) {
    model->acm = std::move(*cached);
  } else {
    model->acm = ComputeAllowedCollisionMatrix(*robot, model->link_geometry, options, &model->srdf_disagreement);
    if (!file.empty()) model->cache_write_error = WriteCache(file, *robot, model->acm);
  }
  model->self_pairs = model->acm.CheckedPairs();
  if (robot->description().arm.ik == robot::IkKind::kAnalyticSphericalWrist) {
    model->ik = std::make_shared<const robot::SphericalWristIk>(*robot);
  }
  return model;
}

}  // namespace imap::scene
