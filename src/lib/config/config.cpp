// Configuration from TOML. Every key is described once, in key_specs() below (a table per group
// of sections): its section, name and how it is read. Reading never stops at the first problem:
// syntax aside, every unknown key, wrong type and out-of-range value is collected, then all are
// thrown together in one ConfigError, each line naming the full key (and, from a file, where it
// is). The acquisition daemon's ranges are its module's (acquisition/acquisition_config.hpp).
#include "nightsky/config/config.hpp"
#include "nightsky/core/errno_text.hpp"
#include "nightsky/protocol/temperature.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace nightsky {

namespace {

// One problem, before formatting. `line` is 0 when the value did not come from the text.
struct Problem {
  std::string key;
  std::string message;
  std::uint32_t line = 0;
  std::uint32_t column = 0;
};

std::string join_lines(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& p : v) {
    if (!s.empty()) s += '\n';
    s += p;
  }
  return s;
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

// ---- readers: each returns an error text, or nothing when the value was stored -------------

using Apply = std::function<std::optional<std::string>(const toml::node&, Config&)>;
/// Writes the key's current value into its section's table (to_toml, config_differences).
using Write = std::function<void(const Config&, toml::table&, const std::string&)>;
struct Accessor {
  Apply apply;
  Write write;
};

/// The field of a const Config: the accessors return a mutable reference, only read here.
template <class Field>
decltype(auto) read(Field field, const Config& c) {
  return field(const_cast<Config&>(c));
}

constexpr std::int64_t kMaxInt = std::numeric_limits<std::int64_t>::max();

std::optional<double> number_of(const toml::node& n) {
  if (const auto* f = n.as_floating_point()) return f->get();
  // An integer is a fine way to write a float ("poll_interval_s = 1").
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  return std::nullopt;
}

/// The reader of real() and optional_real(): a finite number into `field`.
template <class Field>
Apply finite_number_into(Field field) {
  return [field](const toml::node& n, Config& c) -> std::optional<std::string> {
    const auto v = number_of(n);
    if (!v) return "must be a number, not " + type_name(n);
    if (!std::isfinite(*v)) return "must be a finite number";
    field(c) = *v;
    return std::nullopt;
  };
}

template <class Field>
Accessor real(Field field) {
  return {finite_number_into(field),
          [field](const Config& c, toml::table& t, const std::string& k) {
            t.insert_or_assign(k, static_cast<double>(read(field, c)));
          }};
}

// Integers are range-checked while reading, because an out-of-range value cannot even be
// stored in the field (a host address is a byte). TOML hex (0x2F), octal and binary literals
// are integers like any other.
template <class T, class Field>
Accessor integer(Field field, std::int64_t lo, std::int64_t hi) {
  return {[field, lo, hi](const toml::node& n, Config& c) -> std::optional<std::string> {
            const auto* i = n.as_integer();
            if (i == nullptr) return "must be an integer, not " + type_name(n);
            const std::int64_t v = i->get();
            if (v < lo && lo == 0 && hi == kMaxInt) {
              return "must be a non-negative integer (got " + std::to_string(v) + ")";
            }
            if (v < lo || v > hi) {
              return "must be between " + std::to_string(lo) + " and " + std::to_string(hi) +
                     " (got " + std::to_string(v) + ")";
            }
            field(c) = static_cast<T>(v);
            return std::nullopt;
          },
          [field](const Config& c, toml::table& t, const std::string& k) {
            t.insert_or_assign(k, static_cast<std::int64_t>(read(field, c)));
          }};
}

template <class Field>
Accessor boolean(Field field) {
  return {[field](const toml::node& n, Config& c) -> std::optional<std::string> {
            const auto* b = n.as_boolean();
            if (b == nullptr) return "must be true or false, not " + type_name(n);
            field(c) = b->get();
            return std::nullopt;
          },
          [field](const Config& c, toml::table& t, const std::string& k) {
            t.insert_or_assign(k, static_cast<bool>(read(field, c)));
          }};
}

template <class Field>
Accessor text(Field field) {
  return {[field](const toml::node& n, Config& c) -> std::optional<std::string> {
            const auto* s = n.as_string();
            if (s == nullptr) return "must be a string, not " + type_name(n);
            field(c) = s->get();
            return std::nullopt;
          },
          [field](const Config& c, toml::table& t, const std::string& k) {
            t.insert_or_assign(k, std::string(read(field, c)));
          }};
}

template <class Parse, class Field>
Accessor choice(Parse parse, Field field, std::string allowed) {
  return {[parse, field, allowed](const toml::node& n, Config& c) -> std::optional<std::string> {
            const auto* s = n.as_string();
            if (s == nullptr) return "must be one of " + allowed + ", not " + type_name(n);
            const auto v = parse(s->get());
            if (!v) return "must be one of " + allowed + " (got \"" + s->get() + "\")";
            field(c) = *v;
            return std::nullopt;
          },
          [field](const Config& c, toml::table& t, const std::string& k) {
            t.insert_or_assign(k, std::string(to_string(read(field, c))));
          }};
}

// An optional number: absent from the file = unset, and then absent from to_toml too.
template <class Field>
Accessor optional_real(Field field) {
  return {finite_number_into(field),
          [field](const Config& c, toml::table& t, const std::string& k) {
            if (const std::optional<double>& v = read(field, c)) t.insert_or_assign(k, *v);
          }};
}

template <class Field>
Accessor reals(Field field) {
  return {[field](const toml::node& n, Config& c) -> std::optional<std::string> {
            const auto* a = n.as_array();
            if (a == nullptr) return "must be an array of numbers, not " + type_name(n);
            std::vector<double> out;
            for (const toml::node& e : *a) {
              const auto v = number_of(e);
              if (!v)
                return "must be an array of numbers; element " + std::to_string(out.size() + 1) +
                       " is " + type_name(e);
              if (!std::isfinite(*v)) return "must hold finite numbers";
              out.push_back(*v);
            }
            field(c) = std::move(out);
            return std::nullopt;
          },
          [field](const Config& c, toml::table& t, const std::string& k) {
            toml::array a;
            for (double v : read(field, c)) a.push_back(v);
            t.insert_or_assign(k, std::move(a));
          }};
}

struct KeySpec {
  std::string_view section;
  std::string_view name;
  Accessor access;
};

constexpr std::int64_t kU8 = 0xFF;
constexpr std::int64_t kU24 = 0xFF'FFFF;
constexpr std::int64_t kU32 = 0xFFFF'FFFF;
constexpr std::int64_t kMaxSize = kMaxInt;  // sizes: range-checked in check_ranges
constexpr std::int64_t kNsPerS = 1'000'000'000;

// [earth] and [estimator].
std::vector<KeySpec> earth_and_estimator_keys() {
  return {
      {"earth", "dut1_s", real([](Config& c) -> double& { return c.earth.dut1_s; })},
      {"earth", "xp_arcsec", real([](Config& c) -> double& { return c.earth.xp_arcsec; })},
      {"earth", "yp_arcsec", real([](Config& c) -> double& { return c.earth.yp_arcsec; })},
      {"earth", "bpn_node_interval_s",
       real([](Config& c) -> double& { return c.earth.bpn_node_interval_s; })},

      {"estimator", "aberration",
       choice([](const std::string& s) { return parse_aberration_mode(s); },
              [](Config& c) -> AberrationMode& { return c.estimator.aberration; },
              "\"annual\", \"none\"")},
      {"estimator", "outlier_gate_arcsec",
       real([](Config& c) -> double& { return c.estimator.outlier_gate_arcsec; })},
      {"estimator", "startup_samples",
       integer<std::size_t>([](Config& c) -> std::size_t& { return c.estimator.startup_samples; },
                            1, 10'000)},
      {"estimator", "windows_s",
       reals([](Config& c) -> std::vector<double>& { return c.estimator.windows_s; })},
      {"estimator", "earth_rate_tolerance",
       real([](Config& c) -> double& { return c.estimator.earth_rate_tolerance; })},
  };
}

// [tracker]: the sensor, its quaternion convention and its temperature readings.
std::vector<KeySpec> tracker_keys() {
  return {
      {"tracker", "pixel_scale_arcsec",
       real([](Config& c) -> double& { return c.estimator.pixel_scale_arcsec; })},
      {"tracker", "fov_deg", real([](Config& c) -> double& { return c.estimator.fov_deg; })},
      {"tracker", "quaternion_order",
       choice([](const std::string& s) { return parse_quat_order(s); },
              [](Config& c) -> QuatOrder& { return c.tracker.convention.order; },
              "\"scalar-first\", \"scalar-last\"")},
      {"tracker", "quaternion_direction",
       choice([](const std::string& s) { return parse_quat_direction(s); },
              [](Config& c) -> QuatDirection& { return c.tracker.convention.direction; },
              "\"inertial-to-body\", \"body-to-inertial\"")},
      {"tracker", "inertial_frame",
       choice([](const std::string& s) { return parse_inertial_frame(s); },
              [](Config& c) -> InertialFrame& { return c.tracker.convention.frame; },
              "\"gcrs\", \"j2000\"")},

      {"tracker", "detector_temp_formula",
       choice([](const std::string& s) { return nsp::parse_temp_formula(s); },
              [](Config& c) -> nsp::TempFormula& { return c.tracker.detector_temp.formula; },
              "\"linear\", \"cosmos\"")},
      {"tracker", "detector_temp_scale_degC_per_count",
       real([](Config& c) -> double& { return c.tracker.detector_temp.scale_degC_per_count; })},
      {"tracker", "detector_temp_offset_degC",
       real([](Config& c) -> double& { return c.tracker.detector_temp.offset_degC; })},
      {"tracker", "processor_temp_formula",
       choice([](const std::string& s) { return nsp::parse_temp_formula(s); },
              [](Config& c) -> nsp::TempFormula& { return c.tracker.processor_temp.formula; },
              "\"linear\", \"cosmos\"")},
      {"tracker", "processor_temp_scale_degC_per_count",
       real([](Config& c) -> double& { return c.tracker.processor_temp.scale_degC_per_count; })},
      {"tracker", "processor_temp_offset_degC",
       real([](Config& c) -> double& { return c.tracker.processor_temp.offset_degC; })},
  };
}

// [protocol]: addresses, selection and the reply layout.
std::vector<KeySpec> protocol_keys() {
  return {
      {"protocol", "host_address",
       integer<std::uint8_t>(
           [](Config& c) -> std::uint8_t& { return c.tracker.protocol.host_address; }, 0, kU8)},
      {"protocol", "tracker_address",
       integer<std::uint8_t>(
           [](Config& c) -> std::uint8_t& { return c.tracker.protocol.tracker_address; }, 0, kU8)},
      {"protocol", "go_flags",
       integer<std::uint8_t>([](Config& c) -> std::uint8_t& { return c.tracker.protocol.go_flags; },
                             0, kU8)},
      {"protocol", "selection",
       integer<std::uint32_t>(
           [](Config& c) -> std::uint32_t& { return c.tracker.protocol.selection; }, 0, kU24)},
      {"protocol", "valid_mask",
       integer<std::uint32_t>(
           [](Config& c) -> std::uint32_t& { return c.tracker.protocol.valid_mask; }, 0, kU32)},
      {"protocol", "init_address",
       integer<std::uint32_t>(
           [](Config& c) -> std::uint32_t& { return c.tracker.protocol.init_address; }, 0, kU32)},
      {"protocol", "max_data_bytes",
       integer<std::size_t>(
           [](Config& c) -> std::size_t& { return c.tracker.protocol.max_data_bytes; }, 16,
           65'536)},
      {"protocol", "latency_ns",
       integer<std::int64_t>(
           [](Config& c) -> std::int64_t& { return c.tracker.protocol.latency_ns; }, -kNsPerS,
           kNsPerS)},

      {"protocol", "image_base_offset",
       integer<int>([](Config& c) -> int& { return c.tracker.protocol.image_base_offset; }, -64,
                    64)},
      {"protocol", "init_to_ping_delay_ms",
       real([](Config& c) -> double& { return c.tracker.protocol.init_to_ping_delay_ms; })},
  };
}

// [acquisition], [daemon] and [session]: the acquisition daemon's (nightsky/acquisition).
std::vector<KeySpec> acquisition_keys() {
  return {
      {"acquisition", "device",
       text([](Config& c) -> std::string& { return c.acquisition.device; })},
      {"acquisition", "baud",
       integer<int>([](Config& c) -> int& { return c.acquisition.baud; }, 0, 4'000'000)},
      {"acquisition", "poll_interval_s",
       real([](Config& c) -> double& { return c.acquisition.poll_interval_s; })},
      {"acquisition", "reply_timeout_s",
       real([](Config& c) -> double& { return c.acquisition.reply_timeout_s; })},
      {"acquisition", "send_init",
       boolean([](Config& c) -> bool& { return c.acquisition.send_init; })},
      {"acquisition", "silence_warning_s",
       real([](Config& c) -> double& { return c.acquisition.silence_warning_s; })},
      {"acquisition", "align_to_utc",
       boolean([](Config& c) -> bool& { return c.acquisition.align_to_utc; })},

      {"daemon", "state_dir", text([](Config& c) -> std::string& { return c.daemon.state_dir; })},
      {"daemon", "socket", text([](Config& c) -> std::string& { return c.daemon.socket; })},
      {"daemon", "fsync_interval_s",
       real([](Config& c) -> double& { return c.daemon.fsync_interval_s; })},
      {"daemon", "stats_interval_s",
       real([](Config& c) -> double& { return c.daemon.stats_interval_s; })},
      {"daemon", "max_clients",
       integer<std::size_t>([](Config& c) -> std::size_t& { return c.daemon.max_clients; }, 0,
                            kMaxSize)},
      {"daemon", "max_request_bytes",
       integer<std::size_t>([](Config& c) -> std::size_t& { return c.daemon.max_request_bytes; }, 0,
                            kMaxSize)},
      {"daemon", "client_queue_bytes",
       integer<std::size_t>([](Config& c) -> std::size_t& { return c.daemon.client_queue_bytes; },
                            0, kMaxSize)},
      {"daemon", "client_idle_timeout_s",
       real([](Config& c) -> double& { return c.daemon.client_idle_timeout_s; })},
      {"daemon", "mark_burst", real([](Config& c) -> double& { return c.daemon.mark_burst; })},
      {"daemon", "mark_rate_hz", real([](Config& c) -> double& { return c.daemon.mark_rate_hz; })},
      {"daemon", "mark_total_burst",
       real([](Config& c) -> double& { return c.daemon.mark_total_burst; })},
      {"daemon", "mark_total_rate_hz",
       real([](Config& c) -> double& { return c.daemon.mark_total_rate_hz; })},
      {"daemon", "max_marks_per_session",
       integer<std::size_t>(
           [](Config& c) -> std::size_t& { return c.daemon.max_marks_per_session; }, 0, kMaxSize)},

      {"session", "new_night_after_gap_s",
       real([](Config& c) -> double& { return c.session.new_night_after_gap_s; })},
      {"session", "new_night_at_sun_altitude_deg",
       optional_real([](Config& c) -> std::optional<double>& {
         return c.session.new_night_at_sun_altitude_deg;
       })},
  };
}

// [site], [clock], [export] and [spec].
std::vector<KeySpec> site_clock_export_spec_keys() {
  return {
      {"site", "latitude_deg",
       optional_real([](Config& c) -> std::optional<double>& { return c.site.latitude_deg; })},
      {"site", "longitude_deg",
       optional_real([](Config& c) -> std::optional<double>& { return c.site.longitude_deg; })},

      {"clock", "check_interval_s",
       real([](Config& c) -> double& { return c.clock.check_interval_s; })},
      {"clock", "max_error_s", real([](Config& c) -> double& { return c.clock.max_error_s; })},
      {"clock", "step_threshold_s",
       real([](Config& c) -> double& { return c.clock.step_threshold_s; })},
      {"clock", "require_sync", boolean([](Config& c) -> bool& { return c.clock.require_sync; })},
      {"clock", "pps_device", text([](Config& c) -> std::string& { return c.clock.pps_device; })},

      {"export", "prometheus_textfile",
       text([](Config& c) -> std::string& { return c.exports.prometheus_textfile; })},

      {"spec", "cross_boresight_1sigma_arcsec",
       real([](Config& c) -> double& { return c.spec.cross_boresight_1sigma_arcsec; })},
      {"spec", "boresight_1sigma_arcsec",
       real([](Config& c) -> double& { return c.spec.boresight_1sigma_arcsec; })},
  };
}

// The one list of keys, by section (to_toml writes them in this order). A key missing here is
// "unknown"; nightsky.toml must name them all.
const std::vector<KeySpec>& key_specs() {
  static const std::vector<KeySpec> specs = [] {
    std::vector<KeySpec> all;
    for (const auto& part : {earth_and_estimator_keys(), tracker_keys(), protocol_keys(),
                             acquisition_keys(), site_clock_export_spec_keys()})
      all.insert(all.end(), part.begin(), part.end());
    return all;
  }();
  return specs;
}

// ---- ranges of a whole configuration (each section's, collected by check_ranges) -----------

void positive(const SettingProblem& bad, const char* key, double v) {
  if (!(v > 0.0)) bad(key, "must be > 0 (got " + setting_number(v) + ")");
}

// [earth]: the Earth-orientation parameters.
void check_earth(const Config& c, const SettingProblem& bad) {
  // UT1 - UTC is kept within 0.9 s by leap seconds (IERS): anything else is a typo.
  if (!(std::abs(c.earth.dut1_s) < 0.9)) {
    bad("earth.dut1_s", "must satisfy |dut1| < 0.9 s (got " + setting_number(c.earth.dut1_s) + ")");
  }
  // Polar motion stays within about 0.6 arcsec of the pole (IERS EOP C04); 1 arcsec is generous.
  if (!(std::abs(c.earth.xp_arcsec) <= 1.0)) {
    bad("earth.xp_arcsec",
        "must satisfy |xp| <= 1 arcsec (got " + setting_number(c.earth.xp_arcsec) + ")");
  }
  if (!(std::abs(c.earth.yp_arcsec) <= 1.0)) {
    bad("earth.yp_arcsec",
        "must satisfy |yp| <= 1 arcsec (got " + setting_number(c.earth.yp_arcsec) + ")");
  }
  if (!(c.earth.bpn_node_interval_s > 0.0 && c.earth.bpn_node_interval_s <= 86400.0)) {
    bad("earth.bpn_node_interval_s",
        "must be > 0 and <= 86400 s (got " + setting_number(c.earth.bpn_node_interval_s) + ")");
  }
}

// [estimator] and the sensor geometry of [tracker].
void check_estimator(const Config& c, const SettingProblem& bad) {
  positive(bad, "estimator.outlier_gate_arcsec", c.estimator.outlier_gate_arcsec);
  if (c.estimator.startup_samples < 1 || c.estimator.startup_samples > 10'000) {
    bad("estimator.startup_samples",
        "must be between 1 and 10000 (got " + std::to_string(c.estimator.startup_samples) + ")");
  }
  if (c.estimator.windows_s.empty()) {
    bad("estimator.windows_s", "must list at least one window");
  } else {
    std::set<double> seen;
    for (std::size_t i = 0; i < c.estimator.windows_s.size(); ++i) {
      const double w = c.estimator.windows_s[i];
      if (!(w > 0.0 && w <= 1e7)) {
        bad("estimator.windows_s", "element " + std::to_string(i + 1) +
                                       " must be > 0 and at most 1e7 s (got " + setting_number(w) +
                                       ")");
      } else if (!seen.insert(w).second) {
        bad("estimator.windows_s", "window " + setting_number(w) + " s is listed twice");
      }
    }
  }
  if (!(c.estimator.earth_rate_tolerance > 0.0 && c.estimator.earth_rate_tolerance < 1.0)) {
    bad("estimator.earth_rate_tolerance", "must be > 0 and < 1 (relative; got " +
                                              setting_number(c.estimator.earth_rate_tolerance) +
                                              ")");
  }

  if (!(c.estimator.pixel_scale_arcsec > 0.0 && c.estimator.pixel_scale_arcsec <= 3600.0)) {
    bad("tracker.pixel_scale_arcsec", "must be > 0 and <= 3600 arcsec (got " +
                                          setting_number(c.estimator.pixel_scale_arcsec) + ")");
  }
  if (!(c.estimator.fov_deg > 0.0 && c.estimator.fov_deg <= 90.0)) {
    bad("tracker.fov_deg",
        "must be > 0 and <= 90 deg (got " + setting_number(c.estimator.fov_deg) + ")");
  }
}

// [protocol] and the temperature readings of [tracker].
void check_protocol(const Config& c, const SettingProblem& bad) {
  if (c.tracker.protocol.host_address == c.tracker.protocol.tracker_address) {
    bad("protocol.host_address", "must differ from protocol.tracker_address (both " +
                                     std::to_string(c.tracker.protocol.host_address) + ")");
  }
  if (c.tracker.protocol.selection > static_cast<std::uint32_t>(kU24)) {
    bad("protocol.selection", "must fit in 24 bits");
  }
  if (c.tracker.protocol.max_data_bytes < 16 || c.tracker.protocol.max_data_bytes > 65'536) {
    bad("protocol.max_data_bytes", "must be between 16 and 65536 (got " +
                                       std::to_string(c.tracker.protocol.max_data_bytes) + ")");
  }
  if (!(c.tracker.protocol.init_to_ping_delay_ms >= 0.0 &&
        c.tracker.protocol.init_to_ping_delay_ms <= 10'000.0)) {
    bad("protocol.init_to_ping_delay_ms",
        "must be between 0 and 10000 ms (got " +
            setting_number(c.tracker.protocol.init_to_ping_delay_ms) + ")");
  }
  if (c.tracker.detector_temp.scale_degC_per_count == 0.0) {
    bad("tracker.detector_temp_scale_degC_per_count", "must not be 0");
  }
  if (c.tracker.processor_temp.scale_degC_per_count == 0.0) {
    bad("tracker.processor_temp_scale_degC_per_count", "must not be 0");
  }
  if (c.tracker.protocol.latency_ns < -kNsPerS || c.tracker.protocol.latency_ns > kNsPerS) {
    bad("protocol.latency_ns",
        "must be within +-1 s (got " + std::to_string(c.tracker.protocol.latency_ns) + " ns)");
  }
}

// [site] and [export].
void check_site_and_export(const Config& c, const SettingProblem& bad) {
  if (const auto& v = c.site.latitude_deg; v && !(*v >= -90.0 && *v <= 90.0)) {
    bad("site.latitude_deg", "must be between -90 and 90 deg (got " + setting_number(*v) + ")");
  }
  if (const auto& v = c.site.longitude_deg; v && !(*v >= -180.0 && *v <= 360.0)) {
    bad("site.longitude_deg",
        "must be between -180 and 360 deg, east + (got " + setting_number(*v) + ")");
  }

  if (const std::string& p = c.exports.prometheus_textfile;
      !p.empty() && (p.size() <= 5 || p.compare(p.size() - 5, 5, ".prom") != 0)) {
    bad("export.prometheus_textfile",
        "must name a file ending in .prom (node-exporter's textfile collector reads only *.prom; "
        "got '" +
            p + "')");
  }
}

// [clock] and [spec].
void check_clock_and_spec(const Config& c, const SettingProblem& bad) {
  check_seconds(bad, "clock.check_interval_s", c.clock.check_interval_s, 0.1, 3600.0);
  if (!(c.clock.max_error_s > 0.0 && c.clock.max_error_s <= 86400.0)) {
    bad("clock.max_error_s",
        "must be > 0 and at most 86400 s (got " + setting_number(c.clock.max_error_s) + ")");
  }
  if (!(c.clock.step_threshold_s >= 1e-3 && c.clock.step_threshold_s <= 3600.0)) {
    bad("clock.step_threshold_s",
        "must be between 0.001 and 3600 s (a change of the wall clock against the monotonic "
        "clock above it is a clock step; got " +
            setting_number(c.clock.step_threshold_s) + ")");
  }

  positive(bad, "spec.cross_boresight_1sigma_arcsec", c.spec.cross_boresight_1sigma_arcsec);
  positive(bad, "spec.boresight_1sigma_arcsec", c.spec.boresight_1sigma_arcsec);
}

void check_ranges(const Config& c, std::vector<Problem>& out) {
  const SettingProblem bad = [&](std::string key, std::string message) {
    out.push_back(Problem{std::move(key), std::move(message)});
  };
  check_earth(c, bad);
  check_estimator(c, bad);
  check_protocol(c, bad);
  check_acquisition_ranges(c.acquisition, c.daemon, c.session, c.site, bad);
  check_site_and_export(c, bad);
  check_clock_and_spec(c, bad);
}

std::vector<std::string> format(const std::vector<Problem>& problems, const std::string& origin) {
  std::vector<Problem> sorted = problems;
  // In file order; problems without a position (values not from the text) last.
  std::stable_sort(sorted.begin(), sorted.end(), [](const Problem& a, const Problem& b) {
    const auto la = a.line == 0 ? std::numeric_limits<std::uint32_t>::max() : a.line;
    const auto lb = b.line == 0 ? std::numeric_limits<std::uint32_t>::max() : b.line;
    return la < lb;
  });
  std::vector<std::string> out;
  for (const auto& p : sorted) {
    std::string s;
    if (!origin.empty()) {
      s += origin;
      if (p.line != 0) s += ":" + std::to_string(p.line) + ":" + std::to_string(p.column);
      s += ": ";
    }
    s += p.key + ": " + p.message;
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

ConfigError::ConfigError(std::vector<std::string> problems)
    : std::runtime_error(join_lines(problems)), problems_(std::move(problems)) {}

Config load_config_string(const std::string& toml_text, const std::string& origin,
                          const Config& base) {
  toml::table root;
  try {
    root = toml::parse(toml_text, origin);
  } catch (const toml::parse_error& e) {
    // A syntax error stops the parser, so it is the one problem there is to report.
    const auto& b = e.source().begin;
    throw ConfigError({origin + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
                       ": TOML syntax error: " + std::string(e.description())});
  }

  Config c = base;
  std::vector<Problem> problems;
  std::map<std::string, toml::source_position> where;
  auto add = [&](std::string key, std::string message, const toml::node& n) {
    const auto& b = n.source().begin;
    problems.push_back(Problem{std::move(key), std::move(message), b.line, b.column});
  };

  const auto& specs = key_specs();
  for (auto&& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    const bool known = std::any_of(specs.begin(), specs.end(),
                                   [&](const KeySpec& k) { return k.section == section; });
    if (!known) {
      add(section, "unknown section [" + section + "]", section_node);
      continue;
    }
    const toml::table* table = section_node.as_table();
    if (table == nullptr) {
      add(section, "must be a table ([" + section + "]), not " + type_name(section_node),
          section_node);
      continue;
    }
    for (auto&& [key, node] : *table) {
      const std::string name(key.str());
      const std::string full = section + "." + name;
      const auto spec = std::find_if(specs.begin(), specs.end(), [&](const KeySpec& k) {
        return k.section == section && k.name == name;
      });
      if (spec == specs.end()) {
        add(full, "unknown key", node);
        continue;
      }
      where[full] = node.source().begin;
      if (auto err = spec->access.apply(node, c)) add(full, *err, node);
    }
  }

  std::vector<Problem> ranges;
  check_ranges(c, ranges);
  for (auto& p : ranges) {
    if (const auto it = where.find(p.key); it != where.end()) {
      p.line = it->second.line;
      p.column = it->second.column;
    }
    problems.push_back(std::move(p));
  }
  if (!problems.empty()) throw ConfigError(format(problems, origin));
  return c;
}

Config load_config_file(const std::string& path, const Config& base) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ConfigError({last_os_error(path, ": cannot read configuration").message});
  }
  std::ostringstream text;
  text << in.rdbuf();
  return load_config_string(text.str(), path, base);
}

void validate_config(const Config& c) {
  std::vector<Problem> problems;
  check_ranges(c, problems);
  if (!problems.empty()) throw ConfigError(format(problems, ""));
}

void apply_assignment(Config& c, const std::string& assignment) {
  const auto eq = assignment.find('=');
  const std::string key = eq == std::string::npos ? assignment : assignment.substr(0, eq);
  const auto dot = key.rfind('.');
  if (eq == std::string::npos || dot == std::string::npos || dot == 0 || dot + 1 == key.size()) {
    throw ConfigError({"--set " + assignment + ": expected SECTION.KEY=VALUE"});
  }
  const std::string section = key.substr(0, dot);
  const std::string name = key.substr(dot + 1);
  const std::string value = assignment.substr(eq + 1);
  const std::string origin = "--set " + key;
  const auto as_toml = [&](const std::string& v) {
    return "[" + section + "]\n" + name + " = " + v + "\n";
  };
  try {
    c = load_config_string(as_toml(value), origin, c);
    return;
  } catch (const ConfigError&) {
    // A bare word (scalar-last) is not a TOML value: read it as a string, unless the value
    // parsed and the key itself refused it (then that is the error to show).
    bool is_toml = true;
    try {
      (void)toml::parse(as_toml(value), origin);
    } catch (const toml::parse_error&) {
      is_toml = false;
    }
    if (is_toml) throw;
  }
  std::string quoted = "\"";
  for (char ch : value) {
    if (ch == '"' || ch == '\\') quoted += '\\';
    quoted += ch;
  }
  quoted += '"';
  c = load_config_string(as_toml(quoted), origin, c);
}

std::string to_toml(const Config& c) {
  toml::table root;
  for (const KeySpec& k : key_specs()) {
    const std::string section(k.section);
    if (!root.contains(section)) root.insert(section, toml::table{});
    k.access.write(c, *root[section].as_table(), std::string(k.name));
  }
  std::ostringstream o;
  o << toml::toml_formatter(root);
  return o.str();
}

std::vector<std::string> config_differences(const Config& a, const Config& b) {
  std::vector<std::string> out;
  for (const KeySpec& k : key_specs()) {
    toml::table ta, tb;
    const std::string name(k.name);
    k.access.write(a, ta, name);
    k.access.write(b, tb, name);
    if (ta != tb) out.push_back(std::string(k.section) + "." + name);
  }
  return out;
}

}  // namespace nightsky
