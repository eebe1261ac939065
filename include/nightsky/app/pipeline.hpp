// The one path from link bytes to figures, for live acquisition and replay alike:
//   capture record (tx/rx bytes, ev events) -> LinkTracker -> outcome -> validity, convention,
//   clock gate -> Estimator.
// nightskyd feeds each record to the pipeline as it appends it to the capture; nightsky-replay
// feeds the records it reads back. Same records, same order, same figures.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/app/config.hpp"
#include "nightsky/capture/capture_record.hpp"
#include "nightsky/daemon/clock_monitor.hpp"
#include "nightsky/estimator/estimator.hpp"
#include "nightsky/protocol/link_tracker.hpp"

namespace nightsky {

/// One sample as it leaves the protocol boundary (for CSV export, the report, `watch`).
struct SampleEvent {
  UtcNs t;                            ///< time tag
  std::optional<Rejection> rejected;  ///< link/validity/clock reason; nullopt: to the estimator
  std::optional<Mat3> C_body_gcrs;    ///< when the quaternion was valid
  std::optional<nsp::TrackerSolution> solution;
};

struct Mark {
  UtcNs t;
  std::string text;
};

/// Counters of the clock-discipline events seen in the capture (issue: GPS-disciplined tags).
struct ClockSummary {
  std::uint64_t events = 0;
  std::optional<ClockState> last;
  double worst_esterror_s = 0.0;
  std::uint64_t unsynchronised_events = 0;
};

class Pipeline {
 public:
  enum class Source { replay, live };
  using SampleHook = std::function<void(const SampleEvent&)>;

  Pipeline(const Config& cfg, Source source);
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// Feeds one record; `ev` records carry clock states, marks and link resets.
  void on_record(const CaptureRecord& r);
  /// End of one stream (end of a capture file, device closed): closes the pending request.
  void end_stream();

  void set_sample_hook(SampleHook hook) { hook_ = std::move(hook); }

  /// The stats document (stats-json.md), computed now.
  nlohmann::json stats_json() const;
  EstimatorSummary summary(Estimator::Scope scope = Estimator::Scope::all) const {
    return estimator_.summary(scope);
  }

  const Estimator& estimator() const { return estimator_; }
  const nsp::LinkCounters& link() const { return link_.counters(); }
  /// A request is waiting for its reply (nightskyd's request engine: one request in flight).
  bool request_pending() const { return link_.request_pending(); }
  const std::string& ident() const { return ident_; }
  const ClockSummary& clock() const { return clock_; }
  const std::vector<Mark>& marks() const { return marks_; }
  std::uint64_t link_resets() const { return link_resets_; }
  std::uint64_t records() const { return records_; }
  std::uint64_t bad_events() const { return bad_events_; }
  std::optional<UtcNs> last_record_t() const { return last_t_; }
  const Config& config() const { return cfg_; }

 private:
  void on_outcome(const nsp::LinkOutcome& o);
  void on_event(UtcNs t, const std::string& text);
  bool clock_ok_now() const;

  Config cfg_;
  Source source_;
  Estimator estimator_;
  nsp::LinkTracker link_;
  SampleHook hook_;
  std::string ident_;
  ClockSummary clock_;
  bool pending_clock_ok_ = true;  ///< clock verdict at the tx of the pending request
  std::vector<Mark> marks_;
  std::uint64_t link_resets_ = 0;
  std::uint64_t records_ = 0;
  std::uint64_t bad_events_ = 0;
  std::optional<UtcNs> last_t_;
};

/// Builds the stats document from the pieces (used by Pipeline::stats_json).
nlohmann::json make_stats_json(const EstimatorSummary& s, const Pipeline& p,
                               const std::string& source);

}  // namespace nightsky
