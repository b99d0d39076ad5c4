// The file policy of every reader and writer (ngf/io/file.h): regular files only, sizes checked
// before allocating, atomic writes that leave the previous file intact on failure, and names
// that cannot escape their folder.
#include "ngf/io/file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <string>

#include "ngf/io/image_io.h"
#include "ngf/io/npy.h"
#include "ngf/io/ply.h"
#include "testing/test_paths.h"

namespace ngf::io {
namespace {

using ::testing::HasSubstr;

// A mesh of n triangles (a fan), for writes of any size.
TriangleMesh Fan(int n) {
  TriangleMesh m;
  m.vertices.push_back(Vec3f::Zero());
  for (int i = 0; i <= n; ++i) {
    m.vertices.push_back(Vec3f(std::cos(0.01f * i), std::sin(0.01f * i), 0.0f));
  }
  for (int i = 0; i < n; ++i) {
    m.faces.push_back({0u, static_cast<uint32_t>(i + 1), static_cast<uint32_t>(i + 2)});
  }
  return m;
}

// The names in `dir` (to see that no temporary file is left behind).
std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    out.push_back(e.path().filename().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(FileTest, ReadFileTakesOnlyRegularFilesWithinTheLimit) {
  const std::string dir = ngf::testing::MakeTempDir();
  ngf::testing::WriteFileBytes(dir + "/a.bin", "hello");
  EXPECT_EQ(*ReadFile(dir + "/a.bin"), "hello");
  EXPECT_EQ(ReadFile(dir + "/missing").status().code(), absl::StatusCode::kNotFound);
  const absl::StatusOr<std::string> d = ReadFile(dir);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(d.status().message(), HasSubstr(dir + ": is a directory"));
  const absl::StatusOr<std::string> z = ReadFile("/dev/zero");
  ASSERT_FALSE(z.ok());
  EXPECT_THAT(z.status().message(), HasSubstr("/dev/zero: not a regular file"));
  const absl::StatusOr<std::string> big = ReadFile(dir + "/a.bin", 4);
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(big.status().message(), HasSubstr("5 bytes, more than the limit of 4"));
  EXPECT_FALSE(ReadFile("").ok());
  EXPECT_THAT(CheckRegularFile(dir, "--grasps").message(), HasSubstr("--grasps " + dir));
}

TEST(FileTest, AtomicWritesReplaceAndLeaveNoTemporaryFile) {
  const std::string dir = ngf::testing::MakeTempDir();
  const std::string path = dir + "/out.txt";
  ASSERT_TRUE(WriteFileAtomic(path, "first").ok());
  ASSERT_TRUE(WriteFileAtomic(path, "second").ok());
  EXPECT_EQ(*ReadFile(path), "second");
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"out.txt"});
  // An uncommitted file (an error on the way) leaves nothing and changes nothing.
  {
    auto f = AtomicFile::Create(path);
    ASSERT_TRUE(f.ok());
    (*f)->stream() << "half-written";
  }
  EXPECT_EQ(*ReadFile(path), "second");
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"out.txt"});
  // Bad targets are named.
  EXPECT_THAT(WriteFileAtomic(dir + "/no/such/folder/x", "x").message(),
              HasSubstr("does not exist"));
  EXPECT_THAT(WriteFileAtomic(dir, "x").message(), HasSubstr("is a directory"));
  EXPECT_THAT(WriteFileAtomic("", "x").message(), HasSubstr("empty"));
  EXPECT_FALSE(WriteFileAtomic("/proc/ngf_test_x", "x").ok());
}

// A write that fails half-way (the file-size limit, as a full disk would) keeps the good file
// that was there, for every writer built on the atomic file.
TEST(FileTest, AFailedWriteLeavesTheOldFileIntact) {
  const std::string dir = ngf::testing::MakeTempDir();
  const std::string path = dir + "/good.bin";
  const std::string good(1000, 'g');
  ASSERT_TRUE(WriteFileAtomic(path, good).ok());
  ASSERT_TRUE(WritePly(dir + "/mesh.ply", Fan(4)).ok());
  const std::string mesh_before = *ReadFile(dir + "/mesh.ply");
  ASSERT_TRUE(WriteDepthPng(dir + "/d.png", DepthImage(64, 48, 1, 0.5f)).ok());
  const std::string png_before = *ReadFile(dir + "/d.png");

  struct rlimit saved;
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);  // the write then fails with EFBIG
  struct rlimit small = saved;
  small.rlim_cur = 512;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  const absl::Status s = WriteFileAtomic(path, std::string(100000, 'b'));
  const absl::Status ply = WritePly(dir + "/mesh.ply", Fan(2000));
  const absl::Status png = WriteDepthPng(dir + "/d.png", DepthImage(640, 480, 1, 0.7f));
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);

  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr(path));
  EXPECT_THAT(s.message(), HasSubstr("unchanged"));
  EXPECT_THAT(s.message(), HasSubstr(std::strerror(EFBIG)));  // the OS reason
  EXPECT_EQ(*ReadFile(path), good);
  EXPECT_FALSE(ply.ok());
  EXPECT_EQ(*ReadFile(dir + "/mesh.ply"), mesh_before);
  EXPECT_FALSE(png.ok());
  EXPECT_EQ(*ReadFile(dir + "/d.png"), png_before);
  EXPECT_EQ(Entries(dir), (std::vector<std::string>{"d.png", "good.bin", "mesh.ply"}));
}

// A device node or FIFO at the destination is refused, not renamed over (as root, `--ply
// /dev/full` used to replace /dev/full with a regular file); a symbolic link is written through.
TEST(FileTest, DevicesAreNotReplacedAndLinksAreWrittenThrough) {
  const std::string dir = ngf::testing::MakeTempDir();
  const std::string fifo = dir + "/fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  for (const absl::Status& st : {WriteFileAtomic(fifo, "x"), CheckOutputFile(fifo)}) {
    EXPECT_FALSE(st.ok());
    EXPECT_THAT(st.message(), HasSubstr(fifo));
    EXPECT_THAT(st.message(), HasSubstr("only regular files"));
  }
  struct stat st;
  ASSERT_EQ(lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));

  const std::string target = dir + "/target.txt", link = dir + "/link.txt";
  ASSERT_TRUE(WriteFileAtomic(target, "old").ok());
  ASSERT_EQ(symlink("target.txt", link.c_str()), 0);
  ASSERT_TRUE(WriteFileAtomic(link, "new").ok());
  ASSERT_EQ(lstat(link.c_str(), &st), 0);
  EXPECT_TRUE(S_ISLNK(st.st_mode));
  EXPECT_EQ(*ReadFile(target), "new");
  EXPECT_EQ(Entries(dir), (std::vector<std::string>{"fifo", "link.txt", "target.txt"}));
}

TEST(FileTest, EnsureDirectoryCreatesOrExplains) {
  const std::string dir = ngf::testing::MakeTempDir();
  EXPECT_TRUE(EnsureDirectory(dir + "/a/b/c").ok());
  EXPECT_TRUE(std::filesystem::is_directory(dir + "/a/b/c"));
  EXPECT_TRUE(EnsureDirectory(dir + "/a").ok());
  ngf::testing::WriteFileBytes(dir + "/file", "x");
  EXPECT_THAT(EnsureDirectory(dir + "/file").message(), HasSubstr("is not a folder"));
  EXPECT_THAT(EnsureDirectory("").message(), HasSubstr("empty"));
  EXPECT_FALSE(EnsureDirectory("/proc/ngf_test_dir/x").ok());
  EXPECT_FALSE(EnsureDirectory(dir + "/file/sub").ok());
}

TEST(FileTest, PathComponentsCannotEscapeTheirFolder) {
  for (const char* ok : {"banana", "011_banana", "mug.v2", "Crème", "a b"}) {
    EXPECT_TRUE(ValidatePathComponent(ok, "object name").ok()) << ok;
  }
  for (const std::string& bad :
       {std::string(""), std::string("."), std::string(".."), std::string("../../../x"),
        std::string("a/b"), std::string("a\\b"), std::string("a\0b", 3), std::string("tab\tname"),
        std::string(".hidden"), std::string("-rf"), std::string(300, 'x')}) {
    const absl::Status s = ValidatePathComponent(bad, "object name");
    EXPECT_FALSE(s.ok()) << EscapeForMessage(bad);
    EXPECT_THAT(s.message(), HasSubstr("object name"));
  }
  EXPECT_EQ(EscapeForMessage(std::string("a\0b\n", 4)), "a\\x00b\\x0a");
}

}  // namespace
}  // namespace ngf::io
