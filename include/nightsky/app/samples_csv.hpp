// Per-sample export (nightsky-replay --samples-csv): a second pass over the captures, with the
// errors taken about the *final* fixed frame of the first pass (the exact two-pass definition).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nightsky/app/config.hpp"
#include "nightsky/core/linalg.hpp"
#include "nightsky/core/result.hpp"

namespace nightsky {

/// Columns: t_ns, utc, status (accepted|outlier|<rejection>), q0..q3 (C_body_gcrs, nightsky's
/// scalar-first convention, as reported), e_x/e_y/e_z arcsec about R, then RA/Dec (deg, CIRS) of
/// the body x, y, z axes. Returns the number of rows written.
Expected<std::uint64_t, std::string> write_samples_csv(const std::vector<std::string>& captures,
                                                       const Config& cfg,
                                                       const Mat3& C_body_itrs_opt,
                                                       const std::string& out_path);

}  // namespace nightsky
