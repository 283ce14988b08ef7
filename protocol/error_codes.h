#pragma once
/// @file
/// JSON-RPC 2.0 error codes and IMAP's own codes in the implementation-defined server range
/// -32000..-32099. The planning outcomes are modelled on MoveIt's MoveItErrorCodes
/// (PLANNING_FAILED, NO_IK_SOLUTION, START_STATE_IN_COLLISION, TIMED_OUT, PREEMPTED).
/// The numbers are part of the wire protocol "imap/1": never renumber, only add.

#include <string_view>

namespace imap::protocol {

// JSON-RPC 2.0 standard codes.
inline constexpr int kParseError = -32700;      ///< the line is not valid JSON
inline constexpr int kInvalidRequest = -32600;  ///< valid JSON but not a JSON-RPC request
inline constexpr int kMethodNotFound = -32601;  ///< no such method (or not offered yet)
inline constexpr int kInvalidParams = -32602;   ///< bad params; the message names the field
inline constexpr int kInternalError = -32603;   ///< a bug on our side; details in the server log

// Planning outcomes (MoveIt-like).
inline constexpr int kPlanningFailed = -32000;   ///< no solution found (MoveIt PLANNING_FAILED)
inline constexpr int kNoIkSolution = -32001;     ///< no inverse-kinematics solution (NO_IK_SOLUTION)
inline constexpr int kStartInCollision = -32002; ///< start configuration collides (START_STATE_IN_COLLISION)
inline constexpr int kGoalInCollision = -32003;  ///< goal configuration collides (GOAL_IN_COLLISION)
inline constexpr int kTimedOut = -32004;         ///< the request's deadline passed (TIMED_OUT)
inline constexpr int kCancelled = -32005;        ///< cancelled by Cancel, disconnect or shutdown (PREEMPTED)
inline constexpr int kBusy = -32006;             ///< the work queue is full; retry later
inline constexpr int kNotFound = -32007;         ///< a named robot/object/scene/file does not exist

// Transport and server conditions.
inline constexpr int kUnauthorized = -32010;     ///< missing or wrong "auth" token
inline constexpr int kRequestTooLarge = -32011;  ///< the line exceeds the maximum length
inline constexpr int kIoError = -32012;          ///< a file/mesh could not be read or parsed
inline constexpr int kShuttingDown = -32013;     ///< the server is draining and takes no new work
inline constexpr int kVersionConflict = -32014;  ///< UpdateScene if_version is not the scene's version

/// Short symbolic name of a code ("invalid_params", "busy", ...); "unknown" otherwise.
std::string_view ErrorName(int code);

}  // namespace imap::protocol
