// nightskyd: the single-threaded event loop that owns the serial device link (DeviceLink), the
// session (capture + stats.json), the clock and PPS monitors, the control socket and systemd
// notifications, and wires them to the RequestEngine and the pipeline's front. Other threads:
// the BackgroundWriter's, which does the blocking fdatasync/fsync calls (capture, stats.json) so
// that a slow disk cannot make the loop miss poll slots (background_writer.hpp); the
// StatsBuilder's, which owns the pipeline's back (the estimators) and builds the stats document
// from the front's events (stats_builder.hpp); the session archiver's.
//
// Every capture record the daemon writes (tx, rx, ev) is fed to the loop's PipelineFront in the
// same order (the only decode of a record); its events go to the night boundary and, queued, to
// the back, so `nightsky-replay --json DIR/current/capture` reproduces the published figures.
//
// The serial device is DeviceLink's (device_link.hpp): it keeps the port open on the loop, reads
// and writes it, notices its loss and reopens it with back-off (and at once when the path comes
// back); the daemon is its Listener: the bytes read become `rx` records, an open and a loss become
// LinkEvent records (written and fed) and start or stop the request engine and the silence
// monitor; send_request writes through it.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/capture/capture_writer.hpp"
#include "nightsky/config/config.hpp"
#include "nightsky/core/io_error.hpp"
#include "nightsky/core/unique_fd.hpp"
#include "nightsky/daemon/archive_scheduler.hpp"
#include "nightsky/daemon/background_writer.hpp"
#include "nightsky/daemon/clock_monitor.hpp"
#include "nightsky/daemon/clock_step.hpp"
#include "nightsky/daemon/clock_watch.hpp"
#include "nightsky/daemon/control_commands.hpp"
#include "nightsky/daemon/control_server.hpp"
#include "nightsky/daemon/device_link.hpp"
#include "nightsky/daemon/event_loop.hpp"
#include "nightsky/daemon/mark_limiter.hpp"
#include "nightsky/daemon/night_boundary.hpp"
#include "nightsky/daemon/operator_warnings.hpp"
#include "nightsky/daemon/pps_monitor.hpp"
#include "nightsky/daemon/request_engine.hpp"
#include "nightsky/daemon/serial_port.hpp"
#include "nightsky/daemon/session.hpp"
#include "nightsky/daemon/sessions_index.hpp"
#include "nightsky/daemon/startup.hpp"
#include "nightsky/daemon/stats_builder.hpp"
#include "nightsky/daemon/stats_publisher.hpp"
#include "nightsky/pipeline/pipeline_front.hpp"
#include "nightsky/stats/daemon_status.hpp"

namespace nightsky {

struct DaemonOptions {
  Config config;             ///< validated; acquisition.device and daemon.state_dir are used
  std::string socket_path;   ///< resolved (see daemon_socket_path)
  bool new_session = false;  ///< do not resume DIR/current
};

/// --socket, else daemon.socket, else $RUNTIME_DIRECTORY/nightsky.sock (first entry), else
/// state_dir/nightsky.sock.
std::string daemon_socket_path(const std::string& flag, const Config& cfg);

/// Counters of the daemon itself (published in status and in stats.json's "daemon" key; the
/// device's are DeviceLink::Counters).
struct DaemonCounters {
  std::uint64_t sessions = 0;       ///< sessions opened by this process
  std::uint64_t new_nights = 0;     ///< sessions started by the night boundary
  std::uint64_t archives_done = 0;  ///< finished sessions' captures archived
  std::uint64_t archive_failures = 0;
  std::uint64_t hangups = 0;  ///< SIGHUPs received (logged; the night goes on)
};

class Daemon final : private ControlTarget, private RequestPort, private DeviceLink::Listener {
 public:
  /// Start-up, in an order that leaves the state directory as it was when any step fails
  /// (startup.hpp): the socket path, the state directory (if it exists) a writable directory
  /// not held by another nightskyd (asked read-only), the port opened, the state directory (created
  /// if missing), the control socket bound, the state directory locked; only then the session
  /// opened or resumed (its capture replayed). Any failure is a clear message with its exit status
  /// (docs/exit-codes.md); nothing is left running.
  static Expected<std::unique_ptr<Daemon>, StartupError> create(DaemonOptions opts);
  ~Daemon() override;
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Runs until SIGTERM/SIGINT; then writes the final records, stats.json and syncs. 0 on a
  /// clean stop. SIGHUP is logged with a status line and stats.json is rewritten at once; the
  /// night goes on (the configuration is not reloaded).
  int run();

 private:
  explicit Daemon(DaemonOptions opts);

  // ControlTarget (the control commands: control_commands.hpp)
  void status(std::function<void(const DaemonStatus&)> done) override;
  void watch_line(std::function<void(const DaemonWatch&)> done) override;
  void stats_document(StatsBuilder::Done done) override;
  std::string sessions_reply(const nlohmann::json& current) const override;
  std::uint64_t marks_in_session() const override { return marks_total_; }
  void write_mark(const std::string& text) override { emit_event(MarkEvent{text}); }
  Expected<NextSessionDirs, StartupError> begin_next_session() override;

  // RequestPort
  IoResult<UtcNs> send_request(std::span<const std::uint8_t> wire) override;
  bool reply_pending() const override;

  // DeviceLink::Listener
  void on_open(const std::string& path, const std::string& node,
               const std::string& description) override;
  void on_bytes(std::span<const std::uint8_t> bytes) override;  ///< an `rx` record
  void on_lost(const std::string& why) override;
  void on_read_done() override { service_engine(); }

  /// The one place a session starts: chosen and its capture opened by a SessionOpener
  /// (session_opener.hpp), a resumed one read first; then its first records.
  Expected<void, StartupError> start_session(bool new_session);
  /// A resumed session's capture read through the front (the back and the night boundary learn
  /// the night so far); false (logged) when it cannot be read: a new session is started instead.
  bool resume_read(const std::string& cap);
  /// A new session's front (the loop's) and back (handed to the stats builder).
  void begin_pipeline();
  void end_session();
  /// Through the night boundary (night_boundary.hpp), then write_record.
  void emit(CaptureRecord rec);
  void write_record(CaptureRecord rec);  ///< append to the capture and feed the pipeline
  void flush_held();                     ///< the night boundary's held records, to this session
  /// Why the next session starts: the night boundary's cut, or the `new-session` command.
  enum class NextSession { night_boundary, command };
  /// The one place a running daemon starts its next session: the current one closes and is
  /// queued for archiving, the next opens with the link's state (a new night: the clock state
  /// in force at the held request, and a PING; a command: the clock read now, and polling
  /// restarted) and the port's. The previous session's directory; an error stops the daemon
  /// with its exit status (logged).
  Expected<std::string, StartupError> next_session(NextSession cause);
  /// The night boundary's cut: next_session, and its capture receives the records that started
  /// it.
  void begin_new_night(double gap_s, std::optional<UtcNs> dusk);
  void collect_archives();                  ///< once a second: archives_, outcomes counted
  void emit_event(const CaptureEvent& ev);  ///< an `ev` record, appended and fed
  void service_engine();
  void rearm_engine_timer();
  void check_clock(bool force) { clock_.check(force, std::chrono::steady_clock::now()); }
  void check_silence();  ///< the tracker's silence, logged
  void on_hangup(const SignalEvent& s);
  void log_capture_loss();  ///< at stop: records the capture could not take, counted
  void housekeeping();      ///< once a second: device path, watch lines
  void write_stats();       ///< built off the loop, then published (publisher_)
  /// The background writer's outcomes: counted and logged by publisher_ (status reads them there).
  void collect_background();
  void watchdog_tick();
  DaemonStatsFacts stats_facts() const;
  /// The stats document of now, built off the loop by stats_builder_; `done` runs in the loop
  /// when it is ready, after every earlier request's (at once when nothing changed since the
  /// last one). file_text: with its stats.json text.
  void request_stats_document(bool file_text, StatsBuilder::Done done);
  /// Starts stats_builder_ (once) and watches its descriptor.
  Expected<void, StartupError> start_stats_builder();
  /// The status document of now without what the back holds (add_back_status).
  DaemonStatus status_document() const;
  /// The back's part of status (samples, clock segments), from the counts of the same instant.
  static void add_back_status(DaemonStatus& s, const BackCounts& c);
  /// The status document's parts: the front's link counters, the session, capture and socket
  /// (the device's, clock's and PPS's blocks are DeviceLink's and ClockWatch's own, the
  /// acquisition block acquisition_status()'s).
  void add_link_status(DaemonStatus& s) const;
  void add_output_status(DaemonStatus& s) const;
  /// A watch line's part of now: the loop's facts (t, acquiring, slots_missed).
  DaemonWatch watch_facts() const;
  /// The back's part of a watch line, from the counts of the same instant (asked in queue order:
  /// the first line for the `watch` command, the others in housekeeping()).
  static void add_back_watch(DaemonWatch& w, const BackCounts& c);

  /// Where the front's events go: the night boundary (once attached) and the back's queue.
  struct LoopSink final : FrontSink {
    explicit LoopSink(Daemon& daemon) : d(daemon) {}
    void on_sample(SampleEvent&& ev) override;
    void on_ident(const std::string& raw) override;
    void on_clock(const ClockState& c) override;
    void on_clock_step(UtcNs t, double step_s) override;
    void on_mark(UtcNs t, const std::string& text) override;
    void on_link_reset() override;
    Daemon& d;
  };

  DaemonOptions opts_;
  const Config& cfg_;
  std::unique_ptr<EventLoop> loop_;
  UniqueFd state_lock_;
  std::optional<DeviceLink> link_;  ///< the serial device (made with the loop)
  std::string ident_logged_;
  SessionDir session_;
  LoopSink front_sink_{*this};
  /// The session's front: the only LinkTracker and decode of the records written.
  std::unique_ptr<PipelineFront> front_;
  std::string ident_;              ///< the tracker's identification (the front's PING reply)
  std::uint64_t marks_total_ = 0;  ///< marks in this session's records fed so far
  bool night_observes_ = false;    ///< the boundary observes the front (not a resume's read)
  std::optional<CaptureWriter> capture_;
  RequestEngine engine_;
  KernelClockSource clock_src_;
  KernelTimeSource time_src_;
  /// Time tags, clock steps, the clock state and PPS (its `ev` records through emit_event).
  ClockWatch clock_{cfg_.clock, clock_src_, time_src_,
                    [this](const CaptureEvent& ev) { emit_event(ev); }};
  std::unique_ptr<ControlServer> control_;
  TimerId engine_timer_ = 0;
  std::unique_ptr<BackgroundWriter> writer_;  ///< fdatasync and stats.json, off the loop
  /// stats.json, the export and STATUS from each document; the writes' outcomes logged.
  StatsPublisher publisher_;
  std::uint64_t watchdog_progress_mark_ = 0;
  DaemonCounters counters_;
  SilenceMonitor silence_;
  std::unique_ptr<StatsBuilder> stats_builder_;  ///< the stats document, off the loop
  WatchId stats_watch_ = 0;
  /// The last document collected, and the state it is of (StatsBuilder::generation, facts).
  std::shared_ptr<const StatsDocument> stats_last_;
  std::uint64_t stats_last_generation_ = 0;
  DaemonStatsFacts stats_last_facts_;
  nsp::LinkCounters stats_last_link_;
  NightBoundary night_;
  bool splitting_ = false;  ///< begin_new_night's own records bypass the night boundary
  /// Finished sessions' captures, to the archiver once the background writer has nothing queued.
  std::unique_ptr<ArchiveScheduler> archives_;
  std::unique_ptr<SessionsIndex> sessions_index_;  ///< `sessions`, off the loop
  MarkDesk mark_desk_;  ///< `mark`: budget, rates, bounded text; refusals counted
  /// The control socket's commands (control_), asking this daemon for what they reply.
  ControlCommands commands_{*this, mark_desk_};
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  int exit_code_ = 0;
  bool stopping_ = false;  ///< the loop has ended: the port is closed by the stop, not lost
};

}  // namespace nightsky
