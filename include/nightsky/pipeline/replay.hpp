// Replaying captures through the pipeline (nightsky-replay, the daemon's session resume, the
// report, the tests): the records of each file in order, end_stream() after each file.
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/result.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/pipeline_front.hpp"

namespace nightsky {

struct ReplayProgress {
  std::uint64_t bytes_done = 0;
  std::uint64_t bytes_total = 0;
};

struct ReplayReport {
  std::vector<std::string> warnings;  ///< e.g. a torn last line (crash mid-write), per file
  std::uint64_t records = 0;
  std::uint64_t skipped_records = 0;  ///< unknown record types
};

/// Feeds every record of `paths` to `pipeline`. A malformed line stops the replay with an error
/// naming file and line (nothing already fed is lost: the pipeline keeps its figures). `reader`
/// is how each file is opened (decompress_thread for a replay that has a core to spare).
Expected<ReplayReport, CaptureError> replay_captures(
    const std::vector<std::string>& paths, Pipeline& pipeline,
    const std::function<void(const ReplayProgress&)>& progress = {},
    const CaptureReaderOptions& reader = {});

/// The same for a front alone (nightskyd's resume: its events go to the front's sink), with
/// `after_record` (if set) called after each record it was fed.
Expected<ReplayReport, CaptureError> replay_captures(const std::vector<std::string>& paths,
                                                     PipelineFront& front,
                                                     const std::function<void()>& after_record);

}  // namespace nightsky
