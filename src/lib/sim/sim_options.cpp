#include "nightsky/sim/sim_options.hpp"

#include <CLI/CLI.hpp>

#include "nightsky/core/date_range.hpp"

#include "nightsky/core/rotation.hpp"
#include "nightsky/earth/time_scales.hpp"
#include "nightsky/sim/mount_model.hpp"
#include "nightsky/sim/pty_sim.hpp"

namespace nightsky::sim {

namespace {
bool inserted_leap_second_before(UtcNs midnight) {
  const TimeScales before, after;
  return after.tai_minus_utc_s(midnight) -
             before.tai_minus_utc_s(UtcNs{midnight.ns - 3600 * kNsPerSecond}) >
         0.5;
}

/// The night, the rate and where the tracker looks: start, site and mounting.
void add_site_options(CLI::App& app, SimOptions& o) {
  GeneratorConfig& g = o.gen;
  app.add_option("--start", o.start_iso, "UTC start of the night (ISO 8601)")
      ->capture_default_str();
  app.add_option("--rate-hz", g.rate_hz, "COMBINATION requests per second")->capture_default_str();
  app.add_option("--latitude-deg", g.sky.site.latitude_deg, "site geodetic latitude")
      ->capture_default_str();
  app.add_option("--longitude-deg", g.sky.site.longitude_deg, "site longitude, east +")
      ->capture_default_str();
  app.add_option("--azimuth-deg", g.sky.mounting.azimuth_deg, "boresight azimuth")
      ->capture_default_str();
  app.add_option("--elevation-deg", g.sky.mounting.elevation_deg,
                 "boresight elevation (90 = zenith)")
      ->capture_default_str();
  app.add_option("--roll-deg", g.sky.mounting.roll_deg, "roll about the boresight")
      ->capture_default_str();
}

/// The error model: white, slow, drift, the pixel and FOV bands, the thermal error and the
/// detector temperature it follows.
void add_error_model_options(CLI::App& app, SimOptions& o) {
  GeneratorConfig& g = o.gen;
  app.add_option("--noise-arcsec", o.noise, "white error 1-sigma per body axis: X Y Z")
      ->expected(3);
  app.add_option("--slow-arcsec", o.slow, "slow sinusoidal error amplitude per axis: X Y Z")
      ->expected(3);
  app.add_option("--slow-period-s", g.sky.noise.slow_period_s, "period of the slow error")
      ->capture_default_str();
  app.add_option("--drift-arcsec-per-h", o.drift, "mount drift rate per body axis: X Y Z")
      ->expected(3);
  NoiseModel& m = g.sky.noise;
  app.add_option("--pixel-arcsec", o.pixel,
                 "pixel-band periodic error amplitude per axis: X Y Z (docs/method.md section 10)")
      ->expected(3);
  app.add_option("--pixel-period-s", m.pixel_period_s,
                 "its period (between tau_px / 4 and 10 tau_px)")
      ->capture_default_str();
  app.add_option("--fov-arcsec", o.fov, "FOV-band periodic error amplitude per axis: X Y Z")
      ->expected(3);
  app.add_option("--fov-period-s", m.fov_period_s, "its period (between 10 tau_px and tau_fov)")
      ->capture_default_str();
  app.add_option("--thermal-arcsec-per-degC", o.thermal,
                 "thermo-elastic error per deg C of detector temperature per axis: X Y Z "
                 "(implies --telemetry)")
      ->expected(3);
  TemperatureProfile& tp = g.sky.temperature;
  app.add_option("--temp-profile", o.temp_profile,
                 "detector temperature over the night: cooling|sine|ramp")
      ->capture_default_str();
  app.add_option("--temp-start-degC", tp.start_degC, "detector temperature at the first sample")
      ->capture_default_str();
  app.add_option("--temp-end-degC", tp.end_degC, "cooling: the temperature it cools toward")
      ->capture_default_str();
  app.add_option("--temp-time-constant-s", tp.time_constant_s, "cooling: its time constant")
      ->capture_default_str();
  app.add_option("--temp-amplitude-degC", tp.amplitude_degC, "sine: the amplitude")
      ->capture_default_str();
  app.add_option("--temp-period-s", tp.period_s, "sine: the period")->capture_default_str();
  app.add_option("--temp-rate-degC-per-h", tp.rate_degC_per_h, "ramp: the rate")
      ->capture_default_str();
}

/// Events in the night: a leap second, a gap without samples.
void add_night_events_options(CLI::App& app, SimOptions& o) {
  GeneratorConfig& g = o.gen;
  app.add_option("--leap-midnight", o.leap_midnight_iso,
                 "0h UTC after an inserted leap second inside the night (e.g. "
                 "2017-01-01T00:00:00Z): the host's tags repeat 23:59:59 as Linux's do");
  app.add_option("--gap-start-s", g.gap_start_s, "start of a gap without samples (after --start)")
      ->capture_default_str();
  app.add_option("--gap-s", g.gap_s, "length of that gap (0: none)")->capture_default_str();
}

/// The faults drawn per reply.
void add_fault_options(CLI::App& app, SimOptions& o) {
  GeneratorConfig& g = o.gen;
  app.add_option("--outliers", g.faults.outlier, "probability of a misidentified solution")
      ->capture_default_str();
  app.add_option("--invalid", g.faults.invalid, "probability of a non-consistent solution")
      ->capture_default_str();
  app.add_option("--crc", g.faults.crc, "probability of a corrupted reply byte")
      ->capture_default_str();
  app.add_option("--timeouts", g.faults.timeout, "probability of a dropped reply")
      ->capture_default_str();
  app.add_option("--nacks", g.faults.nack, "probability of a NACK")->capture_default_str();
  app.add_option("--junk", g.faults.junk, "probability of junk bytes before a reply")
      ->capture_default_str();
  app.add_option("--max-chunk", g.faults.max_chunk, "image bytes per reply frame (0: one frame)")
      ->capture_default_str();
}

/// The observations' conventions and the clocks: aberration, quaternion order and
/// direction, inertial frame, the host clock's offset and the sky's UT1-UTC.
void add_convention_options(CLI::App& app, SimOptions& o) {
  GeneratorConfig& g = o.gen;
  app.add_option("--aberration", o.aberration, "annual aberration in the observations: annual|none")
      ->capture_default_str();
  app.add_option("--quaternion-order", o.order, "scalar-first|scalar-last")->capture_default_str();
  app.add_option("--quaternion-direction", o.direction, "inertial-to-body|body-to-inertial")
      ->capture_default_str();
  app.add_option("--inertial-frame", o.frame, "gcrs|j2000")->capture_default_str();
  app.add_option("--clock-offset-s", g.sky.clock_offset_s, "constant host clock offset")
      ->capture_default_str();
  app.add_option("--dut1-true-s", g.sky.dut1_true_s, "true UT1-UTC of the simulated sky")
      ->capture_default_str();
}

/// The tracker itself: telemetry, identification, the random seed and which reading of the
/// public sources it follows.
void add_tracker_options(CLI::App& app, SimOptions& o) {
  GeneratorConfig& g = o.gen;
  app.add_flag("--telemetry", g.telemetry, "select hardware telemetry (detector temperature)");
  app.add_option("--ident", g.ident,
                 "the PING reply's identification string, sent as the bytes given (any bytes: "
                 "not necessarily UTF-8)")
      ->capture_default_str();
  app.add_option("--seed", g.sky.seed, "random seed (runs are repeatable)")->capture_default_str();
  // Which reading of the public sources the simulated tracker follows (docs/protocol.md).
  app.add_option("--image-base-shift", g.variant.image_base_offset,
                 "send the result image at this chunk offset (COSMOS's decoders: -2 or +2)")
      ->capture_default_str()
      ->check(CLI::Range(-64, 64));
  app.add_option("--temperature-formula", o.temperature_formula,
                 "telemetry temperature encoding: linear (0.1 deg C per count) or cosmos "
                 "(detector (raw >> 4) / 16, processor 25 + (raw - 0x32) * 1.5)")
      ->capture_default_str();
  app.add_option("--nack-go-flags", o.nack_go_flags,
                 "NACK COMBINATION requests with these GO bytes (e.g. 0x2F: a tracker that "
                 "refuses NOT_OFF)")
      ->check(CLI::Range(0, 255));
  app.add_option("--init-boot-ms", g.variant.init_boot_ms,
                 "a slow INIT: requests within this many ms after an INIT are not answered")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
}

}  // namespace

void add_model_options(CLI::App& app, SimOptions& o) {
  add_site_options(app, o);
  add_error_model_options(app, o);
  add_night_events_options(app, o);
  add_fault_options(app, o);
  add_convention_options(app, o);
  add_tracker_options(app, o);
}

void finish_model_options(SimOptions& o) {
  GeneratorConfig& g = o.gen;
  const auto start = parse_utc_iso(o.start_iso);
  if (!start)
    throw CLI::ValidationError("--start", std::string("not an ISO 8601 UTC time within ") +
                                              kSupportedDates + ": " + o.start_iso);
  g.start = *start;
  if (!(g.rate_hz > 0.0 && g.rate_hz <= 50.0))
    throw CLI::ValidationError("--rate-hz", "must be in (0, 50]");
  g.sky.noise.white_arcsec = Vec3(o.noise[0], o.noise[1], o.noise[2]);
  g.sky.noise.slow_arcsec = Vec3(o.slow[0], o.slow[1], o.slow[2]);
  g.sky.noise.drift_arcsec_per_h = Vec3(o.drift[0], o.drift[1], o.drift[2]);
  g.sky.noise.pixel_arcsec = Vec3(o.pixel[0], o.pixel[1], o.pixel[2]);
  g.sky.noise.fov_arcsec = Vec3(o.fov[0], o.fov[1], o.fov[2]);
  g.sky.noise.thermal_arcsec_per_degC = Vec3(o.thermal[0], o.thermal[1], o.thermal[2]);
  if (!(g.sky.noise.pixel_period_s > 0.0))
    throw CLI::ValidationError("--pixel-period-s", "must be positive");
  if (!(g.sky.noise.fov_period_s > 0.0))
    throw CLI::ValidationError("--fov-period-s", "must be positive");
  // The thermo-elastic error is only observable with the temperature it follows.
  if (g.sky.noise.thermal_arcsec_per_degC != Vec3::Zero()) g.telemetry = true;
  const auto kind = parse_temperature_kind(o.temp_profile);
  if (!kind) throw CLI::ValidationError("--temp-profile", "cooling, sine or ramp");
  g.sky.temperature.kind = *kind;
  if (!(g.sky.temperature.time_constant_s > 0.0))
    throw CLI::ValidationError("--temp-time-constant-s", "must be positive");
  if (!(g.sky.temperature.period_s > 0.0))
    throw CLI::ValidationError("--temp-period-s", "must be positive");
  if (!o.leap_midnight_iso.empty()) {
    const auto midnight = parse_utc_iso(o.leap_midnight_iso);
    if (!midnight || midnight->ns % (86400 * kNsPerSecond) != 0)
      throw CLI::ValidationError("--leap-midnight",
                                 "not a 0h UTC instant (ISO 8601): " + o.leap_midnight_iso);
    if (!inserted_leap_second_before(*midnight))
      throw CLI::ValidationError("--leap-midnight", "no leap second was inserted before " +
                                                        o.leap_midnight_iso + " (ERFA's table)");
    g.leap_midnight = *midnight;
  }
  if (!(g.sky.noise.slow_period_s > 0.0))
    throw CLI::ValidationError("--slow-period-s", "must be positive");
  if (!(g.gap_s >= 0.0 && g.gap_start_s >= 0.0))
    throw CLI::ValidationError("--gap-s", "the gap and its start are >= 0");
  for (double p : {g.faults.outlier, g.faults.invalid, g.faults.crc, g.faults.timeout,
                   g.faults.nack, g.faults.junk})
    if (!(p >= 0.0 && p <= 1.0)) throw CLI::ValidationError("fault", "probabilities are in [0, 1]");
  if (g.faults.outlier + g.faults.invalid + g.faults.crc + g.faults.timeout + g.faults.nack > 1.0)
    throw CLI::ValidationError("fault", "fault probabilities add up to more than 1");
  if (o.aberration != "annual" && o.aberration != "none")
    throw CLI::ValidationError("--aberration", "annual or none");
  g.sky.aberration = o.aberration == "annual";
  const auto ord = parse_quat_order(o.order);
  const auto dir = parse_quat_direction(o.direction);
  const auto frame = parse_inertial_frame(o.frame);
  if (!ord) throw CLI::ValidationError("--quaternion-order", "scalar-first or scalar-last");
  if (!dir)
    throw CLI::ValidationError("--quaternion-direction", "inertial-to-body or body-to-inertial");
  if (!frame) throw CLI::ValidationError("--inertial-frame", "gcrs or j2000");
  g.sky.convention = {*ord, *dir, *frame};
  if (o.temperature_formula == "cosmos") {
    g.variant.detector_temp = {nsp::TempFormula::cosmos, 1.0, 0.0};
    g.variant.processor_temp = {nsp::TempFormula::cosmos, 1.0, 0.0};
  } else if (o.temperature_formula != "linear") {
    throw CLI::ValidationError("--temperature-formula", "linear or cosmos");
  }
  g.variant.nack_go_flags.clear();
  for (int f : o.nack_go_flags) g.variant.nack_go_flags.push_back(static_cast<std::uint8_t>(f));
}

// `--trackers N` and the mount's options (mount_model.hpp).

void add_mount_options(CLI::App& app, MountOptions& o, bool live) {
  app.add_option("--trackers", o.trackers,
                 live ? "several trackers on one mount: serve N pseudo-terminals (one slave path "
                        "a line, --link LINK.1 ...), each tracker with its own mounting and noise, "
                        "all moved by the common mount motion (docs/method.md section 11)"
                      : "several trackers on one mount: write N captures of one night (OUT.1.cap "
                        "...), each with its own mounting and noise, all moved by the common mount "
                        "motion (docs/method.md section 11)")
      ->check(CLI::Range(1, 16));
  app.add_option("--tracker-noise-arcsec", o.noise,
                 "with --trackers: white error 1-sigma per body axis, X Y Z for each tracker")
      ->expected(3, 48);
  app.add_option("--tracker-roll-deg", o.roll_deg, "with --trackers: roll of each tracker")
      ->expected(1, 16);
  app.add_option("--tracker-elevation-deg", o.elevation_deg,
                 "with --trackers: boresight elevation of each tracker")
      ->expected(1, 16);
  app.add_option("--tracker-azimuth-deg", o.azimuth_deg,
                 "with --trackers: boresight azimuth of each tracker")
      ->expected(1, 16);
  app.add_option("--mount-tilt-arcsec", o.tilt,
                 "with --trackers: thermal tilt amplitude about east, north (in quadrature), up")
      ->expected(3);
  app.add_option("--mount-tilt-period-s", o.tilt_period_s, "with --trackers: its period")
      ->check(CLI::PositiveNumber);
  app.add_option("--mount-walk-arcsec-per-sqrt-h", o.walk_arcsec_per_sqrt_h,
                 "with --trackers: random walk of the mount per east/north/up axis")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--clock-rate-ppm", o.clock_rate_ppm,
                 "with --trackers: the host clock's rate error, common to every tracker");
}

std::vector<std::string> given_mount_options(const CLI::App& app) {
  std::vector<std::string> given;
  for (const char* name :
       {"--tracker-noise-arcsec", "--tracker-roll-deg", "--tracker-elevation-deg",
        "--tracker-azimuth-deg", "--mount-tilt-arcsec", "--mount-tilt-period-s",
        "--mount-walk-arcsec-per-sqrt-h", "--clock-rate-ppm"})
    if (app.count(name) > 0) given.emplace_back(name);
  return given;
}

MountConfig make_mount_config(const SimOptions& model, const MountOptions& o) {
  const std::size_t n = o.trackers;
  const auto need = [&](const std::vector<double>& v, std::size_t size, const char* name) {
    if (!v.empty() && v.size() != size)
      throw CLI::ValidationError(name, "expected " + std::to_string(size) + " values for " +
                                           std::to_string(n) + " trackers, got " +
                                           std::to_string(v.size()));
  };
  need(o.noise, 3 * n, "--tracker-noise-arcsec");
  need(o.roll_deg, n, "--tracker-roll-deg");
  need(o.elevation_deg, n, "--tracker-elevation-deg");
  need(o.azimuth_deg, n, "--tracker-azimuth-deg");
  MountConfig mc;
  mc.base = model.gen;
  mc.clock_rate_ppm = o.clock_rate_ppm;
  mc.motion.tilt_arcsec = Vec3(o.tilt[0], o.tilt[1], o.tilt[2]);
  mc.motion.tilt_period_s = o.tilt_period_s;
  mc.motion.walk_arcsec_per_sqrt_h = o.walk_arcsec_per_sqrt_h;
  mc.motion.seed = model.gen.sky.seed;
  const Mounting& base = model.gen.sky.mounting;
  for (std::size_t k = 0; k < n; ++k) {
    MountTracker t;
    const double dk = static_cast<double>(k);
    t.mounting.roll_deg = o.roll_deg.empty() ? base.roll_deg + 40.0 * dk : o.roll_deg[k];
    t.mounting.elevation_deg =
        o.elevation_deg.empty() ? base.elevation_deg - (k == 0 ? 0.0 : 1.5) : o.elevation_deg[k];
    t.mounting.azimuth_deg =
        o.azimuth_deg.empty() ? base.azimuth_deg + 120.0 * dk : o.azimuth_deg[k];
    t.noise = model.gen.sky.noise;
    if (!o.noise.empty())
      t.noise.white_arcsec = Vec3(o.noise[3 * k], o.noise[3 * k + 1], o.noise[3 * k + 2]);
    t.seed = model.gen.sky.seed + 1000003ULL * (k + 1);
    mc.trackers.push_back(t);
  }
  return mc;
}

// The live simulator's link options (pty_sim.hpp).

void add_pty_options(CLI::App& app, PtyOptions& o) {
  app.add_option("--link", o.link,
                 "symlink to the pty slave (replaced atomically, removed at exit)");
  app.add_option("--duration-s", o.duration_s, "run time in seconds (0 = until SIGTERM/SIGINT)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--reply-delay-ms", o.reply_delay_ms,
                 "request -> reply delay (capped at 0.4 / --rate-hz)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  auto* hang = app.add_option("--hangup-after", o.hangup_after_s,
                              "close the pty after S seconds (the host sees a hang-up)")
                   ->check(CLI::NonNegativeNumber);
  auto* hang_n = app.add_option("--hangup-after-requests", o.hangup_after_requests,
                                "answer N requests, then close the pty when the next one arrives")
                     ->check(CLI::NonNegativeNumber);
  hang->excludes(hang_n);
  auto* ret = app.add_option("--return-after", o.return_after_s,
                             "open a new pty S seconds after the hang-up and repoint --link to it")
                  ->check(CLI::NonNegativeNumber);
  auto* usr1 = app.add_flag("--return-on-usr1", o.return_on_usr1,
                            "stay away after the hang-up until SIGUSR1, then open a new pty and "
                            "repoint --link to it");
  ret->excludes(usr1);
  auto* gat = app.add_option("--garbage-after", o.garbage_after_s,
                             "send a burst of random bytes (no FEND) after S seconds")
                  ->check(CLI::NonNegativeNumber);
  auto* gbytes = app.add_option("--garbage-bytes", o.garbage_bytes, "length of the garbage burst")
                     ->check(CLI::PositiveNumber);
  gat->needs(gbytes);
  gbytes->needs(gat);
  auto* sat = app.add_option("--stall-after", o.stall_after_s,
                             "stop answering after S seconds (requests are read and ignored)")
                  ->check(CLI::NonNegativeNumber);
  auto* sat_n = app.add_option("--stall-after-requests", o.stall_after_requests,
                               "stop answering once N requests were answered")
                    ->check(CLI::NonNegativeNumber);
  sat->excludes(sat_n);
  auto* slen =
      app.add_option("--stall-s", o.stall_s, "length of the stall")->check(CLI::PositiveNumber);
  auto* slen_n = app.add_option("--stall-requests", o.stall_requests,
                                "end the stall after ignoring N requests")
                     ->check(CLI::PositiveNumber);
  slen->excludes(slen_n);
  app.callback([&o] {
    if ((o.return_after_s || o.return_on_usr1) && !o.hangup_after_s && !o.hangup_after_requests) {
      throw CLI::ValidationError("--return-after/--return-on-usr1",
                                 "needs --hangup-after or --hangup-after-requests");
    }
    const bool start = o.stall_after_s || o.stall_after_requests;
    const bool length = o.stall_s || o.stall_requests;
    if (start != length) {
      throw CLI::ValidationError("a stall",
                                 "needs a start (--stall-after or --stall-after-requests) "
                                 "and a length (--stall-s or --stall-requests)");
    }
  });
}

}  // namespace nightsky::sim
