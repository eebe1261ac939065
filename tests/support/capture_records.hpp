// A whole capture's records in a vector, for the unit tests that cut, shift or feed them again
// (the programs stream a capture; a test of a night's worth may hold it).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/capture/capture_record.hpp"

namespace nightsky::test {

/// Every record of the capture at `path`, in order; a failure to open or read is a test failure
/// (and ends the list there).
inline std::vector<CaptureRecord> read_capture_records(const std::string& path) {
  std::vector<CaptureRecord> out;
  auto r = CaptureReader::open(path);
  EXPECT_TRUE(r) << path;
  if (!r) return out;
  CaptureRecord rec;
  for (;;) {
    auto more = r.value().next(rec);
    EXPECT_TRUE(more) << path;
    if (!more || !more.value()) break;
    out.push_back(rec);
  }
  return out;
}

/// An `ev` record of `ev` at t_ns, as nightskyd writes one (for inserting events into a night).
inline CaptureRecord event_record(std::int64_t t_ns, const CaptureEvent& ev) {
  CaptureRecord r;
  r.t_ns = t_ns;
  r.dir = CaptureRecord::Dir::ev;
  r.type = "ev";
  r.text = format_event(ev);
  return r;
}

}  // namespace nightsky::test
