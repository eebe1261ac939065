#include "nightsky/sim/pty_sim.hpp"
#include "nightsky/core/errno_text.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <initializer_list>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/core/unique_fd.hpp"
#include "nightsky/protocol/nsp.hpp"
#include "nightsky/protocol/slip.hpp"
#include "nightsky/sim/responder.hpp"

namespace nightsky::sim {

namespace {

std::int64_t now_ns(clockid_t clock) {
  timespec ts{};
  ::clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

std::int64_t ns_of(double s) {
  return static_cast<std::int64_t>(std::llround(s * 1e9));
}

/// The signals blocked and read through a descriptor in the poll set (a clean stop, the link
/// removed); SIGPIPE ignored. An invalid descriptor, with the reason on stderr, if that fails.
UniqueFd signals_as_descriptor(std::initializer_list<int> signals) {
  sigset_t mask;
  sigemptyset(&mask);
  for (const int s : signals) sigaddset(&mask, s);
  if (::sigprocmask(SIG_BLOCK, &mask, nullptr) != 0) {
    std::fprintf(stderr, "nightsky-sim: sigprocmask: %s\n", errno_description(errno).c_str());
    return UniqueFd();
  }
  UniqueFd fd(::signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC));
  if (!fd) std::fprintf(stderr, "nightsky-sim: signalfd: %s\n", errno_description(errno).c_str());
  ::signal(SIGPIPE, SIG_IGN);
  return fd;
}

/// The signal waiting on a signals_as_descriptor() descriptor, or 0 if none could be read.
int read_signal(int fd) {
  signalfd_siginfo si{};
  if (::read(fd, &si, sizeof si) != static_cast<ssize_t>(sizeof si)) return 0;
  return static_cast<int>(si.ssi_signo);
}

/// How a stop signal is named in the last log line.
std::string stop_reason_of(int signo) {
  return signo == SIGINT ? "SIGINT" : "SIGTERM";
}

/// poll()'s timeout for the next thing due at `next` (monotonic ns): -1 if nothing is due
/// (`next` is the maximum), 0 if it is due, else the milliseconds to it rounded up, at most a
/// minute.
int poll_timeout_until(std::int64_t next, std::int64_t now) {
  if (next == std::numeric_limits<std::int64_t>::max()) return -1;
  if (next <= now) return 0;
  return static_cast<int>(std::min<std::int64_t>((next - now + 999'999) / 1'000'000, 60'000));
}

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}

/// One pseudo-terminal. We keep a descriptor of the slave open ourselves: the tty then survives
/// the host closing and reopening it (otherwise the master would see a hang-up of its own), and
/// its termios (raw, set once here) persist for every host open.
struct Pty {
  UniqueFd master;
  UniqueFd slave;
  std::string path;
};

std::optional<Pty> open_pty(std::string& err) {
  Pty p;
  p.master.reset(::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (!p.master) {
    err = "posix_openpt: " + errno_description(errno);
    return std::nullopt;
  }
  if (::grantpt(p.master.get()) != 0 || ::unlockpt(p.master.get()) != 0) {
    err = "grantpt/unlockpt: " + errno_description(errno);
    return std::nullopt;
  }
  char name[128];
  if (::ptsname_r(p.master.get(), name, sizeof name) != 0) {
    err = "ptsname_r: " + errno_description(errno);
    return std::nullopt;
  }
  p.path = name;
  p.slave.reset(::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (!p.slave) {
    err = "cannot open " + p.path + ": " + errno_description(errno);
    return std::nullopt;
  }
  // Raw 8N1 at 115200 (st16-protocol.md "Physical"): no echo, no CR/LF translation, no signals.
  termios tio{};
  if (::tcgetattr(p.slave.get(), &tio) != 0) {
    err = "tcgetattr " + p.path + ": " + errno_description(errno);
    return std::nullopt;
  }
  ::cfmakeraw(&tio);
  ::cfsetispeed(&tio, B115200);
  ::cfsetospeed(&tio, B115200);
  if (::tcsetattr(p.slave.get(), TCSANOW, &tio) != 0) {
    err = "tcsetattr " + p.path + ": " + errno_description(errno);
    return std::nullopt;
  }
  return p;
}

/// Points `link` at `target` atomically (a temporary symlink renamed over it). An existing link
/// is replaced; anything else at that path is left alone and reported.
bool point_link(const std::string& link, const std::string& target, std::string& err) {
  struct stat st {};
  if (::lstat(link.c_str(), &st) == 0 && !S_ISLNK(st.st_mode)) {
    err = link + " exists and is not a symlink; not replacing it";
    return false;
  }
  const std::string tmp = link + ".tmp." + std::to_string(::getpid());
  ::unlink(tmp.c_str());
  if (::symlink(target.c_str(), tmp.c_str()) != 0) {
    err = "cannot create symlink " + tmp + ": " + errno_description(errno);
    return false;
  }
  if (::rename(tmp.c_str(), link.c_str()) != 0) {
    err = "cannot rename " + tmp + " to " + link + ": " + errno_description(errno);
    ::unlink(tmp.c_str());
    return false;
  }
  return true;
}

/// Removes `link` if it still points at `target` (someone else may have repointed it).
void remove_link_if_ours(const std::string& link, const std::string& target) {
  if (link.empty() || target.empty()) return;
  char buf[4096];
  const ssize_t n = ::readlink(link.c_str(), buf, sizeof buf);
  if (n > 0 && static_cast<std::size_t>(n) < sizeof buf &&
      std::string(buf, static_cast<std::size_t>(n)) == target)
    ::unlink(link.c_str());
}

/// A point on the fault time line (CLOCK_MONOTONIC ns), fired once.
struct TimedEvent {
  std::int64_t at_ns = std::numeric_limits<std::int64_t>::max();
  bool armed = false;
  bool due(std::int64_t now) const { return armed && now >= at_ns; }
  void arm(std::int64_t at) {
    at_ns = at;
    armed = true;
  }
};

class PtySim {
 public:
  PtySim(const SimOptions& opt, const PtyOptions& pty)
      : opt_(opt),
        pty_opt_(pty),
        proto_(make_protocol(opt)),
        responder_(opt.gen.sky, opt.gen.faults, proto_, opt.gen.ident, opt.gen.variant),
        decoder_(nsp::max_message_bytes(proto_.max_data_bytes)),
        garbage_rng_(opt.gen.sky.seed * 6364136223846793005ULL + 1442695040888963407ULL) {
    const double cap_ms = 400.0 / opt.gen.rate_hz;  // a reply well inside the request period
    reply_delay_ns_ = ns_of(std::min(pty.reply_delay_ms, cap_ms) * 1e-3);
  }

  int run();

 private:
  static nsp::ProtocolConfig make_protocol(const SimOptions& opt) {
    nsp::ProtocolConfig p = opt.gen.protocol;
    if (opt.gen.telemetry) p.selection |= nsp::kSelHardwareTelemetry;
    return p;
  }

  void log(const std::string& what) const {
    const double t = static_cast<double>(now_ns(CLOCK_MONOTONIC) - start_ns_) * 1e-9;
    std::fprintf(stderr, "nightsky-sim: [%8.3f s] %s\n", t, what.c_str());
  }

  /// 0, or the exit status of the failure: 74 for the pseudo-terminal, 73 for the --link.
  int open_new_pty();
  void hang_up();
  void begin_stall(std::int64_t now);
  void end_stall();
  void fire_events(std::int64_t now);
  void read_master();
  void handle_frame(std::span<const std::uint8_t> frame, std::int64_t t_real_ns);
  void queue_out(std::span<const std::uint8_t> bytes);
  void flush_out();
  std::size_t backlog() const { return out_.size() - out_pos_; }
  int poll_timeout_ms(std::int64_t now) const;

  static constexpr std::size_t kMaxBacklog = 1 << 20;     ///< replies beyond this are dropped
  static constexpr std::size_t kGarbageChunk = 4096;      ///< garbage bytes queued per turn
  static constexpr std::size_t kGarbageLowWater = 16384;  ///< queue garbage below this backlog

  const SimOptions& opt_;
  const PtyOptions& pty_opt_;
  nsp::ProtocolConfig proto_;
  TrackerResponder responder_;
  nsp::SlipDecoder decoder_;
  std::mt19937_64 garbage_rng_;
  std::int64_t reply_delay_ns_ = 0;
  std::int64_t start_ns_ = 0;

  Pty pty_;
  std::string previous_path_;  ///< the hung-up pty's path, not to be reused at the return
  std::string linked_path_;    ///< what --link points to now

  struct PendingReply {
    std::int64_t due_ns;
    std::vector<std::uint8_t> bytes;
  };
  std::deque<PendingReply> pending_;
  std::vector<std::uint8_t> out_;
  std::size_t out_pos_ = 0;

  TimedEvent hangup_, return_, garbage_, stall_begin_, stall_end_, end_;
  bool stalled_ = false;
  bool stall_begun_ = false;
  bool hangup_due_ = false;     ///< --hangup-after-requests: at the next turn of the loop
  bool hangup_done_ = false;    ///< the request-counted hang-up happened (it happens once)
  bool awaiting_usr1_ = false;  ///< hung up, back at SIGUSR1
  std::size_t garbage_left_ = 0;

  std::uint64_t requests_ = 0, answered_ = 0, stalled_requests_ = 0, parse_errors_ = 0,
                dropped_backlog_ = 0, garbage_sent_ = 0, ptys_ = 0;
  bool write_error_logged_ = false;
};

int PtySim::open_new_pty() {
  std::string err;
  // The device comes back as a new pty: a host that holds the old path must not mistake the
  // new one for the old (the kernel may hand out a freed pty number again at once).
  std::vector<Pty> same_number;
  std::optional<Pty> p;
  for (int tries = 0; tries < 4; ++tries) {
    p = open_pty(err);
    if (!p || p->path != previous_path_) break;
    same_number.push_back(std::move(*p));
    p.reset();
  }
  if (!p) {
    log("cannot open a pseudo-terminal: " + err);
    return kExitIoErr;
  }
  pty_ = std::move(*p);
  ++ptys_;
  decoder_.reset();
  // The link first, then the path: whoever reads the line may open the link at once.
  if (!pty_opt_.link.empty()) {
    if (!point_link(pty_opt_.link, pty_.path, err)) {
      log(err);
      return kExitCantCreate;
    }
    linked_path_ = pty_.path;
  }
  std::cout << pty_.path << std::endl;  // the first (and each new) line is the slave path
  log("serving on " + pty_.path + (pty_opt_.link.empty() ? "" : " (link " + pty_opt_.link + ")"));
  return 0;
}

void PtySim::hang_up() {
  const std::string old = pty_.path;
  // A USB adapter that goes away takes its /dev node and udev symlinks with it; removing the
  // link also keeps a host from opening whatever pty later reuses the old number. The link goes
  // first: a host that sees the hang-up must find it gone already.
  remove_link_if_ours(pty_opt_.link, linked_path_);
  linked_path_.clear();
  pty_ = Pty{};  // closing the master (and our slave) hangs up every open slave descriptor
  pending_.clear();
  out_.clear();
  out_pos_ = 0;
  decoder_.reset();
  previous_path_ = old;
  std::string back = "; not coming back";
  if (pty_opt_.return_after_s) {
    return_.arm(now_ns(CLOCK_MONOTONIC) + ns_of(*pty_opt_.return_after_s));
    back = "; back in " + seconds_text(*pty_opt_.return_after_s);
  } else if (pty_opt_.return_on_usr1) {
    awaiting_usr1_ = true;
    back = "; back at SIGUSR1";
  }
  log("hang-up: closed " + old + " after " + std::to_string(answered_) + " answered requests" +
      back);
}

void PtySim::begin_stall(std::int64_t now) {
  stalled_ = true;
  stall_begun_ = true;
  if (pty_opt_.stall_s) {
    stall_end_.arm(now + ns_of(*pty_opt_.stall_s));
    log("stall: not answering for " + seconds_text(*pty_opt_.stall_s));
  } else {
    log("stall: not answering the next " + std::to_string(*pty_opt_.stall_requests) + " requests");
  }
}

void PtySim::end_stall() {
  stall_end_.armed = false;
  stalled_ = false;
  log("stall over: answering again (" + std::to_string(stalled_requests_) + " requests ignored)");
}

void PtySim::fire_events(std::int64_t now) {
  if (hangup_.due(now) || hangup_due_) {
    hangup_.armed = false;
    hangup_due_ = false;
    hang_up();
  }
  if (return_.due(now)) {
    return_.armed = false;
    if (open_new_pty() == 0) log("return: device is back on " + pty_.path);
  }
  if (garbage_.due(now)) {
    garbage_.armed = false;
    garbage_left_ = pty_opt_.garbage_bytes;
    log("garbage burst: " + std::to_string(garbage_left_) + " random bytes");
  }
  if (stall_begin_.due(now)) {
    stall_begin_.armed = false;
    begin_stall(now);
  }
  if (stall_end_.due(now)) end_stall();
  // Due replies go out in arrival order.
  while (!pending_.empty() && pending_.front().due_ns <= now) {
    queue_out(pending_.front().bytes);
    pending_.pop_front();
  }
  // The garbage burst is produced a chunk at a time, so a slow reader costs no memory.
  if (garbage_left_ > 0 && pty_.master && backlog() < kGarbageLowWater) {
    const std::size_t n = std::min(garbage_left_, kGarbageChunk);
    std::uniform_int_distribution<int> byte(0, 255);
    std::vector<std::uint8_t> chunk(n);
    for (auto& b : chunk) {
      b = static_cast<std::uint8_t>(byte(garbage_rng_));
      if (b == nsp::kFend) b = 0x55;  // noise holds no frame delimiter
    }
    queue_out(chunk);
    garbage_left_ -= n;
    garbage_sent_ += n;
    if (garbage_left_ == 0) log("garbage burst queued completely");
  }
}

void PtySim::queue_out(std::span<const std::uint8_t> bytes) {
  if (!pty_.master) return;
  if (backlog() + bytes.size() > kMaxBacklog) {
    if (dropped_backlog_++ == 0) log("host is not reading: dropping replies (counted)");
    return;
  }
  out_.insert(out_.end(), bytes.begin(), bytes.end());
}

void PtySim::flush_out() {
  while (pty_.master && backlog() > 0) {
    const ssize_t n = ::write(pty_.master.get(), out_.data() + out_pos_, backlog());
    if (n > 0) {
      out_pos_ += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && !write_error_logged_) {
      write_error_logged_ = true;
      log("write to the pty master failed: " + errno_description(errno));
    }
    break;  // EAGAIN: wait for POLLOUT
  }
  if (out_pos_ == out_.size()) {
    out_.clear();
    out_pos_ = 0;
  } else if (out_pos_ >= 65536) {
    out_.erase(out_.begin(), out_.begin() + static_cast<std::ptrdiff_t>(out_pos_));
    out_pos_ = 0;
  }
}

void PtySim::handle_frame(std::span<const std::uint8_t> frame, std::int64_t t_real_ns) {
  auto msg = nsp::parse_message(frame, proto_.max_data_bytes);
  if (!msg) {
    if (parse_errors_++ == 0) log("unparseable request frame (further ones counted only)");
    return;
  }
  if (hangup_due_) return;  // the rest of this read goes with the hang-up
  ++requests_;
  if (pty_opt_.hangup_after_requests && !hangup_done_ &&
      answered_ >= *pty_opt_.hangup_after_requests) {
    // Not from inside the decoder's callback: the loop's next turn hangs up.
    hangup_done_ = true;
    hangup_due_ = true;
    return;
  }
  if (stalled_) {
    ++stalled_requests_;
    if (pty_opt_.stall_requests && stalled_requests_ >= *pty_opt_.stall_requests) end_stall();
    return;
  }
  const Reply r = responder_.respond(UtcNs{t_real_ns}, msg.value());
  PendingReply p{now_ns(CLOCK_MONOTONIC) + reply_delay_ns_, r.junk};
  for (const auto& f : r.frames) p.bytes.insert(p.bytes.end(), f.begin(), f.end());
  if (!p.bytes.empty()) pending_.push_back(std::move(p));
  ++answered_;
  if (pty_opt_.stall_after_requests && !stall_begun_ && answered_ >= *pty_opt_.stall_after_requests)
    begin_stall(now_ns(CLOCK_MONOTONIC));
}

void PtySim::read_master() {
  std::uint8_t buf[4096];
  while (pty_.master) {
    const ssize_t n = ::read(pty_.master.get(), buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0 || hangup_due_) return;  // EAGAIN (no EIO while we hold a slave descriptor)
    // The attitude is computed for the moment the request arrived.
    const std::int64_t t_real = now_ns(CLOCK_REALTIME);
    decoder_.feed(
        std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)),
        [&](std::span<const std::uint8_t> frame) { handle_frame(frame, t_real); },
        [](nsp::SlipError) {});
  }
}

int PtySim::poll_timeout_ms(std::int64_t now) const {
  std::int64_t next = std::numeric_limits<std::int64_t>::max();
  for (const TimedEvent* e : {&hangup_, &return_, &garbage_, &stall_begin_, &stall_end_, &end_})
    if (e->armed) next = std::min(next, e->at_ns);
  if (!pending_.empty()) next = std::min(next, pending_.front().due_ns);
  if (garbage_left_ > 0 && backlog() < kGarbageLowWater) next = now;
  if (hangup_due_) next = now;
  return poll_timeout_until(next, now);
}

int PtySim::run() {
  // Signals arrive through a descriptor in the poll set: a clean stop, the link removed.
  UniqueFd sigfd = signals_as_descriptor({SIGTERM, SIGINT, SIGUSR1});
  if (!sigfd) return kExitIoErr;

  start_ns_ = now_ns(CLOCK_MONOTONIC);
  if (const int failed = open_new_pty(); failed != 0) return failed;
  if (pty_opt_.hangup_after_s) hangup_.arm(start_ns_ + ns_of(*pty_opt_.hangup_after_s));
  if (pty_opt_.garbage_after_s) garbage_.arm(start_ns_ + ns_of(*pty_opt_.garbage_after_s));
  if (pty_opt_.stall_after_s) stall_begin_.arm(start_ns_ + ns_of(*pty_opt_.stall_after_s));
  if (pty_opt_.stall_after_requests && *pty_opt_.stall_after_requests == 0) begin_stall(start_ns_);
  if (pty_opt_.duration_s > 0.0) end_.arm(start_ns_ + ns_of(pty_opt_.duration_s));

  std::string stop_reason = "duration over";
  for (;;) {
    std::int64_t now = now_ns(CLOCK_MONOTONIC);
    if (end_.due(now)) break;
    fire_events(now);
    flush_out();
    now = now_ns(CLOCK_MONOTONIC);
    pollfd fds[2] = {{sigfd.get(), POLLIN, 0}, {-1, 0, 0}};
    if (pty_.master) {
      fds[1].fd = pty_.master.get();
      fds[1].events = static_cast<short>(POLLIN | (backlog() > 0 ? POLLOUT : 0));
    }
    const int rc = ::poll(fds, 2, poll_timeout_ms(now));
    if (rc < 0) {
      if (errno == EINTR) continue;
      log("poll: " + errno_description(errno));
      break;
    }
    if (fds[0].revents & POLLIN) {
      if (const int signo = read_signal(sigfd.get()); signo != 0) {
        if (signo == SIGUSR1) {
          if (!awaiting_usr1_) {
            log("SIGUSR1 ignored: not hung up, or not waiting for it");
          } else {
            awaiting_usr1_ = false;
            if (open_new_pty() == 0) log("return: device is back on " + pty_.path + " (SIGUSR1)");
          }
          continue;
        }
        stop_reason = stop_reason_of(signo);
        break;
      }
    }
    if (fds[1].revents & POLLIN) read_master();
    if (fds[1].revents & POLLOUT) flush_out();
  }
  remove_link_if_ours(pty_opt_.link, linked_path_);
  nlohmann::json summary = responder_.counts().to_json();
  summary["frames_received"] = requests_;
  summary["answered"] = answered_;
  summary["ignored_in_stall"] = stalled_requests_;
  summary["unparseable_frames"] = parse_errors_;
  summary["dropped_backlog"] = dropped_backlog_;
  summary["garbage_bytes_queued"] = garbage_sent_;
  summary["ptys"] = ptys_;
  log("stopping (" + stop_reason + "): " + json_text(summary));
  return 0;
}

/// `nightsky-sim pty --trackers N`: N pseudo-terminals of one mount in one process. No link
/// faults (they are one tracker's, PtySim's); each tracker's responder has its own fault draws.
class MountPtySim {
 public:
  MountPtySim(const SimOptions& opt, const PtyOptions& pty, MountConfig mc, std::string truth)
      : opt_(opt), pty_opt_(pty), mc_(std::move(mc)), truth_path_(std::move(truth)) {
    proto_ = opt.gen.protocol;
    if (opt.gen.telemetry) proto_.selection |= nsp::kSelHardwareTelemetry;
    const double cap_ms = 400.0 / opt.gen.rate_hz;
    reply_delay_ns_ = ns_of(std::min(pty.reply_delay_ms, cap_ms) * 1e-3);
  }

  int run();

 private:
  struct PendingReply {
    std::int64_t due_ns;
    std::vector<std::uint8_t> bytes;
  };
  struct Port {
    Port(const GeneratorConfig& g, const nsp::ProtocolConfig& proto)
        : responder(g.sky, g.faults, proto, g.ident, g.variant),
          decoder(nsp::max_message_bytes(proto.max_data_bytes)) {}
    TrackerResponder responder;
    nsp::SlipDecoder decoder;
    Pty pty;
    std::string link;
    std::deque<PendingReply> pending;
    std::vector<std::uint8_t> out;
    std::size_t out_pos = 0;
    std::uint64_t frames = 0, answered = 0, parse_errors = 0, dropped_backlog = 0;
    bool write_error_logged = false;
    std::size_t backlog() const { return out.size() - out_pos; }
  };

  void log(const std::string& what) const {
    const double t = static_cast<double>(now_ns(CLOCK_MONOTONIC) - start_ns_) * 1e-9;
    std::fprintf(stderr, "nightsky-sim: [%8.3f s] %s\n", t, what.c_str());
  }
  void read_master(std::size_t k);
  void handle_frame(std::size_t k, std::span<const std::uint8_t> frame, std::int64_t t_real_ns);
  void flush_out(Port& p);
  int open_ports();
  void announce_ports() const;
  std::int64_t queue_due_replies(std::int64_t now, std::int64_t end_ns);
  nlohmann::json summary_json() const;
  int write_truth(double run_s);

  static constexpr std::size_t kMaxBacklog = 1 << 20;  ///< replies beyond this are dropped

  const SimOptions& opt_;
  const PtyOptions& pty_opt_;
  MountConfig mc_;
  std::string truth_path_;
  nsp::ProtocolConfig proto_;
  std::int64_t reply_delay_ns_ = 0;
  std::int64_t start_ns_ = 0;
  std::vector<std::unique_ptr<Port>> ports_;
  std::optional<CommonTruth> common_;
};

void MountPtySim::flush_out(Port& p) {
  while (p.pty.master && p.backlog() > 0) {
    const ssize_t n = ::write(p.pty.master.get(), p.out.data() + p.out_pos, p.backlog());
    if (n > 0) {
      p.out_pos += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && !p.write_error_logged) {
      p.write_error_logged = true;
      log("write to " + p.pty.path + " failed: " + errno_description(errno));
    }
    break;
  }
  if (p.out_pos == p.out.size()) {
    p.out.clear();
    p.out_pos = 0;
  } else if (p.out_pos >= 65536) {
    p.out.erase(p.out.begin(), p.out.begin() + static_cast<std::ptrdiff_t>(p.out_pos));
    p.out_pos = 0;
  }
}

void MountPtySim::handle_frame(std::size_t k, std::span<const std::uint8_t> frame,
                               std::int64_t t_real_ns) {
  Port& p = *ports_[k];
  auto msg = nsp::parse_message(frame, proto_.max_data_bytes);
  if (!msg) {
    if (p.parse_errors++ == 0)
      log("tracker " + std::to_string(k + 1) + ": unparseable request frame (further counted)");
    return;
  }
  ++p.frames;
  const UtcNs tag{t_real_ns};
  const std::uint64_t drawn = p.responder.counts().good;
  const Reply r = p.responder.respond(tag, msg.value());
  if (p.responder.counts().good > drawn) {
    // The common part of this sample, at its true instant (the host's clock is the tag).
    const UtcNs t_true = p.responder.sky().true_time(tag);
    common_->add(t_true, seconds_between(t_true, tag) - opt_.gen.sky.clock_offset_s);
  }
  PendingReply pr{now_ns(CLOCK_MONOTONIC) + reply_delay_ns_, r.junk};
  for (const auto& f : r.frames) pr.bytes.insert(pr.bytes.end(), f.begin(), f.end());
  if (!pr.bytes.empty()) p.pending.push_back(std::move(pr));
  ++p.answered;
}

void MountPtySim::read_master(std::size_t k) {
  Port& p = *ports_[k];
  std::uint8_t buf[4096];
  for (;;) {
    const ssize_t n = ::read(p.pty.master.get(), buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    const std::int64_t t_real = now_ns(CLOCK_REALTIME);
    p.decoder.feed(
        std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)),
        [&](std::span<const std::uint8_t> frame) { handle_frame(k, frame, t_real); },
        [](nsp::SlipError) {});
  }
}

int MountPtySim::write_truth(double run_s) {
  if (truth_path_.empty()) return 0;
  mc_.base.duration_s = run_s;
  nlohmann::json own = nlohmann::json::array();
  for (std::size_t k = 0; k < ports_.size(); ++k) {
    const Port& p = *ports_[k];
    nlohmann::json o =
        mount_tracker_truth_json(mc_.trackers[k], ports_[k]->responder.sky().truth_json());
    o["pty"] = p.pty.path;
    if (!p.link.empty()) o["link"] = p.link;
    o["injected"] = p.responder.counts().to_json();
    own.push_back(std::move(o));
  }
  nlohmann::json truth = mount_truth_json(mc_, std::move(own), *common_);
  truth["mode"] = "pty";
  if (auto w = write_output(truth_path_, json_text(truth, 2) + "\n"); !w) {
    log(w.error().message);
    return kExitCantCreate;
  }
  log("wrote the mount's truth to " + truth_path_);
  return 0;
}

/// One pseudo-terminal (and its link, if asked) per tracker; on a failure every link made is
/// removed again and the exit code returned.
int MountPtySim::open_ports() {
  for (std::size_t k = 0; k < mc_.trackers.size(); ++k) {
    ports_.push_back(std::make_unique<Port>(mount_tracker_config(mc_, k), proto_));
    Port& p = *ports_.back();
    std::string err;
    auto pty = open_pty(err);
    int failed = 0;
    if (!pty) {
      log("cannot open a pseudo-terminal: " + err);
      failed = kExitIoErr;
    } else {
      p.pty = std::move(*pty);
      if (!pty_opt_.link.empty()) {
        const std::string link = tracker_capture_path(pty_opt_.link, k + 1);
        if (point_link(link, p.pty.path, err)) {
          p.link = link;
        } else {
          log(err);
          failed = kExitCantCreate;
        }
      }
    }
    if (failed != 0) {
      for (const auto& q : ports_) remove_link_if_ours(q->link, q->pty.path);
      return failed;
    }
  }
  return 0;
}

/// Every link first, then the paths, one a line in tracker order: whoever reads the lines may
/// open the links at once.
void MountPtySim::announce_ports() const {
  for (const auto& p : ports_) std::cout << p->pty.path << "\n";
  std::cout << std::flush;
  for (std::size_t k = 0; k < ports_.size(); ++k)
    log("tracker " + std::to_string(k + 1) + " serving on " + ports_[k]->pty.path +
        (ports_[k]->link.empty() ? "" : " (link " + ports_[k]->link + ")"));
}

/// Moves every reply due by `now` to its port's output (dropping it, counted, past the
/// backlog limit) and writes what it can; returns the next instant something is due.
std::int64_t MountPtySim::queue_due_replies(std::int64_t now, std::int64_t end_ns) {
  std::int64_t next = end_ns;
  for (auto& pp : ports_) {
    Port& p = *pp;
    while (!p.pending.empty() && p.pending.front().due_ns <= now) {
      if (p.backlog() + p.pending.front().bytes.size() > kMaxBacklog) {
        if (p.dropped_backlog++ == 0)
          log(p.pty.path + ": host is not reading: dropping replies (counted)");
      } else {
        p.out.insert(p.out.end(), p.pending.front().bytes.begin(), p.pending.front().bytes.end());
      }
      p.pending.pop_front();
    }
    flush_out(p);
    if (!p.pending.empty()) next = std::min(next, p.pending.front().due_ns);
  }
  return next;
}

/// Each tracker's counts for the last log line.
nlohmann::json MountPtySim::summary_json() const {
  nlohmann::json summary = nlohmann::json::array();
  for (const auto& p : ports_) {
    nlohmann::json j = p->responder.counts().to_json();
    j["frames_received"] = p->frames;
    j["answered"] = p->answered;
    j["unparseable_frames"] = p->parse_errors;
    j["dropped_backlog"] = p->dropped_backlog;
    summary.push_back(std::move(j));
  }
  return summary;
}

int MountPtySim::run() {
  if (!truth_path_.empty()) {
    if (auto t = resolve_output(truth_path_); !t) {
      std::fprintf(stderr, "nightsky-sim: %s\n", t.error().message.c_str());
      return kExitCantCreate;
    }
  }
  UniqueFd sigfd = signals_as_descriptor({SIGTERM, SIGINT});
  if (!sigfd) return kExitIoErr;

  start_ns_ = now_ns(CLOCK_MONOTONIC);
  // The mount's motion and the clock's rate error run from the start-up.
  mc_.base.start = UtcNs{now_ns(CLOCK_REALTIME)};
  common_.emplace(mc_);
  if (const int failed = open_ports(); failed != 0) return failed;
  announce_ports();

  const std::int64_t end_ns = pty_opt_.duration_s > 0.0 ? start_ns_ + ns_of(pty_opt_.duration_s)
                                                        : std::numeric_limits<std::int64_t>::max();
  std::string stop_reason = "duration over";
  std::vector<pollfd> fds(ports_.size() + 1);
  for (;;) {
    std::int64_t now = now_ns(CLOCK_MONOTONIC);
    if (now >= end_ns) break;
    const std::int64_t next = queue_due_replies(now, end_ns);
    fds[0] = {sigfd.get(), POLLIN, 0};
    for (std::size_t k = 0; k < ports_.size(); ++k)
      fds[k + 1] = {ports_[k]->pty.master.get(),
                    static_cast<short>(POLLIN | (ports_[k]->backlog() > 0 ? POLLOUT : 0)), 0};
    now = now_ns(CLOCK_MONOTONIC);
    const int timeout = poll_timeout_until(next, now);
    const int rc = ::poll(fds.data(), static_cast<nfds_t>(fds.size()), timeout);
    if (rc < 0) {
      if (errno == EINTR) continue;
      log("poll: " + errno_description(errno));
      break;
    }
    if (fds[0].revents & POLLIN) {
      if (const int signo = read_signal(sigfd.get()); signo != 0) {
        stop_reason = stop_reason_of(signo);
        break;
      }
    }
    for (std::size_t k = 0; k < ports_.size(); ++k) {
      if (fds[k + 1].revents & POLLIN) read_master(k);
      if (fds[k + 1].revents & POLLOUT) flush_out(*ports_[k]);
    }
  }
  for (const auto& p : ports_) remove_link_if_ours(p->link, p->pty.path);
  log("stopping (" + stop_reason + "): " + json_text(summary_json()));
  return write_truth(static_cast<double>(now_ns(CLOCK_MONOTONIC) - start_ns_) * 1e-9);
}

}  // namespace

int run_pty_sim(const SimOptions& opt, const PtyOptions& pty) {
  PtySim sim(opt, pty);
  return sim.run();
}

int run_mount_pty_sim(const SimOptions& opt, const PtyOptions& pty, const MountOptions& mount,
                      const std::string& truth_path) {
  MountPtySim sim(opt, pty, make_mount_config(opt, mount), truth_path);
  return sim.run();
}

}  // namespace nightsky::sim
