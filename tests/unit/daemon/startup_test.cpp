// nightskyd's start-up checks (startup.hpp): the socket path limit, the exit status of a device
// that cannot be opened, the state directory checked without being changed.
#include "nightsky/daemon/startup.hpp"
#include "nightsky/daemon/session.hpp"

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

TEST(StartupChecks, CheckStateDirChangesNothing) {
  test::TempDir tmp;
  const std::string missing = tmp.path + "/missing";
  EXPECT_TRUE(check_state_dir(missing));  // created later, by prepare_state_dir
  EXPECT_FALSE(fs::exists(missing));
  EXPECT_TRUE(check_state_dir(tmp.path));
  const std::string file = tmp.path + "/file";
  { std::ofstream(file) << "mine"; }
  const auto r = check_state_dir(file);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, kExitCantCreate);
  EXPECT_NE(r.error().message.find(file + " is not a directory"), std::string::npos);
  EXPECT_EQ(test::read_file(file), "mine");
}

TEST(StartupChecks, AStateDirInUseIsSeenWithoutTouchingItsLock) {
  test::TempDir tmp;
  EXPECT_FALSE(state_dir_in_use(tmp.path));  // no lock file
  EXPECT_FALSE(fs::exists(tmp.path + "/.lock")) << "the probe created the lock file";
  {
    auto held = lock_state_dir(tmp.path);  // another open file description: flock conflicts
    ASSERT_TRUE(held) << held.error().message;
    struct stat before {};
    ASSERT_EQ(::stat((tmp.path + "/.lock").c_str(), &before), 0);
    const std::string content = test::read_file(tmp.path + "/.lock");
    const auto busy = state_dir_in_use(tmp.path);
    ASSERT_TRUE(busy);
    EXPECT_EQ(busy->errno_value, EBUSY);
    EXPECT_EQ(busy->message, "state directory " + tmp.path +
                                 " is in use by another nightskyd (pid " +
                                 std::to_string(::getpid()) + ") (lock " + tmp.path + "/.lock)");
    struct stat after {};
    ASSERT_EQ(::stat((tmp.path + "/.lock").c_str(), &after), 0);
    EXPECT_EQ(test::read_file(tmp.path + "/.lock"), content);
    EXPECT_EQ(after.st_mtim.tv_sec, before.st_mtim.tv_sec);
    EXPECT_EQ(after.st_mtim.tv_nsec, before.st_mtim.tv_nsec);
    // The probe's shared lock is gone at once: the holder's lock is still the only one.
    EXPECT_TRUE(state_dir_in_use(tmp.path));
  }
  EXPECT_FALSE(state_dir_in_use(tmp.path));  // released with the holder's descriptor
}

}  // namespace
}  // namespace nightsky
