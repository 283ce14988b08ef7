#pragma once
/// @file
/// A small finite-state machine runner for the controller's tasks (thesis 2.1.1, figures 2.3
/// and 2.6): each state runs one operator on the task's context and reports an
/// OperatorStatus; the transition is chosen by the flag. Every step is timed and recorded in
/// the Trace. States are a caller's `enum class`; the context is the task's own struct.

#include <fmt/format.h>

#include <chrono>
#include <functional>
#include <map>
#include <string>
#include <utility>

#include "core/common/check.h"
#include "core/common/progress.h"
#include "core/common/stop_token.h"
#include "core/tasks/operator.h"

namespace imap::tasks {

/// A state action that first checks the task's time limit: `Context` has `bool expired()` (the
/// caller's stop token or the task's deadline) and `StopToken stop`. Returns kStopped naming
/// the stop reason ("cancelled", ...) or "time limit reached" instead of running `action`.
template <typename Context>
std::function<OperatorStatus(Context&)> TimeLimited(OperatorStatus (*action)(Context&)) {
  return [action](Context& c) -> OperatorStatus {
    if (c.expired()) {
      return {Flag::kStopped,
              c.stop.stop_requested() ? std::string(ToString(c.stop.reason())) : std::string("time limit reached")};
    }
    return action(c);
  };
}

/// How a run ended.
struct MachineResult {
  bool succeeded = false;   ///< reached the success state
  int steps = 0;            ///< operator calls made
  std::string final_state;  ///< name of the state the machine stopped in
};

/// Finite-state machine over states `State` (an enum class) acting on `Context`.
template <typename State, typename Context>
class StateMachine {
 public:
  /// The work of a state: runs its operator on the context and returns its status.
  using Action = std::function<OperatorStatus(Context&)>;
  /// A transition that also reads the context (e.g. "more steps left?" after a release).
  using Chooser = std::function<State(Flag, const Context&)>;

  /// Declares the machine's two terminal states.
  StateMachine(State success, std::string success_name, State failure, std::string failure_name)
      : success_(success), failure_(failure) {
    names_[success] = std::move(success_name);
    names_[failure] = std::move(failure_name);
  }

  /// Adds a state running operator `op` through `action`. After the action, the machine goes
  /// to transitions[flag] when present, otherwise to `otherwise` (usually the failure state).
  /// Throws imap::InvalidArgument when the state was already added or is terminal.
  void AddState(State state, std::string name, OperatorKind op, Action action, std::map<Flag, State> transitions,
                State otherwise) {
    IMAP_CHECK_ARG(state != success_ && state != failure_,
                   fmt::format("StateMachine::AddState: '{}' is a terminal state", name));
    IMAP_CHECK_ARG(states_.find(state) == states_.end(),
                   fmt::format("StateMachine::AddState: state '{}' added twice", name));
    names_[state] = name;
    const int order = static_cast<int>(states_.size());
    states_.emplace(state, Node{op, std::move(action), std::move(transitions), otherwise, {}, order});
  }

  /// Adds a state whose next state is chooser(flag, context) after the action.
  /// Throws imap::InvalidArgument as the other overload, or for an empty chooser.
  void AddState(State state, std::string name, OperatorKind op, Action action, Chooser chooser) {
    IMAP_CHECK_ARG(static_cast<bool>(chooser), fmt::format("StateMachine::AddState: '{}' has no chooser", name));
    AddState(state, std::move(name), op, std::move(action), {}, failure_);
    states_.at(state).chooser = std::move(chooser);
  }

  /// The share of a run's progress that state `state` covers: states count in the order they
  /// were added, state k of n spanning fractions [k / n, (k + 1) / n], reported under the
  /// state's name (an operator's nested computation reports into it). Throws
  /// imap::InvalidArgument for a state never added.
  Progress StateProgress(State state, const Progress& progress) const {
    const auto it = states_.find(state);
    IMAP_CHECK_ARG(it != states_.end(), "StateMachine::StateProgress: a state that was never added");
    const double n = static_cast<double>(states_.size());
    return progress.Sub(it->second.order / n, (it->second.order + 1) / n, names_.at(state));
  }

  /// Runs from `start` until a terminal state, `max_steps` operator calls or a stop request
  /// (recorded as a kStopped entry of the state that would have run). Every step is appended
  /// to `trace`. Entering a state reports its name to `progress` with the fraction at the
  /// start of its span (StateProgress); a loop back to an earlier state reports a lower one,
  /// which the listener clamps. Throws imap::InvalidArgument when a reached state was never added.
  MachineResult Run(State start, Context& context, Trace& trace, const StopToken& stop = {}, int max_steps = 64,
                    const Progress& progress = {}) const {
    MachineResult result;
    State s = start;
    while (s != success_ && s != failure_) {
      const auto it = states_.find(s);
      IMAP_CHECK_ARG(it != states_.end(), "StateMachine::Run: reached a state that was never added");
      const Node& node = it->second;
      if (stop.stop_requested() || result.steps >= max_steps) {
        trace.Add({names_.at(s), node.op, Flag::kStopped, 0.0,
                   stop.stop_requested() ? std::string(ToString(stop.reason()))
                                         : fmt::format("step limit {} reached", max_steps)});
        s = failure_;
        break;
      }
      if (progress.due()) {
        progress.Report(names_.at(s), node.order / static_cast<double>(states_.size()),
                        fmt::format("step {}", result.steps + 1));
      }
      const auto t0 = std::chrono::steady_clock::now();
      OperatorStatus status = node.action(context);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      ++result.steps;
      trace.Add({names_.at(s), node.op, status.flag, ms, std::move(status.reason)});
      if (node.chooser) {
        s = node.chooser(status.flag, context);
      } else {
        const auto next = node.transitions.find(status.flag);
        s = next != node.transitions.end() ? next->second : node.otherwise;
      }
    }
    result.succeeded = s == success_;
    result.final_state = names_.at(s);
    return result;
  }

 private:
  struct Node {
    OperatorKind op;
    Action action;
    std::map<Flag, State> transitions;
    State otherwise;
    Chooser chooser;  ///< when set, decides instead of transitions/otherwise
    int order = 0;    ///< position among the added states (progress)
  };
  State success_;
  State failure_;
  std::map<State, Node> states_;
  std::map<State, std::string> names_;
};

}  // namespace imap::tasks
