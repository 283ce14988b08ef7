#include "core/planning/robot_space.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <ompl/base/spaces/RealVectorStateProjections.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/base/spaces/SO2StateSpace.h>

#include "core/common/check.h"
#include "core/planning/hash.h"

namespace imap::planning {

namespace ob = ompl::base;

namespace {

/// The joints' RealVectorStateSpace, with the orthogonal projection onto its first two
/// coordinates (cell sizes from the bounds) as its default projection. OMPL's default for more
/// than two dimensions is a random linear projection whose matrix is drawn from a new
/// ompl::RNG and whose cell sizes are inferred by sampling states (estimateBounds): about
/// 0.1 ms per space, paid by every planning request (a warm roadmap query's largest fixed
/// cost), for projection-based planners (KPIECE, SBL) that IMAP does not run.
class JointSpace : public ob::RealVectorStateSpace {
 public:
  using ob::RealVectorStateSpace::RealVectorStateSpace;
  void registerProjections() override {
    if (getDimension() <= 2) {
      ob::RealVectorStateSpace::registerProjections();
      return;
    }
    registerDefaultProjection(
        std::make_shared<ob::RealVectorOrthogonalProjectionEvaluator>(this, std::vector<unsigned int>{0, 1}));
  }
};

bool IsEndEffectorOnly(const robot::RobotModel& model, int q_index, const std::vector<int>& arm_q) {
  if (model.description().arm.tip_link.empty()) return false;
  return std::find(arm_q.begin(), arm_q.end(), q_index) == arm_q.end();
}

}  // namespace

RobotSpace::RobotSpace(std::shared_ptr<const robot::RobotModel> robot, const Eigen::VectorXd& q_template,
                       const SpaceOptions& options)
    : robot_(std::move(robot)), options_(options), q_template_(q_template) {
  IMAP_CHECK_ARG(robot_ != nullptr, "RobotSpace: robot is null");
  const robot::RobotModel& model = *robot_;
  model.CheckConfiguration(q_template_, "RobotSpace q_template");
  IMAP_CHECK_ARG(model.WithinLimits(q_template_, 1e-9),
                 fmt::format("RobotSpace: q_template of robot '{}' is outside the joint limits", model.name()));

  std::vector<int> arm_q;
  if (!model.description().arm.tip_link.empty()) {
    arm_q = model.QIndicesMoving(model.GetLink(model.description().arm.tip_link, "arm tip"));
  }
  const int nb = model.num_base_q();
  std::vector<int> bounded, continuous;
  for (const robot::Joint& joint : model.joints()) {
    if (joint.q_index < 0) continue;
    for (int k = 0; k < joint.num_q; ++k) {
      const int i = joint.q_index + k;
      if (model.IsPassiveQ(i)) continue;  // not actuated: held at the template's value
      const bool hand = IsEndEffectorOnly(model, i, arm_q);
      if (!options_.plan_hand && hand) continue;
      if (!options_.plan_arm && !hand) continue;
      if (joint.type == robot::JointType::kContinuous) {
        continuous.push_back(i);
      } else {
        IMAP_CHECK_ARG(std::isfinite(model.q_lower()[i]) && std::isfinite(model.q_upper()[i]),
                       fmt::format("RobotSpace: entry '{}' of robot '{}' has unbounded limits", model.q_name(i),
                                   model.name()));
        bounded.push_back(i);
      }
    }
  }

  auto compound = std::make_shared<ob::CompoundStateSpace>();
  int component = 0;
  if (nb == 3 && options_.plan_base) {
    auto se2 = std::make_shared<ob::SE2StateSpace>();
    Eigen::AlignedBox2d box(Eigen::Vector2d(model.q_lower()[0], model.q_lower()[1]),
                            Eigen::Vector2d(model.q_upper()[0], model.q_upper()[1]));
    if (!options_.base_region.isEmpty()) box = box.intersection(options_.base_region);
    IMAP_CHECK_ARG(!box.isEmpty() && box.volume() > 0.0,
                   fmt::format("RobotSpace: base region of robot '{}' is empty", model.name()));
    ob::RealVectorBounds b(2);
    b.setLow(0, box.min().x());
    b.setHigh(0, box.max().x());
    b.setLow(1, box.min().y());
    b.setHigh(1, box.max().y());
    se2->setBounds(b);
    compound->addSubspace(se2, 1.0);
    base_component_ = component++;
    planned_ = {0, 1, 2};
    kinds_ = {EntryKind::kBaseX, EntryKind::kBaseY, EntryKind::kBaseYaw};
  }
  if (!bounded.empty()) {
    auto rv = std::make_shared<JointSpace>(static_cast<unsigned>(bounded.size()));
    ob::RealVectorBounds b(static_cast<unsigned>(bounded.size()));
    for (std::size_t k = 0; k < bounded.size(); ++k) {
      b.setLow(k, model.q_lower()[bounded[k]]);
      b.setHigh(k, model.q_upper()[bounded[k]]);
      planned_.push_back(bounded[k]);
      kinds_.push_back(EntryKind::kBounded);
    }
    rv->setBounds(b);
    compound->addSubspace(rv, 1.0);
    bounded_component_ = component++;
  }
  for (std::size_t k = 0; k < continuous.size(); ++k) {
    compound->addSubspace(std::make_shared<ob::SO2StateSpace>(), 1.0);
    if (k == 0) first_continuous_component_ = component;
    ++component;
    planned_.push_back(continuous[k]);
    kinds_.push_back(EntryKind::kContinuous);
  }
  num_bounded_ = static_cast<int>(bounded.size());
  num_continuous_ = static_cast<int>(continuous.size());
  IMAP_CHECK_ARG(component > 0, fmt::format("RobotSpace: nothing to plan for robot '{}'", model.name()));
  compound->lock();
  compound->setup();
  space_ = compound;

  Fnv1a h;
  h.U64(model.hash());
  h.I64(options_.plan_base);
  h.I64(options_.plan_hand);
  h.I64(options_.plan_arm);
  // The fixed entries only: the planned ones of the template do not change the space.
  for (int i = 0; i < model.num_q(); ++i)
    if (std::find(planned_.begin(), planned_.end(), i) == planned_.end()) h.Dbl(q_template_[i]);
  for (int i : planned_) h.I64(i);
  if (base_component_ >= 0) {
    const auto& b = space_->as<ob::CompoundStateSpace>()->getSubspace(0)->as<ob::SE2StateSpace>()->getBounds();
    for (int k = 0; k < 2; ++k) {
      h.Dbl(b.low[k]);
      h.Dbl(b.high[k]);
    }
  }
  hash_ = h.value();
}

int RobotSpace::FirstTemplateMismatch(const Eigen::VectorXd& q) const {
  std::vector<bool> is_planned(static_cast<std::size_t>(q_template_.size()), false);
  for (int i : planned_) is_planned[static_cast<std::size_t>(i)] = true;
  for (int i = 0; i < q_template_.size(); ++i) {
    if (!is_planned[static_cast<std::size_t>(i)] && q[i] != q_template_[i]) return i;
  }
  return -1;
}

bool RobotSpace::MatchesTemplate(const Eigen::VectorXd& q) const {
  return q.size() == q_template_.size() && FirstTemplateMismatch(q) < 0;
}

namespace {
/// The angle in [-pi, pi), OMPL's SO(2) bounds: std::remainder leaves +pi at +pi (a scene's
/// yaw of exactly pi would be an out-of-bounds start).
double WrapAngle(double a) {
  double r = std::remainder(a, 2.0 * M_PI);
  if (r >= M_PI) r -= 2.0 * M_PI;
  return r;
}
}  // namespace

void RobotSpace::ToState(const Eigen::VectorXd& q, ob::State* state) const {
  auto* c = state->as<ob::CompoundState>();
  int k = 0;
  if (base_component_ >= 0) {
    auto* s = c->as<ob::SE2StateSpace::StateType>(static_cast<unsigned>(base_component_));
    s->setXY(q[0], q[1]);
    s->setYaw(WrapAngle(q[2]));
    k = 3;
  }
  if (bounded_component_ >= 0) {
    double* v = c->as<ob::RealVectorStateSpace::StateType>(static_cast<unsigned>(bounded_component_))->values;
    for (int j = 0; j < num_bounded_; ++j) v[j] = q[planned_[static_cast<std::size_t>(k + j)]];
    k += num_bounded_;
  }
  for (int j = 0; j < num_continuous_; ++j) {
    c->as<ob::SO2StateSpace::StateType>(static_cast<unsigned>(first_continuous_component_ + j))->value =
        WrapAngle(q[planned_[static_cast<std::size_t>(k + j)]]);
  }
}

void RobotSpace::FromState(const ob::State* state, Eigen::VectorXd& q) const {
  const auto* c = state->as<ob::CompoundState>();
  int k = 0;
  if (base_component_ >= 0) {
    const auto* s = c->as<ob::SE2StateSpace::StateType>(static_cast<unsigned>(base_component_));
    q[0] = s->getX();
    q[1] = s->getY();
    q[2] = s->getYaw();
    k = 3;
  }
  if (bounded_component_ >= 0) {
    const double* v =
        c->as<ob::RealVectorStateSpace::StateType>(static_cast<unsigned>(bounded_component_))->values;
    for (int j = 0; j < num_bounded_; ++j) q[planned_[static_cast<std::size_t>(k + j)]] = v[j];
    k += num_bounded_;
  }
  for (int j = 0; j < num_continuous_; ++j) {
    q[planned_[static_cast<std::size_t>(k + j)]] =
        c->as<ob::SO2StateSpace::StateType>(static_cast<unsigned>(first_continuous_component_ + j))->value;
  }
}

void RobotSpace::ToReals(const ob::State* state, double* reals) const {
  const auto* c = state->as<ob::CompoundState>();
  int k = 0;
  if (base_component_ >= 0) {
    const auto* s = c->as<ob::SE2StateSpace::StateType>(static_cast<unsigned>(base_component_));
    reals[0] = s->getX();
    reals[1] = s->getY();
    reals[2] = s->getYaw();
    k = 3;
  }
  if (bounded_component_ >= 0) {
    const double* v =
        c->as<ob::RealVectorStateSpace::StateType>(static_cast<unsigned>(bounded_component_))->values;
    for (int j = 0; j < num_bounded_; ++j) reals[k + j] = v[j];
    k += num_bounded_;
  }
  for (int j = 0; j < num_continuous_; ++j) {
    reals[k + j] =
        c->as<ob::SO2StateSpace::StateType>(static_cast<unsigned>(first_continuous_component_ + j))->value;
  }
}

double RobotSpace::RealsDistance(const double* a, const double* b) const {
  return RealsDistanceBelow(a, b, std::numeric_limits<double>::infinity());
}

double RobotSpace::RealsDistanceBelow(const double* a, const double* b, double bound) const {
  // As ompl::base::CompoundStateSpace::distance: weighted sum of the components' distances, in
  // component order (SO2StateSpace: |d| folded into [0, pi]; SE2: R2 weight 1, SO2 weight 0.5).
  // Every partial result is at most the full one (the terms are >= 0 and rounding is
  // monotone), so a partial result >= bound proves the full one is (an infinite bound: never).
  auto so2 = [](double x, double y) {
    const double d = std::fabs(x - y);
    return d > M_PI ? 2.0 * M_PI - d : d;
  };
  double dist = 0.0;
  int k = 0;
  if (base_component_ >= 0) {
    const double dx = a[0] - b[0], dy = a[1] - b[1];
    double se2 = 0.0;
    se2 += 1.0 * std::sqrt(dx * dx + dy * dy);
    se2 += 0.5 * so2(a[2], b[2]);
    dist += 1.0 * se2;
    if (dist >= bound) return dist;
    k = 3;
  }
  if (num_bounded_ > 0) {
    // sqrt(sq) >= bound - dist once sq exceeds its square by far more than the rounding of
    // either side (relative 1e-12): then the full sum's root does too.
    const double rest = bound - dist;
    const double stop = rest * rest * (1.0 + 1e-12);
    double sq = 0.0;
    for (int j = 0; j < num_bounded_; ++j) {
      const double d = a[k + j] - b[k + j];
      sq += d * d;
      if (sq > stop) return bound;
    }
    dist += 1.0 * std::sqrt(sq);
    k += num_bounded_;
  }
  for (int j = 0; j < num_continuous_; ++j) dist += 1.0 * so2(a[k + j], b[k + j]);
  return dist;
}

void RobotSpace::FromReals(const double* reals, ob::State* state) const {
  auto* c = state->as<ob::CompoundState>();
  int k = 0;
  if (base_component_ >= 0) {
    auto* s = c->as<ob::SE2StateSpace::StateType>(static_cast<unsigned>(base_component_));
    s->setXY(reals[0], reals[1]);
    s->setYaw(reals[2]);
    k = 3;
  }
  if (bounded_component_ >= 0) {
    double* v = c->as<ob::RealVectorStateSpace::StateType>(static_cast<unsigned>(bounded_component_))->values;
    for (int j = 0; j < num_bounded_; ++j) v[j] = reals[k + j];
    k += num_bounded_;
  }
  for (int j = 0; j < num_continuous_; ++j) {
    c->as<ob::SO2StateSpace::StateType>(static_cast<unsigned>(first_continuous_component_ + j))->value =
        reals[k + j];
  }
}

SeededStateSampler::SeededStateSampler(const RobotSpace& space, std::uint64_t seed)
    : ob::StateSampler(space.space().get()), robot_space_(space), random_(seed) {
  const int n = space.dimension();
  lower_.resize(static_cast<std::size_t>(n));
  upper_.resize(static_cast<std::size_t>(n));
  reals_.resize(static_cast<std::size_t>(n));
  const auto* compound = space.space()->as<ob::CompoundStateSpace>();
  for (std::size_t i = 0; i < space.kinds().size(); ++i) {
    const EntryKind kind = space.kinds()[i];
    if (kind == EntryKind::kBaseX || kind == EntryKind::kBaseY) {
      const auto& b = compound->getSubspace(0)->as<ob::SE2StateSpace>()->getBounds();
      const int axis = kind == EntryKind::kBaseX ? 0 : 1;
      lower_[i] = b.low[static_cast<std::size_t>(axis)];
      upper_[i] = b.high[static_cast<std::size_t>(axis)];
    } else if (kind == EntryKind::kBounded) {
      const int q = space.planned()[i];
      lower_[i] = space.robot().q_lower()[q];
      upper_[i] = space.robot().q_upper()[q];
    } else {
      lower_[i] = -M_PI;
      upper_[i] = M_PI;
    }
  }
}

void SeededStateSampler::sampleUniform(ob::State* state) {
  for (std::size_t i = 0; i < reals_.size(); ++i) reals_[i] = random_.Uniform(lower_[i], upper_[i]);
  robot_space_.FromReals(reals_.data(), state);
}

void SeededStateSampler::sampleUniformNear(ob::State* state, const ob::State* near, double distance) {
  robot_space_.ToReals(near, reals_.data());
  for (std::size_t i = 0; i < reals_.size(); ++i) {
    const double v = reals_[i] + random_.Uniform(-distance, distance);
    reals_[i] = robot_space_.kinds()[i] == EntryKind::kBaseYaw || robot_space_.kinds()[i] == EntryKind::kContinuous
                    ? std::remainder(v, 2.0 * M_PI)
                    : std::clamp(v, lower_[i], upper_[i]);
  }
  robot_space_.FromReals(reals_.data(), state);
}

void SeededStateSampler::sampleGaussian(ob::State* state, const ob::State* mean, double std_dev) {
  robot_space_.ToReals(mean, reals_.data());
  for (std::size_t i = 0; i < reals_.size(); ++i) {
    const double v = reals_[i] + std_dev * random_.Normal();
    reals_[i] = robot_space_.kinds()[i] == EntryKind::kBaseYaw || robot_space_.kinds()[i] == EntryKind::kContinuous
                    ? std::remainder(v, 2.0 * M_PI)
                    : std::clamp(v, lower_[i], upper_[i]);
  }
  robot_space_.FromReals(reals_.data(), state);
}

void SetSamplerSeed(const RobotSpace& space, std::uint64_t seed) {
  auto counter = std::make_shared<std::atomic<std::uint64_t>>(0);
  const RobotSpace* s = &space;
  space.space()->setStateSamplerAllocator([s, seed, counter](const ob::StateSpace*) -> ob::StateSamplerPtr {
    return std::make_shared<SeededStateSampler>(*s, Rng::Derive(seed, counter->fetch_add(1)));
  });
}

}  // namespace imap::planning
