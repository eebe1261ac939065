#include "nightsky/sim/mount_model.hpp"

#include <cmath>
#include <iostream>
#include <stdexcept>

#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/sim/mount_motion.hpp"

namespace nightsky::sim {

MountMotion::MountMotion(const MountMotionConfig& cfg, const Mat3& C_enu_itrs)
    : cfg_(cfg), C_enu_itrs_(C_enu_itrs), rng_(cfg.seed * 104729 + 7) {
  walk_.push_back(Vec3::Zero());
}

Vec3 MountMotion::rotation_enu_rad(UtcNs t) {
  const double t_s = std::max(0.0, seconds_between(cfg_.epoch, t));
  const double ph = 2.0 * kPi * t_s / cfg_.tilt_period_s;
  Vec3 c(cfg_.tilt_arcsec.x() * std::sin(ph), cfg_.tilt_arcsec.y() * std::cos(ph),
         cfg_.tilt_arcsec.z() * std::sin(ph));
  c *= kRadPerArcsec;
  if (cfg_.walk_arcsec_per_sqrt_h > 0.0) {
    const double u = t_s / cfg_.walk_step_s;
    const auto j = static_cast<std::size_t>(u);
    const double step_rad =
        cfg_.walk_arcsec_per_sqrt_h * std::sqrt(cfg_.walk_step_s / 3600.0) * kRadPerArcsec;
    while (walk_.size() < j + 2) {
      const Vec3 w(normal_(rng_), normal_(rng_), normal_(rng_));
      walk_.push_back(walk_.back() + step_rad * w);
    }
    const double f = u - static_cast<double>(j);
    c += (1.0 - f) * walk_[j] + f * walk_[j + 1];
  }
  return c;
}

Vec3 MountMotion::rotation_itrs_rad(UtcNs t) {
  return C_enu_itrs_.transpose() * rotation_enu_rad(t);
}

std::string tracker_capture_path(const std::string& path, std::size_t k) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  const std::string idx = "." + std::to_string(k);
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash) || dot == 0 ||
      (slash != std::string::npos && dot == slash + 1))
    return path + idx;
  return path.substr(0, dot) + idx + path.substr(dot);
}

void VecSpread::add(const Vec3& v) {
  if (n == 0) first = v;
  const Vec3 d = v - first;
  s += d;
  ss += d.cwiseProduct(d);
  ++n;
}

Vec3 VecSpread::std_dev() const {
  if (n < 2) return Vec3::Zero();
  const double dn = static_cast<double>(n);
  return ((ss - s.cwiseProduct(s) / dn) / (dn - 1.0)).cwiseMax(0.0).cwiseSqrt();
}

namespace {

nlohmann::json vec_json(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

MountMotionConfig motion_of(const MountConfig& cfg) {
  MountMotionConfig motion = cfg.motion;
  motion.epoch = cfg.base.start;
  return motion;
}

}  // namespace

GeneratorConfig mount_tracker_config(const MountConfig& cfg, std::size_t k) {
  GeneratorConfig g = cfg.base;
  g.sky.mounting = cfg.trackers.at(k).mounting;
  g.sky.noise = cfg.trackers[k].noise;
  g.sky.seed = cfg.trackers[k].seed;
  g.sky.mount = motion_of(cfg);
  g.sky.clock_rate_ppm = cfg.clock_rate_ppm;
  g.sky.clock_epoch = cfg.base.start;
  return g;
}

CommonTruth::CommonTruth(const MountConfig& cfg)
    : motion_(motion_of(cfg), site_C_enu_itrs(cfg.base.sky.site)),
      C_enu_itrs_(site_C_enu_itrs(cfg.base.sky.site)) {}

void CommonTruth::add(UtcNs t_true, double late_s) {
  const Vec3 c = motion_.rotation_itrs_rad(t_true) - kEraRateRadPerS * late_s * Vec3::UnitZ();
  itrs_.add(c * kArcsecPerRad);
  enu_.add(C_enu_itrs_ * c * kArcsecPerRad);
}

nlohmann::json CommonTruth::std_json() const {
  const Vec3 si = itrs_.std_dev(), se = enu_.std_dev();
  return {{"x", si.x()},     {"y", si.y()},  {"z", si.z()},       {"east", se.x()},
          {"north", se.y()}, {"up", se.z()}, {"samples", itrs_.n}};
}

nlohmann::json mount_tracker_truth_json(const MountTracker& t, const nlohmann::json& sky_truth) {
  nlohmann::json o = {{"mounting",
                       {{"azimuth_deg", t.mounting.azimuth_deg},
                        {"elevation_deg", t.mounting.elevation_deg},
                        {"roll_deg", t.mounting.roll_deg}}},
                      {"white_arcsec", vec_json(t.noise.white_arcsec)},
                      {"seed", t.seed}};
  if (sky_truth.contains("injected_std_arcsec"))
    o["own_std_arcsec"] = sky_truth["injected_std_arcsec"]["total"];
  return o;
}

nlohmann::json mount_truth_json(const MountConfig& cfg, nlohmann::json own,
                                const CommonTruth& common) {
  const MountMotionConfig motion = motion_of(cfg);
  return {{"schema", "nightsky-sim-mount/1"},
          {"trackers", std::move(own)},
          {"common_std_arcsec", common.std_json()},
          {"motion",
           {{"tilt_arcsec_enu", vec_json(motion.tilt_arcsec)},
            {"tilt_period_s", motion.tilt_period_s},
            {"walk_arcsec_per_sqrt_h", motion.walk_arcsec_per_sqrt_h},
            {"walk_step_s", motion.walk_step_s},
            {"seed", motion.seed}}},
          {"clock_rate_ppm", cfg.clock_rate_ppm},
          {"site",
           {{"latitude_deg", cfg.base.sky.site.latitude_deg},
            {"longitude_deg", cfg.base.sky.site.longitude_deg}}},
          {"start_utc", format_utc_iso(cfg.base.start)},
          {"duration_s", cfg.base.duration_s},
          {"rate_hz", cfg.base.rate_hz}};
}

MountResult generate_mount_captures(const MountConfig& cfg, const std::vector<std::string>& paths) {
  if (paths.size() != cfg.trackers.size() || cfg.trackers.size() < 2)
    throw std::runtime_error("a mount needs at least two trackers and one path per tracker");
  MountResult res;
  for (std::size_t k = 0; k < cfg.trackers.size(); ++k)
    res.trackers.push_back(generate_capture(mount_tracker_config(cfg, k), paths[k]));
  // The common part on the request grid (tags without the host's write jitter): the mount's
  // rotation at the true instant, and the clock's: a tag late by delta = offset + rate (t - t0)
  // removes the Earth rotation of that instant, i.e. turns the mount by -w delta about ITRS z.
  CommonTruth common(cfg);
  const auto n = static_cast<std::uint64_t>(std::floor(cfg.base.duration_s * cfg.base.rate_hz));
  const double rate = cfg.clock_rate_ppm * 1e-6;
  for (std::uint64_t i = 0; i < n; ++i) {
    const double t_rel_s = static_cast<double>(i) / cfg.base.rate_hz;
    const GeneratorConfig& b = cfg.base;
    if (b.gap_s > 0.0 && t_rel_s >= b.gap_start_s && t_rel_s < b.gap_start_s + b.gap_s) continue;
    const double late_s = rate * t_rel_s / (1.0 + rate);  // tag - true, without the offset
    const UtcNs tag{b.start.ns + static_cast<std::int64_t>(t_rel_s * 1e9)};
    const UtcNs t_true{tag.ns - static_cast<std::int64_t>(std::llround(late_s * 1e9))};
    common.add(t_true, late_s);
  }
  nlohmann::json own = nlohmann::json::array();
  for (std::size_t k = 0; k < cfg.trackers.size(); ++k) {
    nlohmann::json o = mount_tracker_truth_json(cfg.trackers[k], res.trackers[k].truth);
    o["capture"] = paths[k];
    own.push_back(std::move(o));
  }
  res.truth = mount_truth_json(cfg, std::move(own), common);
  for (auto& r : res.trackers) r.truth["mount"] = {{"clock_rate_ppm", cfg.clock_rate_ppm}};
  return res;
}

}  // namespace nightsky::sim

namespace nightsky::sim {

int run_mount_capture(const SimOptions& model, const MountOptions& o, const std::string& out,
                      std::string truth_path) {
  if (out == "-") {
    std::cerr << "nightsky-sim: --trackers writes several files: -o names them (not -)\n";
    return kExitUsage;
  }
  const MountConfig mc = make_mount_config(model, o);
  if (truth_path.empty()) truth_path = out + ".truth.json";
  std::vector<std::string> paths;
  for (std::size_t k = 0; k < mc.trackers.size(); ++k)
    paths.push_back(tracker_capture_path(out, k + 1));
  for (const std::string& p : paths) {
    for (const std::string& path : {p, p + ".truth.json"}) {
      if (auto t = resolve_output(path); !t) {
        std::cerr << "nightsky-sim: " << t.error().message << "\n";
        return kExitCantCreate;
      }
    }
  }
  if (auto t = resolve_output(truth_path); !t) {
    std::cerr << "nightsky-sim: " << t.error().message << "\n";
    return kExitCantCreate;
  }
  try {
    const MountResult res = generate_mount_captures(mc, paths);
    for (std::size_t k = 0; k < paths.size(); ++k) {
      if (auto w =
              write_output(paths[k] + ".truth.json", json_text(res.trackers[k].truth, 2) + "\n");
          !w) {
        std::cerr << "nightsky-sim: " << w.error().message << "\n";
        return kExitCantCreate;
      }
      std::cerr << "nightsky-sim: wrote " << paths[k] << " (" << res.trackers[k].records
                << " records, " << res.trackers[k].injected.requests << " samples)\n";
    }
    if (auto w = write_output(truth_path, json_text(res.truth, 2) + "\n"); !w) {
      std::cerr << "nightsky-sim: " << w.error().message << "\n";
      return kExitCantCreate;
    }
    std::cerr << "nightsky-sim: wrote the mount's truth to " << truth_path << "\n";
  } catch (const std::exception& e) {
    std::cerr << "nightsky-sim: " << e.what() << "\n";
    return kExitCantCreate;
  }
  return kExitOk;
}

}  // namespace nightsky::sim
