#include "core/tasks/operator.h"

#include <fmt/format.h>

namespace imap::tasks {

std::string_view ToString(OperatorKind kind) {
  switch (kind) {
    case OperatorKind::kObjectDecomposition:
      return "object_decomposition";
    case OperatorKind::kInteractiveGrasp:
      return "interactive_grasp";
    case OperatorKind::kGrasp:
      return "grasp";
    case OperatorKind::kGraspSet:
      return "grasp_set";
    case OperatorKind::kStablePlacements:
      return "stable_placements";
    case OperatorKind::kPathPlanner:
      return "path_planner";
    case OperatorKind::kCompatibility:
      return "compatibility";
    case OperatorKind::kRegrasp:
      return "regrasp";
    case OperatorKind::kLoopGenerator:
      return "loop_generator";
    case OperatorKind::kRelease:
      return "release";
  }
  return "unknown";
}

std::string_view ToString(Flag flag) {
  switch (flag) {
    case Flag::kSuccess:
      return "success";
    case Flag::kNoSolution:
      return "no_solution";
    case Flag::kUnreachable:
      return "unreachable";
    case Flag::kInCollision:
      return "in_collision";
    case Flag::kStopped:
      return "stopped";
    case Flag::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

const TraceEntry* Trace::LastFailure() const {
  for (auto it = entries_.rbegin(); it != entries_.rend(); ++it) {
    if (it->flag != Flag::kSuccess) return &*it;
  }
  return nullptr;
}

OperatorStatus Trace::FailureStatus(std::string_view otherwise) const {
  const TraceEntry* f = LastFailure();
  if (!f) return {Flag::kNoSolution, std::string(otherwise)};
  return {f->flag, fmt::format("{}: {}", f->state, f->reason)};
}

std::string Trace::ToText() const {
  std::string out;
  for (const TraceEntry& e : entries_) {
    out += fmt::format("{}/{}: {} ({:.1f} ms)", e.state, ToString(e.op), ToString(e.flag), e.duration_ms);
    if (!e.reason.empty()) out += " " + e.reason;
    out += "\n";
  }
  return out;
}

}  // namespace imap::tasks
