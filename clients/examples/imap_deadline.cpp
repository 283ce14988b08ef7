// Cancellation after a deadline: a long Decompose runs asynchronously with a progress callback;
// another thread cancels it when MS milliseconds have passed (Client::cancel from any thread),
// and the waiting future then throws RpcError -32005. Prints the progress reports and
// "cancelled after N ms"; exit 0 when the request was cancelled, 1 otherwise, 3 on a connection
// failure.
//   imap_deadline [MS [HOST [PORT]]]
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include "clients/client.h"
#include "protocol/error_codes.h"

namespace pc = imap::protocol;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const int deadline_ms = argc > 1 ? std::stoi(argv[1]) : 500;
  imap::ClientOptions options;
  if (argc > 2) options.host = argv[2];
  if (argc > 3) options.port = static_cast<uint16_t>(std::stoi(argv[3]));
  try {
    imap::Client client(options);
    // An approximate convex decomposition of a fine torus: many seconds of cuts.
    pc::DecomposeRequest request;
    request.object.kind = pc::ObjectSpec::Kind::kShape;
    request.object.shape = "torus";
    request.object.shape_params = {{"major_segments", 128}, {"minor_segments", 64}};
    request.options.method = pc::DecompositionMethod::kAcd;
    request.options.lambda = 1e-6;
    request.options.max_parts = 4096;
    request.output = pc::DecomposeOutput::kSummary;
    imap::CallOptions call;
    call.on_progress = [](const imap::Progress& p) {  // on the client's reader thread
      std::printf("progress %s %.3f %s\n", p.state.c_str(), p.fraction, p.message.c_str());
      std::fflush(stdout);
    };
    const auto t0 = Clock::now();
    imap::Pending<pc::DecomposeResult> running = client.async_decompose(request, call);
    std::thread watchdog([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(deadline_ms));
      try {
        client.cancel(running.id);
      } catch (const imap::RpcError&) {  // -32007: it finished first
      }
    });
    int rc = 1;
    try {
      const pc::DecomposeResult r = running.get();
      std::cout << "finished before the deadline: " << r.decomposition.parts.size() << " parts\n";
    } catch (const imap::RpcError& e) {
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      if (e.code() == pc::kCancelled) {
        std::cout << "cancelled after " << static_cast<int>(ms) << " ms\n";
        rc = 0;
      } else {
        std::cerr << "imap_deadline: server error " << e.code() << ": " << e.what() << "\n";
      }
    }
    watchdog.join();
    return rc;
  } catch (const imap::ClientError& e) {
    std::cerr << "imap_deadline: " << e.what() << "\n";
    return 3;
  }
}
