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
#include "nightsky/core/utf8.hpp"
#include "nightsky/daemon/sd_notify.hpp"
#include "nightsky/daemon/session_catalog.hpp"
#include "nightsky/daemon/session_opener.hpp"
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

/// Commands (batches of StatsBuilder::kBatch events) a resume's read may queue ahead of the
/// worker: the queue's memory stays small.
constexpr std::size_t kResumeQueue = 16;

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
      publisher_(time_src_, StatsPublisher::Settings{cfg_.exports.prometheus_textfile,
                                                     cfg_.daemon.stats_interval_s,
                                                     cfg_.daemon.fsync_interval_s}),
      silence_(seconds_ns(cfg_.acquisition.silence_warning_s), SilenceMonitor::kStallGap),
      night_(cfg_, cfg_.session, cfg_.site),
      mark_desk_(
          MarkLimits{cfg_.daemon.mark_burst, cfg_.daemon.mark_rate_hz, cfg_.daemon.mark_total_burst,
                     cfg_.daemon.mark_total_rate_hz, cfg_.daemon.max_marks_per_session},
          std::chrono::steady_clock::now()) {
  engine_.set_utc_clock(realtime_now);  // [acquisition] align_to_utc
}

Daemon::~Daemon() {
  if (stats_watch_ != 0 && loop_) loop_->unwatch(stats_watch_);
  stats_builder_.reset();  // before what its pending requests would answer
  control_.reset();        // unwatches before the loop goes
  link_.reset();           // likewise
}

Expected<std::unique_ptr<Daemon>, StartupError> Daemon::create(DaemonOptions opts) {
  const auto fail = [](ExitCode code, std::string message) {
    return Unexpected{StartupError{code, std::move(message)}};
  };
  // First what touches nothing; the session last, so that a failed start (a second daemon on the
  // socket, a device that is not there) has neither created a session nor appended to one.
  if (auto problem = socket_path_problem(opts.socket_path)) return fail(kExitConfig, *problem);
  std::unique_ptr<Daemon> d(new Daemon(std::move(opts)));
  const Config& cfg = d->cfg_;
  auto loop = EventLoop::create();
  if (!loop) return fail(kExitIoErr, loop.error().message);
  d->loop_ = std::move(loop.value());
  d->link_.emplace(*d->loop_, cfg.acquisition.device, cfg.acquisition.baud, &SerialPort::open,
                   static_cast<DeviceLink::Listener&>(*d));

  // The port is opened (and locked) before anything is created: a device that is missing, not a
  // serial port, busy or refusing fails here, with the state directory untouched. What can be
  // seen of the state directory without changing it is asked first: that it is a writable
  // directory if it exists, and not held by another nightskyd (so that a second daemon on the
  // same device and state directory is told the state directory, not the port, is in use).
  if (auto c = check_state_dir(cfg.daemon.state_dir); !c) return Unexpected{c.error()};
  if (auto busy = state_dir_in_use(cfg.daemon.state_dir)) return fail(kExitIoErr, busy->message);
  auto port = d->link_->open_port();
  if (!port) return fail(device_open_exit(port.error().errno_value), port.error().message);

  // The socket is bound before the state directory is locked: a daemon refused here (another
  // one listens) has not even rewritten the lock file, and its socket goes again with `d`. The
  // loop does not run before run(), so a client that connects meanwhile waits in the backlog.
  // The state directory is created first only when the socket lives in it.
  namespace fs = std::filesystem;
  const bool socket_in_state_dir =
      fs::path(d->opts_.socket_path).parent_path().lexically_normal() ==
      fs::path(cfg.daemon.state_dir).lexically_normal();
  if (socket_in_state_dir) {
    if (auto s = prepare_state_dir(cfg.daemon.state_dir); !s) return Unexpected{s.error()};
  }
  auto server = ControlServer::start(
      *d->loop_, control_server_options(cfg.daemon, d->opts_.socket_path), d->commands_);
  if (!server) return fail(kExitIoErr, server.error().message);
  d->control_ = std::move(server.value());
  if (!socket_in_state_dir) {
    if (auto s = prepare_state_dir(cfg.daemon.state_dir); !s) return Unexpected{s.error()};
  }

  auto lock = lock_state_dir(cfg.daemon.state_dir);
  if (!lock) {
    return fail(lock.error().errno_value == EBUSY ? kExitIoErr : kExitCantCreate,
                lock.error().message);
  }
  d->state_lock_ = std::move(lock.value());

  if (auto s = d->start_session(d->opts_.new_session); !s) return Unexpected{s.error()};

  if (!cfg.clock.pps_device.empty()) {
    auto pps = KernelPpsSource::open(cfg.clock.pps_device);
    if (pps) {
      d->clock_.set_pps(std::move(pps.value()));
    } else {
      spdlog::warn("PPS monitor off: {}", pps.error().message);
      d->clock_.set_pps_error(pps.error().message);
    }
  }

  // After the control socket is bound (that changes the process umask for a moment, which is
  // only safe while no other thread creates files).
  auto writer = BackgroundWriter::start();
  if (!writer) return fail(kExitIoErr, writer.error().message);
  d->writer_ = std::move(writer.value());
  auto archiver = SessionArchiver::start();
  if (!archiver) return fail(kExitIoErr, archiver.error().message);
  d->archives_ = std::make_unique<ArchiveScheduler>(std::move(archiver.value()));
  d->archives_->queue_finished(cfg.daemon.state_dir,
                               std::filesystem::path(d->session_.path).filename().string(),
                               std::chrono::steady_clock::now());
  auto index = SessionsIndex::start(cfg.daemon.state_dir);
  if (!index) return fail(kExitIoErr, index.error().message);
  d->sessions_index_ = std::move(index.value());

  d->check_clock(true);  // the first clock event precedes the first request
  d->link_->install(std::move(port.value()));
  return d;
}

void Daemon::begin_pipeline() {
  // The session's back goes to the stats builder's worker (stats_builder.hpp); the loop keeps
  // the front, whose events are queued to it from now on.
  auto back = std::make_unique<PipelineBack>(cfg_, PipelineBack::Source::live);
  back->set_config_provenance({"capture", {}});  // the configuration this capture records
  stats_builder_->reset(std::move(back));
  night_observes_ = false;  // a resume's records are read before the boundary is reset
  front_ = std::make_unique<PipelineFront>(cfg_, front_sink_);
  ident_.clear();
  marks_total_ = 0;
}

Expected<void, StartupError> Daemon::start_session(bool new_session) {
  // Which session and its capture: session_opener.hpp; here, the read of a resumed one through
  // the loop's front and the records that begin the capture's new part.
  const SessionOpener opener(cfg_.daemon.state_dir,
                             {cfg_.acquisition.device, cfg_.acquisition.baud, NIGHTSKY_VERSION});
  timespec clock{};
  ::clock_gettime(CLOCK_REALTIME, &clock);
  auto choice = opener.choose(new_session, clock);
  if (!choice) return Unexpected{choice.error()};
  session_ = choice.value().dir;
  if (sessions_index_) sessions_index_->refresh_soon();
  if (auto b = start_stats_builder(); !b) return b;
  begin_pipeline();
  ++counters_.sessions;
  if (choice.value().resume_capture) {
    if (!resume_read(*choice.value().resume_capture)) {
      --counters_.sessions;
      return start_session(true);
    }
  } else {
    spdlog::info("new session {}", session_.path);
    // (A new night begun by the boundary keeps the sample that began it.)
    if (!splitting_) night_.reset(std::nullopt);
  }
  // From now on every record written is fed to front_, whose events the boundary observes.
  night_.attach(*front_);
  night_observes_ = true;
  auto w = opener.open_capture(session_);
  if (!w) return Unexpected{w.error()};
  capture_.emplace(std::move(w.value()));
  if (session_.resumed) {
    // Whatever was in flight when the previous run ended is closed before new traffic, in the
    // capture too, so replay resets the link at the same point.
    emit_event(LinkEvent{LinkEvent::State::closed, {}, {}, "resume"});
  }
  emit_event(
      SessionEvent{session_.resumed ? SessionEvent::State::resume : SessionEvent::State::start,
                   NIGHTSKY_VERSION, cfg_.acquisition.device, static_cast<long long>(::getpid()),
                   std::filesystem::path(session_.path).filename().string()});
  // The effective configuration, so that a plain replay of this capture gives these figures.
  emit_event(ConfigEvent{NIGHTSKY_VERSION, to_toml(cfg_)});
  clock_.forget_written();
  if (loop_ && engine_timer_ == 0) {
    // Timers are created once (the first session); a new session reuses them.
    auto t = loop_->add_timer(1h, 1h, [this](std::uint64_t) { service_engine(); });
    if (!t) return Unexpected{StartupError{kExitIoErr, t.error().message}};
    engine_timer_ = t.value();
  }
  return {};
}

bool Daemon::resume_read(const std::string& cap) {
  // Read once, through the loop's front; the back's queue is kept short meanwhile (the worker
  // estimates while the loop decodes).
  auto rep = replay_captures({cap}, *front_, [this] { stats_builder_->wait_below(kResumeQueue); });
  if (!rep) {
    // A night that cannot be resumed must not end the acquisition (under systemd: a restart loop
    // for the rest of the night). Its session is left exactly as it was, to look at.
    spdlog::error(
        "cannot resume session {}: {}; the session is left as it was and a new "
        "one is started",
        session_.path, rep.error().to_string());
    return false;
  }
  for (const auto& w : rep.value().warnings) spdlog::warn("resume: {}", w);
  // The back's counts once the worker has every event of the read (start-up: the loop waits).
  const BackCounts resumed = stats_builder_->query_now(true);
  spdlog::info("resumed session {} ({} records, {} samples accepted)", session_.path,
               rep.value().records, resumed.accepted);
  // The gap to a new night runs from the resumed night's last accepted sample, in the time base
  // of now: the current clock segment's (after a step, the headline's may be another).
  night_.reset(resumed.current_last_t);
  return true;
}

void Daemon::end_session() {
  if (!front_) return;
  if (!splitting_) flush_held();
  if (link_->is_open()) emit_event(LinkEvent{LinkEvent::State::closed, {}, {}, "session end"});
  emit_event(SessionEvent{SessionEvent::State::end,
                          {},
                          {},
                          0,
                          std::filesystem::path(session_.path).filename().string()});
  // The night is over: samples still awaiting the start-up consensus are decided, as a replay of
  // this capture decides them at its end, so the final stats.json is what the capture replays to.
  stats_builder_->finish();
  write_stats();
  if (capture_) capture_->close();
  capture_.reset();
}

void Daemon::emit(CaptureRecord rec) {
  if (!capture_) return;  // only after a failed new-session, while stopping
  if (splitting_) {
    write_record(std::move(rec));
    return;
  }
  auto out = night_.feed(std::move(rec));
  if (out.new_night) begin_new_night(out.gap_s, out.dusk);
  for (auto& r : out.records) write_record(std::move(r));
}

void Daemon::flush_held() {
  for (auto& r : night_.release()) write_record(std::move(r));
}

Expected<std::string, StartupError> Daemon::next_session(NextSession cause) {
  const bool night = cause == NextSession::night_boundary;
  std::string old = session_.path;
  // A new night: the clock state in force when the held request was sent (the one its sample
  // was screened by), so that the new capture gates it as it was gated live.
  const std::optional<ClockState> clock_state = clock_.state_for_next_night();
  splitting_ = night;  // the cut's own records bypass the night boundary
  end_session();
  if (auto s = start_session(true); !s) {
    splitting_ = false;
    spdlog::error("{}: cannot start a new session: {}; stopping",
                  night ? "new night" : "new session", s.error().message);
    exit_code_ = static_cast<int>(s.error().code);
    loop_->stop();
    return Unexpected{s.error()};
  }
  if (night) {
    if (clock_state) emit_event(ClockEvent{*clock_state});
  } else {
    check_clock(true);  // a session asked for begins with the clock read now
  }
  if (link_->is_open()) {
    emit_event(LinkEvent{LinkEvent::State::open, link_->path(), link_->node(), {}});
  }
  splitting_ = false;
  if (night) {
    // The new capture holds its own PING reply: its stats and its replay name the tracker.
    engine_.identify();
  } else if (link_->is_open()) {
    engine_.start(std::chrono::steady_clock::now());
    service_engine();
  }
  archives_->queue(old, std::chrono::steady_clock::now());
  return old;
}

void Daemon::begin_new_night(double gap_s, std::optional<UtcNs> dusk) {
  const auto old = next_session(NextSession::night_boundary);
  if (!old) return;
  ++counters_.new_nights;
  if (dusk) {
    spdlog::info(
        "new night: session {} (the Sun set through {} deg at {}, {:.0f} s after the previous "
        "sample; previous {})",
        session_.path, *cfg_.session.new_night_at_sun_altitude_deg, format_utc_iso(*dusk), gap_s,
        *old);
  } else {
    spdlog::info("new night: session {} (a sample after {:.0f} s without one; previous {})",
                 session_.path, gap_s, *old);
  }
}

void Daemon::collect_archives() {
  const auto c = archives_->collect(writer_->queued() == 0, std::chrono::steady_clock::now());
  counters_.archives_done += c.archived;
  counters_.archive_failures += c.failed;
  if (c.archived > 0 && sessions_index_) sessions_index_->refresh_soon();
}

void Daemon::write_record(CaptureRecord rec) {
  if (!capture_) return;
  capture_->append(rec);
  publisher_.capture_status(capture_->path(), capture_->status());
  front_->on_record(rec);  // its events go to the boundary and the back (LoopSink)
}

void Daemon::LoopSink::on_sample(SampleEvent&& ev) {
  if (d.night_observes_) d.night_.on_screened(ev.t, ev.rejected);
  d.stats_builder_->events().on_sample(std::move(ev));
}

void Daemon::LoopSink::on_ident(const std::string& raw) {
  // As the back keeps it (PipelineBack::on_ident): ill-formed UTF-8 becomes U+FFFD.
  d.ident_ = sanitize_utf8(raw);
  d.stats_builder_->events().on_ident(raw);
}

void Daemon::LoopSink::on_clock(const ClockState& c) {
  d.stats_builder_->events().on_clock(c);
}

void Daemon::LoopSink::on_clock_step(UtcNs t, double step_s) {
  d.stats_builder_->events().on_clock_step(t, step_s);
  if (d.night_observes_) d.night_.on_clock_step(step_s);
}

void Daemon::LoopSink::on_mark(UtcNs t, const std::string& text) {
  ++d.marks_total_;  // as the back's MarkLog::total() counts them
  d.stats_builder_->events().on_mark(t, text);
}

void Daemon::LoopSink::on_link_reset() {
  d.stats_builder_->events().on_link_reset();
}

void Daemon::emit_event(const CaptureEvent& ev) {
  CaptureRecord r;
  r.t_ns = clock_.tag_now().ns;
  r.dir = CaptureRecord::Dir::ev;
  r.type = "ev";
  r.text = format_event(ev);
  emit(std::move(r));
}

IoResult<UtcNs> Daemon::send_request(std::span<const std::uint8_t> wire) {
  // A failed write that found the device gone is acted on after the engine's service.
  if (auto w = link_->write(wire); !w) return Unexpected{w.error()};
  CaptureRecord r;
  r.t_ns = clock_.tag_now().ns;  // the time tag: right after the write returned
  r.dir = CaptureRecord::Dir::tx;
  r.type = "tx";
  r.bytes.assign(wire.begin(), wire.end());
  const UtcNs t{r.t_ns};
  emit(std::move(r));
  return t;
}

bool Daemon::reply_pending() const {
  // front_, or while records are held back (night_boundary.hpp) its look-ahead copy,
  // which has read them.
  return night_.request_pending();
}

void Daemon::on_open(const std::string& path, const std::string& node,
                     const std::string& /*description*/) {
  emit_event(LinkEvent{LinkEvent::State::open, path, node, {}});
  silence_.start(front_->link().replies, std::chrono::steady_clock::now());
  engine_.start(std::chrono::steady_clock::now());
  service_engine();
}

void Daemon::on_bytes(std::span<const std::uint8_t> bytes) {
  CaptureRecord rec;
  rec.t_ns = clock_.tag_now().ns;
  rec.dir = CaptureRecord::Dir::rx;
  rec.type = "rx";
  rec.bytes.assign(bytes.begin(), bytes.end());
  emit(std::move(rec));
}

void Daemon::on_lost(const std::string& why) {
  engine_.stop();
  silence_.stop();
  emit_event(LinkEvent{LinkEvent::State::closed, {}, {}, why});
}

void Daemon::service_engine() {
  engine_.service(std::chrono::steady_clock::now(), *this);
  if (link_->apply_deferred_loss()) return;
  if (ident_ != ident_logged_) {
    ident_logged_ = ident_;
    spdlog::info("tracker identification: {}", ident_logged_);
  }
  check_silence();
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

void Daemon::check_silence() {
  const auto ev = silence_.update(front_->link().replies, std::chrono::steady_clock::now());
  if (!ev) return;
  const double silent_s = std::chrono::duration<double>(ev->silent_for).count();
  if (ev->kind == SilenceMonitor::Event::Kind::host_stall) {
    spdlog::warn(
        "host stall: nightskyd did not run for {:.1f} s (the process was stopped, or the machine "
        "paused or starved of CPU): no poll could be sent, the tracker is not to blame; the "
        "missed slots are counted",
        silent_s);
  } else if (ev->kind == SilenceMonitor::Event::Kind::silent) {
    spdlog::warn(
        "tracker silent: no valid reply for {:.1f} s (acquisition.silence_warning_s = {}); "
        "polling goes on ({} timeouts so far)",
        silent_s, cfg_.acquisition.silence_warning_s, front_->link().timeouts);
  } else {
    spdlog::info("tracker answering again after {:.1f} s of silence", silent_s);
  }
}

void Daemon::on_hangup(const SignalEvent& s) {
  ++counters_.hangups;
  // A closed terminal or ssh session sends SIGHUP to what it started: that must not end the
  // night. Nothing is reloaded; the status goes to the log and stats.json is rewritten now.
  // The count is the back's after the records written so far (answered in queue order).
  stats_builder_->query(
      false, [this, pid = s.sender_pid, session = session_.path,
              device = link_->is_open() ? "open" : "lost, reopening"](const BackCounts& c) {
        spdlog::info(
            "SIGHUP from pid {}: the night goes on (session {}, {} samples accepted, device {}); "
            "the configuration is not reloaded (restart nightskyd to apply a changed one)",
            pid, session, c.accepted, device);
      });
  write_stats();
}

void Daemon::log_capture_loss() {
  if (!capture_) return;
  const auto& c = capture_->status();
  if (c.dropped_records == 0) return;
  spdlog::error(
      "capture: {} records ({} bytes) not written: {} (the figures published include them; a "
      "replay of {} will not)",
      c.dropped_records, c.dropped_bytes,
      c.last_errno != 0 ? errno_description(c.last_errno) + " (" + errno_name(c.last_errno) + ")"
                        : std::string("backlog full"),
      capture_->path());
}

void Daemon::housekeeping() {
  link_->check_path();
  if (link_->is_open()) check_silence();
  // The watchers' line: the loop's facts of now and the back's counts of the same instant.
  if (control_ && control_->watcher_count() > 0) {
    watch_line([this](const DaemonWatch& w) {
      if (control_) control_->broadcast(to_json(w));
    });
  }
  // A capture that could not be written is retried on every append; retry also when idle.
  if (capture_ && !capture_->status().ok) (void)capture_->sync();
  collect_background();
  collect_archives();
}

void Daemon::collect_background() {
  publisher_.collect(writer_->snapshot());
}

DaemonStatsFacts Daemon::stats_facts() const {
  const auto& e = engine_.counters();
  DaemonStatsFacts f;
  f.reconnects = link_->counters().reconnects;
  f.device_losses = link_->counters().device_losses;
  f.polls_sent = e.polls_sent;
  f.slots_missed = e.slots_missed;
  f.session = session_.path;
  f.capture_dropped_records = capture_ ? capture_->status().dropped_records : 0;
  f.capture_write_errors = capture_ ? capture_->status().write_errors : 0;
  f.device_open = link_->is_open();
  return f;
}

Expected<void, StartupError> Daemon::start_stats_builder() {
  if (stats_builder_) return {};
  auto b = StatsBuilder::start();
  if (!b) return Unexpected{StartupError{kExitIoErr, b.error().message}};
  stats_builder_ = std::move(b.value());
  auto w = loop_->watch(stats_builder_->notify_fd(), Interest::read,
                        [this](IoEvents) { stats_builder_->collect(); });
  if (!w) return Unexpected{StartupError{kExitIoErr, w.error().message}};
  stats_watch_ = w.value();
  return {};
}

void Daemon::request_stats_document(bool file_text, StatsBuilder::Done done) {
  const std::uint64_t generation = stats_builder_->generation();
  DaemonStatsFacts facts = stats_facts();
  const nsp::LinkCounters link = front_ ? front_->link() : nsp::LinkCounters{};
  // Nothing changed since the last document and nothing is being built: answer with it now.
  if (stats_last_ && stats_builder_->outstanding() == 0 && stats_last_generation_ == generation &&
      stats_last_facts_ == facts && same_counters(stats_last_link_, link) &&
      (!file_text || !stats_last_->file_text.empty())) {
    done(stats_last_);
    return;
  }
  stats_builder_->request(facts, link, file_text,
                          [this, generation, facts, link, done = std::move(done)](
                              const std::shared_ptr<const StatsDocument>& doc) {
                            if (doc) {
                              stats_last_ = doc;
                              stats_last_generation_ = generation;
                              stats_last_facts_ = facts;
                              stats_last_link_ = link;
                            }
                            done(doc);
                          });
}

void Daemon::write_stats() {
  // Built off the loop, then written where it was asked for (the session of now, not the one
  // open when the document is ready).
  request_stats_document(
      true, [this, path = session_.stats_path()](const std::shared_ptr<const StatsDocument>& doc) {
        if (!doc) return;
        using Device = StatsPublisher::Device;
        publisher_.publish(*writer_, path, *doc,
                           link_->is_open() ? Device::acquiring
                           : stopping_      ? Device::stopping
                                            : Device::lost);
      });
}

void Daemon::watchdog_tick() {
  // Progress = a poll slot handled (served or counted missed); while the device is away the
  // loop waiting on reconnection is the expected work.
  const auto& e = engine_.counters();
  const std::uint64_t mark = e.polls_sent + e.slots_missed;
  if (mark != watchdog_progress_mark_ || !link_->is_open()) {
    watchdog_progress_mark_ = mark;
    (void)systemd::watchdog();
  }
}

int Daemon::run() {
  auto sig = loop_->watch_signals({SIGTERM, SIGINT, SIGHUP}, [this](const SignalEvent& s) {
    if (s.signo == SIGHUP) {
      on_hangup(s);
      return;
    }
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
    clock_.check_pps();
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
  stopping_ = true;
  if (link_->is_open()) {
    link_->close();
    engine_.stop();
    emit_event(LinkEvent{LinkEvent::State::closed, {}, {}, "stop"});
  }
  flush_held();
  if (capture_) {
    if (!capture_->sync()) spdlog::error("capture: final sync failed");
    capture_->close();   // counts what is still in the backlog as dropped
    log_capture_loss();  // the final document carries the count (DaemonStatsFacts)
  }
  write_stats();
  stats_builder_->drain();    // the final document, and the `stats` replies still due
  stats_builder_->collect();  // (their clients get them, as far as their sockets take them)
  writer_->drain();           // the final stats.json is on disk before we exit
  collect_background();
  spdlog::info("stopped; {} samples accepted", stats_builder_->query_now(false).accepted);
  return exit_code_;
}

}  // namespace nightsky
