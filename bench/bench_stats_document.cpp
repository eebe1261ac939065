// The cost of the stats document on the daemon's event loop: a `stats` request (and every
// stats.json rewrite) builds it (Pipeline::stats_json) and serialises it, in the loop's thread.
// Measured on a replayed 12 h night at 10 Hz with 1000 marks (the bound of the mark log), the
// largest document a night makes; the daemon caches the document between records
// (Daemon::cached_stats_document), so any number of requests within one poll period cost at
// most one build each time a record arrives.
//   nightsky-bench-stats --capture /dev/shm/nb/night-12h-10hz.cap --repeats 20
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/daemon/stats_builder.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "process_cpu.hpp"

using namespace nightsky;

namespace {

using nightsky::bench::cpu_s;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightsky-bench-stats: time of the stats document on a long night with marks"};
  std::string capture;
  int repeats = 20;
  int marks = 1000;
  std::size_t mark_chars = 200;
  app.add_option("--capture", capture, "a long capture (nightsky-bench writes a 12 h one)")
      ->required();
  app.add_option("--repeats", repeats, "documents built and serialised")->capture_default_str();
  app.add_option("--marks", marks, "marks added after the night")->capture_default_str();
  app.add_option("--mark-chars", mark_chars, "characters per mark")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  auto rep = replay_captures({capture}, p);
  if (!rep) {
    std::fprintf(stderr, "%s\n", rep.error().to_string().c_str());
    return 1;
  }
  std::int64_t t_ns = 0;
  {
    const auto j = p.stats_json();
    std::printf("night: %llu samples accepted\n",
                static_cast<unsigned long long>(j["samples"]["accepted"].get<std::uint64_t>()));
  }
  for (int i = 0; i < marks; ++i) {
    CaptureRecord r;
    r.t_ns = (t_ns += 1'000'000);
    r.dir = CaptureRecord::Dir::ev;
    r.type = "ev";
    r.text =
        format_event(MarkEvent{"mark " + std::to_string(i) + " " + std::string(mark_chars, 'm')});
    p.on_record(r);
  }
  // Where the build's time goes: the estimator's summary without the rolling windows (the
  // night's accumulators), the windows (exact two-pass figures over the samples they hold), and
  // the document made from the summary; and what a copy of the estimator would cost.
  std::vector<double> global_ms, all_ms, copy_ms;
  for (int r = 0; r < repeats; ++r) {
    const double c0 = cpu_s();
    const auto g = p.summary(Estimator::Scope::without_windows);
    const double c1 = cpu_s();
    const auto a = p.summary(Estimator::Scope::all);
    const double c2 = cpu_s();
    const Estimator copy = p.estimator();
    const double c3 = cpu_s();
    global_ms.push_back(1e3 * (c1 - c0));
    all_ms.push_back(1e3 * (c2 - c1));
    copy_ms.push_back(1e3 * (c3 - c2));
    if (g.accepted != a.accepted || copy.accepted() != a.accepted) return 1;
  }
  // What nightskyd's loop pays for the document now (stats_builder.hpp): each record decoded by
  // the loop's front and its events handed to the builder's back, timed in this thread only
  // (the worker's CPU is not the loop's).
  {
    auto builder = StatsBuilder::start();
    if (!builder) return 1;
    builder.value()->reset(
        std::make_unique<PipelineBack>(PipelineConfig{}, PipelineBack::Source::live));
    PipelineFront front(PipelineConfig{}, builder.value()->events());
    auto reader = CaptureReader::open(capture);
    if (!reader) return 1;
    CaptureRecord rec;
    std::uint64_t n = 0;
    double loop_s = 0;
    for (;;) {
      auto more = reader.value().next(rec);
      if (!more || !more.value()) break;
      timespec a{}, b{};
      ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &a);
      front.on_record(rec);  // as the daemon's write_record feeds it
      ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &b);
      loop_s += static_cast<double>(b.tv_sec - a.tv_sec) +
                1e-9 * static_cast<double>(b.tv_nsec - a.tv_nsec);
      ++n;
    }
    builder.value()->drain();
    std::printf(
        "loop side of the builder: %llu records decoded and their events handed over, %.0f "
        "ns each (thread CPU)\n",
        static_cast<unsigned long long>(n), 1e9 * loop_s / static_cast<double>(n));
  }
  std::vector<double> build_ms, dump_ms;
  std::size_t bytes = 0, marks_in_doc = 0;
  for (int r = 0; r < repeats; ++r) {
    const double c0 = cpu_s();
    const auto j = p.stats_json();
    const double c1 = cpu_s();
    const std::string s = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    const double c2 = cpu_s();
    build_ms.push_back(1e3 * (c1 - c0));
    dump_ms.push_back(1e3 * (c2 - c1));
    bytes = s.size();
    marks_in_doc = j.contains("marks") ? j["marks"].size() : 0;
  }
  std::sort(build_ms.begin(), build_ms.end());
  std::sort(dump_ms.begin(), dump_ms.end());
  const auto med = [](const std::vector<double>& v) { return v[v.size() / 2]; };
  std::printf(
      "stats document: %zu bytes, %zu marks in it; build (stats_json) median %.2f ms, max %.2f "
      "ms; serialise (dump) median %.2f ms, max %.2f ms; CPU time, %d repeats\n",
      bytes, marks_in_doc, med(build_ms), build_ms.back(), med(dump_ms), dump_ms.back(), repeats);
  std::sort(global_ms.begin(), global_ms.end());
  std::sort(all_ms.begin(), all_ms.end());
  std::sort(copy_ms.begin(), copy_ms.end());
  std::printf(
      "estimator summary median: without windows %.2f ms, with windows %.2f ms (windows %.2f ms); "
      "a copy of the estimator %.2f ms (max %.2f)\n",
      med(global_ms), med(all_ms), med(all_ms) - med(global_ms), med(copy_ms), copy_ms.back());
  return 0;
}
