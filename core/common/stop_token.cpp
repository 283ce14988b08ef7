#include "core/common/stop_token.h"

namespace imap {

std::string_view ToString(StopReason reason) {
  switch (reason) {
    case StopReason::kNone: return "none";
    case StopReason::kDeadline: return "deadline";
    case StopReason::kCancelled: return "cancelled";
    case StopReason::kDisconnected: return "disconnected";
    case StopReason::kShutdown: return "shutdown";
  }
  return "unknown";
}

}  // namespace imap
