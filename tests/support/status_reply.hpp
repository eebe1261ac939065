// A status reply as nightskyd sends it (daemon_control.cpp; docs/control-protocol.md): every key,
// acquiring, clock unsynchronised, no PPS device. Shared by the typed status's tests and
// nightskyctl's renderer tests.
#pragma once

#include <nlohmann/json.hpp>

namespace nightsky::test {

inline nlohmann::json status_reply() {
  return nlohmann::json::parse(R"({"class":"status","version":"0.9.0","pid":4242,"uptime_s":3725.0,
    "device":{"path":"/dev/ttyUSB0","open":true,"node":"/dev/ttyUSB0","description":"FTDI",
              "identification":"ST-16RT2 fw 3.1","reconnects":1,"losses":1,"open_failures":0},
    "link":{"requests":3600,"replies":3590,"bad_frames":3,"crc_errors":2,"frames_ok":3590,
            "bytes_rx":1,"bytes_tx":1,"solutions":3580,"nacks":0,"timeouts":10,
            "crc_rejections":2},
    "acquisition":{"phase":"polling","poll_interval_s":1.0,"polls_sent":3598,"slots_missed":0,
                   "requests_sent":3600,"timeouts_waited":10,"send_errors":0,
                   "last_reply_latency_s":0.031,"last_reply_age_s":0.4,
                   "tracker_silent_s":0.4,"tracker_silent":false,"host_stalls":0,
                   "longest_host_stall_s":0.0,"silence_warnings":0,"silence_warning_s":10.0},
    "signals":{"hangups":0},
    "samples":{"accepted":3500,"current_segment_accepted":3500},
    "clock":{"synchronised":false,"ok":false,"state":"unsynchronised","esterror_s":16.0,
             "maxerror_s":16.0,"offset_s":0.0,"frequency_ppm":0.0,"events_written":2,
             "read_errors":0,"steps":0,"step_threshold_s":0.5,"last_step_s":null,
             "last_step_utc":null,"segments":1,"headline_segment":0},
    "pps":null,
    "session":{"dir":"/var/lib/nightsky/default/2026-12-13T12-34-56Z","resumed":true,
               "stats_writes":10,"stats_write_errors":0,"new_nights":0,"archives_done":0,
               "archive_failures":0,"archives_pending":0},
    "capture":{"path":"/x/capture","ok":true,"backlog_bytes":0,"last_errno":0,"records":7300,
               "bytes_written":1,"write_errors":0,"dropped_records":0,"syncs":5,
               "sync_errors":0},
    "socket":{"path":"/run/nightsky/default/nightsky.sock","clients":1,"watchers":0,
              "requests":12,"error_replies":0,"dropped_slow":0,"dropped_stalled":0,
              "rejected_too_many":0,"rejected_reserved":0,"oversize_replies":0,
              "marks_refused_rate":0,"marks_refused_budget":0,
              "sessions_index":{"scans":1,"stats_reads":0}}})");
}

}  // namespace nightsky::test
