// The paper's mean-of-axes fixed frame (eq. 23-27), reported beside the exact Wahba solution
// (method.md section 4: R = polar factor of B = sum_i M_i, eq. 19).
//
// Rows k of M_i = C_body_itrs(i) are the measured body axes k in ITRS (eq. 20-22), so row k of
// B / N is their mean. The paper builds its frame from the means:
//   z_opt = mean(z_i) / |mean(z_i)|                                        (eq. 23)
//   r_1   = mean(x_i) / |mean(x_i)|                                        (eq. 24)
//   x_opt = the unit vector perpendicular to z_opt nearest r_1             (eq. 25, see below)
//   y_opt = z_opt x x_opt                                                  (eq. 26)
//   C_opt = [x_opt y_opt z_opt]^T                                          (eq. 27)
// Eq. 25 as printed, x_opt = z_opt x r_1 / |z_opt x r_1|, is a typo: z x x points along y, and
// with eq. 26 it would give rows (y, -x, z), a quarter turn about the boresight. The text around
// it says the first axis is built from the mean of the measured first axes subject to being
// perpendicular to the third, which is (z_opt x r_1) x z_opt / |.| = normalised
// r_1 - (r_1 . z_opt) z_opt; that is what is computed, and eq. 26 then completes a right-handed
// frame. The scale of B does not matter (every step normalises), so B may be the sum or mean.
//
// Both frames estimate the same rotation; they differ at second order in the scatter (the mean
// of axes favours the boresight, the polar factor weighs the three axes equally), so for
// errors of a few arcseconds they agree to micro-arcseconds, and exactly for noise-free samples.
#pragma once

#include "nightsky/estimator/layer.hpp"

#include "nightsky/core/linalg.hpp"

namespace nightsky {

/// The paper's frame C_opt (eq. 23-27) from B = sum_i M_i (rows of M_i: body axes in ITRS).
/// Requires mean z and mean x not parallel (always so for attitudes within ~90 deg).
Mat3 mean_of_axes_frame(const Mat3& B);

/// Rotation angle (arcsec) between mean_of_axes_frame(B) and nearest_rotation(B):
/// |log(C_mean C_polar^T)|, exact down to zero (no acos).
double mean_of_axes_vs_polar_arcsec(const Mat3& B);

}  // namespace nightsky
