#include "nightsky/daemon/daemon.hpp"

#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/daemon/sd_notify.hpp"
#include "nightsky/pipeline/prometheus_text.hpp"
#include "nightsky/pipeline/replay.hpp"

namespace nightsky {

namespace {

using namespace std::chrono_literals;

std::chrono::nanoseconds seconds_ns(double s) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(s * 1e9)));
}

UtcNs realtime_now() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return UtcNs{static_cast<std::int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec};
}

constexpr std::chrono::milliseconds kBackoffFirst{1000};
constexpr std::chrono::milliseconds kBackoffMax{30'000};
constexpr std::size_t kReadBuffer = 4096;
constexpr int kReadsPerEvent = 16;  ///< then yield to the loop (level-triggered: called again)

/// Resolved node of `path`, empty when it does not exist.
std::string node_of(const std::string& path) {
  auto r = resolve_device_path(path);
  return r ? r.value() : std::string{};
}

}  // namespace

std::string daemon_socket_path(const std::string& flag, const Config& cfg) {
  if (!flag.empty()) return flag;
  if (!cfg.daemon.socket.empty()) return cfg.daemon.socket;
  if (const char* rd = std::getenv("RUNTIME_DIRECTORY"); rd != nullptr && *rd != '\0') {
    std::string first(rd);
    if (const auto colon = first.find(':'); colon != std::string::npos) first.resize(colon);
    return first + "/nightsky.sock";
  }
  return cfg.daemon.state_dir + "/nightsky.sock";
}

Daemon::Daemon(DaemonOptions opts)
    : opts_(std::move(opts)),
      cfg_(opts_.config),
      engine_(cfg_.acquisition, cfg_.tracker.protocol),
      clock_rec_(cfg_.clock) {}

Daemon::~Daemon() {
  control_.reset();  // unwatches before the loop goes
  if (port_ && port_watch_ != 0 && loop_) loop_->unwatch(port_watch_);
}

IoResult<std::unique_ptr<Daemon>> Daemon::create(DaemonOptions opts) {
  std::unique_ptr<Daemon> d(new Daemon(std::move(opts)));
  const Config& cfg = d->cfg_;
  auto loop = EventLoop::create();
  if (!loop) return Unexpected{loop.error()};
  d->loop_ = std::move(loop.value());

  auto lock = lock_state_dir(cfg.daemon.state_dir);
  if (!lock) return Unexpected{lock.error()};
  d->state_lock_ = std::move(lock.value());

  auto port = SerialPort::open(cfg.acquisition.device, cfg.acquisition.baud);
  if (!port) return Unexpected{port.error()};

  if (auto s = d->start_session(d->opts_.new_session); !s) return Unexpected{s.error()};

  auto server =
      ControlServer::start(*d->loop_, control_server_options(cfg.daemon, d->opts_.socket_path), *d);
  if (!server) return Unexpected{server.error()};
  d->control_ = std::move(server.value());

  if (!cfg.clock.pps_device.empty()) {
    auto pps = KernelPpsSource::open(cfg.clock.pps_device);
    if (pps) {
      d->pps_ = std::move(pps.value());
    } else {
      d->pps_error_ = pps.error().message;
      spdlog::warn("PPS monitor off: {}", d->pps_error_);
    }
  }

  // After the control socket is bound (that changes the process umask for a moment, which is
  // only safe while no other thread creates files).
  auto writer = BackgroundWriter::start();
  if (!writer) return Unexpected{writer.error()};
  d->writer_ = std::move(writer.value());

  d->check_clock(true);  // the first clock event precedes the first request
  d->install_port(std::move(port.value()));
  return d;
}

IoResult<void> Daemon::start_session(bool new_session) {
  auto s = open_session(cfg_.daemon.state_dir, new_session, realtime_now());
  if (!s) return Unexpected{s.error()};
  session_ = s.value();
  pipeline_ = std::make_unique<Pipeline>(cfg_, Pipeline::Source::live);
  pipeline_->set_config_provenance({"capture", {}});  // the configuration this capture records
  ++counters_.sessions;
  const std::string cap = session_.capture_path();
  std::error_code ec;
  if (session_.resumed && std::filesystem::exists(cap, ec)) {
    auto rep = replay_captures({cap}, *pipeline_);
    if (!rep) {
      return Unexpected{plain_error("cannot resume session " + session_.path + ": " +
                                    rep.error().to_string() + " (start with --new-session)")};
    }
    for (const auto& w : rep.value().warnings) spdlog::warn("resume: {}", w);
    spdlog::info("resumed session {} ({} records, {} samples accepted)", session_.path,
                 rep.value().records, pipeline_->estimator().accepted());
  } else {
    spdlog::info("new session {}", session_.path);
  }
  CaptureMetadata meta = {{"device", cfg_.acquisition.device},
                          {"baud", std::to_string(cfg_.acquisition.baud)},
                          {"writer", std::string("nightskyd ") + NIGHTSKY_VERSION}};
  auto w = CaptureWriter::open(cap, meta);
  if (!w) return Unexpected{plain_error("cannot open capture: " + w.error().to_string())};
  capture_.emplace(std::move(w.value()));
  if (session_.resumed) {
    // Whatever was in flight when the previous run ended is closed before new traffic, in the
    // capture too, so replay resets the link at the same point.
    emit_event(LinkEvent{LinkEvent::State::closed, {}, {}, "resume"});
  }
  emit_event(
      SessionEvent{session_.resumed ? SessionEvent::State::resume : SessionEvent::State::start,
                   NIGHTSKY_VERSION, cfg_.acquisition.device, static_cast<long long>(::getpid())});
  // The effective configuration, so that a plain replay of this capture gives these figures.
  emit_event(ConfigEvent{NIGHTSKY_VERSION, to_toml(cfg_)});
  clock_rec_.reset();
  if (loop_ && engine_timer_ == 0) {
    // Timers are created once (the first session); a new session reuses them.
    auto t = loop_->add_timer(1h, 1h, [this](std::uint64_t) { service_engine(); });
    if (!t) return Unexpected{t.error()};
    engine_timer_ = t.value();
  }
  return {};
}

void Daemon::end_session() {
  if (!pipeline_) return;
  if (port_) emit_event(LinkEvent{LinkEvent::State::closed, {}, {}, "session end"});
  emit_event(SessionEvent{SessionEvent::State::end, {}, {}, 0});
  write_stats();
  if (capture_) capture_->close();
  capture_.reset();
}

void Daemon::emit(CaptureRecord rec) {
  if (!capture_) return;  // only after a failed new-session, while stopping
  capture_->append(rec);
  const auto& st = capture_->status();
  if (!st.ok && !disk_error_logged_) {
    disk_error_logged_ = true;
    spdlog::error(
        "capture {}: writing fails ({}); records are kept in memory (backlog {} bytes) "
        "and written when possible; acquisition continues",
        capture_->path(), errno_name(st.last_errno), st.backlog_bytes);
  } else if (st.ok && disk_error_logged_) {
    disk_error_logged_ = false;
    spdlog::info("capture {}: writing again (dropped {} records)", capture_->path(),
                 st.dropped_records);
  }
  pipeline_->on_record(rec);
}

void Daemon::emit_event(const CaptureEvent& ev) {
  CaptureRecord r;
  r.t_ns = realtime_now().ns;
  r.dir = CaptureRecord::Dir::ev;
  r.type = "ev";
  r.text = format_event(ev);
  emit(std::move(r));
}

IoResult<UtcNs> Daemon::send_request(std::span<const std::uint8_t> wire) {
  if (!port_) return Unexpected{plain_error("port closed")};
  auto w = port_->write_all(wire);
  if (!w) {
    if (is_device_gone(w.error().errno_value) || w.error().errno_value == ETIMEDOUT) {
      device_lost_pending_ = true;
      device_lost_reason_ = w.error().message;
    }
    return Unexpected{w.error()};
  }
  CaptureRecord r;
  r.t_ns = realtime_now().ns;  // the time tag: right after the write returned
  r.dir = CaptureRecord::Dir::tx;
  r.type = "tx";
  r.bytes.assign(wire.begin(), wire.end());
  const UtcNs t{r.t_ns};
  emit(std::move(r));
  return t;
}

bool Daemon::reply_pending() const {
  return pipeline_->request_pending();
}

void Daemon::install_port(SerialPort port) {
  spdlog::info("device open: {} ({})", describe(port.info()),
               port.backend() == SerialPort::Backend::termios ? "termios" : "libserialport");
  port_node_ = port.info().path;
  port_.emplace(std::move(port));
  auto w = loop_->watch(port_->fd(), Interest::read, [this](IoEvents ev) { on_port_event(ev); });
  if (!w) {
    spdlog::error("cannot watch the port: {}", w.error().message);
    port_.reset();
    schedule_reopen(backoff_);
    return;
  }
  port_watch_ = w.value();
  backoff_ = kBackoffFirst;
  emit_event(LinkEvent{LinkEvent::State::open, port_->path(), port_node_, {}});
  engine_.start(std::chrono::steady_clock::now());
  service_engine();
}

void Daemon::on_port_event(IoEvents ev) {
  if (!port_) return;
  std::array<std::uint8_t, kReadBuffer> buf{};
  for (int i = 0; i < kReadsPerEvent; ++i) {
    const auto r = port_->read_some(buf);
    if (r.status == ReadResult::Status::data) {
      CaptureRecord rec;
      rec.t_ns = realtime_now().ns;
      rec.dir = CaptureRecord::Dir::rx;
      rec.type = "rx";
      rec.bytes.assign(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.bytes));
      emit(std::move(rec));
      continue;
    }
    if (r.status == ReadResult::Status::would_block) break;
    lose_device(r.status == ReadResult::Status::hangup
                    ? (r.failure.message.empty() ? std::string("hang-up (read returned 0)")
                                                 : r.failure.message)
                    : r.failure.message);
    return;
  }
  if (ev.error() || (ev.hangup() && !ev.readable())) {
    lose_device(ev.error() ? "poll error on the port" : "hang-up on the port");
    return;
  }
  service_engine();
}

void Daemon::lose_device(const std::string& why) {
  if (!port_) return;
  loop_->unwatch(port_watch_);
  port_watch_ = 0;
  port_.reset();
  engine_.stop();
  ++counters_.device_losses;
  emit_event(LinkEvent{LinkEvent::State::closed, {}, {}, why});
  spdlog::warn("device {} lost: {}; reopening with back-off", cfg_.acquisition.device, why);
  backoff_ = kBackoffFirst;
  node_at_last_attempt_ = node_of(cfg_.acquisition.device);
  schedule_reopen(backoff_);
}

void Daemon::schedule_reopen(std::chrono::milliseconds delay) {
  if (reopen_timer_ != 0) loop_->cancel_timer(reopen_timer_);
  auto t = loop_->add_timer(delay, 0ns, [this](std::uint64_t) {
    reopen_timer_ = 0;
    try_reopen();
  });
  reopen_timer_ = t ? t.value() : 0;
}

void Daemon::try_reopen() {
  if (port_) return;
  auto p = SerialPort::open(cfg_.acquisition.device, cfg_.acquisition.baud);
  node_at_last_attempt_ = node_of(cfg_.acquisition.device);
  if (!p) {
    ++counters_.open_failures;
    spdlog::debug("reopen failed: {}", p.error().message);
    backoff_ = std::min(backoff_ * 2, kBackoffMax);
    schedule_reopen(backoff_);
    return;
  }
  if (reopen_timer_ != 0) {
    loop_->cancel_timer(reopen_timer_);
    reopen_timer_ = 0;
  }
  ++counters_.reconnects;
  spdlog::info("device {} is back (reconnect {})", cfg_.acquisition.device, counters_.reconnects);
  install_port(std::move(p.value()));
}

void Daemon::service_engine() {
  engine_.service(std::chrono::steady_clock::now(), *this);
  if (device_lost_pending_) {
    device_lost_pending_ = false;
    lose_device(device_lost_reason_);
    return;
  }
  if (pipeline_->ident() != ident_logged_) {
    ident_logged_ = pipeline_->ident();
    spdlog::info("tracker identification: {}", ident_logged_);
  }
  rearm_engine_timer();
}

void Daemon::rearm_engine_timer() {
  const auto wake = engine_.next_wakeup();
  if (!wake) {
    (void)loop_->rearm_timer(engine_timer_, 1h, 1h);
    return;
  }
  auto delay = *wake - std::chrono::steady_clock::now();
  if (delay.count() < 1) delay = 1ns;
  (void)loop_->rearm_timer(engine_timer_,
                           std::chrono::duration_cast<std::chrono::nanoseconds>(delay), 1h);
}

void Daemon::check_clock(bool force) {
  auto st = clock_src_.read();
  if (!st) {
    ++counters_.clock_read_errors;
    if (!clock_error_logged_) {
      clock_error_logged_ = true;
      spdlog::error("cannot read the clock state: {}", st.error().message);
    }
    return;
  }
  clock_error_logged_ = false;
  const auto now = std::chrono::steady_clock::now();
  if (force) clock_rec_.reset();
  const bool was_ok = clock_now_ ? clock_ok(*clock_now_, cfg_.clock) : true;
  clock_now_ = st.value();
  if (clock_rec_.should_record(st.value(), now)) {
    ++counters_.clock_events;
    emit_event(ClockEvent{st.value()});
    const bool ok = clock_ok(st.value(), cfg_.clock);
    if (ok != was_ok || force) {
      if (ok) {
        spdlog::info("clock: synchronised={} esterror={} s: samples accepted",
                     st.value().synchronised, st.value().esterror_s);
      } else {
        spdlog::warn("clock: synchronised={} esterror={} s: samples are rejected (clock)",
                     st.value().synchronised, st.value().esterror_s);
      }
    }
  }
}

void Daemon::check_pps() {
  if (!pps_) return;
  auto s = pps_->latest();
  if (!s) {
    pps_error_ = s.error().message;
    return;
  }
  if (s.value()) pps_last_ = s.value();
}

void Daemon::housekeeping() {
  const std::string node = node_of(cfg_.acquisition.device);
  if (port_) {
    if (node.empty()) {
      lose_device("device path vanished");
    } else if (node != port_node_) {
      lose_device("device path now names " + node);
    }
  } else if (!node.empty() && node != node_at_last_attempt_) {
    // The device came back (or the path names a new node): try now, not after the back-off.
    try_reopen();
  }
  if (control_ && control_->watcher_count() > 0) control_->broadcast(watch_line());
  // A capture that could not be written is retried on every append; retry also when idle.
  if (capture_ && !capture_->status().ok) (void)capture_->sync();
  collect_background();
}

namespace {

/// Logs the first failure of a stretch and the recovery, not every failure (style.md: repeated
/// faults are logged rate-limited; on a full disk these fail at every interval).
void report_outcome(const BackgroundWriter::Counters& c, std::uint64_t& seen_failed, bool& logged,
                    std::string_view what, double retry_s) {
  if (c.failed > seen_failed && !logged) {
    logged = true;
    spdlog::warn("{}: {} (retried every {} s; not logged again until it succeeds)", what,
                 c.last_error, retry_s);
  }
  seen_failed = c.failed;
  if (c.last_ok && logged) {
    logged = false;
    spdlog::info("{}: writing again ({} failures so far)", what, c.failed);
  }
}

}  // namespace

void Daemon::collect_background() {
  const auto s = writer_->snapshot();
  counters_.stats_writes = s.writes.done;
  counters_.stats_write_errors = s.writes.failed;
  counters_.capture_syncs = s.syncs.done;
  counters_.capture_sync_errors = s.syncs.failed;
  report_outcome(s.writes, stats_failures_seen_, stats_error_logged_, "stats.json",
                 cfg_.daemon.stats_interval_s);
  report_outcome(s.syncs, sync_failures_seen_, sync_error_logged_, "capture fdatasync",
                 cfg_.daemon.fsync_interval_s);
  report_outcome(s.outputs, export_failures_seen_, export_error_logged_,
                 "export.prometheus_textfile", cfg_.daemon.stats_interval_s);
}

nlohmann::json Daemon::stats_document() const {
  auto j = pipeline_->stats_json();
  const auto& e = engine_.counters();
  j["daemon"] = {{"reconnects", counters_.reconnects},
                 {"device_losses", counters_.device_losses},
                 {"polls_sent", e.polls_sent},
                 {"slots_missed", e.slots_missed},
                 {"session", session_.path}};
  j["daemon"]["device_open"] = port_.has_value();
  return j;
}

void Daemon::write_stats() {
  const auto j = stats_document();
  // Written (fsync, rename, fsync of the directory) by the background writer: a slow disk
  // must not hold up the loop. The outcome is collected in collect_background().
  writer_->write_file(session_.stats_path(), json_text(j, 2) + "\n");
  // The Prometheus textfile from the same document (docs/monitoring.md); outside the state
  // directory, so by the safe-output rule. 0644: node-exporter runs as another user, and the
  // unit's UMask=0027 would hide the file from it.
  if (!cfg_.exports.prometheus_textfile.empty()) {
    writer_->write_output_file(cfg_.exports.prometheus_textfile,
                               format_prometheus_textfile(j, realtime_now()), 0644);
  }
  std::string sigma = "n/a";
  const auto& cb = j["error_arcsec"]["cross_boresight"]["rms"];
  if (cb.is_number()) sigma = fmt::format("{:.3f}\"", cb.get<double>());
  (void)systemd::status(fmt::format("{} samples accepted, cross-boresight sigma {}, verdict {}, {}",
                                    j["samples"]["accepted"].get<std::uint64_t>(), sigma,
                                    j["verdict"]["result"].get<std::string>(),
                                    port_ ? "acquiring" : "device lost"));
}

void Daemon::watchdog_tick() {
  // Progress = a poll slot handled (served or counted missed); while the device is away the
  // loop waiting on reconnection is the expected work.
  const auto& e = engine_.counters();
  const std::uint64_t mark = e.polls_sent + e.slots_missed;
  if (mark != watchdog_progress_mark_ || !port_) {
    watchdog_progress_mark_ = mark;
    (void)systemd::watchdog();
  }
}

int Daemon::run() {
  auto sig = loop_->watch_signals({SIGTERM, SIGINT}, [this](const SignalEvent& s) {
    spdlog::info("signal {} from pid {}: stopping", s.signo, s.sender_pid);
    loop_->stop();
  });
  if (!sig) {
    spdlog::error("{}", sig.error().message);
    return 1;
  }
  auto add = [this](std::chrono::nanoseconds period, EventLoop::TimerCallback cb) {
    auto t = loop_->add_timer(period, period, std::move(cb));
    if (!t) spdlog::error("timer: {}", t.error().message);
  };
  add(seconds_ns(cfg_.daemon.stats_interval_s), [this](std::uint64_t) { write_stats(); });
  add(seconds_ns(cfg_.daemon.fsync_interval_s), [this](std::uint64_t) {
    // fdatasync in the background writer (it can take longer than half a poll period). A capture
    // with a backlog is retried (backlog, then sync) by housekeeping every second instead.
    if (capture_ && capture_->status().ok) writer_->sync_file(capture_->path());
  });
  add(seconds_ns(cfg_.clock.check_interval_s), [this](std::uint64_t) {
    check_clock(false);
    check_pps();
  });
  add(1s, [this](std::uint64_t) { housekeeping(); });
  if (const auto wd = systemd::watchdog_interval(); wd && wd->count() > 0) {
    add(std::chrono::duration_cast<std::chrono::nanoseconds>(*wd) / 2,
        [this](std::uint64_t) { watchdog_tick(); });
  }
  write_stats();
  if (auto r = systemd::ready(); !r) spdlog::warn("sd_notify: {}", r.error().message);
  spdlog::info("nightskyd {} running: session {}, socket {}", NIGHTSKY_VERSION, session_.path,
               control_->path());

  if (auto r = loop_->run(); !r) {
    spdlog::error("event loop: {}", r.error().message);
    exit_code_ = 1;
  }
  (void)systemd::stopping();
  if (port_) {
    loop_->unwatch(port_watch_);
    port_watch_ = 0;
    port_.reset();
    engine_.stop();
    emit_event(LinkEvent{LinkEvent::State::closed, {}, {}, "stop"});
  }
  write_stats();
  if (capture_) {
    if (!capture_->sync()) spdlog::error("capture: final sync failed");
    capture_->close();
  }
  writer_->drain();  // the final stats.json is on disk before we exit
  collect_background();
  spdlog::info("stopped; {} samples accepted", pipeline_->estimator().accepted());
  return exit_code_;
}

}  // namespace nightsky
