#pragma once
/// Test helper: a ProgressSink that records every report and is always due (core tests of
/// the progress hooks: decomposition, grasp planner, motion planner, task state machine).

#include <string>
#include <string_view>
#include <vector>

#include "core/common/progress.h"

namespace imap::testing {

class RecordingSink final : public ProgressSink {
 public:
  bool due() const noexcept override { return true; }
  void Report(std::string_view state, double fraction, std::string_view message) noexcept override {
    states.emplace_back(state);
    fractions.push_back(fraction);
    messages.emplace_back(message);
  }
  std::vector<std::string> states;
  std::vector<double> fractions;
  std::vector<std::string> messages;
};

}  // namespace imap::testing
