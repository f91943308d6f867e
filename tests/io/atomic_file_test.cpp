#include "tilam/io/atomic_file.h"

#include <gtest/gtest.h>

#include "io_test_util.h"

namespace tilam {
namespace {

using test::freshDir;
using test::listDir;
using test::readText;
using test::writeText;

TEST(AtomicFile, WritesBytesAndReadsThemBack) {
  const auto dir = freshDir();
  const std::string bytes("line 1\n\0binary\xff", 15);
  ASSERT_TRUE(writeFileAtomically(dir / "a.bin", bytes));
  auto read = readWholeFile(dir / "a.bin");
  ASSERT_TRUE(read) << read.message();
  EXPECT_EQ(*read, bytes);
  EXPECT_EQ(listDir(dir), std::vector<std::string>{"a.bin"});  // no temp file left
}

TEST(AtomicFile, ReplacesAnExistingFile) {
  const auto dir = freshDir();
  writeText(dir / "a.txt", "old content that is longer");
  ASSERT_TRUE(writeFileAtomically(dir / "a.txt", "new"));
  EXPECT_EQ(readText(dir / "a.txt"), "new");
  EXPECT_EQ(listDir(dir), std::vector<std::string>{"a.txt"});
}

TEST(AtomicFile, MissingFileNamesPathAndOsReason) {
  const auto dir = freshDir();
  auto read = readWholeFile(dir / "missing.csv");
  ASSERT_FALSE(read);
  EXPECT_EQ(read.message(), (dir / "missing.csv").string() + ": cannot open: No such file or directory");
}

TEST(AtomicFile, ReadingADirectoryIsAnError) {
  const auto dir = freshDir();
  auto read = readWholeFile(dir);
  ASSERT_FALSE(read);
  EXPECT_NE(read.message().find("Is a directory"), std::string::npos) << read.message();
}

TEST(AtomicFile, FailedWriterLeavesOldFileIntactAndNoTemp) {
  const auto dir = freshDir();
  writeText(dir / "map.pcd", "old");
  const Status s = writeFileAtomicallyWith(dir / "map.pcd", [](const std::filesystem::path& temp) -> Status {
    test::writeText(temp, "half a fi");
    return Error("disk on fire");
  });
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), (dir / "map.pcd").string() + ": disk on fire");
  EXPECT_EQ(readText(dir / "map.pcd"), "old");
  EXPECT_EQ(listDir(dir), std::vector<std::string>{"map.pcd"});
}

TEST(AtomicFile, TempFileIsInTargetDirectoryWithTargetExtension) {
  const auto dir = freshDir();
  std::filesystem::path seen;
  ASSERT_TRUE(writeFileAtomicallyWith(dir / "map.pcd", [&](const std::filesystem::path& temp) -> Status {
    seen = temp;
    EXPECT_TRUE(std::filesystem::exists(temp));
    test::writeText(temp, "payload");
    return Status::ok();
  }));
  EXPECT_EQ(seen.parent_path(), dir);
  EXPECT_EQ(seen.extension(), ".pcd");
  EXPECT_NE(seen.filename(), "map.pcd");
  EXPECT_EQ(readText(dir / "map.pcd"), "payload");
  EXPECT_EQ(listDir(dir), std::vector<std::string>{"map.pcd"});
}

TEST(AtomicFile, RenameOntoADirectoryFailsAndRemovesTemp) {
  // The rename is the last step: its failure must still clean up and leave the target as it was.
  const auto dir = freshDir();
  std::filesystem::create_directory(dir / "target");
  writeText(dir / "target" / "keep.txt", "keep");
  const Status s = writeFileAtomically(dir / "target", "bytes");
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find((dir / "target").string()), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("Is a directory"), std::string::npos) << s.message();
  EXPECT_EQ(listDir(dir), std::vector<std::string>{"target"});
  EXPECT_EQ(readText(dir / "target" / "keep.txt"), "keep");
}

TEST(AtomicFile, ParentThatIsARegularFileIsAnErrorNamingThePath) {
  // A failure that root cannot bypass: the parent "directory" is a regular file.
  const auto dir = freshDir();
  writeText(dir / "plain", "I am a file");
  const Status s = writeFileAtomically(dir / "plain" / "child.txt", "bytes");
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find((dir / "plain" / "child.txt").string()), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("Not a directory"), std::string::npos) << s.message();
  EXPECT_EQ(readText(dir / "plain"), "I am a file");
}

}  // namespace
}  // namespace tilam
