// libFuzzer target: the stats document. Arbitrary bytes go through the pipeline twice, as a
// capture file (records, events, marks) and as the tracker's side of the link after a PING and
// COMBINATION requests (so any identification string and any reply bytes reach it); then the
// document is built (make_stats_json) and written with nlohmann's *strict* dump(): text that
// entered it must already be UTF-8 (core/utf8.hpp), or dump() throws type_error.316 and the
// fuzzer reports the uncaught exception. The readable summary and the Prometheus textfile are
// made from it too, and it is read back as a StatsSnapshot (stats/stats_snapshot.hpp) and
// written again to the same text. Seeds: tests/fuzz/corpus_stats/ (and tests/fuzz/corpus/).
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/control/stats_text.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/prometheus_text.hpp"
#include "nightsky/pipeline/stats_json.hpp"
#include "nightsky/protocol/nsp.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

#define NIGHTSKY_FUZZ_TARGET "fuzz_stats"
#include "fuzz_check.hpp"

namespace {

using namespace nightsky;

using nightsky::fuzz::check;

const PipelineConfig& config() {
  static const PipelineConfig c = [] {
    PipelineConfig p;
    p.estimator.startup_samples = 3;  // decisions within a few samples, as inputs are short
    p.estimator.windows_s = {2.0, 60.0};
    return p;
  }();
  return c;
}

/// Builds and writes the document; every sample reached the hook exactly once.
void check_document(Pipeline& p, std::uint64_t hooked) {
  const nlohmann::json stats = p.stats_json();
  const std::string text = stats.dump();  // strict: throws on text that is not UTF-8
  const auto back = nlohmann::json::parse(text, nullptr, false);
  check(!back.is_discarded(), "the dumped document parses");
  check(back["tracker"]["ident"] == stats["tracker"]["ident"], "ident survives the round trip");
  // The typed document reads what the writer wrote (a StatsDocumentError would be an uncaught
  // exception) and writes the same text again.
  check(to_json(stats_from_json(back)).dump() == text,
        "the document read as a StatsSnapshot and written again is the same text");
  (void)format_stats_text(stats);
  const std::string prom = format_prometheus_textfile(stats, UtcNs{1797620400000000000});
  check(prom.empty() || prom.back() == '\n', "textfile ends with a newline");
  std::uint64_t outcomes = stats["samples"]["accepted"].get<std::uint64_t>();
  for (const auto& [reason, n] : stats["samples"]["rejected"].items())
    outcomes += n.get<std::uint64_t>();
  check(outcomes == hooked, "every sample counted once, and reached the hook once");
}

void as_capture(std::string_view text) {
  CaptureReaderOptions opt;
  auto r = CaptureReader::from_memory(text, "fuzz", opt);
  if (!r) return;
  Pipeline p(config(), Pipeline::Source::replay);
  std::uint64_t hooked = 0;
  p.set_sample_hook([&](const SampleEvent&) { ++hooked; });
  CaptureRecord rec;
  for (int guard = 0; guard < 100'000; ++guard) {
    auto n = r->next(rec);
    if (!n) continue;
    if (!*n) break;
    p.on_record(rec);
  }
  p.end_stream();
  p.finish();
  check_document(p, hooked);
}

void as_link_bytes(std::string_view raw) {
  const nsp::ProtocolConfig& proto = config().tracker.protocol;
  Pipeline p(config(), Pipeline::Source::replay);
  std::uint64_t hooked = 0;
  p.set_sample_hook([&](const SampleEvent&) { ++hooked; });
  auto record = [&](std::int64_t t_ns, CaptureRecord::Dir dir, std::vector<std::uint8_t> bytes) {
    CaptureRecord rec;
    rec.t_ns = t_ns;
    rec.dir = dir;
    rec.type = dir == CaptureRecord::Dir::tx ? "tx" : "rx";
    rec.bytes.assign(bytes.begin(), bytes.end());
    p.on_record(rec);
  };
  const std::int64_t t0 = 1797620400000000000;
  const auto* b = reinterpret_cast<const std::uint8_t*>(raw.data());
  // The input cut in four, each the reply to one request: PING first (the identification),
  // then COMBINATION requests half a second apart.
  const std::size_t quarter = raw.size() / 4;
  for (std::size_t k = 0; k < 4; ++k) {
    const std::int64_t t = t0 + static_cast<std::int64_t>(k) * 500'000'000;
    record(t, CaptureRecord::Dir::tx,
           nsp::encode_message(k == 0 ? nsp::make_ping_request(proto)
                                      : nsp::make_combination_request(proto)));
    const std::size_t from = k * quarter, to = k == 3 ? raw.size() : from + quarter;
    if (to > from)
      record(t + 100'000'000, CaptureRecord::Dir::rx, std::vector<std::uint8_t>(b + from, b + to));
  }
  p.end_stream();
  p.finish();
  check_document(p, hooked);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  as_capture(text);
  as_link_bytes(text);
  return 0;
}
