// PairedDevices' file: parse errors name file and line; two processes writing the file (the
// editor pairing, `roomcast-editor --revoke`) never lose each other's change: add() and
// revoke() re-read the file under an flock before they write it.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "roomcast/editor/paired_devices.hpp"

using roomcast::editor::PairedDevice;
using roomcast::editor::PairedDevices;

namespace {

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/roomcast-paired-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
};

PairedDevice device(const std::string& id) {
  return {id, id, std::string(32, 'k'), 1700000000};
}

}  // namespace

TEST(PairedDevices, ParseNamesTheLineOfABadEntry) {
  std::vector<PairedDevice> out;
  const std::string token(64, 'a');
  EXPECT_EQ(PairedDevices::parse("# c\n\nphone " + token + " 17 Front row\n", "f", out), "");
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].name, "Front row");
  EXPECT_EQ(out[0].token, std::string(32, '\xaa'));
  EXPECT_EQ(PairedDevices::parse("# c\nphone zz 17 x\n", "f", out),
            "f:2: the token is not hex of 16 bytes or more");
  EXPECT_EQ(PairedDevices::parse("phone " + token + "\n", "f", out),
            "f:1: expected '<id> <token hex> <unix s> <name>'");
  EXPECT_EQ(PairedDevices::parse("a/b " + token + " 1 x\n", "f", out).rfind("f:1: a device id", 0),
            0u);
  EXPECT_EQ(PairedDevices::parse("p " + token + " 1 x\np " + token + " 2 y\n", "f", out),
            "f:2: device 'p' is listed twice");
  EXPECT_EQ(out.size(), 1u);  // untouched by the failures
}

TEST(PairedDevices, ARevocationByAnotherWriterIsNotLostToTheEditorsNextSave) {
  TempDir dir;
  const std::string path = (dir.path / "paired").string();
  PairedDevices editor(path);
  ASSERT_EQ(editor.load(), "");
  editor.add(device("phone"));
  editor.add(device("tablet"));
  // The CLI revokes the phone; the editor has not reloaded yet when it pairs a third device.
  PairedDevices cli(path);
  ASSERT_EQ(cli.load(), "");
  ASSERT_TRUE(cli.revoke("phone"));
  editor.add(device("lectern"));
  PairedDevices reread(path);
  ASSERT_EQ(reread.load(), "");
  EXPECT_EQ(reread.find("phone"), nullptr);
  EXPECT_NE(reread.find("tablet"), nullptr);
  EXPECT_NE(reread.find("lectern"), nullptr);
  EXPECT_EQ(editor.find("phone"), nullptr);  // the editor's list is the file's
  // The other way round: a device paired by the editor survives a revocation written by a
  // CLI that read the file before.
  PairedDevices stale_cli(path);
  ASSERT_EQ(stale_cli.load(), "");
  editor.add(device("podium"));
  ASSERT_TRUE(stale_cli.revoke("tablet"));
  ASSERT_EQ(reread.load(), "");
  EXPECT_NE(reread.find("podium"), nullptr);
  EXPECT_EQ(reread.find("tablet"), nullptr);
  // Revoking what the other writer already removed is reported as not paired.
  EXPECT_FALSE(editor.revoke("tablet"));
}

TEST(PairedDevices, TwoConcurrentWritersKeepEveryChange) {
  TempDir dir;
  const std::string path = (dir.path / "paired").string();
  constexpr int kEach = 40;
  auto writer = [&](const std::string& prefix) {
    PairedDevices mine(path);
    ASSERT_EQ(mine.load(), "");
    for (int i = 0; i < kEach; ++i) mine.add(device(prefix + std::to_string(i)));
    for (int i = 0; i < kEach; i += 2) ASSERT_TRUE(mine.revoke(prefix + std::to_string(i)));
  };
  std::thread a(writer, "a"), b(writer, "b");
  a.join();
  b.join();
  PairedDevices reread(path);
  ASSERT_EQ(reread.load(), "");
  EXPECT_EQ(reread.list().size(), static_cast<std::size_t>(kEach));  // the odd ones of both
  for (int i = 1; i < kEach; i += 2) {
    EXPECT_NE(reread.find("a" + std::to_string(i)), nullptr) << i;
    EXPECT_NE(reread.find("b" + std::to_string(i)), nullptr) << i;
  }
}

TEST(PairedDevices, ABadFileIsNotWrittenOver) {
  TempDir dir;
  const std::string path = (dir.path / "paired").string();
  {
    std::ofstream out(path);
    out << "broken line\n";
  }
  ::chmod(path.c_str(), 0600);
  PairedDevices devices(path);
  EXPECT_THROW(devices.add(device("phone")), std::runtime_error);
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "broken line\n");
}
