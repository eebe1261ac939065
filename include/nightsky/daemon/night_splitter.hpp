// When one night ends and the next begins, decided from the time tags of the samples that reach
// the estimator, and nothing else: no clock is read here (the daemon passes the time tags; tests
// pass chosen ones). Two rules, either of which starts a new night:
//   - the gap ([session] new_night_after_gap_s): at least that long since the previous sample;
//   - dusk ([session] new_night_at_sun_altitude_deg, with [site]): the Sun set through that
//     altitude (a descending crossing, dusk_crossings.hpp) since the previous sample. A night then
//     runs from one dusk to the next, whether or not the tracker kept solving through the dawn
//     and the day between.
//
// A sample counts when it passes every check before the estimator (a complete reply, a valid
// return code and quaternion, the clock rule: pipeline/pipeline_front.hpp), whatever the
// estimator's outlier gate then says: after a day the mount may have settled by more than the
// gate, and judging the first sample of the next night against the previous night's frame would
// reject that whole night as outliers. In daylight the tracker has no valid solution, so the day
// is a gap in these samples.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <optional>

#include "nightsky/acquisition/acquisition_config.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/daemon/dusk_crossings.hpp"
#include "nightsky/earth/earth_config.hpp"
#include "nightsky/earth/site_config.hpp"

namespace nightsky {

class NightSplitter {
 public:
  /// The gap rule only.
  explicit NightSplitter(const SessionConfig& cfg);
  /// Both rules: the dusk rule when cfg.new_night_at_sun_altitude_deg is set (the site's latitude
  /// and longitude must then be set: validate_config checks it).
  NightSplitter(const SessionConfig& cfg, const SiteConfig& site, const EarthConfig& earth);

  /// Whether a sample tagged `t` starts a new night: the night has a previous sample and
  /// t - previous >= new_night_after_gap_s (> 0), or the Sun set through the altitude in
  /// (previous, t]. Does not record the sample (non-const: the Sun's grid is evaluated lazily).
  bool starts_new_night(UtcNs t);
  /// The dusk in (previous sample, t], if the dusk rule is on and there is one.
  std::optional<UtcNs> dusk_before(UtcNs t);
  /// The sample tagged `t` belongs to the current night (after starts_new_night was asked; a
  /// time tag before the latest one, a clock step, is kept as the latest too: the gap is measured
  /// from the most recent sample the night received).
  void add(UtcNs t);
  /// The wall clock stepped by `ns` (a clock_step event): the previous sample's tag is moved into
  /// the new time base, so that the gap is the time that passed (the monotonic clock's), and a
  /// step is never a new night.
  void shift(std::int64_t ns) {
    if (last_) last_->ns += ns;
  }
  /// A new night begins; `last` seeds it (a resumed session: its last sample), or nothing.
  void reset(std::optional<UtcNs> last = std::nullopt);

  std::optional<UtcNs> last() const { return last_; }
  /// The gap in ns; 0 = never.
  std::int64_t gap_ns() const { return gap_ns_; }
  /// The dusk rule (nullopt: off).
  const std::optional<DuskCrossings>& dusk() const { return dusk_; }

 private:
  std::int64_t gap_ns_ = 0;
  std::optional<UtcNs> last_;
  std::optional<DuskCrossings> dusk_;
};

}  // namespace nightsky
