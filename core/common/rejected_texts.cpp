#include "core/common/rejected_texts.h"

#include <algorithm>

namespace imap {

std::uint64_t RejectedTexts::Key(std::string_view text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const char c : text) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  return h ^ (static_cast<std::uint64_t>(text.size()) * 0x9E3779B97F4A7C15ULL);
}

bool RejectedTexts::Contains(std::uint64_t key) const {
  std::lock_guard lock(mutex_);
  return std::find(keys_.begin(), keys_.end(), key) != keys_.end();
}

void RejectedTexts::Add(std::uint64_t key) {
  std::lock_guard lock(mutex_);
  if (std::find(keys_.begin(), keys_.end(), key) != keys_.end()) return;
  if (keys_.size() == kMaxRejected) keys_.pop_front();
  keys_.push_back(key);
}

}  // namespace imap
