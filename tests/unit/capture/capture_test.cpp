#include <gtest/gtest.h>

#include <unistd.h>
#include "support/temp_files.hpp"

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/capture/capture_writer.hpp"
#include "nightsky/capture/session_capture.hpp"

namespace nightsky {
namespace {

namespace fs = std::filesystem;
using test::read_file;
using Bytes = CaptureRecord::Bytes;
using Dir = CaptureRecord::Dir;

constexpr std::int64_t kT0 = 1797620400001250304;

/// A fresh file path under the test temp dir, removed at the end of the test.
class TempPath {
 public:
  TempPath() {
    static std::atomic<int> n{0};
    path_ = fs::path(::testing::TempDir()) /
            ("nightsky_capture_" + std::to_string(::getpid()) + "_" + std::to_string(n++) + ".cap");
    fs::remove(path_);
  }
  ~TempPath() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  std::string str() const { return path_.string(); }

 private:
  fs::path path_;
};

void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
}

/// All records of a capture in memory, or the first error.
struct ReadAll {
  std::vector<CaptureRecord> records;
  std::optional<CaptureError> open_error;
  std::vector<CaptureError> errors;
  bool torn = false;
  std::string warning;
  std::uint64_t skipped = 0;
  CaptureMetadata metadata;
};

ReadAll read_all(Expected<CaptureReader, CaptureError> opened) {
  ReadAll r;
  if (!opened) {
    r.open_error = opened.error();
    return r;
  }
  CaptureReader& reader = *opened;
  CaptureRecord rec;
  for (;;) {
    auto n = reader.next(rec);
    if (!n) {
      r.errors.push_back(n.error());
      continue;
    }
    if (!*n) break;
    r.records.push_back(rec);
  }
  r.torn = reader.torn_last_line();
  r.warning = reader.warning();
  r.skipped = reader.skipped_records();
  r.metadata = reader.metadata();
  return r;
}

ReadAll read_text(const std::string& text, CaptureReaderOptions opt = {}) {
  static std::vector<std::string> keep;  // from_memory needs the bytes to outlive the reader
  keep.push_back(text);
  return read_all(CaptureReader::from_memory(keep.back(), "mem.cap", opt));
}

TEST(CaptureReader, ParsesTheFormatExample) {
  const std::string text =
      "# nightsky-capture 1\n"
      "# device: /dev/ttyUSB0\n"
      "# baud: 115200\n"
      "# any other comment line\n"
      "1797620400001250304 tx c00e11922f1f00005069c0\n"
      "\n"
      "1797620400152026112 rx C0110EB2\n"
      "1797620400152026113 ev {\"clock\": \"sync\", \"esterror_us\": 12}\n";
  const ReadAll r = read_text(text);
  ASSERT_FALSE(r.open_error);
  ASSERT_TRUE(r.errors.empty());
  ASSERT_EQ(r.records.size(), 3U);
  EXPECT_EQ(r.records[0].t_ns, 1797620400001250304);
  EXPECT_EQ(r.records[0].dir, Dir::tx);
  EXPECT_EQ(r.records[0].type, "tx");
  EXPECT_EQ(r.records[0].line, 5U);
  EXPECT_EQ(r.records[0].bytes,
            (Bytes{0xc0, 0x0e, 0x11, 0x92, 0x2f, 0x1f, 0x00, 0x00, 0x50, 0x69, 0xc0}));
  EXPECT_EQ(r.records[1].dir, Dir::rx);
  EXPECT_EQ(r.records[1].line, 7U);
  EXPECT_EQ(r.records[1].bytes, (Bytes{0xc0, 0x11, 0x0e, 0xb2}));  // upper case accepted
  EXPECT_EQ(r.records[2].dir, Dir::ev);
  EXPECT_EQ(r.records[2].text, "{\"clock\": \"sync\", \"esterror_us\": 12}");
  EXPECT_TRUE(r.records[2].bytes.empty());
  ASSERT_EQ(r.metadata.size(), 2U);
  EXPECT_EQ(r.metadata[0], (std::pair<std::string, std::string>{"device", "/dev/ttyUSB0"}));
  EXPECT_EQ(r.metadata[1], (std::pair<std::string, std::string>{"baud", "115200"}));
  EXPECT_FALSE(r.torn);
}

TEST(CaptureReader, HeaderMetadataAvailableAfterOpen) {
  const std::string text =
      "# nightsky-capture 1\n# device: /dev/x\n# tracker: ST-16RT2 sn 42\n1 tx c0\n";
  auto reader = CaptureReader::from_memory(text);
  ASSERT_TRUE(reader);
  EXPECT_EQ(reader->metadata_value("device"), "/dev/x");
  EXPECT_EQ(reader->metadata_value("tracker"), "ST-16RT2 sn 42");
  EXPECT_FALSE(reader->metadata_value("baud").has_value());
  EXPECT_EQ(reader->line(), 3U);  // the first record is not consumed yet
  CaptureRecord rec;
  ASSERT_TRUE(*reader->next(rec));
  EXPECT_EQ(rec.line, 4U);
}

TEST(CaptureReader, EmptyFileIsAClearError) {
  const ReadAll r = read_text("");
  ASSERT_TRUE(r.open_error);
  EXPECT_EQ(r.open_error->line, 0U);
  EXPECT_NE(r.open_error->message.find("empty file"), std::string::npos);
  EXPECT_EQ(r.open_error->path, "mem.cap");
}

TEST(CaptureReader, MissingOrWrongHeader) {
  ReadAll r = read_text("1797620400001250304 tx c0\n");
  ASSERT_TRUE(r.open_error);
  EXPECT_EQ(r.open_error->line, 1U);
  EXPECT_NE(r.open_error->message.find("missing header"), std::string::npos);
  EXPECT_EQ(r.open_error->to_string().substr(0, 10), "mem.cap:1:");

  r = read_text("# nightsky-capture 2\n1 tx c0\n");
  ASSERT_TRUE(r.open_error);
  EXPECT_EQ(r.open_error->line, 1U);
  EXPECT_NE(r.open_error->message.find("unsupported capture version '2'"), std::string::npos);

  r = read_text("\n# nightsky-capture 1\n");
  ASSERT_TRUE(r.open_error);
  EXPECT_EQ(r.open_error->line, 1U);

  r = read_text("# nightsky-capt");  // torn header
  ASSERT_TRUE(r.open_error);
  EXPECT_NE(r.open_error->message.find("truncated header"), std::string::npos);

  r = read_text("# nightsky-capture 1\n");  // header only: valid, no records
  EXPECT_FALSE(r.open_error);
  EXPECT_TRUE(r.records.empty());
  EXPECT_TRUE(r.errors.empty());
}

/// The single error of a capture whose line `bad` (line 4) is malformed, the others valid.
CaptureError error_for(const std::string& bad) {
  const ReadAll r = read_text("# nightsky-capture 1\n# device: x\n1 tx c0\n" + bad + "\n3 rx c0\n");
  EXPECT_FALSE(r.open_error);
  EXPECT_EQ(r.errors.size(), 1U) << bad;
  EXPECT_EQ(r.records.size(), 2U) << bad;  // the reader continues after a bad line
  return r.errors.empty() ? CaptureError{} : r.errors[0];
}

TEST(CaptureReader, MalformedLinesNameTheirLine) {
  struct Case {
    std::string line;
    std::string message_part;
  };
  const std::vector<Case> cases = {
      {"12a3 tx c0", "malformed time '12a3'"},
      {"x tx c0", "malformed time 'x'"},
      {"-5 tx c0", "malformed time '-5'"},
      {" 1 tx c0", "malformed time"},
      {"99999999999999999999 tx c0", "more than int64"},
      {"1797620400001250304", "missing fields"},
      {"1797620400001250304 ", "empty record type"},
      {"1797620400001250304  tx c0", "empty record type"},
      {"1797620400001250304 tx", "missing hex"},
      {"1797620400001250304 rx ", "missing hex"},
      {"1797620400001250304 tx c0e", "odd-length hex (3 digits)"},
      {"1797620400001250304 tx c0zz", "non-hex character 'z' at column 26"},
      {"1797620400001250304 tx c0 11a", "non-hex character ' ' at column 26"},
      {"1797620400001250304 tx c011\r", "odd-length"},
      {"1797620400001250304 tx c0\r", "odd-length"},
      {"1797620400001250304 tx c00\r", "non-hex character byte 0x0d at column 27"},
  };
  for (const Case& c : cases) {
    const CaptureError e = error_for(c.line);
    EXPECT_EQ(e.line, 4U) << c.line;
    EXPECT_NE(e.message.find(c.message_part), std::string::npos) << c.line << " -> " << e.message;
    EXPECT_EQ(e.to_string().substr(0, 10), "mem.cap:4:") << c.line;
  }
}

// The reader reuses the value of the first eight digits when a time tag starts like the last
// one: every combination of shared and new leading digits must still parse to the exact value,
// and a malformed tail after a reused head must still be an error.
TEST(CaptureReader, TimesSharingLeadingDigitsParseExactly) {
  const std::string text =
      "# nightsky-capture 1\n"
      "1797620400001250304 tx c0\n"
      "1797620499999999999 tx c0\n"     // same first eight digits
      "1797620500000000000 tx c0\n"     // new first eight
      "17976205 tx c0\n"                // only the shared eight
      "17976205x tx c0\n"               // malformed after a shared head
      "1797620500000000000000 tx c0\n"  // 22 digits after a shared head
      "00000000000000042 tx c0\n"       // leading zeros (the reader's initial head)
      "9 tx c0\n"
      "1797620400001250305 tx c0\n";
  const ReadAll r = read_text(text);
  ASSERT_FALSE(r.open_error);
  ASSERT_EQ(r.errors.size(), 2U);
  EXPECT_EQ(r.errors[0].line, 6U);
  EXPECT_NE(r.errors[0].message.find("malformed time '17976205x'"), std::string::npos);
  EXPECT_EQ(r.errors[1].line, 7U);
  EXPECT_NE(r.errors[1].message.find("more than int64"), std::string::npos);
  const std::vector<std::int64_t> want = {
      1797620400001250304, 1797620499999999999, 1797620500000000000, 17976205, 42, 9,
      1797620400001250305};
  ASSERT_EQ(r.records.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(r.records[i].t_ns, want[i]) << i;
}

TEST(CaptureReader, UnknownRecordTypesAreSkippedAndCounted) {
  const std::string text =
      "# nightsky-capture 1\n1 tx c0\n2 clock {\"synced\":true}\n3 TX c0\n4 mark\n5 rx c0\n";
  ReadAll r = read_text(text);
  ASSERT_TRUE(r.errors.empty());
  ASSERT_EQ(r.records.size(), 2U);
  EXPECT_EQ(r.records[1].line, 6U);
  EXPECT_EQ(r.skipped, 3U);
  // With return_other they are handed over, type word and rest kept.
  CaptureReaderOptions opt;
  opt.return_other = true;
  r = read_text(text, opt);
  ASSERT_EQ(r.records.size(), 5U);
  EXPECT_EQ(r.records[1].dir, Dir::other);
  EXPECT_EQ(r.records[1].type, "clock");
  EXPECT_EQ(r.records[1].text, "{\"synced\":true}");
  EXPECT_EQ(r.records[1].t_ns, 2);
  EXPECT_EQ(r.records[3].type, "mark");
  EXPECT_EQ(r.records[3].text, "");
  EXPECT_EQ(r.skipped, 3U);
}

TEST(CaptureReader, TornLastLineIsIgnoredWithWarning) {
  const ReadAll r = read_text("# nightsky-capture 1\n1 tx c0\n2 rx c011\n3 rx c0");
  ASSERT_TRUE(r.errors.empty());
  ASSERT_EQ(r.records.size(), 2U);
  EXPECT_TRUE(r.torn);
  EXPECT_NE(r.warning.find("mem.cap:4:"), std::string::npos);
  EXPECT_NE(r.warning.find("no newline"), std::string::npos);
  // A torn line that is garbage is still just ignored.
  const ReadAll g = read_text("# nightsky-capture 1\n1 tx c0\n2 rx c0zz");
  EXPECT_TRUE(g.errors.empty());
  EXPECT_TRUE(g.torn);
  // No torn line: no warning.
  const ReadAll ok = read_text("# nightsky-capture 1\n1 tx c0\n");
  EXPECT_FALSE(ok.torn);
  EXPECT_TRUE(ok.warning.empty());
}

TEST(CaptureReader, EventWithEmptyTextAndCommentsAfterRecords) {
  const ReadAll r =
      read_text("# nightsky-capture 1\n1 ev\n# resumed: yes\n2 ev  two spaces kept\n");
  ASSERT_TRUE(r.errors.empty());
  ASSERT_EQ(r.records.size(), 2U);
  EXPECT_EQ(r.records[0].text, "");
  EXPECT_EQ(r.records[1].text, " two spaces kept");
  ASSERT_EQ(r.metadata.size(), 1U);  // comments anywhere are collected
  EXPECT_EQ(r.metadata[0].first, "resumed");
}

TEST(CaptureReader, FileAndMemoryAgreeAcrossBufferBoundaries) {
  // Many records with lengths that do not divide the buffer, read with the smallest buffer.
  std::string text = "# nightsky-capture 1\n# device: /dev/ttyUSB0\n";
  for (int i = 0; i < 3000; ++i) {
    text += std::to_string(kT0 + i) + (i % 2 != 0 ? " rx " : " tx ");
    for (int k = 0; k < i % 97 + 1; ++k) text += "c0db";
    text += '\n';
  }
  // One line much longer than the buffer.
  text += std::to_string(kT0 + 3000) + " rx " + std::string(50000, 'a') + "\n";
  TempPath p;
  write_file(p.str(), text);
  CaptureReaderOptions opt;
  opt.buffer_bytes = 4096;
  const ReadAll f = read_all(CaptureReader::open(p.str(), opt));
  const ReadAll m = read_text(text);
  ASSERT_FALSE(f.open_error);
  ASSERT_TRUE(f.errors.empty());
  ASSERT_EQ(f.records.size(), 3001U);
  ASSERT_EQ(m.records.size(), 3001U);
  for (std::size_t i = 0; i < f.records.size(); ++i) {
    ASSERT_EQ(f.records[i].t_ns, m.records[i].t_ns);
    ASSERT_EQ(f.records[i].bytes, m.records[i].bytes);
    ASSERT_EQ(f.records[i].line, i + 3);
  }
  EXPECT_EQ(f.records[2999].bytes.size(), 2U * (2999 % 97 + 1));
  EXPECT_EQ(f.records[3000].bytes.size(), 25000U);
  EXPECT_EQ(f.metadata, m.metadata);
}

/// The record a line is, by a plain reference reading of capture-format.md (for well-formed
/// tx/rx lines only).
CaptureRecord reference_record(const std::string& line, std::size_t line_no) {
  CaptureRecord r;
  const std::size_t sp1 = line.find(' '), sp2 = line.find(' ', sp1 + 1);
  r.t_ns = std::stoll(line.substr(0, sp1));
  r.type = line.substr(sp1 + 1, sp2 - sp1 - 1);
  r.dir = r.type == "tx" ? Dir::tx : Dir::rx;
  const std::string hex = line.substr(sp2 + 1);
  for (std::size_t i = 0; i < hex.size(); i += 2)
    r.bytes.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  r.line = line_no;
  return r;
}

TEST(CaptureReader, EveryHexLengthAndCaseAgreesWithAReferenceReading) {
  // The common tx/rx line is parsed in one pass, its newline found by the hex decoder 16 or 32
  // characters at a time; lines of every length around those steps, upper and lower case,
  // times of 1 to 19 digits, must give exactly the records a plain reading gives, from memory
  // and from a file read through a small buffer (lines then straddle refills).
  std::string text = "# nightsky-capture 1\n";
  std::vector<std::string> lines;
  std::uint32_t x = 12345;
  const auto rnd = [&x] { return (x = x * 1664525U + 1013904223U) >> 8; };
  for (int i = 0; i < 2000; ++i) {
    const std::size_t nbytes = 1 + static_cast<std::size_t>(i % 83);
    std::string hex;
    for (std::size_t k = 0; k < nbytes; ++k) {
      static constexpr char kLower[] = "0123456789abcdef", kUpper[] = "0123456789ABCDEF";
      const char* digits = (i % 7 == 3) ? kUpper : kLower;
      const unsigned b = rnd() & 0xFF;
      hex += digits[b >> 4];
      hex += digits[b & 0xF];
    }
    const std::int64_t t = i % 19 == 0 ? static_cast<std::int64_t>(rnd() % 1000) : kT0 + i;
    lines.push_back(std::to_string(t) + (i % 3 == 0 ? " tx " : " rx ") + hex);
    text += lines.back() + "\n";
  }
  TempPath p;
  write_file(p.str(), text);
  CaptureReaderOptions small;
  small.buffer_bytes = 4096;
  for (const ReadAll& got : {read_text(text), read_all(CaptureReader::open(p.str(), small)),
                             read_all(CaptureReader::open(p.str()))}) {
    ASSERT_FALSE(got.open_error);
    ASSERT_TRUE(got.errors.empty()) << got.errors.front().to_string();
    ASSERT_EQ(got.records.size(), lines.size());
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const CaptureRecord want = reference_record(lines[i], i + 2);
      const CaptureRecord& r = got.records[i];
      ASSERT_TRUE(r.t_ns == want.t_ns && r.dir == want.dir && r.type == want.type &&
                  r.bytes == want.bytes && r.line == want.line && r.text.empty())
          << "line " << i + 2 << ": " << lines[i];
    }
  }
}

TEST(CaptureReader, MalformedLinesGiveTheirErrorsInTheMiddleOfTheInputToo) {
  // The one-pass parser sees a line only when plenty of input follows it; a malformed line must
  // then be left to the general parser and give the same error as at the end of the input.
  const std::vector<std::string> bad = {
      "1797620400001250304 tx c0e",
      "1797620400001250304 tx c0zz",
      "1797620400001250304 tx c0 11a",
      "1797620400001250304 tx c011\r",
      "1797620400001250304 tx",
      "1797620400001250304 rx ",
      "99999999999999999999 tx c0",
      "1797620400001250304  tx c0",
      "12a3 tx c0",
      "1797620400001250304 tx " + std::string(39, 'a'),
      "1797620400001250304 tx " + std::string(64, 'b') + "g0",
  };
  const std::string good = std::to_string(kT0) + " rx " + std::string(120, 'c');
  for (const std::string& line : bad) {
    const std::string tail = "\n" + good + "\n" + good + "\n";
    const ReadAll end = read_text("# nightsky-capture 1\n" + good + "\n" + line + "\n");
    const ReadAll mid = read_text("# nightsky-capture 1\n" + good + "\n" + line + tail);
    ASSERT_EQ(end.errors.size(), 1U) << line;
    ASSERT_EQ(mid.errors.size(), 1U) << line;
    EXPECT_EQ(mid.errors[0].line, 3U) << line;
    EXPECT_EQ(mid.errors[0].message, end.errors[0].message) << line;
    EXPECT_EQ(mid.records.size(), 3U) << line;  // the good lines around it
  }
}

TEST(CaptureReader, OverlongLineIsFatal) {
  TempPath p;
  write_file(p.str(), "# nightsky-capture 1\n1 tx " + std::string(20000, 'a') + "\n2 tx c0\n");
  CaptureReaderOptions opt;
  opt.buffer_bytes = 4096;
  opt.max_line_bytes = 8192;
  auto reader = CaptureReader::open(p.str(), opt);
  ASSERT_TRUE(reader);
  CaptureRecord rec;
  auto n = reader->next(rec);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().line, 2U);
  EXPECT_NE(n.error().message.find("longer than"), std::string::npos);
  EXPECT_TRUE(reader->fatal());
  auto again = reader->next(rec);
  ASSERT_TRUE(again);
  EXPECT_FALSE(*again);
}

TEST(CaptureReader, MissingFileNamesPathAndErrno) {
  auto r = CaptureReader::open("/nonexistent/dir/night.cap");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().errno_value, ENOENT);
  EXPECT_NE(r.error().to_string().find("/nonexistent/dir/night.cap"), std::string::npos);
}

TEST(CaptureWriter, RoundTripThroughReader) {
  TempPath p;
  {
    auto w = CaptureWriter::open(p.str(), {{"device", "/dev/ttyUSB0"}, {"baud", "115200"}});
    ASSERT_TRUE(w);
    EXPECT_FALSE(w->resumed());
    w->append_bytes(kT0, Dir::tx,
                    Bytes{0xc0, 0x0e, 0x11, 0x92, 0x2f, 0x1f, 0x00, 0x00, 0x50, 0x69, 0xc0});
    w->append_bytes(kT0 + 1, Dir::rx, Bytes{0x00, 0xff, 0xdb});
    w->append_bytes(kT0 + 2, Dir::rx, Bytes{});  // nothing read: nothing written
    w->append_event(kT0 + 3, "{\"clock\":\"unsync\"}\nsecond line");
    CaptureRecord other;
    other.t_ns = kT0 + 4;
    other.dir = Dir::other;
    other.type = "mark";
    other.text = "dome closed";
    w->append(other);
    EXPECT_TRUE(w->sync());
    EXPECT_TRUE(w->status().ok);
    EXPECT_EQ(w->status().records, 4U);
    EXPECT_EQ(w->status().backlog_bytes, 0U);
  }
  EXPECT_EQ(read_file(p.str()),
            "# nightsky-capture 1\n"
            "# device: /dev/ttyUSB0\n"
            "# baud: 115200\n"
            "1797620400001250304 tx c00e11922f1f00005069c0\n"
            "1797620400001250305 rx 00ffdb\n"
            "1797620400001250307 ev {\"clock\":\"unsync\"} second line\n"
            "1797620400001250308 mark dome closed\n");
  CaptureReaderOptions opt;
  opt.return_other = true;
  const ReadAll r = read_all(CaptureReader::open(p.str(), opt));
  ASSERT_FALSE(r.open_error);
  ASSERT_TRUE(r.errors.empty());
  ASSERT_EQ(r.records.size(), 4U);
  EXPECT_EQ(r.records[1].bytes, (Bytes{0x00, 0xff, 0xdb}));
  EXPECT_EQ(r.records[2].text, "{\"clock\":\"unsync\"} second line");
  EXPECT_EQ(r.records[3].type, "mark");
  EXPECT_EQ(r.metadata.size(), 2U);
}

TEST(CaptureWriter, ResumesAnExistingCaptureWithoutASecondHeader) {
  TempPath p;
  {
    auto w = CaptureWriter::open(p.str(), {{"session", "1"}});
    ASSERT_TRUE(w);
    w->append_bytes(1, Dir::tx, Bytes{0xc0});
  }
  {
    auto w = CaptureWriter::open(p.str(), {{"session", "2"}});
    ASSERT_TRUE(w);
    EXPECT_TRUE(w->resumed());
    w->append_bytes(2, Dir::rx, Bytes{0x01});
  }
  EXPECT_EQ(read_file(p.str()), "# nightsky-capture 1\n# session: 1\n1 tx c0\n2 rx 01\n");
}

TEST(CaptureWriter, ResumeCutsOffATornLastLine) {
  TempPath p;
  write_file(p.str(), "# nightsky-capture 1\n1 tx c0\n2 rx c01");
  {
    auto w = CaptureWriter::open(p.str());
    ASSERT_TRUE(w);
    EXPECT_EQ(w->torn_bytes_removed(), 8U);  // "2 rx c01"
    w->append_bytes(3, Dir::rx, Bytes{0xc0});
  }
  EXPECT_EQ(read_file(p.str()), "# nightsky-capture 1\n1 tx c0\n3 rx c0\n");
  // Only a torn header: started again.
  write_file(p.str(), "# nightsky-cap");
  {
    auto w = CaptureWriter::open(p.str());
    ASSERT_TRUE(w);
    EXPECT_FALSE(w->resumed());
  }
  EXPECT_EQ(read_file(p.str()), "# nightsky-capture 1\n");
}

TEST(CaptureWriter, RefusesToAppendToAForeignFile) {
  TempPath p;
  write_file(p.str(), "hello\n");
  auto w = CaptureWriter::open(p.str());
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("not a nightsky capture"), std::string::npos);
  EXPECT_EQ(read_file(p.str()), "hello\n");
}

/// A disk that can be switched full / not full, optionally after writing part of a request.
struct FakeDisk {
  bool full = false;
  std::size_t partial = 0;  ///< when full, write this many bytes first (once)
  int calls = 0;
  ssize_t write(int fd, const void* buf, std::size_t n) {
    ++calls;
    if (full) {
      if (partial > 0) {
        const std::size_t k = std::min(partial, n);
        partial = 0;
        return ::write(fd, buf, k);
      }
      errno = ENOSPC;
      return -1;
    }
    return ::write(fd, buf, n);
  }
};

TEST(CaptureWriter, DiskFullKeepsRecordsInBacklogAndRetries) {
  TempPath p;
  FakeDisk disk;
  CaptureWriterOptions opt;
  opt.write_fn = [&disk](int fd, const void* b, std::size_t n) { return disk.write(fd, b, n); };
  auto w = CaptureWriter::open(p.str(), {}, opt);
  ASSERT_TRUE(w);
  w->append_bytes(1, Dir::tx, Bytes{0x01});
  disk.full = true;
  w->append_bytes(2, Dir::rx, Bytes{0x02});  // "2 rx 02\n": 8 bytes
  EXPECT_FALSE(w->status().ok);
  EXPECT_EQ(w->status().last_errno, ENOSPC);
  EXPECT_EQ(w->status().backlog_bytes, 8U);
  w->append_bytes(3, Dir::rx, Bytes{0x03});
  EXPECT_EQ(w->status().backlog_bytes, 16U);
  EXPECT_FALSE(w->sync());
  EXPECT_EQ(w->status().dropped_bytes, 0U);
  disk.full = false;
  w->append_bytes(4, Dir::rx, Bytes{0x04});  // flushes the backlog first, in order
  EXPECT_TRUE(w->status().ok);
  EXPECT_EQ(w->status().backlog_bytes, 0U);
  EXPECT_EQ(w->status().last_errno, ENOSPC);  // kept for the log
  EXPECT_EQ(w->status().records, 4U);
  EXPECT_TRUE(w->sync());
  EXPECT_EQ(read_file(p.str()), "# nightsky-capture 1\n1 tx 01\n2 rx 02\n3 rx 03\n4 rx 04\n");
}

TEST(CaptureWriter, PartialWriteIsCompletedLater) {
  TempPath p;
  FakeDisk disk;
  CaptureWriterOptions opt;
  opt.write_fn = [&disk](int fd, const void* b, std::size_t n) { return disk.write(fd, b, n); };
  opt.max_backlog_bytes = 0;  // even with no room, a started line is finished
  auto w = CaptureWriter::open(p.str(), {}, opt);
  ASSERT_TRUE(w);
  disk.full = true;
  disk.partial = 3;
  w->append_bytes(5, Dir::tx, Bytes{0xaa, 0xbb});  // "5 tx aabb\n": "5 t" written
  EXPECT_EQ(w->status().backlog_bytes, 7U);
  w->append_bytes(6, Dir::tx, Bytes{0xcc});  // no room: dropped, counted
  EXPECT_EQ(w->status().dropped_records, 1U);
  EXPECT_EQ(w->status().dropped_bytes, 8U);
  disk.full = false;
  EXPECT_TRUE(w->sync());
  EXPECT_EQ(read_file(p.str()), "# nightsky-capture 1\n5 tx aabb\n");
}

TEST(CaptureWriter, BacklogOverflowDropsWholeRecords) {
  TempPath p;
  FakeDisk disk;
  CaptureWriterOptions opt;
  opt.write_fn = [&disk](int fd, const void* b, std::size_t n) { return disk.write(fd, b, n); };
  opt.max_backlog_bytes = 20;
  auto w = CaptureWriter::open(p.str(), {}, opt);
  ASSERT_TRUE(w);
  disk.full = true;
  for (int i = 1; i <= 5; ++i) w->append_bytes(i, Dir::rx, Bytes{0x0f});  // 8 bytes each
  EXPECT_EQ(w->status().backlog_bytes, 16U);
  EXPECT_EQ(w->status().dropped_records, 3U);
  EXPECT_EQ(w->status().dropped_bytes, 24U);
  EXPECT_EQ(w->status().records, 2U);
  disk.full = false;
  EXPECT_TRUE(w->sync());
  const ReadAll r = read_all(CaptureReader::open(p.str()));
  ASSERT_TRUE(r.errors.empty());
  ASSERT_EQ(r.records.size(), 2U);
  EXPECT_EQ(r.records[1].t_ns, 2);
}

TEST(CaptureWriter, RealFullDeviceNeverThrows) {
  // /dev/full fails every write with ENOSPC: open still succeeds (header in the backlog).
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  CaptureWriterOptions opt;
  opt.max_backlog_bytes = 64;
  auto w = CaptureWriter::open("/dev/full", {{"k", "v"}}, opt);
  ASSERT_TRUE(w);
  EXPECT_FALSE(w->status().ok);
  EXPECT_EQ(w->status().last_errno, ENOSPC);
  EXPECT_EQ(w->status().backlog_bytes, 28U);  // "# nightsky-capture 1\n# k: v\n"
  for (int i = 0; i < 100; ++i) w->append_bytes(i, Dir::rx, Bytes{0x01, 0x02});
  EXPECT_LE(w->status().backlog_bytes, 64U);
  EXPECT_GT(w->status().dropped_records, 90U);
  EXPECT_FALSE(w->sync());
}

}  // namespace
}  // namespace nightsky

namespace nightsky {
namespace {

// Issue 21: nightskyd's capture is durable from its first byte. With durable_header the header
// is written and synced inside open(), or open() fails and leaves an empty file (a full disk):
// before, the header waited in the backlog and was dropped at the stop, leaving 0 bytes.
TEST(CaptureWriter, ADurableHeaderIsOnTheDiskOrOpenFails) {
  TempPath p;
  CaptureWriterOptions full;
  full.durable_header = true;
  full.write_fn = [](int, const void*, std::size_t) -> ssize_t {
    errno = ENOSPC;
    return -1;
  };
  auto refused = CaptureWriter::open(p.str(), {{"device", "/dev/ttyUSB0"}}, full);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().errno_value, ENOSPC);
  EXPECT_NE(refused.error().to_string().find("cannot write the capture header"), std::string::npos);
  EXPECT_EQ(read_file(p.str()), "");
  // Half a header written, then the disk is full: cut back to nothing, not a torn header.
  CaptureWriterOptions half = full;
  bool first = true;
  half.write_fn = [&first](int fd, const void* b, std::size_t n) -> ssize_t {
    if (first) {
      first = false;
      return ::write(fd, b, n / 2);
    }
    errno = ENOSPC;
    return -1;
  };
  ASSERT_FALSE(CaptureWriter::open(p.str(), {{"device", "/dev/ttyUSB0"}}, half));
  EXPECT_EQ(read_file(p.str()), "");
  CaptureWriterOptions ok;
  ok.durable_header = true;
  auto w = CaptureWriter::open(p.str(), {{"device", "/dev/ttyUSB0"}}, ok);
  ASSERT_TRUE(w);
  EXPECT_EQ(read_file(p.str()), "# nightsky-capture 1\n# device: /dev/ttyUSB0\n");  // before any
  EXPECT_EQ(w->status().bytes_written, 44u);                                        // sync()
}

TEST(CaptureWriter, NoFollowRefusesALinkAndAnotherUsersFile) {
  TempPath target, link;
  { std::ofstream(target.str()) << "someone else's\nlast"; }
  std::filesystem::remove(link.str());
  std::filesystem::create_symlink(target.str(), link.str());
  CaptureWriterOptions o;
  o.no_follow = true;
  auto r = CaptureWriter::open(link.str(), {}, o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().errno_value, ELOOP);
  EXPECT_NE(r.error().to_string().find("is a symbolic link: refused"), std::string::npos);
  EXPECT_EQ(read_file(target.str()), "someone else's\nlast");  // not cut, nothing appended
  if (::geteuid() == 0) {
    ASSERT_EQ(::chown(target.str().c_str(), 65534, 65534), 0);
    auto foreign = CaptureWriter::open(target.str(), {}, o);
    ASSERT_FALSE(foreign);
    EXPECT_NE(foreign.error().to_string().find("not a regular file of this user"),
              std::string::npos);
    EXPECT_EQ(read_file(target.str()), "someone else's\nlast");
  }
}

TEST(SessionCapture, WithoutHeaderIsAnEmptyFileOrATornMagicLineOnly) {
  TempPath p;
  EXPECT_FALSE(capture_without_header(p.str()));  // no file
  for (const char* torn : {"", "#", "# nights", "# nightsky-capture 1"}) {
    write_file(p.str(), torn);
    EXPECT_TRUE(capture_without_header(p.str())) << '"' << torn << '"';
  }
  for (const char* whole : {"# nightsky-capture 1\n", "# nightsky-capture 1\n# dev", "garbage",
                            "# nightsky-capture 2"}) {
    write_file(p.str(), whole);
    EXPECT_FALSE(capture_without_header(p.str())) << '"' << whole << '"';
  }
}

}  // namespace
}  // namespace nightsky
