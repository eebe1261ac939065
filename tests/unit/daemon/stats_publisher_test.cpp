// StatsPublisher (stats_publisher.hpp): a failure of stats.json, the capture's fdatasync, the
// Prometheus export or the capture's appends is logged once per streak and its recovery once;
// the counters follow the background writer's; the documents written are the document's.
#include "nightsky/daemon/stats_publisher.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nightsky/core/json_text.hpp"
#include "nightsky/pipeline/prometheus_text.hpp"
#include "support/fake_sources.hpp"
#include "support/fake_systemd.hpp"
#include "support/log_capture.hpp"
#include "support/stats_document.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

using Lines = std::vector<std::string>;

/// The files a publisher queues, kept instead of written.
struct KeptFileJobs final : FileJobs {
  struct File {
    std::string path, content;
    unsigned mode = 0;  ///< 0: write_file
  };
  std::vector<File> files;
  void write_file(std::string path, std::string content) override {
    files.push_back({std::move(path), std::move(content), 0});
  }
  void write_output_file(std::string path, std::string content, unsigned mode) override {
    files.push_back({std::move(path), std::move(content), mode});
  }
};

StatsPublisher::Settings publisher_settings(std::string textfile = {}) {
  return StatsPublisher::Settings{std::move(textfile), 10, 2};
}

FileJobs::Counters failing(std::uint64_t done, std::uint64_t failed, std::string why) {
  return FileJobs::Counters{done, failed, false, std::move(why)};
}

FileJobs::Counters succeeding(std::uint64_t done, std::uint64_t failed, std::string last = {}) {
  return FileJobs::Counters{done, failed, true, std::move(last)};
}

StatsDocument publisher_document() {
  StatsDocument doc;
  doc.json = test::committed_stats_document();
  doc.file_text = json_text(doc.json, 2) + "\n";
  return doc;
}

TEST(StatsPublisher, AStatsJsonFailureIsLoggedOnceAndItsRecoveryOnce) {
  test::LogCapture log;
  test::FakeTimeSource time;
  StatsPublisher p(time, publisher_settings());
  FileJobs::Snapshot s;
  s.writes = succeeding(3, 0);
  p.collect(s);
  EXPECT_EQ(log.take(), Lines{});
  EXPECT_EQ(p.counts().stats_writes, 3u);

  s.writes = failing(3, 1, "cannot write stats.json: No space left on device");
  p.collect(s);
  EXPECT_EQ(log.take(),
            Lines{"warning stats.json: cannot write stats.json: No space left on device "
                  "(retried every 10 s; not logged again until it succeeds)"});
  for (std::uint64_t failed = 2; failed <= 4; ++failed) {
    s.writes = failing(3, failed, "again");
    p.collect(s);
    EXPECT_EQ(log.take(), Lines{});
    EXPECT_EQ(p.counts().stats_write_errors, failed);
    EXPECT_EQ(p.counts().stats_writes, 3u);
  }
  s.writes = succeeding(4, 4, "again");
  p.collect(s);
  EXPECT_EQ(log.take(), Lines{"info stats.json: writing again (4 failures so far)"});
  p.collect(s);  // nothing new
  EXPECT_EQ(log.take(), Lines{});
  EXPECT_EQ(p.counts().stats_writes, 4u);
  EXPECT_EQ(p.counts().stats_write_errors, 4u);

  // A new streak is logged again.
  s.writes = failing(4, 5, "later");
  p.collect(s);
  EXPECT_EQ(log.take(), Lines{"warning stats.json: later (retried every 10 s; not logged again "
                              "until it succeeds)"});
}

TEST(StatsPublisher, AFailureAndItsRecoveryBetweenTwoCollectsAreBothLogged) {
  test::LogCapture log;
  test::FakeTimeSource time;
  StatsPublisher p(time, publisher_settings());
  FileJobs::Snapshot s;
  s.syncs = succeeding(7, 2, "cannot fdatasync capture: Input/output error");
  p.collect(s);
  EXPECT_EQ(log.take(),
            (Lines{"warning capture fdatasync: cannot fdatasync capture: Input/output error "
                   "(retried every 2 s; not logged again until it succeeds)",
                   "info capture fdatasync: writing again (2 failures so far)"}));
  EXPECT_EQ(p.counts().capture_syncs, 7u);
  EXPECT_EQ(p.counts().capture_sync_errors, 2u);
  // A success with no new failure says nothing.
  s.syncs = succeeding(8, 2, "cannot fdatasync capture: Input/output error");
  p.collect(s);
  EXPECT_EQ(log.take(), Lines{});
}

TEST(StatsPublisher, EachKindHasItsOwnStreak) {
  test::LogCapture log;
  test::FakeTimeSource time;
  StatsPublisher p(time, publisher_settings("/x/nightsky.prom"));
  FileJobs::Snapshot s;
  s.outputs = failing(0, 1, "export refused");
  p.collect(s);
  EXPECT_EQ(log.take(), Lines{"warning export.prometheus_textfile: export refused (retried "
                              "every 10 s; not logged again until it succeeds)"});
  s.writes = failing(0, 1, "stats refused");
  s.outputs = failing(0, 2, "export refused");
  p.collect(s);
  EXPECT_EQ(log.take(), Lines{"warning stats.json: stats refused (retried every 10 s; not logged "
                              "again until it succeeds)"});
  s.writes = succeeding(1, 1);
  p.collect(s);
  EXPECT_EQ(log.take(), Lines{"info stats.json: writing again (1 failures so far)"});
  s.outputs = succeeding(1, 2);
  p.collect(s);
  EXPECT_EQ(log.take(),
            Lines{"info export.prometheus_textfile: writing again (2 failures so far)"});
  // The export's outcomes are logged, not counted among the daemon's four.
  EXPECT_EQ(p.counts().stats_writes, 1u);
  EXPECT_EQ(p.counts().stats_write_errors, 1u);
  EXPECT_EQ(p.counts().capture_syncs, 0u);
  EXPECT_EQ(p.counts().capture_sync_errors, 0u);
}

TEST(StatsPublisher, ACaptureThatCannotBeWrittenIsLoggedOnceAndItsRecoveryOnce) {
  test::LogCapture log;
  test::FakeTimeSource time;
  StatsPublisher p(time, publisher_settings());
  CaptureWriterStatus st;
  p.capture_status("/s/capture", st);
  EXPECT_EQ(log.take(), Lines{});
  st.ok = false;
  st.last_errno = ENOSPC;
  st.backlog_bytes = 4096;
  p.capture_status("/s/capture", st);
  EXPECT_EQ(log.take(), Lines{"error capture /s/capture: writing fails (ENOSPC); records are kept "
                              "in memory (backlog 4096 bytes) and written when possible; "
                              "acquisition continues"});
  st.backlog_bytes = 8192;
  p.capture_status("/s/capture", st);
  EXPECT_EQ(log.take(), Lines{});
  st.ok = true;
  st.backlog_bytes = 0;
  st.dropped_records = 3;
  p.capture_status("/s/capture", st);
  EXPECT_EQ(log.take(), Lines{"info capture /s/capture: writing again (dropped 3 records)"});
  p.capture_status("/s/capture", st);
  EXPECT_EQ(log.take(), Lines{});
}

TEST(StatsPublisher, PublishQueuesStatsJsonAndTheTextfileOfTheDocumentAtTheTimeSourcesTime) {
  test::FakeTimeSource time;
  KeptFileJobs jobs;
  const StatsDocument doc = publisher_document();
  StatsPublisher without(time, publisher_settings());
  without.publish(jobs, "/s/stats.json", doc, StatsPublisher::Device::acquiring);
  ASSERT_EQ(jobs.files.size(), 1u);  // no export configured: stats.json only
  EXPECT_EQ(jobs.files[0].path, "/s/stats.json");
  EXPECT_EQ(jobs.files[0].content, doc.file_text);
  EXPECT_EQ(jobs.files[0].mode, 0u);

  jobs.files.clear();
  StatsPublisher with(time, publisher_settings("/m/nightsky.prom"));
  with.publish(jobs, "/s/stats.json", doc, StatsPublisher::Device::acquiring);
  ASSERT_EQ(jobs.files.size(), 2u);
  EXPECT_EQ(jobs.files[1].path, "/m/nightsky.prom");
  EXPECT_EQ(jobs.files[1].mode, 0644u);
  EXPECT_EQ(jobs.files[1].content,
            format_prometheus_textfile(stats_from_json(doc.json), UtcNs{time.realtime_ns()}));
  time.advance(5'000'000'000);
  with.publish(jobs, "/s/stats.json", doc, StatsPublisher::Device::acquiring);
  ASSERT_EQ(jobs.files.size(), 4u);
  EXPECT_EQ(jobs.files[3].content,
            format_prometheus_textfile(stats_from_json(doc.json), UtcNs{time.realtime_ns()}));
  EXPECT_NE(jobs.files[3].content, jobs.files[1].content);  // the textfile's time moved
}

TEST(StatsPublisher, StatusLineNamesTheFiguresAndTheDevice) {
  nlohmann::json j = test::committed_stats_document();
  EXPECT_EQ(StatsPublisher::status_text(stats_from_json(j), StatsPublisher::Device::acquiring),
            "1717 samples accepted, cross-boresight sigma 7.012\", verdict inconclusive, "
            "acquiring");
  j["error_arcsec"]["cross_boresight"]["rms"] = nullptr;
  j.erase("verdict");
  const StatsSnapshot snap = stats_from_json(j);
  EXPECT_EQ(StatsPublisher::status_text(snap, StatsPublisher::Device::lost),
            "1717 samples accepted, cross-boresight sigma n/a, verdict none, device lost");
  EXPECT_EQ(StatsPublisher::status_text(snap, StatsPublisher::Device::stopping),
            "1717 samples accepted, cross-boresight sigma n/a, verdict none, stopping");
}

TEST(StatsPublisher, PublishSendsSystemdTheStatusLineOfTheDocument) {
  test::FakeSystemd systemd(test::temp_socket_path());
  test::FakeTimeSource time;
  KeptFileJobs jobs;
  StatsPublisher p(time, publisher_settings());
  const StatsDocument doc = publisher_document();
  p.publish(jobs, "/s/stats.json", doc, StatsPublisher::Device::lost);
  EXPECT_EQ(systemd.receive(),
            "STATUS=1717 samples accepted, cross-boresight sigma 7.012\", verdict inconclusive, "
            "device lost");
  p.publish(jobs, "/s/stats.json", doc, StatsPublisher::Device::acquiring);
  EXPECT_EQ(systemd.receive(),
            "STATUS=1717 samples accepted, cross-boresight sigma 7.012\", verdict inconclusive, "
            "acquiring");
}

TEST(StatsPublisher, ThroughTheBackgroundWriterAFailedExportIsLoggedOnceUntilItsDirectoryIsBack) {
  test::TempDir dir("nightsky-publisher");
  const std::string out_dir = dir.path + "/metrics";
  const std::string textfile = out_dir + "/nightsky.prom";
  auto writer = BackgroundWriter::start();
  ASSERT_TRUE(writer);
  BackgroundWriter& w = *writer.value();
  test::LogCapture log;
  test::FakeTimeSource time;
  StatsPublisher p(time, publisher_settings(textfile));
  const StatsDocument doc = publisher_document();
  const std::string stats = dir.path + "/stats.json";

  for (int i = 0; i < 3; ++i) {  // the textfile's directory is missing
    p.publish(w, stats, doc, StatsPublisher::Device::acquiring);
    w.drain();
    p.collect(w.snapshot());
  }
  Lines lines = log.take();
  ASSERT_EQ(lines.size(), 1u) << ::testing::PrintToString(lines);
  EXPECT_EQ(lines[0].rfind("warning export.prometheus_textfile: ", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find("not logged again until it succeeds"), std::string::npos) << lines[0];
  EXPECT_EQ(test::read_file(stats), doc.file_text);  // stats.json is written regardless
  EXPECT_EQ(p.counts().stats_writes, 3u);
  EXPECT_EQ(p.counts().stats_write_errors, 0u);
  EXPECT_FALSE(std::filesystem::exists(textfile));

  std::filesystem::create_directory(out_dir);
  p.publish(w, stats, doc, StatsPublisher::Device::acquiring);
  w.drain();
  p.collect(w.snapshot());
  EXPECT_EQ(log.take(),
            Lines{"info export.prometheus_textfile: writing again (3 failures so far)"});
  EXPECT_EQ(test::read_file(textfile),
            format_prometheus_textfile(stats_from_json(doc.json), UtcNs{time.realtime_ns()}));
  struct stat st {};
  ASSERT_EQ(::stat(textfile.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  EXPECT_EQ(p.counts().stats_writes, 4u);
}

TEST(StatsPublisher, ThroughTheBackgroundWriterAStatsJsonThatCannotBeWrittenIsCounted) {
  test::TempDir dir("nightsky-publisher");
  auto writer = BackgroundWriter::start();
  ASSERT_TRUE(writer);
  BackgroundWriter& w = *writer.value();
  test::LogCapture log;
  test::FakeTimeSource time;
  StatsPublisher p(time, publisher_settings());
  const StatsDocument doc = publisher_document();
  const std::string session = dir.path + "/session";  // not there yet
  p.publish(w, session + "/stats.json", doc, StatsPublisher::Device::acquiring);
  p.publish(w, session + "/other.json", doc, StatsPublisher::Device::acquiring);
  w.drain();
  p.collect(w.snapshot());
  EXPECT_EQ(p.counts().stats_writes, 0u);
  EXPECT_EQ(p.counts().stats_write_errors, 2u);
  Lines lines = log.take();
  ASSERT_EQ(lines.size(), 1u) << ::testing::PrintToString(lines);
  EXPECT_EQ(lines[0].rfind("warning stats.json: ", 0), 0u) << lines[0];
  std::filesystem::create_directory(session);
  p.publish(w, session + "/stats.json", doc, StatsPublisher::Device::acquiring);
  w.drain();
  p.collect(w.snapshot());
  EXPECT_EQ(log.take(), Lines{"info stats.json: writing again (2 failures so far)"});
  EXPECT_EQ(p.counts().stats_writes, 1u);
  EXPECT_EQ(test::read_file(session + "/stats.json"), doc.file_text);
}

}  // namespace
}  // namespace nightsky
