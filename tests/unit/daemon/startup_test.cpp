// nightskyd's start-up checks (startup.hpp): the socket path limit, the exit status of a device
// that cannot be opened, the state directory checked without being changed.
#include "nightsky/daemon/startup.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "support/temp_files.hpp"

namespace nightsky {
namespace {

namespace fs = std::filesystem;

TEST(StartupChecks, SocketPathsUpTo107BytesPassLongerOnesAreNamed) {
  EXPECT_EQ(max_socket_path_bytes(), 107u);
  EXPECT_FALSE(socket_path_problem("/run/nightsky/nightsky.sock"));
  const std::string at_limit = "/" + std::string(106, 's');
  EXPECT_EQ(at_limit.size(), 107u);
  EXPECT_FALSE(socket_path_problem(at_limit));
  const std::string over = at_limit + "s";
  const auto p = socket_path_problem(over);
  ASSERT_TRUE(p);
  EXPECT_NE(p->find("108 bytes"), std::string::npos) << *p;
  EXPECT_NE(p->find("at most 107"), std::string::npos) << *p;
  EXPECT_NE(p->find(over), std::string::npos) << *p;
  EXPECT_TRUE(socket_path_problem(""));
}

TEST(StartupChecks, MissingDeviceIs66OtherOpenFailuresAre74) {
  EXPECT_EQ(device_open_exit(ENOENT), kExitNoInput);
  EXPECT_EQ(device_open_exit(ENOTDIR), kExitNoInput);
  EXPECT_EQ(device_open_exit(ENXIO), kExitNoInput);
  EXPECT_EQ(device_open_exit(ENODEV), kExitNoInput);
  EXPECT_EQ(device_open_exit(EBUSY), kExitIoErr);
  EXPECT_EQ(device_open_exit(EACCES), kExitIoErr);
  EXPECT_EQ(device_open_exit(EIO), kExitIoErr);
  EXPECT_EQ(device_open_exit(0), kExitIoErr);
}

TEST(StartupChecks, StateDirIsCreatedWhenMissingAndLeftAloneWhenThere) {
  test::TempDir tmp;
  const std::string fresh = tmp.path + "/a/b/state";
  ASSERT_TRUE(prepare_state_dir(fresh));
  EXPECT_TRUE(fs::is_directory(fresh));
  EXPECT_TRUE(fs::is_empty(fresh));  // no lock file, no session: that comes later
  { std::ofstream(fresh + "/keep") << "x"; }
  ASSERT_TRUE(prepare_state_dir(fresh));
  EXPECT_EQ(test::read_file(fresh + "/keep"), "x");
  EXPECT_EQ(std::distance(fs::directory_iterator(fresh), fs::directory_iterator()), 1);
}

TEST(StartupChecks, AFileInsteadOfTheStateDirIs73) {
  test::TempDir tmp;
  const std::string file = tmp.path + "/state";
  { std::ofstream(file) << "not a directory"; }
  const auto r = prepare_state_dir(file);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, kExitCantCreate);
  EXPECT_NE(r.error().message.find("not a directory"), std::string::npos) << r.error().message;
  EXPECT_EQ(test::read_file(file), "not a directory");
}

TEST(StartupChecks, AnUnwritableStateDirIs73) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes any directory";
  test::TempDir tmp;
  const std::string dir = tmp.path + "/ro";
  ASSERT_EQ(::mkdir(dir.c_str(), 0500), 0);
  const auto r = prepare_state_dir(dir);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, kExitCantCreate);
  EXPECT_NE(r.error().message.find("not writable"), std::string::npos) << r.error().message;
  ::chmod(dir.c_str(), 0700);
}

}  // namespace
}  // namespace nightsky
