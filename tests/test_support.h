#pragma once
/// Test helpers: where the shared real data lives (../shared/data next to the
/// checkout, or $IMAP_SHARED_DATA), so tests can skip with a message without it.

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#ifndef IMAP_TEST_TIME_SCALE
#define IMAP_TEST_TIME_SCALE 1
#endif

namespace imap::testing {

/// Factor on planning time limits in tests: 8 in sanitizer builds (IMAP_SANITIZE, several times
/// slower), 1 otherwise, so a limit that is a safe bound in a release build stays one there.
inline constexpr double kTimeScale = IMAP_TEST_TIME_SCALE;

/// The source tree root.
inline std::filesystem::path SourceDir() { return IMAP_SOURCE_DIR; }

/// ../shared/data, or nullopt when it is absent.
inline std::optional<std::filesystem::path> SharedDataDir() {
  if (const char* env = std::getenv("IMAP_SHARED_DATA")) {
    if (std::filesystem::is_directory(env)) return std::filesystem::path(env);
  }
  for (const std::filesystem::path& p :
       {SourceDir() / ".." / "shared" / "data", std::filesystem::path("/work/shared/data")}) {
    if (std::filesystem::is_directory(p / "objects")) return std::filesystem::canonical(p);
  }
  return std::nullopt;
}

}  // namespace imap::testing

/// Skips the current test when ../shared/data is absent; else binds `var` to its path.
#define IMAP_REQUIRE_SHARED_DATA(var)                                                  \
  const auto var##_opt = ::imap::testing::SharedDataDir();                             \
  if (!var##_opt) GTEST_SKIP() << "../shared/data not found (set IMAP_SHARED_DATA)";   \
  const std::filesystem::path var = *var##_opt
