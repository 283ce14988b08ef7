#pragma once
/// @file
/// The three levels of checks used throughout IMAP (house style, "Errors"):
///  - IMAP_CHECK_ARG(cond, message): bad caller input; throws imap::InvalidArgument
///    with a message naming the field and the value. Always on.
///  - IMAP_DEMAND(cond): an invariant of our own; aborts with file:line. Always on.
///  - IMAP_DASSERT(cond): an expensive invariant; debug builds only.
/// Expected outcomes (no grasp, timeout, infeasible) are statuses, never exceptions.

#include <stdexcept>
#include <string>

namespace imap {

/// Thrown when a caller passes input that violates a documented precondition.
/// The server's dispatcher maps it to JSON-RPC -32602 (invalid params).
class InvalidArgument : public std::invalid_argument {
 public:
  explicit InvalidArgument(const std::string& what) : std::invalid_argument(what) {}
};

/// Thrown when a file cannot be read or parsed (missing, unsupported, corrupt).
/// The message names the file and the reason.
class IoError : public std::runtime_error {
 public:
  explicit IoError(const std::string& what) : std::runtime_error(what) {}
};

namespace internal {
[[noreturn]] void DemandFailed(const char* condition, const char* file, int line);
}  // namespace internal

}  // namespace imap

#define IMAP_CHECK_ARG(cond, message)                      \
  do {                                                     \
    if (!(cond)) throw ::imap::InvalidArgument(message);   \
  } while (false)

#define IMAP_DEMAND(cond)                                                   \
  do {                                                                      \
    if (!(cond)) ::imap::internal::DemandFailed(#cond, __FILE__, __LINE__); \
  } while (false)

#ifdef NDEBUG
#define IMAP_DASSERT(cond) \
  do {                     \
  } while (false)
#else
#define IMAP_DASSERT(cond) IMAP_DEMAND(cond)
#endif
