// Where nightskyd's record stream is cut between two nights, so that the sample that starts a
// new night (night_splitter.hpp) is the new night's first sample, in its capture and its
// figures, and in no other: the old session's capture then replays to its final stats.json.
//
// Gaps are measured in one time base across clock steps: at a `clock_step` event the previous
// sample's tag is moved by the step (NightSplitter::shift), so a gap is the time that passed on the
// monotonic clock and a step is never a new night (docs/clock.md).
//
// Every record the daemon writes passes through feed() first; the boundary decodes nothing
// itself. It observes the session's front (FrontObserver: the samples that reach the estimator
// and the clock steps, as the daemon feeds the records it writes to that front; attach()), and
// asks that front whether a request is pending. While a new night would start -- the last
// usable sample is at least the gap ago -- a sample request's `tx` record and everything after
// it are held back (not written, not fed) until the request closes; meanwhile a copy of the
// pipeline's front (PipelineFront's copy constructor, taken at that tx) reads the held records,
// so the boundary knows when the request closes and whether its reply gives a usable sample,
// and the session's pipeline is left as it was. It closes by a usable reply (the held records
// go to a new session, begun first), or by anything else (a NACK, a bad reply, a timeout at the
// next `tx`, the link closing: they go to the current session, in order). So at most one
// request's records (< the reply timeout) wait, and only while the tracker is silent or failing
// for longer than the gap, i.e. in daylight; the look-ahead exists only then.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "nightsky/acquisition/acquisition_config.hpp"
#include "nightsky/capture/capture_record.hpp"
#include "nightsky/daemon/night_splitter.hpp"
#include "nightsky/earth/site_config.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"
#include "nightsky/pipeline/pipeline_front.hpp"

namespace nightsky {

class NightBoundary : public FrontObserver {
 public:
  NightBoundary(const PipelineConfig& pipeline, const SessionConfig& session,
                const SiteConfig& site = {});
  ~NightBoundary() override = default;
  NightBoundary(const NightBoundary&) = delete;
  NightBoundary& operator=(const NightBoundary&) = delete;

  /// The session's front, to which the daemon feeds every record it writes (after a resume's
  /// read) and whose events it gives to this observer (on_screened, on_clock_step): the
  /// boundary asks it whether a request is pending and copies it to look ahead. Again for each
  /// new session; it is not fed once the boundary is gone.
  void attach(const PipelineFront& front);
  /// The same for a Pipeline's front, observed through the pipeline (tests, a replay).
  void attach(Pipeline& p);

  // FrontObserver: the attached front's events.
  void on_screened(UtcNs t, const std::optional<Rejection>& rejected) override;
  void on_clock_step(double step_s) override;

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

  /// The next record of the stream. The records released must be fed to the attached front
  /// (after a new night: to the next session's, attached first) before the next feed().
  Release feed(CaptureRecord rec);
  /// Whatever is held, for the current session (it ends, or the daemon stops).
  std::vector<CaptureRecord> release();
  /// A request is pending in the stream fed so far (held records included): the request
  /// engine's half-duplex rule.
  bool request_pending() const;
  bool holding() const { return !held_.empty(); }
  /// A session begins: its last usable sample (a resumed one) or none (a new one).
  void reset(std::optional<UtcNs> last) { splitter_.reset(last); }
  const NightSplitter& splitter() const { return splitter_; }

 private:
  /// The copy of the session's front that reads the held records (only while holding).
  struct Lookahead final : FrontSink {
    explicit Lookahead(const PipelineFront& of) : front(of, *this) {}
    void on_sample(SampleEvent&& ev) override;
    void on_clock_step(UtcNs t, double step_s) override;
    /// The samples the latest record closed (usually 0 or 1): time tag, usable.
    std::vector<std::pair<UtcNs, bool>> closed;
    /// Clock steps in the records it read, in ns: not yet applied to the splitter.
    std::int64_t shift_ns = 0;
    PipelineFront front;
  };
  /// Whether this tx, read by a look-ahead that also read the records before it, holds.
  bool holds(Lookahead& look, UtcNs t);

  const PipelineFront* front_ = nullptr;
  NightSplitter splitter_;
  std::int64_t latency_ns_ = 0;
  std::vector<CaptureRecord> held_;
  std::unique_ptr<Lookahead> look_;
};

}  // namespace nightsky
