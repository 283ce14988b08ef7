#include "core/common/check.h"

#include <cstdio>
#include <cstdlib>

namespace imap::internal {

void DemandFailed(const char* condition, const char* file, int line) {
  std::fprintf(stderr, "IMAP internal invariant failed: %s at %s:%d\n", condition, file, line);
  std::abort();
}

}  // namespace imap::internal
