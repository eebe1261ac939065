#include "nightsky/estimator/estimator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "nightsky/core/units.hpp"
#include "nightsky/estimator/mean_of_axes.hpp"

namespace nightsky {

namespace {
constexpr double kMinCheckSpanS = 60.0;     ///< below this the Earth-rate slope is not judged
constexpr double kSlopeSignificance = 5.0;  ///< a failure must also be this many sigma away
/// Samples a check shorter than kMinCheckSpanS needs for its slope's sigma to be trusted.
constexpr std::uint64_t kMinShortCheckSamples = 20;
}  // namespace

std::string to_string(EarthRateVerdict v) {
  switch (v) {
    case EarthRateVerdict::pass:
      return "pass";
    case EarthRateVerdict::fail:
      return "fail";
    default:
      return "insufficient";
  }
}

Estimator::Estimator(const EstimatorConfig& est, const EarthConfig& earth)
    : cfg_(est),
      builder_(earth, est.aberration),
      gate_rad_(arcsec_to_rad(est.outlier_gate_arcsec)) {
  for (double w : cfg_.windows_s) longest_window_s_ = std::max(longest_window_s_, w);
}

void Estimator::add(UtcNs t, const Mat3& C_body_gcrs_reported,
                    std::optional<double> detector_temp_degC) {
  const Observation o = builder_.build(t, C_body_gcrs_reported);
  // RA lines over every sample with a valid quaternion too: a wrong convention makes most
  // samples outliers, and the check must still see it.
  const std::uint64_t id = ++valid_seen_;
  if (!check_t0_) check_t0_ = o.t;
  ra_valid_.add(o, *check_t0_, id);
  if (acc_.count() == 0) {
    startup_.push_back(o);
    startup_temp_.push_back(detector_temp_degC);
    resolve_startup(false);
    return;
  }
  const Vec3 e = acc_.current_error(o.C_body_itrs);
  const bool inlier = e.norm() <= gate_rad_;
  if (inlier) {
    temp_now_ = detector_temp_degC;
    accept(o, id);
  } else {
    rejected_.add(Rejection::outlier);
  }
  decide(o, inlier, e);
}

void Estimator::resolve_startup(bool final) {
  // Consensus among the first samples (method.md section 7): an outlier may be the very first
  // sample, so the frame is seeded by the largest group that agrees within the gate, and only
  // a strict majority of a full buffer (or, at the end of the data, the largest group) counts.
  const std::size_t want = std::max<std::size_t>(cfg_.startup_samples, 1);
  while (!startup_.empty()) {
    if (startup_.size() < want && !final) return;
    const std::size_t n = startup_.size();
    std::size_t best = 0, best_count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      std::size_t count = 0;
      for (std::size_t j = 0; j < n; ++j) {
        const Vec3 d = so3_log(startup_[i].C_body_itrs * startup_[j].C_body_itrs.transpose());
        if (d.norm() <= gate_rad_) ++count;
      }
      if (count > best_count) {
        best = i;
        best_count = count;
      }
    }
    if (2 * best_count <= n && !final) {
      // No majority yet: the oldest sample cannot be judged against anything; it is an outlier
      // (counted) and the window slides. Its error is reported about the largest group's seed.
      rejected_.add(Rejection::outlier);
      decide(startup_.front(), false,
             -so3_log(startup_.front().C_body_itrs * startup_[best].C_body_itrs.transpose()));
      startup_.erase(startup_.begin());
      startup_temp_.erase(startup_temp_.begin());
      continue;
    }
    Mat3 sum = Mat3::Zero();
    for (const Observation& o : startup_) {
      if (so3_log(startup_[best].C_body_itrs * o.C_body_itrs.transpose()).norm() <= gate_rad_)
        sum += o.C_body_itrs;
    }
    const Mat3 R0 = nearest_rotation(sum);
    std::vector<Observation> buffered;
    buffered.swap(startup_);
    std::vector<std::optional<double>> temps;
    temps.swap(startup_temp_);
    for (std::size_t i = 0; i < buffered.size(); ++i) {
      const Observation& o = buffered[i];
      temp_now_ = temps[i];
      const Vec3 e = -so3_log(o.C_body_itrs * R0.transpose());
      const bool inlier = e.norm() <= gate_rad_;
      if (inlier) {
        accept(o);
      } else {
        rejected_.add(Rejection::outlier);
      }
      decide(o, inlier, e);
    }
    return;
  }
}

void Estimator::accept(const Observation& o, std::uint64_t id) {
  acc_.add(o.C_body_itrs);
  if (!first_t_) first_t_ = o.t;
  last_t_ = o.t;
  for (std::size_t k = 0; k < 3; ++k) {
    // Dec of a unit row (x, y, z): sin Dec = z, cos Dec = hypot(x, y) >= 0. Its scatter is taken
    // about the first accepted Dec0 (a shift leaves a standard deviation unchanged): sin and cos
    // of Dec - Dec0 by the angle-difference formulas, the angle by the asin series when small
    // (always, for a fixed sensor), else atan2. Exact, and well conditioned at the poles too.
    const auto row = static_cast<Eigen::Index>(k);
    const double z = o.C_body_cirs(row, 2);
    const double h = std::sqrt(o.C_body_cirs(row, 0) * o.C_body_cirs(row, 0) +
                               o.C_body_cirs(row, 1) * o.C_body_cirs(row, 1));
    if (dec_[k].n == 0) {
      dec0_sin_[k] = z;
      dec0_cos_[k] = h;
    }
    const double s = z * dec0_cos_[k] - h * dec0_sin_[k];
    const double c = h * dec0_cos_[k] + z * dec0_sin_[k];
    dec_[k].add(c > 0.0 && std::abs(s) < 1e-3 ? asin_small(s) : std::atan2(s, c));
  }
  if (!check_t0_) check_t0_ = o.t;
  ra_accepted_.add(o, *check_t0_, id, &ra_valid_);
  if (acc_.count() == 1) ref_ = o.C_body_itrs;
  const Vec3 d_ref = -so3_log(o.C_body_itrs * ref_.transpose());
  spread_.add(d_ref);
  sum_dM_ += o.C_body_itrs - ref_;
  classes_.add(o.t, d_ref);
  if (temp_now_) thermal_.add(d_ref, *temp_now_);
  add_allan(o, d_ref);
  if (longest_window_s_ > 0.0) {
    window_M_.push_back(o.C_body_itrs);
    window_t_ns_.push_back(o.t.ns);
    const auto horizon_ns = static_cast<std::int64_t>(longest_window_s_ * 1e9);
    // The expiry test reads only the times: the matrices' front is an hour of samples (~3 MB)
    // behind, out of every cache, and reading it with the time cost a miss per sample.
    while (!window_t_ns_.empty() && window_t_ns_.front() <= o.t.ns - horizon_ns) {
      window_t_ns_.pop_front();
      window_M_.pop_front();
    }
  }
}

void Estimator::add_allan(const Observation& o, const Vec3& d_ref) {
  constexpr std::size_t kIntervalsForPeriod = 16;
  if (!allan_prev_t_) {
    allan_prev_t_ = o.t;
    return;
  }
  const double dt = seconds_between(*allan_prev_t_, o.t);
  allan_prev_t_ = o.t;
  if (!allan_) {
    allan_intervals_s_.push_back(dt);
    if (allan_intervals_s_.size() < kIntervalsForPeriod) return;
    std::nth_element(allan_intervals_s_.begin(),
                     allan_intervals_s_.begin() + kIntervalsForPeriod / 2,
                     allan_intervals_s_.end());
    const double tau0 = allan_intervals_s_[kIntervalsForPeriod / 2];
    if (!(tau0 > 0.0)) {
      allan_intervals_s_.clear();
      return;
    }
    allan_.emplace(tau0);
    allan_intervals_s_.clear();
    allan_intervals_s_.shrink_to_fit();
  }
  if (dt > 5.0 * allan_->tau0_s()) allan_->break_continuity();
  allan_->add(d_ref);
}

void Estimator::RaTrack::add(const Observation& o, UtcNs t0, std::uint64_t id,
                             const RaTrack* peer) {
  const bool reuse = peer != nullptr && id != 0 && n > 0 && last_id != 0 && peer->last_id == id &&
                     peer->prev_id == last_id;
  prev_id = last_id;
  last_id = id;
  const double t = seconds_between(t0, o.t);
  ++n;
  const double inv_n = 1.0 / static_cast<double>(n);  // one division for the four means
  const double dt = t - mean_t;
  mean_t += dt * inv_n;
  m2_t += dt * (t - mean_t);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto row = static_cast<Eigen::Index>(k);
    const double x = o.C_body_cirs(row, 0), y = o.C_body_cirs(row, 1);
    if (n == 1) {
      ra[k] = std::atan2(y, x);
      step[k] = 0.0;
    } else if (reuse) {
      step[k] = peer->step[k];
      ra[k] += step[k];
    } else {
      // Unwrapped RA advances by the signed angle between consecutive xy projections, in
      // (-pi, pi]: the same as unwrapping atan2(y, x), without an atan2 per sample when the step
      // is small (asin series, exact to 1e-25 relative below 1e-3 rad).
      const double cross = px[k] * y - py[k] * x;
      const double dot = px[k] * x + py[k] * y;
      const double rr = std::sqrt((px[k] * px[k] + py[k] * py[k]) * (x * x + y * y));
      const double s = rr > 0.0 ? cross / rr : 0.0;
      if (dot > 0.0 && std::abs(s) < 1e-3) {
        step[k] = asin_small(s);
      } else {
        step[k] = std::atan2(cross, dot);
      }
      ra[k] += step[k];
    }
    px[k] = x;
    py[k] = y;
    const double dy = ra[k] - mean_ra[k];
    mean_ra[k] += dy * inv_n;
    m2_ra[k] += dy * (ra[k] - mean_ra[k]);
    c_t_ra[k] += dt * (ra[k] - mean_ra[k]);
  }
}

namespace {

/// The published std's with the n_eff of `spread` (method.md section 9).
FigureIntervals intervals_of(const ErrorFigures& f, const StdIntervals& spread) {
  FigureIntervals out;
  for (std::size_t k = 0; k < 3; ++k) {
    if (!f.error[k] || !spread.axis[k]) continue;
    const double sd = f.error[k]->std_arcsec, n_eff = spread.axis[k]->n_eff;
    out.axis[k] = SpreadInterval{sd, n_eff, std_interval(sd, n_eff)};
  }
  if (f.error[0] && f.error[1] && spread.cross_boresight) {
    const double sd = std::hypot(f.error[0]->std_arcsec, f.error[1]->std_arcsec);
    const double n_eff = spread.cross_boresight->n_eff;
    out.cross_boresight = SpreadInterval{sd, n_eff, std_interval(sd, n_eff)};
  }
  return out;
}

/// The Earth-rate check (method.md section 6): the boresight's RA rate z against the Earth's
/// rotation rate within `tolerance` (relative); failed if most samples are outliers.
void check_earth_rate(EarthRateCheck& er, const RunningLine& z, bool mostly_outliers,
                      double tolerance) {
  er.reference_rad_s = kEraRateRadPerS;
  er.measured_rad_s = z.slope();
  er.slope_sigma_rad_s = z.slope_sigma();
  const double span_s = z.n > 1 ? 2.0 * std::sqrt(3.0 * z.m2_x / static_cast<double>(z.n))
                                : 0.0;  // ~ time span for uniform sampling
  if (er.measured_rad_s) {
    const double diff = *er.measured_rad_s - er.reference_rad_s;
    er.relative_error = diff / er.reference_rad_s;
    const bool significant =
        !er.slope_sigma_rad_s || std::abs(diff) > kSlopeSignificance * *er.slope_sigma_rad_s;
    // Under 60 s the check decides only when the slope's own standard error allows it: a
    // failure far outside its sigma (a wrong convention is off by orders of magnitude), or a
    // pass whose whole 5-sigma band lies inside the tolerance.
    const double tol_rad_s = tolerance * er.reference_rad_s;
    const bool sigma_known = er.slope_sigma_rad_s && z.n >= kMinShortCheckSamples;
    const bool short_fail = sigma_known && std::abs(diff) > tol_rad_s && significant;
    const bool short_pass =
        sigma_known && std::abs(diff) + kSlopeSignificance * *er.slope_sigma_rad_s <= tol_rad_s;
    if (span_s < kMinCheckSpanS && !short_fail && !short_pass) {
      er.verdict = EarthRateVerdict::insufficient;
      er.reason = "less than 60 s of data: the Earth-rate check needs a longer span";
    } else if (std::abs(*er.relative_error) > tolerance && significant) {
      er.verdict = EarthRateVerdict::fail;
      char buf[400];
      std::snprintf(buf, sizeof buf,
                    "boresight RA rate %.6e rad/s differs from the Earth rotation rate %.6e rad/s "
                    "by %.3g %% (tolerance %.3g %%): the quaternion order or direction is wrong "
                    "(tracker.quaternion_order / quaternion_direction), the sensor is not fixed, "
                    "or the clock drifts (method.md section 6)",
                    *er.measured_rad_s, er.reference_rad_s, 100.0 * *er.relative_error,
                    100.0 * tolerance);
      er.reason = buf;
    } else {
      er.verdict = EarthRateVerdict::pass;
    }
  }
  if (mostly_outliers) {
    if (!er.reason.empty()) er.reason += "; ";
    er.reason +=
        "most samples are outliers about one Earth-fixed frame: the quaternion "
        "convention is wrong or the sensor moved";
    if (er.verdict == EarthRateVerdict::pass) er.verdict = EarthRateVerdict::fail;
  }
}

/// The rolling windows' figures, from the samples of the longest (M, their times t_ns).
void window_figures(std::vector<WindowFigures>& out, const Ring<Mat3>& M,
                    const Ring<std::int64_t>& t_ns, const EstimatorConfig& cfg,
                    double nominal_period_s) {
  if (!t_ns.empty()) {
    const std::int64_t t_end_ns = t_ns.back();
    for (double w : cfg.windows_s) {
      const auto horizon_ns = static_cast<std::int64_t>(w * 1e9);
      std::size_t count = 0;
      while (count < t_ns.size() && t_ns[t_ns.size() - 1 - count] > t_end_ns - horizon_ns) {
        ++count;
      }
      const std::size_t first = t_ns.size() - count;
      WindowFigures wf{
          w,
          exact_figures(count, [&](std::size_t i) -> const Mat3& { return M[first + i]; }),
          {},
          std::nullopt};
      if (count >= 2) {
        std::vector<Vec3> e(count);
        const Mat3 RT = wf.figures.C_body_itrs_opt.transpose();
        for (std::size_t i = 0; i < count; ++i) e[i] = -so3_log(M[first + i] * RT);
        wf.intervals = intervals_of(wf.figures, std_intervals(e));
        if (count >= 3) {
          // At the night's nominal period, so that a window's gaps are told as the night's are.
          ErrorClassAccumulator classes(nominal_period_s);
          for (std::size_t i = 0; i < count; ++i) classes.add(UtcNs{t_ns[first + i]}, e[i]);
          wf.error_classes = classes.result(tau_scales(
              boresight_dec_rad(wf.figures.C_body_itrs_opt), cfg.pixel_scale_arcsec, cfg.fov_deg));
        }
      }
      out.push_back(std::move(wf));
    }
  } else {
    for (double w : cfg.windows_s) out.push_back({w, ErrorFigures{}, {}, std::nullopt});
  }
}

}  // namespace

EstimatorSummary Estimator::summary(Scope scope) const {
  if (!startup_.empty()) {
    Estimator settled = *this;
    settled.sink_ = nullptr;  // a what-if: its decisions are not the real ones
    settled.resolve_startup(true);
    return settled.summary(scope);
  }
  EstimatorSummary s;
  finalize(s, scope);
  return s;
}

void Estimator::finalize(EstimatorSummary& s, Scope scope) const {
  s.accepted = acc_.count();
  s.rejected = rejected_;
  s.pending_startup = startup_.size();
  s.first_t = first_t_;
  s.last_t = last_t_;
  s.aberration = cfg_.aberration;
  if (acc_.count() > 0) s.figures = acc_.figures();
  if (acc_.count() >= 2) {
    // Errors about the final R = exp(-[c x]) ref: e_i = L d_i - c (frame_accumulator.hpp).
    const Vec3 c = -so3_log(s.figures.C_body_itrs_opt * ref_.transpose());
    const Mat3 L = Mat3::Identity() - 0.5 * skew(c);
    s.intervals = intervals_of(s.figures, spread_.result(L, c));
  }
  if (acc_.count() >= 3) {
    s.error_classes = classes_.result(tau_scales(boresight_dec_rad(s.figures.C_body_itrs_opt),
                                                 cfg_.pixel_scale_arcsec, cfg_.fov_deg));
    s.thermal = thermal_.result();
  }
  if (acc_.count() > 0) {
    const Mat3 B = sum_dM_ + static_cast<double>(acc_.count()) * ref_;
    s.C_body_itrs_mean_of_axes = mean_of_axes_frame(B);
    s.mean_of_axes_angle_arcsec = rad_to_arcsec(
        so3_log(*s.C_body_itrs_mean_of_axes * s.figures.C_body_itrs_opt.transpose()).norm());
  }
  // Outliers (misidentifications, up to degrees) would bias a least-squares slope, so the rates
  // come from accepted samples -- unless most samples are outliers, which is itself the sign of a
  // wrong convention: then every valid sample tells the rate.
  const std::uint64_t outliers = rejected_[Rejection::outlier];
  const bool mostly_outliers = valid_seen_ >= 10 && 2 * outliers > valid_seen_;
  const RaTrack& ra = mostly_outliers ? ra_valid_ : ra_accepted_;
  for (std::size_t k = 0; k < 3; ++k) {
    if (auto sd = dec_[k].stddev()) s.axes[k].dec_std_arcsec = *sd * kArcsecPerRad;
    s.axes[k].ra_rate_rad_s = ra.line(k).slope();
  }
  check_earth_rate(s.earth_rate, ra.line(2), mostly_outliers, cfg_.earth_rate_tolerance);
  if (allan_) s.allan = allan_->result();
  if (scope == Scope::without_windows) return;
  window_figures(s.windows, window_M_, window_t_ns_, cfg_, classes_.nominal_period_s());
}

}  // namespace nightsky
