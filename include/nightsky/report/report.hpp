// The morning report (docs/report.md): one self-contained HTML page (inline SVG and
// CSS, no scripts, no external resources) with the night's figures against the specification
// and the plots a test engineer reads them by.
//
// collect_report_data() replays the captures once through the Pipeline (the published figures,
// stats-json.md) and keeps, per accepted sample (the estimator's decision, made once on arrival:
// the plots show exactly the samples the figures count), the small rotation d_i = -log(M_i A^T)
// about a fixed anchor A (the first accepted M_i) with its RA/Dec. Once the final fixed frame
// R = summary().figures.C_body_itrs_opt is known, each error is taken exactly about it,
// e_i = -log(exp(-[d_i x]) A R^T) (docs/method.md, the two-pass definition) -- one pass over the
// bytes instead of two.
#pragma once

#include "nightsky/report/layer.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "nightsky/core/rejection.hpp"
#include "nightsky/core/result.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/estimator/allan.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {

/// A stretch without accepted samples longer than ReportData::kGapPeriods nominal periods.
struct ReportGap {
  double begin_s = 0.0;  ///< last sample before the gap (ReportData time base)
  double end_s = 0.0;    ///< first sample after it
};

struct ReportMark {
  double t_s = 0.0;
  std::string text;
};

struct ReportRejection {
  double t_s = 0.0;
  Rejection reason = Rejection::timeout;
};

/// Everything the report draws. Times are seconds since t0 (the first sample's time tag).
struct ReportData {
  static constexpr double kGapPeriods = 5.0;  ///< a gap is > 5 nominal sample periods

  std::vector<std::string> captures;
  PipelineConfig config;
  /// The stats document of the replay (nightsky-stats/1) as C++ values: every table reads its
  /// fields, so a renamed key is a compile error here, not an "n/a" on the page.
  StatsSnapshot stats;

  UtcNs t0;                   ///< time base of every *_s below
  double day_offset_h = 0.0;  ///< hours from 00:00 UTC of t0's day to t0 (time axes in UTC)
  double period_s = 0.0;      ///< nominal sample period: median request interval (0: unknown)

  // The accepted samples (the estimator's decisions), time order.
  std::vector<double> t_s;
  std::array<std::vector<double>, 3> error_arcsec;    ///< e_x, e_y, e_z about the final R
  std::array<std::vector<double>, 3> dec_dev_arcsec;  ///< Dec_k - mean Dec_k (CIRS)
  std::vector<double> ra_z_rad;                       ///< boresight RA, unwrapped (CIRS)
  std::vector<double> detector_temp_c;                ///< NaN where the sample had none
  bool has_telemetry = false;                         ///< some sample carried a temperature

  std::vector<double> outlier_t_s;          ///< rejected by the estimator's gate (outliers)
  std::vector<ReportRejection> rejections;  ///< link / validity / clock rejections
  std::vector<ReportGap> gaps;
  std::vector<double> reconnect_t_s;  ///< first sample after a link reset (file end, link closed)
  std::vector<ReportMark> marks;
  AllanResult allan;  ///< of the accepted errors, tau0 = period_s, broken at gaps
};

/// Replays `captures` with `cfg` and collects the report's series. An error names the file and
/// line (a malformed capture).
Expected<ReportData, std::string> collect_report_data(const std::vector<std::string>& captures,
                                                      const PipelineConfig& cfg,
                                                      const ConfigProvenance& provenance = {});

struct ReportOptions {
  std::string title = "Star tracker relative accuracy: night-sky test";
  int plot_width_px = 1160;  ///< SVG width of a full-width plot (its data area is ~1070 columns)
};

/// The HTML page. Each plot is an <svg class="plot" id="plot-..."> (docs/report.md lists them).
std::string render_report_html(const ReportData& data, const ReportOptions& options = {});

}  // namespace nightsky
