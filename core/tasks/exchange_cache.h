#pragma once
/// @file
/// Learnt exchange configurations (thesis 2.4.1, figure 2.8: in a learning phase a PRM method
/// finds robot placements where a hand-over can take place; its nodes are the candidate
/// exchange configurations). The first hand-over of an object between two robots with a given
/// pair of grasps samples a larger set with the random loop generator; later hand-overs with the
/// same robots, object, grasps and bounds take them from here, each re-checked in the world of
/// the request (objects may have moved), before sampling anew. Thread-safe; kept per loaded
/// scene by the server.

#include <cstdint>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "core/tasks/loop_generator.h"

namespace imap::tasks {

class ExchangeCache {
 public:
  /// Key of a loop problem: object, both robots, both grasps (X_OT and hand values, bit for
  /// bit), the (x, y) and z bounds and the orientation constraint.
  static std::uint64_t Key(const LoopProblem& problem);
  /// The configurations learnt for `key`, or null.
  std::shared_ptr<const std::vector<ExchangeConfiguration>> Find(std::uint64_t key) const;
  /// Keeps `configurations` for `key` (replacing what was there).
  void Store(std::uint64_t key, std::vector<ExchangeConfiguration> configurations);
  /// Number of keys held.
  std::size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::unordered_map<std::uint64_t, std::shared_ptr<const std::vector<ExchangeConfiguration>>> entries_;
};

}  // namespace imap::tasks
