#pragma once
/// @file
/// Operators, state flags and the trace of the IMAP controller (thesis 2.1.1-2.1.2, table 2.1).
/// An operator is one call into a planning module with typed input and output; it reports a
/// Flag. The controller's state machines (state_machine.h) read the flags to choose the next
/// state and record every step in a Trace, which is returned with every plan so that a
/// supervisor can see which operator failed and why.

#include <string>
#include <string_view>
#include <vector>

namespace imap::tasks {

/// The operators of table 2.1 (plus the closed-chain sampler of 2.3.2 / 2.4.1).
enum class OperatorKind {
  kObjectDecomposition,  ///< OD_op: polyhedron -> 2 polyhedra
  kInteractiveGrasp,     ///< IGP_op: double grasp
  kGrasp,                ///< GP_op: best grasp + robot configuration
  kGraspSet,             ///< SG_op: set of grasps
  kStablePlacements,     ///< SP_op: manipulation site + polyhedron -> placements
  kPathPlanner,          ///< PP_op: two configurations -> path
  kCompatibility,        ///< CT_op: grasp + two object poses -> robot configurations
  kRegrasp,              ///< RG_op: grasps + placements -> regrasp sequence
  kLoopGenerator,        ///< RLG (algorithms 4-6): exchange configurations
  kRelease,              ///< detach the object and retreat
};

/// Outcome of one operator call (the flag of table 2.1, with the failure kinds spelled out).
enum class Flag {
  kSuccess,       ///< the operator produced its output
  kNoSolution,    ///< searched and found nothing (no grasp, no placement, no sequence)
  kUnreachable,   ///< a pose is out of every reach of the robot (base placements + arm IK)
  kInCollision,   ///< reachable, but every configuration found collides
  kStopped,       ///< deadline or cancellation
  kInvalidInput,  ///< the request cannot be planned as given (e.g. object not on a support)
};

/// "object_decomposition", "compatibility", ...
std::string_view ToString(OperatorKind kind);
/// "success", "no_solution", "unreachable", "in_collision", "stopped", "invalid_input".
std::string_view ToString(Flag flag);

/// What an operator reports besides its typed output.
struct OperatorStatus {
  Flag flag = Flag::kSuccess;
  std::string reason;  ///< short explanation when flag != kSuccess; on success empty or a note
  bool ok() const { return flag == Flag::kSuccess; }
};

/// One step of a task: the controller state, the operator it ran and the result.
struct TraceEntry {
  std::string state;  ///< controller state name ("compatibility", "regrasp", ...)
  OperatorKind op = OperatorKind::kGrasp;
  Flag flag = Flag::kSuccess;
  double duration_ms = 0.0;  ///< wall-clock time of the operator [ms]
  std::string reason;        ///< the status's reason (on success empty or a note, e.g. the grasp planner used)
};

/// The ordered record of a task's steps.
class Trace {
 public:
  /// Appends one entry.
  void Add(TraceEntry entry) { entries_.push_back(std::move(entry)); }
  const std::vector<TraceEntry>& entries() const { return entries_; }
  bool empty() const { return entries_.empty(); }
  /// The last entry whose flag is not kSuccess, or null.
  const TraceEntry* LastFailure() const;
  /// The status of a failed run: the last failure's flag with "state: reason", or kNoSolution
  /// with `otherwise` when no entry failed.
  OperatorStatus FailureStatus(std::string_view otherwise) const;
  /// One line per entry: "state/operator: flag (12.3 ms) reason".
  std::string ToText() const;

 private:
  std::vector<TraceEntry> entries_;
};

}  // namespace imap::tasks
