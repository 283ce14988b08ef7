#pragma once
/// @file
/// `imap batch`: JSON-RPC requests (or params objects with --method) one per line in, one
/// response line per request out in input order; N connections in parallel. Also the load
/// generator of deploy/loadtest.sh (--stats prints throughput and latency percentiles).

#include <iosfwd>
#include <string>

#include "clients/client.h"

namespace imap::cli {

struct BatchOptions {
  int concurrency = 1;          ///< connections, each one request at a time
  std::string method;           ///< when set, input lines are params objects
  bool stats = false;           ///< print "requests=… rps=… p50_ms=… p99_ms=…" on stderr
  bool progress = false;        ///< progress line on stderr
  std::optional<double> timeout_ms;
};

/// Runs the batch; returns the process exit code (0 all ok, 1 some request failed,
/// 3 connection failure).
int RunBatch(const ClientOptions& client, const BatchOptions& options, std::istream& in, std::ostream& out);

}  // namespace imap::cli
