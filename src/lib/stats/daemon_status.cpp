// The status reply's one serialisation each way (daemon_status.hpp). Each block's keys are listed
// once (fields()), and walked by a Writer (to_json) or a Reader (status_from_json), so the two
// directions cannot disagree about a key.
#include "nightsky/stats/daemon_status.hpp"

#include "json_fields.hpp"

namespace nightsky {

namespace {

using json = nlohmann::json;

/// The status reply's rules (json_fields.hpp): a number is never read from null.
struct StatusDoc {
  using Error = DaemonStatusError;
  static constexpr bool kNullNumberIsNaN = false;
};
using Writer = json_fields::Writer<StatusDoc>;
using Reader = json_fields::Reader<StatusDoc>;

// Every block's keys, in one place (json_fields.hpp: the rule of each key). Writer walks a const
// value through the same (non-const) signature: it only reads the members.
template <class IO>
void fields(IO& io, StatusDevice& d);
template <class IO>
void fields(IO& io, StatusLink& l);
template <class IO>
void fields(IO& io, StatusAcquisition& a);
template <class IO>
void fields(IO& io, StatusSignals& s);
template <class IO>
void fields(IO& io, StatusSamples& s);
template <class IO>
void fields(IO& io, StatusClock& c);
template <class IO>
void fields(IO& io, StatusPps& p);
template <class IO>
void fields(IO& io, StatusSession& s);
template <class IO>
void fields(IO& io, StatusCapture& c);
template <class IO>
void fields(IO& io, StatusSessionsIndex& s);
template <class IO>
void fields(IO& io, StatusSocket& s);
template <class IO>
void fields(IO& io, DaemonStatus& s);
template <class IO>
void fields(IO& io, WatchLastSample& l);
template <class IO>
void fields(IO& io, DaemonWatch& w);

template <class IO>
void fields(IO& io, StatusDevice& d) {
  io("path", d.path);
  io("open", d.open);
  io("node", d.node);
  io("description", d.description);
  io("identification", d.identification);
  io("reconnects", d.reconnects);
  io("losses", d.losses);
  io("open_failures", d.open_failures);
}

template <class IO>
void fields(IO& io, StatusLink& l) {
  io("requests", l.requests);
  io("replies", l.replies);
  io("bad_frames", l.bad_frames);
  io("crc_errors", l.crc_errors);
  io("frames_ok", l.frames_ok);
  io("bytes_rx", l.bytes_rx);
  io("bytes_tx", l.bytes_tx);
  io("solutions", l.solutions);
  io("nacks", l.nacks);
  io("timeouts", l.timeouts);
  io("crc_rejections", l.crc_rejections);
}

template <class IO>
void fields(IO& io, StatusAcquisition& a) {
  io("phase", a.phase);
  io("poll_interval_s", a.poll_interval_s);
  io("polls_sent", a.polls_sent);
  io("slots_missed", a.slots_missed);
  io("requests_sent", a.requests_sent);
  io("timeouts_waited", a.timeouts_waited);
  io("send_errors", a.send_errors);
  io.nullable("last_reply_latency_s", a.last_reply_latency_s);
  io.nullable("last_reply_age_s", a.last_reply_age_s);
  io.nullable("tracker_silent_s", a.tracker_silent_s);
  io("tracker_silent", a.tracker_silent);
  io("host_stalls", a.host_stalls);
  io("longest_host_stall_s", a.longest_host_stall_s);
  io("silence_warnings", a.silence_warnings);
  io("silence_warning_s", a.silence_warning_s);
}

template <class IO>
void fields(IO& io, StatusSignals& s) {
  io("hangups", s.hangups);
}

template <class IO>
void fields(IO& io, StatusSamples& s) {
  io("accepted", s.accepted);
  io("current_segment_accepted", s.current_segment_accepted);
}

template <class IO>
void fields(IO& io, StatusClock& c) {
  io.present("synchronised", c.synchronised);
  io.nullable("ok", c.ok);
  io.present("state", c.state);
  io.present("esterror_s", c.esterror_s);
  io.present("maxerror_s", c.maxerror_s);
  io.present("offset_s", c.offset_s);
  io.present("frequency_ppm", c.frequency_ppm);
  io.present("events_written", c.events_written);
  io("read_errors", c.read_errors);
  io("steps", c.steps);
  io("step_threshold_s", c.step_threshold_s);
  io.nullable("last_step_s", c.last_step_s);
  io.nullable("last_step_utc", c.last_step_utc);
  io("segments", c.segments);
  io("headline_segment", c.headline_segment);
}

template <class IO>
void fields(IO& io, StatusPps& p) {
  io("device", p.device);
  io("open", p.open);
  io("error", p.error);
  io.nullable("sequence", p.sequence);
  io.nullable("offset_s", p.offset_s);
  io.nullable("assert_utc", p.assert_utc);
}

template <class IO>
void fields(IO& io, StatusSession& s) {
  io("dir", s.dir);
  io("resumed", s.resumed);
  io("stats_writes", s.stats_writes);
  io("stats_write_errors", s.stats_write_errors);
  io("new_nights", s.new_nights);
  io("archives_done", s.archives_done);
  io("archive_failures", s.archive_failures);
  io("archives_pending", s.archives_pending);
}

template <class IO>
void fields(IO& io, StatusCapture& c) {
  io("path", c.path);
  io("ok", c.ok);
  io("backlog_bytes", c.backlog_bytes);
  io("last_errno", c.last_errno);
  io("records", c.records);
  io("bytes_written", c.bytes_written);
  io("write_errors", c.write_errors);
  io("dropped_records", c.dropped_records);
  io("syncs", c.syncs);
  io("sync_errors", c.sync_errors);
}

template <class IO>
void fields(IO& io, StatusSessionsIndex& s) {
  io("scans", s.scans);
  io("stats_reads", s.stats_reads);
}

template <class IO>
void fields(IO& io, StatusSocket& s) {
  io("path", s.path);
  io("clients", s.clients);
  io("watchers", s.watchers);
  io("requests", s.requests);
  io("error_replies", s.error_replies);
  io("dropped_slow", s.dropped_slow);
  io("dropped_stalled", s.dropped_stalled);
  io("rejected_too_many", s.rejected_too_many);
  io("rejected_reserved", s.rejected_reserved);
  io("oversize_replies", s.oversize_replies);
  io("marks_refused_rate", s.marks_refused_rate);
  io("marks_refused_budget", s.marks_refused_budget);
  io.present("sessions_index", s.sessions_index);
}

template <class IO>
void fields(IO& io, DaemonStatus& s) {
  io("version", s.version);
  io("pid", s.pid);
  io("uptime_s", s.uptime_s);
  io("device", s.device);
  io("link", s.link);
  io("acquisition", s.acquisition);
  io("signals", s.signals);
  io("samples", s.samples);
  io("clock", s.clock);
  io.nullable("pps", s.pps);
  io("session", s.session);
  io.present("capture", s.capture);
  io.present("socket", s.socket);
}

template <class IO>
void fields(IO& io, WatchLastSample& l) {
  io("t", l.t);
  io("result", l.result);
  io("error_arcsec", l.error_arcsec);
}

template <class IO>
void fields(IO& io, DaemonWatch& w) {
  io("t", w.t);
  io("accepted", w.accepted);
  io("rejected", w.rejected);
  io.nullable("cross_boresight_rms_arcsec", w.cross_boresight_rms_arcsec);
  io.nullable("z_std_arcsec", w.z_std_arcsec);
  io("verdict", w.verdict);
  io("acquiring", w.acquiring);
  io("slots_missed", w.slots_missed);
  io.nullable("last_sample", w.last_sample);
}

}  // namespace

json to_json(const DaemonStatus& s) {
  json j = Writer::put(s);
  j["class"] = "status";
  return j;
}

DaemonStatus status_from_json(const json& j) {
  DaemonStatus s;
  Reader r(j, "", "status document");
  fields(r, s);
  return s;
}

json to_json(const DaemonWatch& w) {
  json j = Writer::put(w);
  j["class"] = "watch";
  return j;
}

DaemonWatch watch_from_json(const json& j) {
  DaemonWatch w;
  Reader r(j, "", "watch line");
  fields(r, w);
  return w;
}

}  // namespace nightsky
