#include "nightsky/pipeline/reading_probe.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "nightsky/core/units.hpp"
#include "nightsky/pipeline/pipeline.hpp"

namespace nightsky {
namespace {

/// The records through a fresh pipeline under cfg; hook sees every sample.
void run(std::span<const CaptureRecord> records, const PipelineConfig& cfg, Pipeline& p,
         const Pipeline::SampleHook& hook) {
  p.set_sample_hook(hook);
  for (const CaptureRecord& r : records) p.on_record(r);
  p.end_stream();
  p.finish();
  (void)cfg;
}

ImageBaseEvidence judge_image_base(std::span<const CaptureRecord> records, PipelineConfig cfg,
                                   int base_offset) {
  cfg.tracker.protocol.image_base_offset = base_offset;
  ImageBaseEvidence e;
  e.image_base_offset = base_offset;
  std::optional<std::uint32_t> last_seq;
  Pipeline p(cfg, Pipeline::Source::replay);
  run(records, cfg, p, [&](const SampleEvent& ev) {
    ++e.requests;
    if (!ev.solution) return;
    ++e.decoded;
    double n2 = 0.0;
    for (double q : ev.solution->q_raw) n2 += q * q;
    if (std::abs(std::sqrt(n2) - 1.0) < kUnitTolerance) ++e.unit;
    if (last_seq) {
      ++e.pairs;
      if (ev.solution->sequence > *last_seq) ++e.counting_pairs;
    }
    last_seq = ev.solution->sequence;
  });
  const auto frac = [](std::uint64_t a, std::uint64_t b) {
    return b == 0 ? 0.0 : static_cast<double>(a) / static_cast<double>(b);
  };
  e.consistent = e.decoded >= kMinEvidenceSamples &&
                 frac(e.decoded, e.requests) >= kMinDecodedFraction &&
                 frac(e.unit, e.decoded) >= kConsistentFraction &&
                 frac(e.counting_pairs, e.pairs) >= kConsistentFraction;
  return e;
}

/// How well the records read under convention c (cfg otherwise) follow the Earth's rate.
ConventionEvidence judge_convention(std::span<const CaptureRecord> records,
                                    const PipelineConfig& cfg, const TrackerConvention& c) {
  PipelineConfig cc = cfg;
  cc.tracker.convention = c;
  ConventionEvidence e;
  e.convention = c;
  Pipeline p(cc, Pipeline::Source::replay);
  run(records, cc, p, [](const SampleEvent&) {});
  const EstimatorSummary s = p.summary(Estimator::Scope::without_windows);
  e.accepted = s.accepted;
  e.valid = s.accepted + s.rejected[Rejection::outlier];
  e.rate_rad_s = s.earth_rate.measured_rad_s;
  e.sigma_rad_s = s.earth_rate.slope_sigma_rad_s;
  e.relative_error = s.earth_rate.relative_error;
  const double ref = kEraRateRadPerS;
  if (e.valid < kMinEvidenceSamples || !e.relative_error || !e.sigma_rad_s) {
    e.note = "too few valid samples to measure the boresight's rate";
  } else {
    e.band = std::max(cc.estimator.earth_rate_tolerance, 5.0 * *e.sigma_rad_s / ref);
    const bool mostly_outliers = 2 * (e.valid - e.accepted) > e.valid;
    e.consistent = *e.sigma_rad_s / ref <= kMaxRelativeSigma &&
                   std::abs(*e.relative_error) <= e.band && !mostly_outliers;
    if (mostly_outliers) {
      e.note = "most samples are outliers about one Earth-fixed frame";
    } else if (std::abs(*e.relative_error) > e.band) {
      e.note = "the boresight does not move at the Earth's rate";
    }
  }
  return e;
}

/// Whether the one reading that fits (best) is decided: every other excluded by its rate
/// (outside its own 5-sigma band) or by its scatter; the others' notes say why, or that they
/// cannot be excluded yet.
bool others_excluded(std::vector<ConventionEvidence>& evidence, const ConventionEvidence& best) {
  bool all_excluded = true;
  for (ConventionEvidence& e : evidence) {
    if (&e == &best) continue;
    if (e.relative_error && std::abs(*e.relative_error) > e.band) continue;
    if (e.sigma_rad_s && *e.sigma_rad_s >= kScatterRatio * *best.sigma_rad_s) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "the boresight wanders: its rate's sigma is %.0f times that of the reading "
                    "that fits",
                    *e.sigma_rad_s / *best.sigma_rad_s);
      e.note = buf;
      continue;
    }
    all_excluded = false;
    if (e.note.empty()) e.note = "cannot be excluded yet (poll longer: --duration)";
  }
  return all_excluded;
}

}  // namespace

ReadingAnalysis analyse_readings(std::span<const CaptureRecord> records, const PipelineConfig& base,
                                 std::span<const int> image_bases) {
  ReadingAnalysis a;
  std::vector<int> bases{base.tracker.protocol.image_base_offset};
  for (int b : image_bases)
    if (std::find(bases.begin(), bases.end(), b) == bases.end()) bases.push_back(b);
  for (int b : bases) a.image_base.push_back(judge_image_base(records, base, b));
  std::vector<int> ok;
  for (const auto& e : a.image_base)
    if (e.consistent) ok.push_back(e.image_base_offset);
  if (ok.size() == 1) a.image_base_decided = ok.front();

  PipelineConfig cfg = base;
  if (a.image_base_decided) cfg.tracker.protocol.image_base_offset = *a.image_base_decided;
  // The configured convention first, then the others.
  std::vector<TrackerConvention> conventions{base.tracker.convention};
  for (QuatOrder o : {QuatOrder::scalar_first, QuatOrder::scalar_last}) {
    for (QuatDirection d : {QuatDirection::inertial_to_body, QuatDirection::body_to_inertial}) {
      TrackerConvention c = base.tracker.convention;
      c.order = o;
      c.direction = d;
      if (c.order != conventions.front().order || c.direction != conventions.front().direction)
        conventions.push_back(c);
    }
  }
  for (const TrackerConvention& c : conventions)
    a.convention.push_back(judge_convention(records, cfg, c));
  // One reading fits: every other must be excluded, by its rate (outside its own 5-sigma band)
  // or by its scatter: the same samples read right follow a line with the tracker's noise, read
  // wrong the "boresight" wanders and its rate's sigma is many times larger.
  std::vector<std::size_t> fits;
  for (std::size_t i = 0; i < a.convention.size(); ++i)
    if (a.convention[i].consistent) fits.push_back(i);
  a.convention_undecidable =
      std::none_of(a.convention.begin(), a.convention.end(), [](const ConventionEvidence& e) {
        return e.sigma_rad_s.has_value() && *e.sigma_rad_s / kEraRateRadPerS <= kMaxRelativeSigma;
      });
  if (fits.size() == 1 && others_excluded(a.convention, a.convention[fits.front()]))
    a.convention_decided = a.convention[fits.front()].convention;

  // Link health and the temperatures under the decided (else configured) reading.
  PipelineConfig fin = cfg;
  if (a.convention_decided) fin.tracker.convention = *a.convention_decided;
  Pipeline p(fin, Pipeline::Source::replay);
  const auto widen = [](std::optional<RawRange>& r, double v) {
    if (!r) r = RawRange{v, v, 0};
    r->min = std::min(r->min, v);
    r->max = std::max(r->max, v);
    ++r->count;
  };
  run(records, fin, p, [&](const SampleEvent& ev) {
    if (!ev.solution || !ev.solution->hw) return;
    widen(a.detector_raw, ev.solution->hw->detector_temp_raw);
    widen(a.processor_raw, ev.solution->hw->processor_temp_raw);
  });
  a.link = p.link();
  const EstimatorSummary s = p.summary(Estimator::Scope::without_windows);
  for (std::size_t k = 0; k < 3; ++k)
    if (s.figures.error[k]) a.std_arcsec[k] = s.figures.error[k]->std_arcsec;
  return a;
}

}  // namespace nightsky
