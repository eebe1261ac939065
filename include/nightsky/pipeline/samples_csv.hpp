// Per-sample export (nightsky-replay --samples-csv): a second pass over the captures, with the
// errors taken about the *final* fixed frame of the first pass (the exact two-pass definition).
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <cstdint>
#include <string>
#include <vector>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/result.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"

namespace nightsky {

/// Columns: t_ns, utc, status (accepted|outlier|<rejection>: the estimator's decision, so the
/// counts equal the stats document's), q0..q3 (C_body_gcrs, nightsky's scalar-first convention,
/// as reported), e_x/e_y/e_z arcsec about R (the final frame), RA/Dec (deg, CIRS) of the body x,
/// y, z axes, then judged_e_x/y/z arcsec: the error about the frame the sample was judged against
/// on arrival (what the outlier gate saw). Returns the number of rows written. `out_path` follows
/// the rule of core/safe_output.hpp ("-": standard output; a FIFO, device or directory is
/// refused; a file is replaced atomically, so a failure leaves the previous one intact).
Expected<std::uint64_t, std::string> write_samples_csv(const std::vector<std::string>& captures,
                                                       const PipelineConfig& cfg,
                                                       const Mat3& C_body_itrs_opt,
                                                       const std::string& out_path);

}  // namespace nightsky
