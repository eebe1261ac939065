#include "nightsky/config/replay_config.hpp"

#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/capture/stream_inputs.hpp"
#include "nightsky/core/exit_codes.hpp"

#include <cerrno>

namespace nightsky {

Expected<std::optional<ConfigEvent>, CaptureError> find_recorded_config(
    const std::vector<std::string>& captures) {
  CaptureRecord rec;
  for (const std::string& path : captures) {
    // Standard input can be read only once: the replay itself reads it (pass --config).
    if (path == "-" && spooled_input_fd(path) < 0) continue;
    auto opened = CaptureReader::open(path);
    if (!opened) return Unexpected{opened.error()};
    for (;;) {
      auto more = opened.value().next(rec);
      if (!more) return Unexpected{more.error()};
      if (!more.value() || rec.dir == CaptureRecord::Dir::tx || rec.dir == CaptureRecord::Dir::rx)
        break;
      if (rec.dir != CaptureRecord::Dir::ev) continue;
      auto ev = parse_event(rec.text);
      if (!ev) continue;  // the pipeline counts bad events; here they only cannot be a config
      if (const auto* c = std::get_if<ConfigEvent>(&ev.value())) return std::optional{*c};
    }
  }
  return std::optional<ConfigEvent>{};
}

ReplayConfig resolve_replay_config(const std::optional<ConfigEvent>& recorded,
                                   const std::string& config_path,
                                   const std::function<void(Config&)>& apply_flags) {
  ReplayConfig r;
  std::optional<Config> from_capture;
  if (recorded) {
    from_capture = load_config_string(recorded->toml, "the configuration recorded in the capture");
    r.config = *from_capture;
    r.provenance.source = "capture";
  }
  if (!config_path.empty()) {
    r.config = load_config_file(config_path);
    r.provenance.source = "file";
  }
  if (apply_flags) {
    const Config before = r.config;
    apply_flags(r.config);
    if (!config_differences(before, r.config).empty()) r.provenance.source = "flags";
  }
  validate_config(r.config);
  if (from_capture) {
    r.provenance.differs_from_capture = config_differences(*from_capture, r.config);
    std::string note = "configuration recorded in the capture (nightsky " +
                       (recorded->version.empty() ? std::string("?") : recorded->version) + ")";
    if (r.provenance.differs_from_capture.empty()) {
      note += (r.provenance.source == "capture" ? " used" : " used: the overrides change nothing");
    } else {
      note += " overridden; keys that differ from it:";
      for (const auto& k : r.provenance.differs_from_capture) note += " " + k;
    }
    r.notes.push_back(note);
  } else {
    r.notes.push_back(
        "the capture records no configuration (written before nightsky recorded it, or by "
        "another tool): " +
        std::string(config_path.empty() ? "built-in defaults" : config_path) + " used");
  }
  return r;
}

namespace {

ReplayStartError config_start_error(const ConfigError& e) {
  return {std::string("configuration error:\n") + e.what(), kExitConfig};
}

}  // namespace

Expected<ReplayConfig, ReplayStartError> start_night_replay(
    const std::vector<std::string>& captures, const std::string& config_path,
    const std::function<void(Config&)>& apply_flags) {
  if (auto spooled = spool_stream_inputs(captures); !spooled) {
    return Unexpected{
        ReplayStartError{spooled.error().to_string(),
                         spooled.error().errno_value == ENOENT ? kExitNoInput : kExitIoErr}};
  }
  try {
    const auto found = find_recorded_config(captures);
    const std::optional<ConfigEvent> recorded = found ? found.value() : std::nullopt;
    return resolve_replay_config(recorded, config_path, apply_flags);
  } catch (const ConfigError& e) {
    return Unexpected{config_start_error(e)};
  }
}

std::optional<ReplayStartError> check_campaign_config(
    const std::string& config_path, const std::function<void(Config&)>& apply_flags) {
  try {
    (void)resolve_replay_config(std::nullopt, config_path, apply_flags);
    return std::nullopt;
  } catch (const ConfigError& e) {
    return config_start_error(e);
  }
}

}  // namespace nightsky
