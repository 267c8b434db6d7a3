// writeSecretFile: the file gets mode 0600 through a temporary file created with
// O_CREAT|O_EXCL|O_NOFOLLOW; a symlink or file planted at the temporary path is never
// followed or reused.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "roomcast/common/auth.hpp"

namespace {

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/roomcast-secret-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace

TEST(SecretFile, ASymlinkPlantedAtTheTemporaryPathIsNotFollowed) {
  TempDir dir;
  const auto victim = dir.path / "victim";
  {
    std::ofstream out(victim);
    out << "not yours\n";
  }
  ::chmod(victim.c_str(), 0644);
  const auto target = dir.path / "paired";
  std::filesystem::create_symlink(victim, dir.path / "paired.tmp");
  roomcast::writeSecretFile(target.string(), "secret\n");
  EXPECT_EQ(slurp(victim), "not yours\n");
  struct stat vst {};
  ASSERT_EQ(::stat(victim.c_str(), &vst), 0);
  EXPECT_EQ(vst.st_mode & 0777, 0644u);  // neither written nor chmod-ed through the link
  struct stat st {};
  ASSERT_EQ(::lstat(target.c_str(), &st), 0);
  EXPECT_TRUE(S_ISREG(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(slurp(target), "secret\n");
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(dir.path / "paired.tmp")));
}

TEST(SecretFile, AFilePlantedAtTheTemporaryPathIsNotReused) {
  TempDir dir;
  const auto tmp = dir.path / "key.tmp";
  {
    std::ofstream out(tmp);
    out << "planted";
  }
  ::chmod(tmp.c_str(), 0666);
  const auto target = dir.path / "key";
  roomcast::writeSecretFile(target.string(), "a-secret-of-enough-bytes");
  struct stat st {};
  ASSERT_EQ(::stat(target.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(slurp(target), "a-secret-of-enough-bytes");
  // Written again over an existing file: still 0600, the new content.
  roomcast::writeSecretFile(target.string(), "another-secret-of-bytes");
  EXPECT_EQ(slurp(target), "another-secret-of-bytes");
}
