// Where nightskyd's record stream is cut between two nights, so that the sample that starts a
// new night (night_splitter.hpp) is the new night's first sample, in its capture and its
// figures, and in no other: the old session's capture then replays to its final stats.json.
//
// Gaps are measured in one time base across clock steps: at a `clock_step` event the previous
// sample's tag is moved by the step (NightSplitter::shift), so a gap is the time that passed on the
// monotonic clock and a step is never a new night (docs/clock.md).
//
// Every record the daemon writes passes through feed() first. A SampleScreen (the Pipeline's
// checks before the estimator, pipeline/sample_screen.hpp) sees every record, so the boundary
// knows when a request is pending and whether its reply gives a usable sample. While a new
// night would start -- the last usable sample is at least the gap ago -- a sample request's
// `tx` record and everything after it are held back (not written, not fed) until the request
// closes: by a usable reply (the held records go to a new session, begun first), by anything
// else (a NACK, a bad reply, a timeout at the next `tx`, the link closing: they go to the current
// session, in order). So at most one request's records (< the reply timeout) wait, and only
// while the tracker is silent or failing for longer than the gap, i.e. in daylight.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <optional>
#include <vector>

#include "nightsky/capture/capture_record.hpp"
#include "nightsky/daemon/daemon_config.hpp"
#include "nightsky/daemon/night_splitter.hpp"
#include "nightsky/earth/site_config.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"
#include "nightsky/pipeline/sample_screen.hpp"

namespace nightsky {

class NightBoundary {
 public:
  NightBoundary(const PipelineConfig& pipeline, const SessionConfig& session,
                const SiteConfig& site = {});

  struct Release {
    /// The records are the first of a new night: close the session, open the next, then write
    /// them there. `gap_s`: from the previous night's last usable sample.
    bool new_night = false;
    double gap_s = 0.0;
    /// When the Sun set through [session] new_night_at_sun_altitude_deg between the two (the
    /// dusk rule; nullopt: the gap rule alone, or the dusk rule off).
    std::optional<UtcNs> dusk;
    std::vector<CaptureRecord> records;  ///< to write now, in order (empty: held)
  };

  /// The next record of the stream.
  Release feed(CaptureRecord rec);
  /// Whatever is held, for the current session (it ends, or the daemon stops).
  std::vector<CaptureRecord> release();
  /// A request is pending in the stream fed so far (held records included): the request
  /// engine's half-duplex rule.
  bool request_pending() const { return screen_.request_pending(); }
  bool holding() const { return !held_.empty(); }
  /// A session begins: its last usable sample (a resumed one) or none (a new one).
  void reset(std::optional<UtcNs> last) { splitter_.reset(last); }
  const NightSplitter& splitter() const { return splitter_; }

 private:
  void note_usable();
  /// A `clock_step` ev record: the splitter's time base follows the step.
  void on_clock_step(const CaptureRecord& rec);

  /// Steps seen since the pending request's tx (its sample's tag is in the time base before them).
  std::int64_t shift_since_tx_ns_ = 0;
  /// The shift that applies to the samples the current record closed.
  std::int64_t closed_shift_ns_ = 0;

  SampleScreen screen_;
  NightSplitter splitter_;
  std::int64_t latency_ns_ = 0;
  std::vector<CaptureRecord> held_;
};

}  // namespace nightsky
