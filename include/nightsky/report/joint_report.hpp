// The joint report (`nightsky-report --joint A B [C ...] -o joint.html`, docs/report.md): one page
// over several trackers of one mount (docs/method.md section 11), drawn from the same JointRun
// and nightsky-joint/1 document as `nightsky-replay --joint --json`, plus the series the figures
// need, collected from the paired epochs as the replay streams:
//   - per epoch and tracker the small rotation d_k = -log(M_k A_k^T) about an anchor A_k (the
//     tracker's first paired M); once the final frames R_k are known, e_k = -log(exp(-[d_k x])
//     A_k R_k^T) and u_k = R_k^T e_k exactly (as the single report does);
//   - the common part per epoch: the estimate c = (sum W_k)^-1 sum W_k u_k, W_k the inverse of
//     tracker k's own covariance in ITRS, R_k^T diag(own variance) R_k (the hat's figures; an
//     upper bound where the variance is not significant). It holds the common motion plus a
//     residual of the trackers' own noise of covariance (sum W_k)^-1 (its std is drawn);
//   - per pair, the inter-boresight angle of every epoch.
// Memory: one Vec3 per tracker and a double per pair per epoch (the plots need the night).
#pragma once

#include "nightsky/report/layer.hpp"

#include <array>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/core/result.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/estimator/allan.hpp"
#include "nightsky/joint/joint_replay.hpp"

namespace nightsky {

struct JointReportData {
  JointRun run;
  nlohmann::json doc;  ///< make_joint_json(run): every number on the page comes from it

  UtcNs t0;                   ///< first paired epoch (its trackers' mean tag)
  double day_offset_h = 0.0;  ///< hours from 00:00 UTC of t0's day to t0
  double period_s = 0.0;      ///< median interval between paired epochs

  std::vector<double> t_s;  ///< paired epochs, seconds since t0
  /// The common part's per-epoch estimate, arcsec: east, north, up when the site is known
  /// (common_enu), else ITRS x, y, z.
  bool common_enu = false;
  std::array<std::vector<double>, 3> common_arcsec;
  std::array<double, 3> common_residual_std_arcsec{};  ///< own noise left in the estimate
  AllanResult common_allan;  ///< of the estimate, tau0 = period_s, broken at gaps
  /// Per pair (doc["pairs"] order): the inter-boresight angle minus its mean, arcsec.
  std::vector<std::vector<double>> angle_dev_arcsec;
};

/// The series of one joint night from its paired epochs (give on_epoch to JointOptions::on_epoch
/// of the replay), then the report data once the replay's run is known.
class JointSeriesCollector {
 public:
  explicit JointSeriesCollector(std::size_t trackers);
  void on_epoch(std::span<const Mat3> M_body_itrs, std::span<const UtcNs> t);
  /// An error when the run has no joint figures or fewer than 2 epochs were seen.
  Expected<JointReportData, std::string> finish(JointRun run);

 private:
  std::size_t nt_;
  std::vector<Mat3> anchor_;
  std::vector<std::vector<Vec3>> d_;  ///< per tracker, per epoch
  std::vector<std::int64_t> t_ns_;
  std::vector<std::vector<double>> angle_;  ///< per pair
};

/// Replays the inputs as run_joint() does and collects the series. An error names the input; a
/// night with fewer than 2 paired epochs is an error (nothing to draw).
Expected<JointReportData, std::string> collect_joint_report_data(
    const std::vector<std::string>& inputs, const JointOptions& options);

struct JointReportOptions {
  std::string title = "Several star trackers on one mount: own noise and common part";
  int plot_width_px = 1160;
};

/// The HTML page (self-contained: inline SVG and CSS, no scripts). Cells carry ids the tests read
/// (docs/report.md): single-K-A, own-K-A, verdict-single-K, verdict-own-K, common-AXIS,
/// pair-A-B-{x,y,z,angle-mean,angle-std,angle-max,drift}.
std::string render_joint_report_html(const JointReportData& data,
                                     const JointReportOptions& options = {});

}  // namespace nightsky
