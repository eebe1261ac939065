#include "nightsky/core/safe_output.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <optional>
#include <string>
#include <utility>

#include "nightsky/core/errno_text.hpp"

namespace nightsky {

namespace {

// Linux's own limit on symlinks followed in one lookup (MAXSYMLINKS, path_resolution(7)).
constexpr int kMaxSymlinks = 40;
constexpr int kTempAttempts = 100;

std::string dir_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string base_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

const char* kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO (named pipe)";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

/// "out.html", or "out.html (a symlink to /x/y.html)" once a link was followed.
std::string shown(const OutputTarget& t) {
  std::string s = t.given;
  if (!t.path.empty() && t.path != t.given) s += " (a symlink to " + t.path + ")";
  return s;
}

std::string random_suffix() {
  static constexpr char kAlphabet[] =
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  std::array<unsigned char, 8> raw{};
  if (::getrandom(raw.data(), raw.size(), GRND_NONBLOCK) != static_cast<ssize_t>(raw.size())) {
    // Without entropy (very early boot): unique enough with the pid and a counter, O_EXCL decides.
    static unsigned counter = 0;
    const auto v = static_cast<unsigned long long>(::getpid()) * 1000003ULL + ++counter;
    for (std::size_t i = 0; i < raw.size(); ++i) raw[i] = static_cast<unsigned char>(v >> (i * 8));
  }
  std::string s;
  for (unsigned char c : raw) s.push_back(kAlphabet[c % (sizeof kAlphabet - 1)]);
  return s;
}

std::optional<std::string> protected_link_problem(const std::string& link, const struct stat& lst) {
  if (!S_ISLNK(lst.st_mode)) return std::nullopt;
  const std::string dir = dir_of(link);
  struct stat ds {};
  if (::stat(dir.c_str(), &ds) != 0) return std::nullopt;
  const bool sticky_world_writable = (ds.st_mode & S_ISVTX) != 0 && (ds.st_mode & S_IWOTH) != 0;
  const uid_t me = ::geteuid();
  if (!sticky_world_writable || lst.st_uid == me || lst.st_uid == ds.st_uid) return std::nullopt;
  return link + " is a symbolic link owned by uid " + std::to_string(lst.st_uid) +
         " in the sticky world-writable directory " + dir + ", owned neither by this user (uid " +
         std::to_string(me) + ") nor by the directory's owner (uid " + std::to_string(ds.st_uid) +
         "): not followed (the kernel's fs.protected_symlinks rule; name the target itself)";
}

}  // namespace

std::optional<std::string> protected_symlink_problem(const std::string& link) {
  struct stat lst {};
  if (::lstat(link.c_str(), &lst) != 0) return std::nullopt;
  return protected_link_problem(link, lst);
}

IoResult<OutputTarget> resolve_output(std::string_view given) {
  OutputTarget t;
  t.given = std::string(given);
  if (given.empty()) return Unexpected{plain_error("empty output path")};
  if (given == "-") {
    t.to_stdout = true;
    return t;
  }
  std::string p = t.given;
  for (int hops = 0;; ++hops) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0) {
      if (errno != ENOENT) {
        t.path = p;
        return Unexpected{last_os_error("cannot write ", shown(t))};
      }
      // A new file: its directory must exist (the temporary file goes there).
      const std::string dir = dir_of(p);
      struct stat ds {};
      if (::stat(dir.c_str(), &ds) != 0) {
        t.path = p;
        return Unexpected{last_os_error("cannot write ", shown(t), ": directory ", dir)};
      }
      if (!S_ISDIR(ds.st_mode)) {
        t.path = p;
        return Unexpected{
            plain_error("cannot write " + shown(t) + ": " + dir + " is not a directory")};
      }
      t.path = p;
      if (::access(dir.c_str(), W_OK) != 0)
        return Unexpected{last_os_error("cannot write ", shown(t), ": directory ", dir)};
      t.exists = false;
      return t;
    }
    if (S_ISLNK(st.st_mode)) {
      if (hops >= kMaxSymlinks) {
        t.path = p;
        return Unexpected{os_error(ELOOP, "cannot write " + t.given)};
      }
      if (auto problem = protected_link_problem(p, st)) {
        t.path = p;
        return Unexpected{plain_error("cannot write " + t.given + ": " + *problem)};
      }
      std::string target(static_cast<std::size_t>(st.st_size > 0 ? st.st_size : 255) + 1, '\0');
      const ssize_t n = ::readlink(p.c_str(), target.data(), target.size());
      if (n < 0) {
        t.path = p;
        return Unexpected{last_os_error("cannot read the symlink ", p)};
      }
      target.resize(static_cast<std::size_t>(n));
      p = (!target.empty() && target.front() == '/') ? target : dir_of(p) + "/" + target;
      continue;
    }
    t.path = p;
    if (!S_ISREG(st.st_mode)) {
      return Unexpected{plain_error(shown(t) + " is " + kind_of(st.st_mode) +
                                    ", not a regular file: not written (name a regular file, "
                                    "or - for standard output)")};
    }
    // The temporary file is made in the target's directory (EROFS there: a read-only mount, or
    // systemd's ProtectSystem= without ReadWritePaths=).
    const std::string dir = dir_of(p);
    if (::access(dir.c_str(), W_OK) != 0)
      return Unexpected{last_os_error("cannot write ", shown(t), ": directory ", dir)};
    t.exists = true;
    t.mode = st.st_mode & 07777;
    return t;
  }
}

IoResult<AtomicOutput> AtomicOutput::open(std::string_view given, OutputOptions options) {
  auto t = resolve_output(given);
  if (!t) return Unexpected{t.error()};
  AtomicOutput out;
  out.target_ = std::move(t.value());
  out.options_ = options;
  if (out.target_.to_stdout) {
    out.fd_.reset(::fcntl(STDOUT_FILENO, F_DUPFD_CLOEXEC, 3));
    if (!out.fd_) return Unexpected{last_os_error("cannot use standard output")};
    return out;
  }
  // Hidden and without the target's extension, so that a directory watcher (node-exporter's
  // textfile collector reads *.prom) never picks up a half-written file.
  const std::string prefix = dir_of(out.target_.path) + "/." + base_of(out.target_.path) + ".";
  for (int attempt = 0; attempt < kTempAttempts; ++attempt) {
    std::string tmp = prefix + random_suffix();
    // 0666: the umask applies to a new file, as it does for every program's output.
    out.fd_.reset(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666));
    if (out.fd_) {
      out.tmp_ = std::move(tmp);
      break;
    }
    if (errno != EEXIST) {
      return Unexpected{
          last_os_error("cannot write ", shown(out.target_), ": cannot create ", tmp)};
    }
  }
  if (!out.fd_) {
    return Unexpected{plain_error("cannot write " + shown(out.target_) +
                                  ": no free temporary file name in " + dir_of(out.target_.path))};
  }
  std::optional<unsigned> mode = options.mode;
  if (!mode && out.target_.exists) mode = out.target_.mode;
  if (mode && ::fchmod(out.fd_.get(), static_cast<mode_t>(*mode)) != 0) {
    IoError e = last_os_error("cannot set the mode of ", out.tmp_);
    out.abandon();
    return Unexpected{std::move(e)};
  }
  return out;
}

AtomicOutput::AtomicOutput(AtomicOutput&& o) noexcept {
  *this = std::move(o);
}

AtomicOutput& AtomicOutput::operator=(AtomicOutput&& o) noexcept {
  if (this != &o) {
    abandon();
    target_ = std::move(o.target_);
    options_ = o.options_;
    fd_ = std::move(o.fd_);
    tmp_ = std::exchange(o.tmp_, {});
    done_ = std::exchange(o.done_, true);
  }
  return *this;
}

AtomicOutput::~AtomicOutput() {
  abandon();
}

void AtomicOutput::abandon() {
  fd_.reset();
  if (!done_ && !tmp_.empty()) ::unlink(tmp_.c_str());
  tmp_.clear();
  done_ = true;
}

IoResult<void> AtomicOutput::write(std::string_view bytes) {
  if (!fd_) return Unexpected{plain_error("output " + target_.given + " is closed")};
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_.get(), bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return Unexpected{
          last_os_error("cannot write ", target_.to_stdout ? "standard output" : shown(target_))};
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return {};
}

IoResult<void> AtomicOutput::commit() {
  if (done_ || !fd_) return Unexpected{plain_error("output " + target_.given + " is closed")};
  if (target_.to_stdout) {
    fd_.reset();
    done_ = true;
    return {};
  }
  auto fail = [&](IoError e) -> IoResult<void> {
    abandon();
    return Unexpected{std::move(e)};
  };
  if (::fsync(fd_.get()) != 0) return fail(last_os_error("cannot write ", shown(target_)));
  // close() reports what fsync may not have (NFS, quotas): the only chance to see it.
  if (::close(fd_.release()) != 0) return fail(last_os_error("cannot write ", shown(target_)));
  // Once more, just before the rename: the target may have been swapped for a FIFO or a device
  // since open(). rename() replaces what it finds without looking (the rule above forbids that).
  struct stat st {};
  if (::lstat(target_.path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    return fail(plain_error(shown(target_) + " is now " +
                            (S_ISLNK(st.st_mode) ? "a symlink" : kind_of(st.st_mode)) +
                            ", not the regular file it was: not written"));
  }
  if (::rename(tmp_.c_str(), target_.path.c_str()) != 0)
    return fail(last_os_error("cannot rename ", tmp_, " to ", target_.path));
  done_ = true;
  tmp_.clear();
  // The rename is durable once the directory is: without this a crash can bring the old file
  // back (or none, for a new one).
  const std::string dir = dir_of(target_.path);
  UniqueFd d(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!d) return Unexpected{last_os_error("wrote ", shown(target_), " but cannot open ", dir)};
  if (::fsync(d.get()) != 0 && errno != EINVAL && errno != EROFS)
    return Unexpected{last_os_error("wrote ", shown(target_), " but cannot fsync ", dir)};
  return {};
}

IoResult<void> write_output(std::string_view given, std::string_view content,
                            OutputOptions options) {
  auto out = AtomicOutput::open(given, options);
  if (!out) return Unexpected{out.error()};
  if (auto w = out->write(content); !w) return w;
  return out->commit();
}

}  // namespace nightsky
