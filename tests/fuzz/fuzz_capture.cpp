// libFuzzer target: arbitrary bytes as a capture file, through the reader (from memory and from
// a file with a small buffer, which must agree), a writer -> reader round trip of what was read,
// and the LinkTracker over the records and over the raw input. Traps on any broken invariant;
// ASan/UBSan catch the rest. Seeds: tests/fuzz/corpus/.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/capture/capture_writer.hpp"
#include "nightsky/protocol/link_tracker.hpp"

#define NIGHTSKY_FUZZ_TARGET "fuzz_capture"
#include "fuzz_check.hpp"

namespace {

using nightsky::CaptureReader;
using nightsky::CaptureRecord;

using nightsky::fuzz::check;

/// What a reader produced: records, then the line of each error, in order.
struct Trace {
  std::vector<CaptureRecord> records;
  std::vector<std::size_t> error_lines;
  bool opened = false;
  bool torn = false;
  std::uint64_t skipped = 0;
};

Trace drain(nightsky::Expected<CaptureReader, nightsky::CaptureError> r) {
  Trace t;
  if (!r) return t;
  t.opened = true;
  CaptureRecord rec;
  for (int guard = 0; guard < 1'000'000; ++guard) {
    auto n = r->next(rec);
    if (!n) {
      t.error_lines.push_back(n.error().line);
      continue;
    }
    if (!*n) break;
    t.records.push_back(rec);
  }
  t.torn = r->torn_last_line();
  t.skipped = r->skipped_records();
  return t;
}

bool same(const CaptureRecord& a, const CaptureRecord& b, bool compare_lines) {
  return a.t_ns == b.t_ns && a.dir == b.dir && a.bytes == b.bytes && a.text == b.text &&
         a.type == b.type && (!compare_lines || a.line == b.line);
}

std::string temp_path(const char* tag) {
  // tmpfs when there is one: the writer's fdatasync on a real disk would dominate the run time.
  const char* dir = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  return std::string(dir) + "/nightsky_fuzz_" + std::to_string(::getpid()) + "_" + tag + ".cap";
}

void write_file(const std::string& path, std::string_view text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (!text.empty()) std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
}

void run_link(const std::vector<CaptureRecord>& records, std::string_view raw) {
  nightsky::nsp::ProtocolConfig cfg;
  cfg.max_data_bytes = 64;  // small, so that oversize paths are reachable
  std::uint64_t sample_outcomes = 0;
  nightsky::nsp::LinkTracker lt(cfg, [&](const nightsky::nsp::LinkOutcome& o) {
    if (o.kind == nightsky::nsp::LinkOutcome::Kind::solution ||
        o.kind == nightsky::nsp::LinkOutcome::Kind::rejected) {
      ++sample_outcomes;
    }
  });
  for (const CaptureRecord& r : records) {
    if (r.dir == CaptureRecord::Dir::tx) lt.on_tx(nightsky::UtcNs{r.t_ns}, r.bytes);
    if (r.dir == CaptureRecord::Dir::rx) lt.on_rx(nightsky::UtcNs{r.t_ns}, r.bytes);
  }
  // The raw input as link bytes too: first half host, second half tracker, interleaved.
  const auto* p = reinterpret_cast<const std::uint8_t*>(raw.data());
  const std::size_t half = raw.size() / 2;
  for (std::size_t at = 0; at < half; at += 7) {
    const std::size_t n = std::min<std::size_t>(7, half - at);
    lt.on_tx(nightsky::UtcNs{static_cast<std::int64_t>(at)}, {p + at, n});
    lt.on_rx(nightsky::UtcNs{static_cast<std::int64_t>(at)}, {p + half + at, n});
  }
  lt.finish();
  const auto& c = lt.counters();
  check(!lt.request_pending(), "nothing pending after finish");
  check(sample_outcomes == c.sample_requests, "one outcome per sample request");
  check(c.solutions + c.nacks + c.timeouts + c.crc_rejections == c.sample_requests,
        "outcome counters add up");
  check(c.bad_frames ==
            c.junk_runs + c.framing_errors + c.parse_errors + c.stray_frames + c.truncated_frames,
        "bad_frames is the sum of its breakdown");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  nightsky::CaptureReaderOptions opt;
  opt.return_other = true;
  const Trace mem = drain(CaptureReader::from_memory(text, "fuzz", opt));

  // The file path, with the smallest buffer so that lines straddle refills.
  static const std::string in_path = temp_path("in");
  static const std::string out_path = temp_path("out");
  static const bool cleanup_registered = [] {
    std::atexit([] {
      ::unlink(in_path.c_str());
      ::unlink(out_path.c_str());
    });
    return true;
  }();
  (void)cleanup_registered;
  write_file(in_path, text);
  opt.buffer_bytes = 4096;
  const Trace file = drain(CaptureReader::open(in_path, opt));
  check(mem.opened == file.opened, "memory and file open alike");
  check(mem.records.size() == file.records.size(), "memory and file: same record count");
  for (std::size_t i = 0; i < mem.records.size(); ++i) {
    check(same(mem.records[i], file.records[i], true), "memory and file: same records");
  }
  check(mem.error_lines == file.error_lines, "memory and file: same errors");
  check(mem.torn == file.torn && mem.skipped == file.skipped, "memory and file: same warnings");

  // Whatever was read must survive a writer -> reader round trip unchanged (lines renumber:
  // comments and bad lines are not rewritten). Event / other text with newlines or an empty
  // type cannot come out of the reader, so no rewriting rule applies.
  if (mem.opened) {
    ::unlink(out_path.c_str());
    {
      auto w = nightsky::CaptureWriter::open(out_path);
      check(w.has_value(), "writer opens a fresh file");
      for (const CaptureRecord& r : mem.records) w->append(r);
      check(w->status().ok, "writer ok on a healthy disk");
    }
    const std::string out_text = [&] {
      std::string s;
      std::FILE* f = std::fopen(out_path.c_str(), "rb");
      if (f == nullptr) std::abort();
      char buf[65536];
      std::size_t n = 0;
      while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
      std::fclose(f);
      return s;
    }();
    nightsky::CaptureReaderOptions o2;
    o2.return_other = true;
    const Trace back = drain(CaptureReader::from_memory(out_text, "round-trip", o2));
    // Records with empty bytes cannot occur (the reader rejects empty hex), so the writer
    // skips none of them.
    check(back.opened && back.error_lines.empty() && !back.torn, "round trip reads cleanly");
    check(back.records.size() == mem.records.size(), "round trip keeps every record");
    for (std::size_t i = 0; i < mem.records.size(); ++i) {
      check(same(mem.records[i], back.records[i], false), "round trip keeps record content");
    }
  }

  run_link(mem.records, text);
  return 0;
}
