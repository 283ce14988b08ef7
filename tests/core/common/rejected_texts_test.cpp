#include "core/common/rejected_texts.h"

#include <gtest/gtest.h>

#include <string>

namespace imap {
namespace {

TEST(RejectedTextsTest, RemembersTheLastRejectedTextsOnly) {
  RejectedTexts r;
  const std::uint64_t a = RejectedTexts::Key("a"), b = RejectedTexts::Key("b");
  EXPECT_NE(a, b);
  EXPECT_NE(RejectedTexts::Key(std::string("\\0", 1)), RejectedTexts::Key(std::string("\\0\\0", 2)));
  EXPECT_FALSE(r.Contains(a));
  r.Add(a);
  r.Add(a);  // once
  EXPECT_TRUE(r.Contains(a));
  EXPECT_FALSE(r.Contains(b));
  for (std::uint64_t i = 1; i < RejectedTexts::kMaxRejected; ++i) r.Add(i);  // other keys
  EXPECT_TRUE(r.Contains(a));  // exactly kMaxRejected kept
  r.Add(b);
  EXPECT_FALSE(r.Contains(a));  // the oldest forgotten
  EXPECT_TRUE(r.Contains(b));
}

}  // namespace
}  // namespace imap
