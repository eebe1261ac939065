// The stats document's one serialisation each way (stats_snapshot.hpp). Each block's keys are
// listed once (fields()), with the rule each key has (json_fields.hpp): the keys
// docs/stats-json-extensions.md added are read leniently, so that a document written before them
// still reads. Objects are nlohmann's (sorted keys), numbers are written with the type they have
// here, so a document read and written again is the same text.
#include "nightsky/stats/stats_snapshot.hpp"

#include "json_fields.hpp"

namespace nightsky {

namespace {

using json = nlohmann::json;

/// The stats document's rules (json_fields.hpp): a plain number read from null is NaN, the
/// inverse of nlohmann's writing a non-finite double as null.
struct StatsDoc {
  using Error = StatsDocumentError;
  static constexpr bool kNullNumberIsNaN = true;
};
using Writer = json_fields::Writer<StatsDoc>;
using Reader = json_fields::Reader<StatsDoc>;
constexpr const char* kWhat = "stats document";

template <class IO, class T>
void fields(IO& io, PerAxis<T>& a) {
  io("x", a.x);
  io("y", a.y);
  io("z", a.z);
}

template <class IO>
void fields(IO& io, RejectionCounts& r) {
  for (std::size_t i = 0; i < kRejectionCount; ++i) {
    const char* key = kRejectionNames[i].data();  // a literal: NUL-terminated
    if (static_cast<Rejection>(i) == Rejection::clock) {
      io.defaulted(key, r.n[i]);  // 0 in a document from before the clock rule
    } else {
      io(key, r.n[i]);
    }
  }
}

template <class IO>
void fields(IO& io, StatsSamples& s) {
  io("accepted", s.accepted);
  io("rejected", s.rejected);
}

template <class IO>
void fields(IO& io, StatsLink& l) {
  io("bad_frames", l.bad_frames);
  io.present("crc_errors", l.crc_errors);
  io.present("junk_runs", l.junk_runs);
  io.present("framing_errors", l.framing_errors);
  io.present("stray_frames", l.stray_frames);
  io.present("frames_ok", l.frames_ok);
  io.present("requests", l.requests);
  io.present("bytes_rx", l.bytes_rx);
  io.present("bytes_tx", l.bytes_tx);
  io.present("resets", l.resets);
}

template <class IO>
void fields(IO& io, StatsCorrections& c) {
  io("aberration", c.aberration);
  io.present("inertial_frame", c.inertial_frame);
  io.present("dut1_s", c.dut1_s);
  io.present("polar_motion_arcsec", c.polar_motion_arcsec);
}

template <class IO>
void fields(IO& io, StatsSeries& s) {
  io.nullable("mean", s.mean);
  io.nullable("rms", s.rms);
  io.nullable("std", s.std);
  io.nullable("three_sigma", s.three_sigma);
  io.nullable("max_abs", s.max_abs);
}

template <class IO>
void fields(IO& io, StatsAxisError& a) {
  fields(io, static_cast<StatsSeries&>(a));
  io.nullable_or_absent("n_eff", a.n_eff);
  io.nullable_or_absent("std_ci95", a.std_ci95);
}

template <class IO>
void fields(IO& io, StatsCrossBoresight& c) {
  io.nullable("rms", c.rms);
  io.nullable("three_sigma", c.three_sigma);
  io.nullable_or_absent("std", c.std);
  io.nullable_or_absent("n_eff", c.n_eff);
  io.nullable_or_absent("std_ci95", c.std_ci95);
}

template <class IO>
void fields(IO& io, StatsErrorBlock& e) {
  fields(io, static_cast<PerAxis<StatsAxisError>&>(e));
  io("cross_boresight", e.cross_boresight);
}

template <class IO>
void fields(IO& io, StatsAxisVerdict& a) {
  io("result", a.result);
  io.nullable("hours_to_conclusive", a.hours_to_conclusive);
  io.present("reason", a.reason);
}

template <class IO>
void fields(IO& io, StatsVerdict& v) {
  fields(io, static_cast<PerAxis<StatsAxisVerdict>&>(v));
  io("confidence", v.confidence);
  io("spec_1sigma_arcsec", v.spec_1sigma_arcsec);
  io("result", v.result);
  io("reasons", v.reasons);
}

template <class IO>
void fields(IO& io, StatsClassesAxis& a) {
  io.nullable("temporal_noise", a.temporal_noise);
  io.nullable("pixel_spatial", a.pixel_spatial);
  io.nullable("fov_spatial", a.fov_spatial);
  io.nullable("slow", a.slow);
  io("total", a.total);
  io.present("unresolved", a.unresolved);
}

template <class IO>
void fields(IO& io, StatsThermalAxis& a) {
  io("slope_arcsec_per_degC", a.slope_arcsec_per_degC);
  io("ci95", a.ci95);
  io.present("n_eff", a.n_eff);
}

template <class IO>
void fields(IO& io, StatsThermal& t) {
  fields(io, static_cast<PerAxis<StatsThermalAxis>&>(t));
  io("samples", t.samples);
  io.present("temperature_std_degC", t.temperature_std_degC);
}

template <class IO>
void fields(IO& io, StatsErrorClasses& c) {
  fields(io, static_cast<PerAxis<StatsClassesAxis>&>(c));
  io("tau_px_s", c.tau_px_s);
  io("tau_fov_s", c.tau_fov_s);
  io.present("bias", c.bias);
  io.defaulted("reasons", c.reasons);
  io.present_only("thermal", c.thermal);
}

template <class IO>
void fields(IO& io, StatsClassInterval& i) {
  io("ci95", i.ci95);
  io("significant", i.significant);
  io.nullable("upper_bound", i.upper_bound);
  io.present("detection_limit", i.detection_limit);
}

template <class IO>
void fields(IO& io, StatsClassesCiAxis& a) {
  io.nullable("temporal_noise", a.temporal_noise);
  io.nullable("pixel_spatial", a.pixel_spatial);
  io.nullable("fov_spatial", a.fov_spatial);
  io.nullable("slow", a.slow);
}

template <class IO>
void fields(IO& io, StatsEarthRate& e) {
  io.nullable("measured_rad_s", e.measured_rad_s);
  io("reference_rad_s", e.reference_rad_s);
  io.nullable("relative_error", e.relative_error);
  io.nullable_or_absent("slope_sigma_rad_s", e.slope_sigma_rad_s);
  io.present("check", e.check);
  io.present("reason", e.reason);
}

template <class IO>
void fields(IO& io, StatsAxis& a) {
  io.nullable("dec_std_arcsec", a.dec_std_arcsec);
  io.nullable("ra_rate_rad_s", a.ra_rate_rad_s);
}

template <class IO>
void fields(IO& io, StatsMeanOfAxes& m) {
  io("q_body_itrs", m.q_body_itrs);
  io("angle_from_wahba_arcsec", m.angle_from_wahba_arcsec);
}

template <class IO>
void fields(IO& io, StatsFixedFrame& f) {
  io.nullable("q_body_itrs", f.q_body_itrs);
  io.present("mean_of_axes", f.mean_of_axes);
}

template <class IO>
void fields(IO& io, StatsWindow& w) {
  io("seconds", w.seconds);
  io("samples", w.samples);
  io("error_arcsec", w.error_arcsec);
  io.nullable_or_absent("error_classes_arcsec", w.error_classes_arcsec);
  io.present("error_classes_reason", w.error_classes_reason);
  io.nullable_or_absent("error_classes_ci95_arcsec", w.error_classes_ci95_arcsec);
}

template <class IO>
void fields(IO& io, StatsAllan& a) {
  fields(io, static_cast<PerAxis<std::vector<double>>&>(a));
  io("tau_s", a.tau_s);
  io("differences", a.differences);
  io("terms", a.terms);
  io("estimator", a.estimator);
  // Empty in a document written before the intervals were.
  io.defaulted("ci95", a.ci95);
  io.defaulted("edf", a.edf);
  io.defaulted("noise_alpha", a.noise_alpha);
}

template <class IO>
void fields(IO& io, StatsClock& c) {
  io("events", c.events);
  io("unsynchronised_events", c.unsynchronised_events);
  io.nullable("worst_esterror_s", c.worst_esterror_s);
  io.nullable("synchronised", c.synchronised);
  io.nullable("esterror_s", c.esterror_s);
  io("max_error_s", c.max_error_s);
}

template <class IO>
void fields(IO& io, StatsMark& m) {
  io("utc", m.utc);
  io("t_ns", m.t_ns);
  io("text", m.text);
}

template <class IO>
void fields(IO& io, StatsConfig& c) {
  io("source", c.source);
  io("differs_from_capture", c.differs_from_capture);
}

template <class IO>
void fields(IO& io, StatsTracker& t) {
  io("ident", t.ident);
  io("quaternion_order", t.quaternion_order);
  io("quaternion_direction", t.quaternion_direction);
}

template <class IO>
void fields(IO& io, StatsClockSegment& s) {
  io("index", s.index);
  io.nullable("step_before_s", s.step_before_s);
  io.nullable("began_utc", s.began_utc);
  io("samples", s.samples);
  io.nullable("first_utc", s.first_utc);
  io.nullable("last_utc", s.last_utc);
  io.nullable("span_s", s.span_s);
  io("error_arcsec", s.error_arcsec);
  io("verdict", s.verdict);
}

template <class IO>
void fields(IO& io, StatsClockSegments& s) {
  io("steps", s.steps);
  io("headline", s.headline);
  io("headline_rule", s.headline_rule);
  io("segments", s.segments);
  io("segments_not_listed", s.segments_not_listed);
}

template <class IO>
void fields(IO& io, StatsDaemon& d) {
  io("reconnects", d.reconnects);
  io("device_losses", d.device_losses);
  io("polls_sent", d.polls_sent);
  io("slots_missed", d.slots_missed);
  io("session", d.session);
  io.present("capture_dropped_records", d.capture_dropped_records);
  io.present("capture_write_errors", d.capture_write_errors);
  io.present("device_open", d.device_open);
}

/// The document's keys, in the order they are read (the first bad key is the one reported).
template <class IO>
void fields(IO& io, StatsSnapshot& s) {
  io.constant("schema", s.schema, "nightsky-stats/1");
  io("source", s.source);
  io("samples", s.samples);
  io("link", s.link);
  io.nullable("first_utc", s.first_utc);
  io.nullable("last_utc", s.last_utc);
  io.nullable("span_s", s.span_s);
  io("corrections", s.corrections);
  io("error_arcsec", s.error_arcsec);
  io.present("verdict", s.verdict);
  io.nullable_or_absent("error_classes_arcsec", s.error_classes_arcsec);
  io.nullable_or_absent("error_classes_ci95_arcsec", s.error_classes_ci95_arcsec);
  io("axis_angle_arcsec", s.axis_angle_arcsec);
  io("earth_rate", s.earth_rate);
  io("axes", s.axes);
  io("fixed_frame", s.fixed_frame);
  io("windows", s.windows);
  io.present("allan_deviation_arcsec", s.allan_deviation_arcsec);
  io.present("clock", s.clock);
  io.present("marks", s.marks);
  io.present("marks_total", s.marks_total);
  io.present("marks_dropped", s.marks_dropped);
  // Written beside the marks only (null: none dropped).
  if (!IO::writing || s.marks) io.nullable_or_absent("marks_dropped_utc", s.marks_dropped_utc);
  io.present("config", s.config);
  io.present("tracker", s.tracker);
  io.present("clock_segments", s.clock_segments);
  io.present("daemon", s.daemon);
}

}  // namespace

json to_json(const StatsDaemon& d) {
  return Writer::put(d);
}

json to_json(const StatsVerdict& v) {
  return Writer::put(v);
}

json to_json(const StatsClockSegment& s) {
  return Writer::put(s);
}

json to_json(const StatsClockSegments& s) {
  return Writer::put(s);
}

json to_json(const StatsSnapshot& s) {
  return Writer::put(s);
}

StatsClockSegments clock_segments_from_json(const json& v) {
  StatsClockSegments s;
  Reader r(v, "clock_segments", kWhat);
  fields(r, s);
  return s;
}

StatsSnapshot stats_from_json(const json& j) {
  StatsSnapshot s;
  Reader r(j, "", kWhat);
  fields(r, s);
  return s;
}

}  // namespace nightsky
