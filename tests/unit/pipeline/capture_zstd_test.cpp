// zstd-compressed captures and standard input, read by the same CaptureReader as plain files: the
// same records and the same stats document, and clear errors for truncated, corrupt, empty or
// garbage input that name the file and, for compressed data, the compressed byte offset.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <zstd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "nightsky/capture/capture_archive.hpp"
#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "support/json_compare.hpp"
#include "support/replay_json.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::replay_json;

const std::string kData = NIGHTSKY_TEST_DATA_DIR;
const std::string kNight = kData + "/night-faults.cap";

void spit(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string zstd_compress(std::string_view text, int level = 3) {
  std::string out(ZSTD_compressBound(text.size()), '\0');
  const std::size_t n = ZSTD_compress(out.data(), out.size(), text.data(), text.size(), level);
  EXPECT_FALSE(ZSTD_isError(n));
  out.resize(n);
  return out;
}

json read_json(const std::string& path) {
  std::ifstream f(path);
  return json::parse(f);
}

/// Every record of a reader; error: why it could not open, or its fatal error (a malformed line
/// is not fatal: damaged compressed data may decode to such lines before zstd notices).
struct Drained {
  std::vector<CaptureRecord> records;
  std::string error;  ///< empty: read to the end
  std::size_t line_errors = 0;
  CaptureMetadata metadata;
};

Drained drain(Expected<CaptureReader, CaptureError> opened) {
  Drained d;
  if (!opened) {
    d.error = opened.error().to_string();
    return d;
  }
  d.metadata = opened->metadata();
  CaptureRecord rec;
  for (;;) {
    auto more = opened->next(rec);
    if (!more) {
      if (opened->fatal()) {
        d.error = more.error().to_string();
        return d;
      }
      ++d.line_errors;
      continue;
    }
    if (!*more) return d;
    d.records.push_back(rec);
  }
}

void expect_same_records(const Drained& a, const Drained& b) {
  ASSERT_EQ(a.error, "");
  ASSERT_EQ(b.error, "");
  ASSERT_EQ(a.line_errors + b.line_errors, 0u);
  EXPECT_EQ(a.metadata, b.metadata);
  ASSERT_EQ(a.records.size(), b.records.size());
  for (std::size_t i = 0; i < a.records.size(); ++i) {
    const CaptureRecord& x = a.records[i];
    const CaptureRecord& y = b.records[i];
    ASSERT_TRUE(x.t_ns == y.t_ns && x.dir == y.dir && x.bytes == y.bytes && x.text == y.text &&
                x.type == y.type && x.line == y.line)
        << "record " << i << " (line " << x.line << ")";
  }
}

/// A compressed copy of the committed night, made by archive_capture (as the daemon will).
class CaptureZstd : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::copy_file(kNight, dir_ / "capture");
    auto r = archive_capture((dir_ / "capture").string());
    ASSERT_TRUE(r) << r.error().to_string();
    zst_ = r->archive_path;
    bytes_ = test::read_file(zst_);
    ASSERT_GT(bytes_.size(), 1000u);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  test::TempDir dir_{"nightsky-zstd-test"};
  std::string zst_;
  std::string bytes_;  ///< the compressed night
};

TEST_F(CaptureZstd, CompressedNightReplaysToTheCommittedFigures) {
  const json plain = replay_json({kNight});
  const json packed = replay_json({zst_});
  EXPECT_EQ(nightsky::test::json_diff(packed, read_json(kData + "/night-faults.expected.json"),
                                      1e-9, 1e-9),
            "");
  EXPECT_EQ(packed, plain);  // to the bit
}

TEST_F(CaptureZstd, SameRecordsAsThePlainFileWhateverTheBufferSize) {
  const Drained plain = drain(CaptureReader::open(kNight));
  expect_same_records(plain, drain(CaptureReader::open(zst_)));
  CaptureReaderOptions small;
  small.buffer_bytes = 4096;  // many refills, and compressed input read in several chunks
  expect_same_records(plain, drain(CaptureReader::open(zst_, small)));
  expect_same_records(plain, drain(CaptureReader::from_memory(bytes_, "mem.zst", small)));
}

TEST_F(CaptureZstd, DetectedByTheMagicNumberNotTheName) {
  spit(path("night.cap"), bytes_);  // compressed, named like a plain capture
  auto r = CaptureReader::open(path("night.cap"));
  ASSERT_TRUE(r) << r.error().to_string();
  EXPECT_TRUE(r->compressed());
  expect_same_records(drain(CaptureReader::open(kNight)),
                      drain(CaptureReader::open(path("night.cap"))));
  fs::copy_file(kNight, path("plain.zst"));  // plain, named like a compressed one
  auto p = CaptureReader::open(path("plain.zst"));
  ASSERT_TRUE(p) << p.error().to_string();
  EXPECT_FALSE(p->compressed());
}

TEST_F(CaptureZstd, ProgressCountsCompressedBytes) {
  auto r = CaptureReader::open(zst_);
  ASSERT_TRUE(r);
  CaptureRecord rec;
  while (r->next(rec).value()) {
  }
  EXPECT_EQ(r->bytes_consumed(), bytes_.size());
}

TEST_F(CaptureZstd, SeveralFramesAreOneCapture) {
  // What `cat a.zst b.zst` or a multi-threaded compressor gives: the text split mid-line.
  const std::string text = test::read_file(kNight);
  const std::size_t cut = text.size() / 3 + 7;
  spit(path("frames.zst"), zstd_compress(std::string_view(text).substr(0, cut), 1) +
                               zstd_compress(std::string_view(text).substr(cut), 19));
  expect_same_records(drain(CaptureReader::open(kNight)),
                      drain(CaptureReader::open(path("frames.zst"))));
}

TEST_F(CaptureZstd, TruncatedFileIsAnErrorNamingTheFileAndTheOffset) {
  for (const std::size_t keep :
       {std::size_t{6}, std::size_t{200}, bytes_.size() / 2, bytes_.size() - 1}) {
    const std::string p = path("cut-" + std::to_string(keep) + ".zst");
    spit(p, bytes_.substr(0, keep));
    const Drained d = drain(CaptureReader::open(p));
    EXPECT_NE(d.error.find(p + ": truncated zstd data"), std::string::npos)
        << keep << ": " << d.error;
    EXPECT_NE(d.error.find("compressed byte offset " + std::to_string(keep)), std::string::npos)
        << d.error;
    // Replay stops with the same error.
    Pipeline pipe(PipelineConfig{}, Pipeline::Source::replay);
    auto rep = replay_captures({p}, pipe);
    ASSERT_FALSE(rep);
    EXPECT_NE(rep.error().to_string().find("truncated zstd data"), std::string::npos);
  }
}

TEST_F(CaptureZstd, CorruptFileIsAnErrorNamingTheFileAndTheOffset) {
  for (const std::size_t at :
       {std::size_t{2}, std::size_t{40}, bytes_.size() / 2, bytes_.size() - 2}) {
    std::string bad = bytes_;
    bad[at] = static_cast<char>(bad[at] ^ 0x5A);
    const std::string p = path("bad-" + std::to_string(at) + ".zst");
    spit(p, bad);
    const Drained d = drain(CaptureReader::open(p));
    // The magic number itself damaged: no longer zstd, so not a capture either.
    if (at < 4) {
      EXPECT_NE(d.error.find("missing header"), std::string::npos) << d.error;
      EXPECT_NE(d.error.find("zstd magic number"), std::string::npos) << d.error;
      continue;
    }
    const std::string want = p + ": corrupt zstd data at compressed byte offset ";
    const std::size_t found = d.error.find(want);
    ASSERT_NE(found, std::string::npos) << at << ": " << d.error;
    const std::uint64_t offset = std::stoull(d.error.substr(found + want.size()));
    EXPECT_LE(offset, bytes_.size());
    // The error is where the damage is (a block's data) or at the frame's checksum at the end.
    EXPECT_GE(offset + 140 * 1024, at) << d.error;
  }
}

TEST_F(CaptureZstd, EmptyAndGarbageInputGiveClearErrors) {
  spit(path("empty.zst"), "");
  Drained d = drain(CaptureReader::open(path("empty.zst")));
  EXPECT_NE(d.error.find(path("empty.zst") + ": empty file"), std::string::npos) << d.error;
  EXPECT_NE(d.error.find("does not start with the zstd magic number"), std::string::npos);

  std::string noise(5000, '\0');
  std::uint32_t x = 12345;
  for (char& c : noise) c = static_cast<char>((x = x * 1664525 + 1013904223) >> 24);
  spit(path("noise.cap"), noise);
  d = drain(CaptureReader::open(path("noise.cap")));
  EXPECT_NE(d.error.find(path("noise.cap") + ":"), std::string::npos) << d.error;
  EXPECT_TRUE(d.error.find("header") != std::string::npos) << d.error;

  // The zstd magic number followed by noise.
  spit(path("noise.zst"), bytes_.substr(0, 4) + noise);
  d = drain(CaptureReader::open(path("noise.zst")));
  EXPECT_NE(d.error.find(path("noise.zst") + ": corrupt zstd data at compressed byte offset"),
            std::string::npos)
      << d.error;

  // Valid zstd around text that is not a capture.
  spit(path("text.zst"), zstd_compress("hello\nworld\n"));
  d = drain(CaptureReader::open(path("text.zst")));
  EXPECT_NE(d.error.find(path("text.zst") + ":1: missing header"), std::string::npos) << d.error;

  d = drain(CaptureReader::open(path("missing.zst")));
  EXPECT_NE(d.error.find(path("missing.zst") + ": cannot open"), std::string::npos) << d.error;
}

TEST_F(CaptureZstd, ReadsAPipe) {
  for (const bool compressed : {true, false}) {
    const std::string data = compressed ? bytes_ : test::read_file(kNight);
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    std::thread writer([&, w = fds[1]] {
      // Small, uneven writes: the reader must cope with short reads of the magic number too.
      std::size_t off = 0, step = 3;
      while (off < data.size()) {
        const std::size_t n = std::min(step, data.size() - off);
        if (::write(w, data.data() + off, n) != static_cast<ssize_t>(n)) break;
        off += n;
        step = step * 7 % 65521 + 1;
      }
      ::close(w);
    });
    const Drained d = drain(CaptureReader::from_fd(UniqueFd(fds[0]), "<pipe>"));
    writer.join();
    expect_same_records(drain(CaptureReader::open(kNight)), d);
  }
}

/// A few MiB of capture text: records of many lengths, and lines longer than the decompression
/// thread's headroom (64 KiB) and than its chunks (1 MiB), which it must join across chunks.
std::string big_capture_text() {
  std::string text = "# nightsky-capture 1\n# device: /dev/ttyUSB0\n";
  std::uint32_t x = 7;
  for (int i = 0; i < 60000; ++i) {
    text +=
        std::to_string(1797620400001250304 + 100'000'000LL * i) + (i % 4 == 0 ? " tx " : " rx ");
    const int n = 1 + i % 61;
    for (int k = 0; k < n; ++k) {
      static constexpr char kHexDigits[] = "0123456789abcdef";
      x = x * 1664525U + 1013904223U;
      text += kHexDigits[x >> 28];
      text += kHexDigits[(x >> 24) & 0xF];
    }
    text += '\n';
    if (i == 20000) text += "1797620400001250304 ev " + std::string(100'000, 'e') + "\n";
    if (i == 40000) text += "1797620400001250304 rx " + std::string(3'000'000, 'd') + "\n";
  }
  return text;
}

/// Compressed with a content checksum, as our archives are (damage is then always caught).
std::string zstd_compress_checked(std::string_view text) {
  ZSTD_CCtx* c = ZSTD_createCCtx();
  EXPECT_FALSE(ZSTD_isError(ZSTD_CCtx_setParameter(c, ZSTD_c_checksumFlag, 1)));
  std::string out(ZSTD_compressBound(text.size()), '\0');
  const std::size_t n = ZSTD_compress2(c, out.data(), out.size(), text.data(), text.size());
  ZSTD_freeCCtx(c);
  EXPECT_FALSE(ZSTD_isError(n));
  out.resize(n);
  return out;
}

CaptureReaderOptions threaded() {
  CaptureReaderOptions o;
  o.decompress_thread = true;
  return o;
}

TEST_F(CaptureZstd, DecompressedAheadOnAThreadGivesTheSameRecordsErrorsAndProgress) {
  const std::string text = big_capture_text();
  spit(path("big.cap"), text);
  const std::string z = zstd_compress(text, 1);
  spit(path("big.zst"), z);
  const Drained plain = drain(CaptureReader::open(path("big.cap")));
  ASSERT_EQ(plain.records.size(), 60002U);
  expect_same_records(plain, drain(CaptureReader::open(path("big.zst"), threaded())));
  CaptureReaderOptions small = threaded();
  small.buffer_bytes = 4096;
  expect_same_records(plain, drain(CaptureReader::open(path("big.zst"), small)));
  // The committed night too, and its figures.
  expect_same_records(drain(CaptureReader::open(kNight)),
                      drain(CaptureReader::open(zst_, threaded())));
  Pipeline pipe(PipelineConfig{}, Pipeline::Source::replay);
  ASSERT_TRUE(replay_captures({zst_}, pipe, {}, threaded()));
  EXPECT_EQ(pipe.stats_json(), replay_json({kNight}));

  // Progress: the compressed bytes behind the text taken, all of them at the end.
  {
    auto r = CaptureReader::open(path("big.zst"), threaded());
    ASSERT_TRUE(r);
    CaptureRecord rec;
    std::uint64_t last = 0;
    while (r->next(rec).value()) {
      EXPECT_GE(r->bytes_consumed(), last);
      last = r->bytes_consumed();
    }
    EXPECT_EQ(r->bytes_consumed(), z.size());
    EXPECT_TRUE(r->compressed());
  }
  // Truncated and corrupt: the same fatal errors as without the thread.
  for (const std::size_t keep : {std::size_t{300}, z.size() / 2, z.size() - 1}) {
    spit(path("cut.zst"), z.substr(0, keep));
    const Drained a = drain(CaptureReader::open(path("cut.zst")));
    const Drained b = drain(CaptureReader::open(path("cut.zst"), threaded()));
    EXPECT_NE(b.error.find("truncated zstd data"), std::string::npos) << b.error;
    EXPECT_NE(b.error.find("compressed byte offset " + std::to_string(keep)), std::string::npos)
        << b.error;
    EXPECT_EQ(a.error, b.error);
  }
  std::string bad = zstd_compress_checked(text);
  bad[bad.size() / 3] = static_cast<char>(bad[bad.size() / 3] ^ 0x5A);
  spit(path("bad.zst"), bad);
  // Caught by the checksum at the frame's end; the offset is where the decoder had got to,
  // which depends on how much it was asked for at a time, so only its range is checked.
  for (const CaptureReaderOptions& o : {CaptureReaderOptions{}, threaded()}) {
    const Drained d = drain(CaptureReader::open(path("bad.zst"), o));
    const std::string want = path("bad.zst") + ": corrupt zstd data at compressed byte offset ";
    const std::size_t found = d.error.find(want);
    ASSERT_NE(found, std::string::npos) << d.error;
    const std::uint64_t offset = std::stoull(d.error.substr(found + want.size()));
    EXPECT_LE(offset, bad.size());
    EXPECT_GE(offset + 140 * 1024, bad.size() / 3) << d.error;
  }
}

TEST_F(CaptureZstd, AReaderLeftEarlyStopsItsDecompressionThread) {
  // A reader closed after a few records (a probe, an error) joins its thread, which may be
  // waiting for a free buffer; with a pipe there is no thread at all (its read could block).
  spit(path("big.zst"), zstd_compress(big_capture_text(), 1));
  for (int i = 0; i < 20; ++i) {
    auto r = CaptureReader::open(path("big.zst"), threaded());
    ASSERT_TRUE(r);
    CaptureRecord rec;
    for (int k = 0; k < i * 50; ++k) ASSERT_TRUE(r->next(rec).value());
  }
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  std::thread writer([&, w = fds[1]] {
    const std::string data = bytes_;
    std::size_t off = 0;
    while (off < data.size()) {
      const ssize_t n = ::write(w, data.data() + off, data.size() - off);
      if (n <= 0) break;
      off += static_cast<std::size_t>(n);
    }
    ::close(w);
  });
  const Drained d = drain(CaptureReader::from_fd(UniqueFd(fds[0]), "<pipe>", threaded()));
  writer.join();
  expect_same_records(drain(CaptureReader::open(kNight)), d);
}

/// Standard input replaced by `path` for the scope.
class StdinFrom {
 public:
  explicit StdinFrom(const std::string& path) : saved_(::dup(STDIN_FILENO)) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    EXPECT_GE(fd, 0);
    EXPECT_EQ(::dup2(fd, STDIN_FILENO), STDIN_FILENO);
    ::close(fd);
  }
  ~StdinFrom() {
    ::dup2(saved_, STDIN_FILENO);
    ::close(saved_);
  }
  StdinFrom(const StdinFrom&) = delete;
  StdinFrom& operator=(const StdinFrom&) = delete;

 private:
  int saved_;
};

TEST_F(CaptureZstd, DashIsStandardInputPlainOrCompressed) {
  const json want = replay_json({kNight});
  for (const std::string& src : {zst_, kNight}) {
    const StdinFrom in(src);
    EXPECT_EQ(replay_json({"-"}), want) << src;
    // The reader closed its own descriptor, not the process's stdin.
    EXPECT_NE(::fcntl(STDIN_FILENO, F_GETFD), -1);
  }
  {
    spit(path("empty"), "");
    const StdinFrom in(path("empty"));
    const Drained d = drain(CaptureReader::open("-"));
    EXPECT_NE(d.error.find("<stdin>: empty file"), std::string::npos) << d.error;
  }
}

}  // namespace
}  // namespace nightsky
