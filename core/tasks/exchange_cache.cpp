#include "core/tasks/exchange_cache.h"

#include <cstring>

namespace imap::tasks {

namespace {

/// FNV-1a over raw bytes.
struct Hasher {
  std::uint64_t h = 1469598103934665603ULL;
  void Bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 1099511628211ULL;
    }
  }
  template <typename T>
  void Value(const T& v) {
    Bytes(&v, sizeof(v));
  }
  void Matrix(const double* d, std::size_t n) { Bytes(d, n * sizeof(double)); }
  void Grasp(const HeldGrasp& g) {
    Matrix(g.X_OT.matrix().data(), 16);
    for (const auto& [i, v] : g.hand_q) {
      Value(i);
      Value(v);
    }
  }
};

}  // namespace

std::uint64_t ExchangeCache::Key(const LoopProblem& p) {
  Hasher h;
  h.Value(p.object);
  h.Value(p.robot_a);
  h.Value(p.robot_b);
  h.Grasp(p.grasp_a);
  h.Grasp(p.grasp_b);
  h.Matrix(p.xy_lower.data(), 2);
  h.Matrix(p.xy_upper.data(), 2);
  h.Matrix(p.z_bounds.data(), 2);
  h.Value(p.keep_upright);
  h.Matrix(p.R_upright.data(), 9);
  return h.h;
}

std::shared_ptr<const std::vector<ExchangeConfiguration>> ExchangeCache::Find(std::uint64_t key) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(key);
  return it == entries_.end() ? nullptr : it->second;
}

void ExchangeCache::Store(std::uint64_t key, std::vector<ExchangeConfiguration> configurations) {
  auto value = std::make_shared<const std::vector<ExchangeConfiguration>>(std::move(configurations));
  std::lock_guard<std::mutex> lock(mutex_);
  entries_[key] = std::move(value);
}

std::size_t ExchangeCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

}  // namespace imap::tasks
