#include "protocol/framing.h"

#include <algorithm>
#include <stdexcept>

namespace imap::protocol {
namespace {
bool IsBlank(std::string_view s) {
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return c == ' ' || c == '\t' || c == '\r'; });
}
}  // namespace

bool LooksLikeHttp(std::string_view line) {
  static constexpr std::string_view kMethods[] = {"GET ",    "POST ",  "PUT ",     "OPTIONS ", "HEAD ",
                                                  "DELETE ", "PATCH ", "CONNECT ", "TRACE "};
  for (const std::string_view method : kMethods)
    if (line.substr(0, method.size()) == method) return true;
  // Any request line ("METHOD TARGET HTTP/1.1"); no JSON text ends this way.
  static constexpr std::string_view kVersion = " HTTP/1.";
  if (line.size() >= kVersion.size() + 1 &&
      line.substr(line.size() - kVersion.size() - 1, kVersion.size()) == kVersion)
    return true;
  std::size_t i = 0;
  while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
  static constexpr std::string_view kHost = "host";
  if (line.size() - i < kHost.size()) return false;
  for (std::size_t k = 0; k < kHost.size(); ++k) {
    const char c = line[i + k];
    if ((c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c) != kHost[k]) return false;
  }
  i += kHost.size();
  while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
  return i < line.size() && line[i] == ':';
}

LineFramer::LineFramer(std::size_t max_line_bytes) : max_line_bytes_(max_line_bytes) {
  if (max_line_bytes == 0) throw std::invalid_argument("max_line_bytes must be > 0, got 0");
}

void LineFramer::Feed(std::string_view data, std::vector<Event>& events) {
  while (!data.empty()) {
    const std::size_t nl = data.find('\n');
    const std::string_view chunk = data.substr(0, nl);  // whole data when no newline
    if (discarding_) {
      if (nl == std::string_view::npos) return;  // still inside the oversized line
      discarding_ = false;
      data.remove_prefix(nl + 1);
      continue;
    }
    if (partial_.size() + chunk.size() > max_line_bytes_) {
      partial_.clear();
      partial_.shrink_to_fit();
      events.push_back({Event::Kind::kOversized, {}});
      if (nl == std::string_view::npos) {
        discarding_ = true;
        return;
      }
      data.remove_prefix(nl + 1);
      continue;
    }
    if (nl == std::string_view::npos) {
      partial_.append(chunk);
      return;
    }
    partial_.append(chunk);
    if (!partial_.empty() && partial_.back() == '\r') partial_.pop_back();
    if (!IsBlank(partial_)) events.push_back({Event::Kind::kLine, std::move(partial_)});
    partial_.clear();
    data.remove_prefix(nl + 1);
  }
}

}  // namespace imap::protocol
