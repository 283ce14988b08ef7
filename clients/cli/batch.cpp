#include "clients/cli/batch.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <thread>

#include "protocol/error_codes.h"

namespace imap::cli {

namespace {
using Clock = std::chrono::steady_clock;

struct Item {
  Json id;  // the input's id, or the 1-based line number
  Call call;
  std::optional<Json> invalid;  // the input line itself was unusable: this error response
};

Item ParseItem(const std::string& line, std::size_t number, const BatchOptions& options) {
  Item item;
  item.id = static_cast<int64_t>(number);
  const Json j = Json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    item.invalid = protocol::MakeError(item.id, protocol::kParseError, "line " + std::to_string(number) + ": not a JSON object");
    return item;
  }
  if (j.contains("method") && j.contains("jsonrpc")) {
    if (!j["method"].is_string()) {
      item.invalid = protocol::MakeError(item.id, protocol::kInvalidRequest, "\"method\" must be a string");
      return item;
    }
    item.call.method = j["method"].get<std::string>();
    item.call.params = j.value("params", Json::object());
    if (j.contains("id")) item.id = j["id"];
    if (j.contains("timeout_ms") && j["timeout_ms"].is_number()) item.call.timeout_ms = j["timeout_ms"].get<double>();
  } else if (!options.method.empty()) {
    item.call.method = options.method;
    item.call.params = j;
  } else {
    item.invalid = protocol::MakeError(item.id, protocol::kInvalidRequest,
                                       "line " + std::to_string(number) + ": not a JSON-RPC request (use --method for params lines)");
    return item;
  }
  if (!item.call.timeout_ms) item.call.timeout_ms = options.timeout_ms;
  return item;
}

double Percentile(std::vector<double> sorted, double p) {
  if (sorted.empty()) return 0.0;
  const double rank = p / 100.0 * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(rank);
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (rank - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}
}  // namespace

int RunBatch(const ClientOptions& client, const BatchOptions& options, std::istream& in, std::ostream& out) {
  std::vector<Item> items;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    items.push_back(ParseItem(line, number, options));
  }
  const std::size_t n = items.size();
  std::vector<std::optional<std::string>> lines(n);
  std::vector<double> latency_ms(n, 0.0);
  std::vector<char> failed(n, 0);
  std::mutex mutex;
  std::condition_variable cv;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> connection_failed{false};
  std::string connection_error;

  const auto t0 = Clock::now();
  const int threads = std::max(1, std::min<int>(options.concurrency, static_cast<int>(std::max<std::size_t>(n, 1))));
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t) {
    workers.emplace_back([&] {
      std::optional<Client> connection;
      for (std::size_t i = next++; i < n; i = next++) {
        Json response;
        const auto start = Clock::now();
        if (items[i].invalid) {
          response = *items[i].invalid;
        } else {
          try {
            if (!connection) connection.emplace(client);
            const int64_t id = connection->send(items[i].call.method, items[i].call.params, items[i].call.timeout_ms);
            protocol::Response r = connection->receive();
            if (r.id != Json(id)) throw ConnectionError("reply for id " + r.id.dump() + " while waiting for " + std::to_string(id));
            response = r.result ? protocol::MakeResult(items[i].id, std::move(*r.result))
                                : protocol::MakeError(items[i].id, r.error->code, r.error->message, r.error->data);
          } catch (const ConnectionError& e) {
            connection.reset();
            {
              std::lock_guard lock(mutex);
              if (!connection_failed.exchange(true)) connection_error = e.what();
            }
            response = protocol::MakeError(items[i].id, protocol::kInternalError, std::string("connection: ") + e.what());
          }
        }
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
        std::lock_guard lock(mutex);
        latency_ms[i] = ms;
        failed[i] = response.contains("error");
        lines[i] = protocol::ToLine(response);
        cv.notify_one();
      }
    });
  }

  // Print in input order as results arrive.
  std::size_t printed = 0;
  auto last_progress = Clock::now();
  {
    std::unique_lock lock(mutex);
    while (printed < n) {
      cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return lines[printed].has_value(); });
      while (printed < n && lines[printed]) {
        out << *lines[printed];
        lines[printed].reset();
        ++printed;
      }
      if (options.progress && Clock::now() - last_progress > std::chrono::milliseconds(100)) {
        std::fprintf(stderr, "\r[batch] %zu/%zu", printed, n);
        last_progress = Clock::now();
      }
    }
  }
  out.flush();
  for (std::thread& w : workers) w.join();
  const double elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (options.progress) std::fprintf(stderr, "\r[batch] %zu/%zu\n", printed, n);

  const auto errors = static_cast<std::size_t>(std::count(failed.begin(), failed.end(), 1));
  if (options.stats) {
    std::vector<double> sorted = latency_ms;
    std::sort(sorted.begin(), sorted.end());
    std::fprintf(stderr,
                 "requests=%zu errors=%zu concurrency=%d elapsed_s=%.3f rps=%.1f p50_ms=%.3f p90_ms=%.3f "
                 "p99_ms=%.3f max_ms=%.3f\n",
                 n, errors, threads, elapsed_s, elapsed_s > 0 ? static_cast<double>(n) / elapsed_s : 0.0,
                 Percentile(sorted, 50), Percentile(sorted, 90), Percentile(sorted, 99),
                 sorted.empty() ? 0.0 : sorted.back());
  }
  if (connection_failed) {
    std::cerr << "imap batch: " << connection_error << "\n";
    return 3;
  }
  if (errors > 0) {
    std::cerr << "imap batch: " << errors << " of " << n << " requests failed\n";
    return 1;
  }
  return 0;
}

}  // namespace imap::cli
