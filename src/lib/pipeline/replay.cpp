#include "nightsky/pipeline/replay.hpp"

#include <sys/stat.h>

#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/capture/session_capture.hpp"

namespace nightsky {

namespace {

/// Feeds the records of `paths` to `sink` (on_record(rec), end_stream()).
template <typename Sink>
Expected<ReplayReport, CaptureError> replay_into(
    const std::vector<std::string>& paths, Sink& pipeline,
    const std::function<void(const ReplayProgress&)>& progress,
    const CaptureReaderOptions& reader_options) {
  ReplayReport rep;
  ReplayProgress prog;
  for (const auto& p : paths) {
    struct stat st {};
    const auto file = resolve_capture_path(p);  // a session directory: its capture file
    if (file && ::stat(file->c_str(), &st) == 0)
      prog.bytes_total += static_cast<std::uint64_t>(st.st_size);
  }
  CaptureRecord rec;
  for (const auto& path : paths) {
    auto opened = CaptureReader::open(path, reader_options);
    if (!opened) return Unexpected{opened.error()};
    CaptureReader& reader = opened.value();
    const std::uint64_t base = prog.bytes_done;
    std::uint64_t n = 0;
    for (;;) {
      auto more = reader.next(rec);
      if (!more) {
        pipeline.end_stream();
        return Unexpected{more.error()};
      }
      if (!more.value()) break;
      pipeline.on_record(rec);
      ++rep.records;
      if (progress && (++n & 0x3FFF) == 0) {
        prog.bytes_done = base + reader.bytes_consumed();
        progress(prog);
      }
    }
    pipeline.end_stream();
    rep.skipped_records += reader.skipped_records();
    if (!reader.warning().empty()) rep.warnings.push_back(reader.warning());
    prog.bytes_done = base + reader.bytes_consumed();
    if (progress) progress(prog);
  }
  return rep;
}

/// A front and what runs after each record.
struct FrontFeed {
  PipelineFront& front;
  const std::function<void()>& after_record;
  void on_record(const CaptureRecord& r) {
    front.on_record(r);
    if (after_record) after_record();
  }
  void end_stream() { front.end_stream(); }
};

}  // namespace

Expected<ReplayReport, CaptureError> replay_captures(
    const std::vector<std::string>& paths, Pipeline& pipeline,
    const std::function<void(const ReplayProgress&)>& progress,
    const CaptureReaderOptions& reader_options) {
  return replay_into(paths, pipeline, progress, reader_options);
}

Expected<ReplayReport, CaptureError> replay_captures(const std::vector<std::string>& paths,
                                                     PipelineFront& front,
                                                     const std::function<void()>& after_record) {
  FrontFeed feed{front, after_record};
  return replay_into(paths, feed, {}, {});
}

}  // namespace nightsky
