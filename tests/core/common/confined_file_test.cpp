// Confined reading (issue 17, defects 2 and 3): only plain relative paths, resolved inside the
// root, regular files, within a size limit; a refusal tells nothing about files outside.
#include "core/common/confined_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/common/check.h"

namespace imap {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

class ConfinedFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() / ("imap-confined-" + std::to_string(::getpid()));
    fs::remove_all(base_);
    fs::create_directories(base_ / "root" / "sub");
    fs::create_directories(base_ / "outside");
    std::ofstream(base_ / "root" / "sub" / "a.txt") << "inside";
    std::ofstream(base_ / "outside" / "secret.txt") << "secret";
  }
  void TearDown() override { fs::remove_all(base_); }
  fs::path root() const { return base_ / "root"; }
  fs::path base_;
};

TEST_F(ConfinedFileTest, PlainRelativePaths) {
  EXPECT_TRUE(IsPlainRelativePath("robots/jido.json"));
  EXPECT_TRUE(IsPlainRelativePath("a/./b"));
  EXPECT_FALSE(IsPlainRelativePath(""));
  EXPECT_FALSE(IsPlainRelativePath("/etc/passwd"));
  EXPECT_FALSE(IsPlainRelativePath("a/../b"));
  EXPECT_FALSE(IsPlainRelativePath(".."));
  EXPECT_FALSE(IsPlainRelativePath(std::string("a\0b", 3)));
}

TEST_F(ConfinedFileTest, ResolvesInsideAndRefusesEverythingElse) {
  EXPECT_EQ(ResolveConfinedFile(root(), "sub/a.txt", "f"), fs::canonical(root() / "sub" / "a.txt"));
  EXPECT_THAT([&] { ResolveConfinedFile(root(), "../outside/secret.txt", "f"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("f: \"../outside/secret.txt\" must be a relative path")));
  EXPECT_THAT([&] { ResolveConfinedFile(root(), "sub/none.txt", "f"); },
              ThrowsMessage<IoError>(HasSubstr("f: no file \"sub/none.txt\"")));
  fs::create_symlink(base_ / "outside" / "secret.txt", root() / "sub" / "link.txt");
  EXPECT_THAT([&] { ResolveConfinedFile(root(), "sub/link.txt", "f"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("resolves outside its root folder")));
  EXPECT_THAT([&] { ResolveConfinedFile(root(), "sub/a.txt", "f", 3); },
              ThrowsMessage<IoError>(HasSubstr("more than the limit of 3")));
  ASSERT_EQ(::mkfifo((root() / "sub" / "fifo").c_str(), 0600), 0);
  EXPECT_THAT([&] { ResolveConfinedFile(root(), "sub/fifo", "f"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("must name a regular file")));
}

TEST_F(ConfinedFileTest, AResolvedPathOutsideIsRefusedWhetherOrNotItExists) {
  // The same refusal for an existing and a missing file outside: no existence oracle.
  for (const char* rel : {"sub/../../outside/secret.txt", "sub/../../outside/missing.txt"}) {
    EXPECT_THAT([&] { ConfineResolvedPath(root(), root() / rel, rel, "urdf mesh"); },
                ThrowsMessage<InvalidArgument>(HasSubstr("urdf mesh: \"" + std::string(rel) + "\" resolves outside")))
        << rel;
  }
  EXPECT_EQ(ConfineResolvedPath(root(), root() / "sub" / ".." / "sub" / "a.txt", "x", "f"),
            fs::canonical(root() / "sub" / "a.txt"));
}

TEST_F(ConfinedFileTest, ReadRegularFileHasALimitAndRefusesSpecialFiles) {
  const fs::path file = root() / "sub" / "a.txt";
  EXPECT_EQ(ReadRegularFile(file, "f", 6), "inside");
  EXPECT_THAT([&] { ReadRegularFile(file, "f", 5); }, ThrowsMessage<IoError>(HasSubstr("limit of 5")));
  EXPECT_THAT([&] { ReadRegularFile("/nonexistent/x", "f"); }, ThrowsMessage<IoError>(HasSubstr("f: cannot open")));
  ASSERT_EQ(::mkfifo((root() / "fifo").c_str(), 0600), 0);
  EXPECT_THAT([&] { ReadRegularFile(root() / "fifo", "f"); }, ThrowsMessage<InvalidArgument>(HasSubstr("regular file")));
  EXPECT_THAT([&] { ReadRegularFile(root(), "f"); }, ThrowsMessage<InvalidArgument>(HasSubstr("regular file")));
}

}  // namespace
}  // namespace imap
