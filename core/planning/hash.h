#pragma once
/// @file
/// FNV-1a 64-bit hashing of planning inputs (cache keys, checksums). Stable across runs and
/// platforms with IEEE doubles (doubles are hashed by their bit patterns).

#include <cstdint>
#include <cstring>
#include <string_view>

namespace imap::planning {

/// Incremental FNV-1a (64 bit).
class Fnv1a {
 public:
  void Bytes(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      value_ ^= p[i];
      value_ *= 0x100000001b3ULL;
    }
  }
  void U64(std::uint64_t v) { Bytes(&v, sizeof v); }
  void I64(std::int64_t v) { Bytes(&v, sizeof v); }
  void Dbl(double v) {
    if (v == 0.0) v = 0.0;  // -0 and +0 hash alike
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    U64(bits);
  }
  void Str(std::string_view s) {
    U64(s.size());
    Bytes(s.data(), s.size());
  }
  std::uint64_t value() const { return value_; }

 private:
  std::uint64_t value_ = 0xcbf29ce484222325ULL;
};

}  // namespace imap::planning
