// The report's series: one replay, the estimator's decisions, errors about the final fixed frame
// (report.hpp).
#include <algorithm>
#include <cmath>
#include <limits>

#include "nightsky/core/units.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "nightsky/report/report.hpp"

namespace nightsky {

namespace {

/// One accepted sample, as seen during the replay.
struct ValidSample {
  std::int64_t t_ns;
  Vec3 d_rad;  ///< -log(M_i A^T), M_i = C_body_itrs, A the anchor
  std::array<double, 3> dec_rad;
  double ra_z_rad;          ///< unwrapped
  float temp_c;             ///< NaN: no telemetry
  std::size_t segment = 0;  ///< clock segment (pipeline.hpp): only the headline's are drawn
};

/// Unwraps an angle series (jumps of more than pi are turns).
struct Unwrapper {
  bool started = false;
  double prev = 0.0;
  double turns = 0.0;
  double operator()(double a) {
    if (started) {
      if (a - prev > kPi) turns -= 1.0;
      if (a - prev < -kPi) turns += 1.0;
    }
    started = true;
    prev = a;
    return a + 2.0 * kPi * turns;
  }
};

double median_interval_s(std::vector<std::int64_t> t_ns) {
  std::vector<std::int64_t> d;
  d.reserve(t_ns.size());
  std::sort(t_ns.begin(), t_ns.end());
  for (std::size_t i = 1; i < t_ns.size(); ++i)
    if (t_ns[i] > t_ns[i - 1]) d.push_back(t_ns[i] - t_ns[i - 1]);
  if (d.empty()) return 0.0;
  auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return static_cast<double>(*mid) * 1e-9;
}

/// The report's time origin: the first request, and its hour of the day.
std::int64_t set_time_origin(ReportData& r, const std::vector<std::int64_t>& request_ns) {
  std::int64_t t0_ns = 0;
  if (!request_ns.empty()) t0_ns = *std::min_element(request_ns.begin(), request_ns.end());
  r.t0 = UtcNs{t0_ns};
  constexpr std::int64_t kNsPerDay = 86400LL * kNsPerSecond;
  const std::int64_t day0 =
      (t0_ns >= 0 ? t0_ns / kNsPerDay : (t0_ns - kNsPerDay + 1) / kNsPerDay) * kNsPerDay;
  r.day_offset_h = static_cast<double>(t0_ns - day0) / (3600.0 * kNsPerSecond);
  return t0_ns;
}

/// The plotted series from the accepted samples in time order: the errors about the final frame
/// (A_RT: the anchor times the final R^T), the declination deviations, RA and temperature.
void fill_sample_series(ReportData& r, std::vector<ValidSample>& valid, const Mat3& A_RT,
                        std::int64_t t0_ns) {
  const auto rel_s = [&](std::int64_t t) { return static_cast<double>(t - t0_ns) * 1e-9; };
  const auto by_time = [](const ValidSample& a, const ValidSample& b) { return a.t_ns < b.t_ns; };
  if (!std::is_sorted(valid.begin(), valid.end(), by_time))
    std::stable_sort(valid.begin(), valid.end(), by_time);
  r.t_s.reserve(valid.size());
  for (auto& v : r.error_arcsec) v.reserve(valid.size());
  std::array<double, 3> dec_sum{};
  std::vector<std::array<double, 3>> dec;
  dec.reserve(valid.size());
  for (const ValidSample& s : valid) {
    const Vec3 e = -so3_log(so3_exp(-s.d_rad) * A_RT);
    r.t_s.push_back(rel_s(s.t_ns));
    for (std::size_t k = 0; k < 3; ++k) {
      r.error_arcsec[k].push_back(rad_to_arcsec(e[static_cast<Eigen::Index>(k)]));
      dec_sum[k] += s.dec_rad[k];
    }
    dec.push_back(s.dec_rad);
    r.ra_z_rad.push_back(s.ra_z_rad);
    r.detector_temp_c.push_back(static_cast<double>(s.temp_c));
    if (!std::isnan(s.temp_c)) r.has_telemetry = true;
  }
  const std::size_t n = r.t_s.size();
  for (std::size_t k = 0; k < 3; ++k) {
    const double mean = n ? dec_sum[k] / static_cast<double>(n) : 0.0;
    r.dec_dev_arcsec[k].reserve(n);
    for (const auto& d : dec) r.dec_dev_arcsec[k].push_back(rad_to_arcsec(d[k] - mean));
  }
}

}  // namespace

Expected<ReportData, std::string> collect_report_data(const std::vector<std::string>& captures,
                                                      const PipelineConfig& cfg,
                                                      const ConfigProvenance& provenance) {
  ReportData r;
  r.captures = captures;
  r.config = cfg;

  Pipeline pipeline(cfg, Pipeline::Source::replay);
  pipeline.set_config_provenance(provenance);
  std::vector<ValidSample> valid;
  std::vector<std::int64_t> request_ns;
  std::vector<std::pair<std::int64_t, Rejection>> rejected;
  std::vector<std::int64_t> outlier_ns;
  std::vector<std::int64_t> reconnect_ns;
  std::optional<Mat3> anchor;
  std::vector<Mat3> anchors;  ///< per clock segment: the first sample of each
  Unwrapper ra_z;
  std::uint64_t resets_seen = 0;

  pipeline.set_sample_hook([&](const SampleEvent& ev) {
    // A link reset (end of a capture file, link closed) happened since the last sample: this is
    // the first sample after the reconnect.
    if (pipeline.link_resets() != resets_seen) {
      resets_seen = pipeline.link_resets();
      if (!request_ns.empty()) reconnect_ns.push_back(ev.t.ns);
    }
    request_ns.push_back(ev.t.ns);
    if (ev.rejected == Rejection::outlier) {
      outlier_ns.push_back(ev.t.ns);
      return;
    }
    if (ev.rejected) {
      rejected.emplace_back(ev.t.ns, *ev.rejected);
      return;
    }
    const Observation& o = *ev.obs;
    // Samples of each clock segment about that segment's own anchor (a step changes the frame).
    const std::size_t seg = pipeline.clock_steps();
    while (anchors.size() <= seg) anchors.push_back(o.C_body_itrs);
    ValidSample s;
    s.segment = seg;
    s.t_ns = ev.t.ns;
    s.d_rad = -so3_log(o.C_body_itrs * anchors[seg].transpose());
    for (int k = 0; k < 3; ++k)
      s.dec_rad[static_cast<std::size_t>(k)] = axis_ra_dec(o.C_body_cirs, k).dec_rad;
    s.ra_z_rad = ra_z(axis_ra_dec(o.C_body_cirs, 2).ra_rad);
    // The front's conversion from counts (the one the estimator's thermal figures took).
    s.temp_c = ev.detector_temp_degC ? static_cast<float>(*ev.detector_temp_degC)
                                     : std::numeric_limits<float>::quiet_NaN();
    valid.push_back(s);
  });
  CaptureReaderOptions reader;
  reader.decompress_thread = true;  // one night: decompressed on a second core
  auto replayed = replay_captures(captures, pipeline, {}, reader);
  if (!replayed) return Unexpected{replayed.error().to_string()};
  pipeline.finish();

  r.stats = pipeline.stats_snapshot();
  const EstimatorSummary summary = pipeline.summary();
  if (pipeline.clock_steps() > 0) {
    // After a clock step the figures are the headline segment's (docs/method.md, "Clock steps"):
    // so are the plotted samples; the others are in their own frames.
    const std::size_t head = pipeline.headline_segment();
    std::erase_if(valid, [&](const ValidSample& v) { return v.segment != head; });
    if (head < anchors.size()) anchor = anchors[head];
  } else if (!anchors.empty()) {
    anchor = anchors[0];
  }

  const std::int64_t t0_ns = set_time_origin(r, request_ns);
  const auto rel_s = [&](std::int64_t t) { return static_cast<double>(t - t0_ns) * 1e-9; };

  r.period_s = median_interval_s(request_ns);
  for (const auto& [t, why] : rejected) r.rejections.push_back({rel_s(t), why});
  for (std::int64_t t : outlier_ns) r.outlier_t_s.push_back(rel_s(t));
  for (std::int64_t t : reconnect_ns) r.reconnect_t_s.push_back(rel_s(t));
  for (const Mark& m : pipeline.marks()) r.marks.push_back({rel_s(m.t.ns), m.text});

  // Errors about the final R: M_i = exp(-[d_i x]) A, e_i = -log(M_i R^T).
  const Mat3 A_RT =
      anchor ? Mat3(*anchor * summary.figures.C_body_itrs_opt.transpose()) : Mat3(Mat3::Identity());
  fill_sample_series(r, valid, A_RT, t0_ns);
  const std::size_t n = r.t_s.size();

  // Gaps (evenly spaced samples assumed). The Allan deviation is the estimator's, the one the
  // stats document publishes, with its intervals.
  const double max_step_s = ReportData::kGapPeriods * r.period_s;
  for (std::size_t i = 1; i < n; ++i)
    if (r.period_s > 0.0 && r.t_s[i] - r.t_s[i - 1] > max_step_s)
      r.gaps.push_back({r.t_s[i - 1], r.t_s[i]});
  r.allan = summary.allan;
  return r;
}

}  // namespace nightsky
