#include "protocol/error_codes.h"

namespace imap::protocol {

std::string_view ErrorName(int code) {
  switch (code) {
    case kParseError: return "parse_error";
    case kInvalidRequest: return "invalid_request";
    case kMethodNotFound: return "method_not_found";
    case kInvalidParams: return "invalid_params";
    case kInternalError: return "internal_error";
    case kPlanningFailed: return "planning_failed";
    case kNoIkSolution: return "no_ik_solution";
    case kStartInCollision: return "start_in_collision";
    case kGoalInCollision: return "goal_in_collision";
    case kTimedOut: return "timed_out";
    case kCancelled: return "cancelled";
    case kBusy: return "busy";
    case kNotFound: return "not_found";
    case kUnauthorized: return "unauthorized";
    case kRequestTooLarge: return "request_too_large";
    case kIoError: return "io_error";
    case kShuttingDown: return "shutting_down";
    case kVersionConflict: return "version_conflict";
    default: return "unknown";
  }
}

}  // namespace imap::protocol
