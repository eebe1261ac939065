// The Debian package (cmake/packaging.cmake): cpack builds it from this build into a scratch
// directory (the build tree keeps no package), and dpkg-deb shows what an `apt install` would put
// on a machine: nightskyd in /usr/sbin and the four other programs in /usr/bin, a unit in Debian's
// unit directory that starts the packaged nightskyd with the packaged configuration, that
// configuration as a conffile, Depends from the linked libraries, man pages that render without
// warnings, the changelog and copyright, the dashboard and alert rules; lintian finds no error
// or warning. Also `cmake --install` to a scratch prefix: the unit is written for the prefix
// installed to, and an edited configuration survives a reinstall. The package's life on a
// machine (install, upgrade, remove, purge) is tests/package/lifecycle_test.sh.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/temp_files.hpp"

namespace {

namespace fs = std::filesystem;
using nightsky::test::read_file;
using nightsky::test::TempDir;

const std::vector<std::string> kPrograms = {"nightskyd", "nightskyctl", "nightsky-replay",
                                            "nightsky-report", "nightsky-sim"};
/// Where the package puts a program: the daemon (section 8) in sbin, as chronyd and gpsd.
std::string program_path(const std::string& p) {
  return (p == "nightskyd" ? "usr/sbin/" : "usr/bin/") + p;
}
const std::vector<std::string> kManPages = {
    "man8/nightskyd.8.gz",       "man1/nightskyctl.1.gz",  "man1/nightsky-replay.1.gz",
    "man1/nightsky-report.1.gz", "man1/nightsky-sim.1.gz", "man5/nightsky.toml.5.gz"};
// Debian 12's unit directory (pkg-config systemd: systemdsystemunitdir).
const std::string kUnitPath = "lib/systemd/system/nightsky@.service";
const std::string kConfig = "/etc/nightsky/nightsky.toml";
const std::string kExecStart =
    "ExecStart=/usr/sbin/nightskyd --device /dev/%I --state-dir ${STATE_DIRECTORY} --config " +
    kConfig;

struct Output {
  int status = -1;
  std::string text;  ///< standard output and standard error
};

Output run(const std::string& cmd) {
  Output o;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return o;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) o.text.append(buf, n);
  const int st = ::pclose(p);
  o.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return o;
}

std::string find_in_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  std::string d;
  while (std::getline(dirs, d, ':'))
    if (!d.empty() && ::access((fs::path(d) / name).c_str(), X_OK) == 0)
      return (fs::path(d) / name).string();
  return {};
}

/// The cmake/cpack of this build (next to CMAKE_COMMAND in its cache), else the ones on PATH.
std::string build_tool(const std::string& name) {
  std::ifstream cache(fs::path(NIGHTSKY_BIN_DIR) / "CMakeCache.txt");
  std::string line;
  const std::string key = "CMAKE_COMMAND:INTERNAL=";
  while (std::getline(cache, line))
    if (line.rfind(key, 0) == 0) {
      const fs::path tool = fs::path(line.substr(key.size())).parent_path() / name;
      if (::access(tool.c_str(), X_OK) == 0) return tool.string();
    }
  return find_in_path(name);
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string l;
  while (std::getline(s, l)) out.push_back(l);
  return out;
}

std::string field(const std::string& deb, const std::string& name) {
  auto o = run("dpkg-deb -f " + deb + " " + name);
  while (!o.text.empty() && o.text.back() == '\n') o.text.pop_back();
  return o.status == 0 ? o.text : std::string{};
}

/// The package, built once for all the tests here, and its contents unpacked.
class Package : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (find_in_path("dpkg-deb").empty() || find_in_path("dpkg-shlibdeps").empty()) {
      skip_ = "dpkg-deb / dpkg-shlibdeps not installed (dpkg-dev; tools/install-deps.sh)";
      return;
    }
    scratch_ = std::make_unique<TempDir>("nightsky-package");
    const std::string cpack = build_tool("cpack");
    ASSERT_FALSE(cpack.empty());
    const auto built = run(cpack + " -G DEB --config " + std::string(NIGHTSKY_BIN_DIR) +
                           "/CPackConfig.cmake -B " + scratch_->path);
    build_log_ = built.text;
    ASSERT_EQ(built.status, 0) << built.text;
    const auto arch = run("dpkg --print-architecture");
    ASSERT_EQ(arch.status, 0);
    deb_ = scratch_->path + "/nightsky_" + NIGHTSKY_VERSION + "_" +
           arch.text.substr(0, arch.text.find('\n')) + ".deb";
    ASSERT_TRUE(fs::exists(deb_)) << deb_ << "\n" << built.text;
    tree_ = scratch_->path + "/tree";
    control_ = scratch_->path + "/control";
    ASSERT_EQ(run("dpkg-deb -x " + deb_ + " " + tree_).status, 0);
    ASSERT_EQ(run("dpkg-deb -e " + deb_ + " " + control_).status, 0);
    const auto listing = run("dpkg-deb -c " + deb_);
    ASSERT_EQ(listing.status, 0) << listing.text;
    listing_ = listing.text;
  }
  static void TearDownTestSuite() { scratch_.reset(); }

  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    ASSERT_FALSE(deb_.empty()) << "the package was not built:\n" << build_log_;
  }

  /// The mode string (e.g. -rwxr-xr-x) of ./path in `dpkg-deb -c`, empty when not listed.
  static std::string listed_mode(const std::string& path) {
    for (const auto& l : lines(listing_)) {
      const auto at = l.rfind(" ./" + path);
      if (at != std::string::npos && at + 3 + path.size() == l.size()) return l.substr(0, 10);
    }
    return {};
  }

  static inline std::unique_ptr<TempDir> scratch_;
  static inline std::string skip_, build_log_, deb_, tree_, control_, listing_;
};

TEST_F(Package, HoldsTheProgramsUnitConfigurationAndDocumentation) {
  for (const auto& p : kPrograms) EXPECT_EQ(listed_mode(program_path(p)), "-rwxr-xr-x") << p;
  EXPECT_TRUE(listed_mode("usr/bin/nightskyd").empty());
  for (const auto& m : kManPages) EXPECT_FALSE(listed_mode("usr/share/man/" + m).empty()) << m;
  for (const std::string& f : {kUnitPath, std::string("usr/lib/sysusers.d/nightsky.conf"),
                               kConfig.substr(1), std::string("usr/share/doc/nightsky/README.md"),
                               std::string("usr/share/doc/nightsky/clock.md"),
                               std::string("usr/share/doc/nightsky/exit-codes.md"),
                               std::string("usr/share/nightsky/examples/nightsky.toml"),
                               std::string("usr/share/nightsky/examples/99-nightsky.rules"),
                               std::string("usr/share/nightsky/grafana/nightsky.json"),
                               std::string("usr/share/nightsky/prometheus/nightsky.rules.yml"),
                               std::string("usr/share/doc/nightsky/copyright"),
                               std::string("usr/share/doc/nightsky/changelog.gz")})
    EXPECT_EQ(listed_mode(f), "-rw-r--r--") << f << "\n" << listing_;
  // Nothing of the build machine's prefix, no static libraries or headers.
  EXPECT_EQ(listing_.find("/usr/local"), std::string::npos) << listing_;
  EXPECT_EQ(listing_.find(".a\n"), std::string::npos) << listing_;
  EXPECT_EQ(listing_.find("include/"), std::string::npos) << listing_;
}

TEST_F(Package, ControlFieldsAndDependsFromTheLinkedLibraries) {
  EXPECT_EQ(field(deb_, "Package"), "nightsky");
  EXPECT_EQ(field(deb_, "Version"), NIGHTSKY_VERSION);
  EXPECT_FALSE(field(deb_, "Maintainer").empty());
  const std::string description = field(deb_, "Description");
  EXPECT_NE(description.find("relative accuracy"), std::string::npos) << description;
  EXPECT_EQ(description.find(';'), std::string::npos) << "a CMake list leaked: " << description;
  const std::string depends = field(deb_, "Depends");
  EXPECT_FALSE(depends.empty());
  // dpkg-shlibdeps names the runtime package of every shared library the programs link.
  for (const char* lib : {"libserialport", "libc6", "libstdc++6", "liberfa", "libspdlog"})
    EXPECT_NE(depends.find(lib), std::string::npos) << lib << " not in Depends: " << depends;
}

TEST_F(Package, TheConfigurationIsAConffile) {
  const auto conffiles = lines(read_file(control_ + "/conffiles"));
  EXPECT_EQ(conffiles, std::vector<std::string>{kConfig});
  // The packaged configuration is the documented one (every key at its default).
  EXPECT_EQ(read_file(tree_ + kConfig),
            read_file(std::string(NIGHTSKY_SOURCE_DIR) + "/config/nightsky.toml"));
  for (const char* script : {"postinst", "prerm", "postrm"}) {
    struct stat st {};
    ASSERT_EQ(::stat((control_ + "/" + script).c_str(), &st), 0) << script;
    EXPECT_EQ(st.st_mode & 0777, 0755U) << script;
  }
  EXPECT_NE(read_file(control_ + "/postinst").find("systemd-sysusers "), std::string::npos);
  // The sysusers Depends dh_installsysusers adds; no adduser in the scripts.
  EXPECT_NE(field(deb_, "Depends").find("systemd | systemd-standalone-sysusers | systemd-sysusers"),
            std::string::npos)
      << field(deb_, "Depends");
  for (const char* script : {"postinst", "prerm", "postrm"})
    EXPECT_EQ(read_file(control_ + "/" + script).find("adduser "), std::string::npos) << script;
}

TEST_F(Package, LintianFindsNoErrorOrWarning) {
  const std::string lintian = find_in_path("lintian");
  if (lintian.empty()) GTEST_SKIP() << "lintian not installed (tools/install-deps.sh)";
  // The default level (errors, warnings), as a packager runs it. Root gets a note about running
  // as root on stderr, which is not a tag.
  const auto out = run(lintian + " --no-cfg " + deb_ + " 2>/dev/null");
  std::size_t errors = 0, warnings = 0;
  for (const auto& l : lines(out.text)) {
    if (l.rfind("E: ", 0) == 0) ++errors;
    if (l.rfind("W: ", 0) == 0) ++warnings;
  }
  EXPECT_EQ(errors, 0u) << out.text;
  EXPECT_EQ(warnings, 0u) << out.text;
  EXPECT_EQ(out.status, 0) << out.text;
  // The hardening lintian checks for is there (blhc's and lintian's own checks): BIND_NOW, RELRO,
  // the stack protector and fortified calls in the daemon. Not in the sanitizer or fuzz builds,
  // which leave the hardening flags out (CMakeLists.txt: their run-time checks replace them) and
  // are never packaged.
  if (!NIGHTSKY_HARDENED_BUILD) {
    std::printf("this build leaves the hardening flags out (sanitizers): not checked here\n");
    return;
  }
  const std::string daemon = tree_ + "/usr/sbin/nightskyd";
  const auto dynamic = run("readelf -d " + daemon);
  EXPECT_NE(dynamic.text.find("BIND_NOW"), std::string::npos) << dynamic.text;
  const auto segments = run("readelf -lW " + daemon);
  EXPECT_NE(segments.text.find("GNU_RELRO"), std::string::npos);
  const auto symbols = run("readelf --dyn-syms -W " + daemon);
  EXPECT_NE(symbols.text.find("__stack_chk_fail"), std::string::npos);
  EXPECT_NE(symbols.text.find("_chk@"), std::string::npos) << "no fortified libc call";
}

TEST_F(Package, TheUnitStartsThePackagedDaemonWithThePackagedConfiguration) {
  const std::string unit = read_file(tree_ + "/" + kUnitPath);
  const auto settings = lines(unit);
  const std::set<std::string> have(settings.begin(), settings.end());
  EXPECT_TRUE(have.count(kExecStart)) << unit;
  EXPECT_TRUE(
      have.count("Documentation=man:nightskyd(8) "
                 "file:///usr/share/doc/nightsky/clock.md"))
      << unit;
  EXPECT_EQ(unit.find("@NIGHTSKY_"), std::string::npos) << unit;
  EXPECT_EQ(unit.find("/usr/local"), std::string::npos) << unit;
  // What it names is in the package.
  EXPECT_EQ(::access((tree_ + "/usr/sbin/nightskyd").c_str(), X_OK), 0);
  EXPECT_TRUE(fs::is_regular_file(tree_ + kConfig));
  EXPECT_TRUE(fs::is_regular_file(tree_ + "/usr/share/doc/nightsky/clock.md"));
}

TEST_F(Package, ThePackagedProgramsRun) {
  for (const auto& p : kPrograms) {
    const auto o = run(tree_ + "/" + program_path(p) + " --version");
    EXPECT_EQ(o.status, 0) << p << ": " << o.text;
    EXPECT_EQ(o.text, p + " " + NIGHTSKY_VERSION + "\n") << p;
  }
}

TEST_F(Package, ManPagesRenderWithoutWarnings) {
  const std::string groff = find_in_path("groff");
  if (groff.empty()) GTEST_SKIP() << "groff not installed";
  for (const auto& m : kManPages) {
    const std::string page = tree_ + "/usr/share/man/" + m;
    ASSERT_TRUE(fs::exists(page)) << m;
    // -ww: every groff warning; -z: format, print nothing but the warnings.
    const auto warnings = run("gzip -dc " + page + " | " + groff + " -man -Tutf8 -ww -z");
    EXPECT_EQ(warnings.status, 0) << m << ": " << warnings.text;
    EXPECT_EQ(warnings.text, "") << m;
    const auto text = run("gzip -dc " + page + " | " + groff + " -man -Tutf8 -P-cbou");
    ASSERT_EQ(text.status, 0) << m;
    EXPECT_NE(text.text.find("EXIT STATUS"), std::string::npos) << m;
    EXPECT_NE(text.text.find("SEE ALSO"), std::string::npos) << m;
    if (m.rfind("man5/", 0) != 0) {
      EXPECT_NE(text.text.find("--version"), std::string::npos) << m;
      EXPECT_NE(text.text.find("64"), std::string::npos) << m;
    }
  }
}

TEST_F(Package, SystemdAnalyzeVerifyPassesOnThePackagedUnit) {
  const std::string analyze = find_in_path("systemd-analyze");
  if (analyze.empty()) GTEST_SKIP() << "systemd-analyze not installed";
  // verify checks that ExecStart's program exists and that the man: page is found; point them at
  // the unpacked package, as an installation would have them in /usr.
  std::string unit = read_file(tree_ + "/" + kUnitPath);
  const auto at = unit.find("ExecStart=/usr/sbin/nightskyd");
  ASSERT_NE(at, std::string::npos) << unit;
  unit.replace(at + 10, std::string("/usr/sbin").size(), tree_ + "/usr/sbin");
  const TempDir dir("nightsky-unit");
  {
    std::ofstream f(dir / "nightsky@.service");
    f << unit;
  }
  for (const char* name : {"nightsky@.service", "nightsky@ttyUSB0.service"}) {
    const auto out = run("MANPATH=" + tree_ + "/usr/share/man " + analyze + " verify --man=yes " +
                         (dir / name).string());
    EXPECT_EQ(out.status, 0) << name << ":\n" << out.text;
    for (const auto& l : lines(out.text)) {
      EXPECT_EQ(l.find("Unknown"), std::string::npos) << name << ": " << l;
      EXPECT_EQ(l.find("Failed"), std::string::npos) << name << ": " << l;
      EXPECT_EQ(l.find("not executable"), std::string::npos) << name << ": " << l;
      EXPECT_EQ(l.find("failed with code"), std::string::npos) << name << ": " << l;  // man:
    }
  }
}

TEST(PackageInstall, CmakeInstallWritesTheUnitForThePrefixAndKeepsAnEditedConfiguration) {
  const std::string cmake = build_tool("cmake");
  ASSERT_FALSE(cmake.empty());
  const TempDir prefix("nightsky-prefix");
  const std::string install =
      cmake + " --install " + std::string(NIGHTSKY_BIN_DIR) + " --prefix " + prefix.path;
  const auto first = run(install);
  ASSERT_EQ(first.status, 0) << first.text;
  // Not /usr: the configuration goes to PREFIX/etc, and the unit says so.
  const std::string config = prefix.path + "/etc/nightsky/nightsky.toml";
  const std::string unit = read_file(prefix.path + "/lib/systemd/system/nightsky@.service");
  EXPECT_NE(unit.find("ExecStart=" + prefix.path +
                      "/sbin/nightskyd --device /dev/%I --state-dir "
                      "${STATE_DIRECTORY} --config " +
                      config + "\n"),
            std::string::npos)
      << unit;
  EXPECT_EQ(::access((prefix.path + "/sbin/nightskyd").c_str(), X_OK), 0);
  EXPECT_EQ(::access((prefix.path + "/bin/nightskyctl").c_str(), X_OK), 0);
  EXPECT_TRUE(fs::is_regular_file(config));
  EXPECT_TRUE(fs::is_regular_file(prefix.path + "/share/man/man8/nightskyd.8.gz"));
  EXPECT_TRUE(fs::is_regular_file(prefix.path + "/lib/sysusers.d/nightsky.conf"));
  // The install manifest lists the generated files too (so that they can be removed).
  const std::string manifest = read_file(std::string(NIGHTSKY_BIN_DIR) + "/install_manifest.txt");
  EXPECT_NE(manifest.find(prefix.path + "/lib/systemd/system/nightsky@.service"),
            std::string::npos);

  {
    std::ofstream f(config, std::ios::app);
    f << "# edited\n";
  }
  const auto again = run(install);
  ASSERT_EQ(again.status, 0) << again.text;
  EXPECT_NE(read_file(config).find("# edited\n"), std::string::npos);
}

}  // namespace
