#pragma once
/// @file
/// A bounded memory of texts a third-party parser rejected, for parsers that leak what they
/// parsed of a text they reject (urdfdom 3.0, assimp 5.2: upstream bugs). A text seen rejected
/// is refused again without being parsed, so a daemon leaks at most once per distinct bad text
/// among the last kMaxRejected. Thread-safe.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string_view>

namespace imap {

class RejectedTexts {
 public:
  static constexpr std::size_t kMaxRejected = 256;

  /// FNV-1a 64 of the bytes, mixed with their length.
  static std::uint64_t Key(std::string_view text);
  /// True when a text of this key was rejected (and is still remembered).
  bool Contains(std::uint64_t key) const;
  /// Remembers a rejected text's key; the oldest is forgotten beyond kMaxRejected.
  void Add(std::uint64_t key);

 private:
  mutable std::mutex mutex_;
  std::deque<std::uint64_t> keys_;
};

}  // namespace imap
