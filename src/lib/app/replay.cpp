#include "nightsky/app/replay.hpp"

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "nightsky/capture/capture_reader.hpp"

namespace nightsky {

Expected<ReplayReport, CaptureError> replay_captures(
    const std::vector<std::string>& paths, Pipeline& pipeline,
    const std::function<void(const ReplayProgress&)>& progress) {
  ReplayReport rep;
  ReplayProgress prog;
  for (const auto& p : paths) {
    struct stat st {};
    if (::stat(p.c_str(), &st) == 0) prog.bytes_total += static_cast<std::uint64_t>(st.st_size);
  }
  CaptureRecord rec;
  for (const auto& path : paths) {
    auto opened = CaptureReader::open(path);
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

namespace {

std::string fmt(const nlohmann::json& v, const char* f = "%.3f") {
  if (!v.is_number()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v.get<double>());
  return buf;
}

}  // namespace

std::string format_stats_text(const nlohmann::json& s) {
  std::ostringstream o;
  const auto& smp = s["samples"];
  o << "nightsky " << s.value("source", "") << " summary\n";
  o << "  span       " << (s["first_utc"].is_string() ? s["first_utc"].get<std::string>() : "-")
    << " .. " << (s["last_utc"].is_string() ? s["last_utc"].get<std::string>() : "-") << "  ("
    << fmt(s["span_s"], "%.1f") << " s)\n";
  o << "  samples    " << smp["accepted"].get<std::uint64_t>() << " accepted; rejected:";
  for (const auto& [k, v] : smp["rejected"].items()) o << ' ' << k << ' ' << v.get<std::uint64_t>();
  o << "\n  link       " << s["link"]["bad_frames"].get<std::uint64_t>() << " bad frames\n";
  o << "  aberration " << s["corrections"]["aberration"].get<std::string>() << "\n\n";
  o << "  error (arcsec)      mean       rms       std   3-sigma   max|e|\n";
  const auto& e = s["error_arcsec"];
  const char* label[3] = {"  x (cross-boresight)", "  y (cross-boresight)", "  z (about boresight)"};
  const char* keys[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    const auto& a = e[keys[k]];
    char line[160];
    std::snprintf(line, sizeof line, "%s %9s %9s %9s %9s %9s\n", label[k], fmt(a["mean"]).c_str(),
                  fmt(a["rms"]).c_str(), fmt(a["std"]).c_str(), fmt(a["three_sigma"]).c_str(),
                  fmt(a["max_abs"]).c_str());
    o << line;
  }
  o << "  cross-boresight     rms " << fmt(e["cross_boresight"]["rms"]) << "   3-sigma "
    << fmt(e["cross_boresight"]["three_sigma"]) << "\n";
  const auto& aa = s["axis_angle_arcsec"];
  o << "  paper axis angles   alpha " << fmt(aa["x"]["rms"]) << "  beta " << fmt(aa["y"]["rms"])
    << "  epsilon " << fmt(aa["z"]["rms"]) << " (rms)\n\n";
  const auto& er = s["earth_rate"];
  o << "  earth rate  measured " << fmt(er["measured_rad_s"], "%.9e") << " rad/s, reference "
    << fmt(er["reference_rad_s"], "%.9e") << ", relative error "
    << fmt(er["relative_error"], "%.2e") << "  [" << er.value("check", "") << "]\n";
  if (!er.value("reason", "").empty()) o << "  !! " << er["reason"].get<std::string>() << "\n";
  o << "  dec std (arcsec)    x " << fmt(s["axes"]["x"]["dec_std_arcsec"]) << "  y "
    << fmt(s["axes"]["y"]["dec_std_arcsec"]) << "  z " << fmt(s["axes"]["z"]["dec_std_arcsec"])
    << "\n";
  if (s.contains("windows")) {
    for (const auto& [name, w] : s["windows"].items()) {
      o << "  " << name << " (" << w["samples"].get<std::uint64_t>() << " samples): x std "
        << fmt(w["error_arcsec"]["x"]["std"]) << "  y std " << fmt(w["error_arcsec"]["y"]["std"])
        << "  z std " << fmt(w["error_arcsec"]["z"]["std"]) << "\n";
    }
  }
  return o.str();
}

}  // namespace nightsky
