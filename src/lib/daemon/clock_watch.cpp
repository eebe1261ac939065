#include "nightsky/daemon/clock_watch.hpp"

#include <spdlog/spdlog.h>

#include <string_view>
#include <utility>

#include "nightsky/core/time.hpp"
#include "nightsky/pipeline/clock_rule.hpp"

namespace nightsky {

ClockWatch::ClockWatch(const ClockConfig& cfg, ClockSource& clock, TimeSource& time, Emit emit)
    : cfg_(cfg),
      clock_(clock),
      time_(time),
      emit_(std::move(emit)),
      recorder_(cfg),
      step_detector_(cfg.step_threshold_s) {}

UtcNs ClockWatch::tag_now() {
  const auto r = step_detector_.read(time_);
  if (r.step) on_step(*r.step);
  return r.t;
}

void ClockWatch::on_step(const ClockStep& step) {
  spdlog::warn(
      "clock step: the system clock moved by {:+.3f} s against the monotonic clock (now {}, "
      "expected {}; clock.step_threshold_s = {}): a new clock segment begins, the night's "
      "figures are computed per segment (docs/clock.md)",
      step.step_s, format_utc_iso(step.now), format_utc_iso(step.expected), cfg_.step_threshold_s);
  emit_(ClockStepEvent{step.step_s, step.expected.ns});
}

void ClockWatch::check(bool force, Clock::time_point now) {
  (void)tag_now();  // a step is seen within a check interval even while nothing is recorded
  auto st = clock_.read();
  if (!st) {
    ++counters_.read_errors;
    if (read_errors_.failed()) spdlog::error("cannot read the clock state: {}", st.error().message);
    return;
  }
  (void)read_errors_.succeeded();  // the recovery is not logged: the state's own line follows
  if (force) recorder_.reset();
  latest_ = st.value();
  if (recorder_.should_record(st.value(), now)) {
    ++counters_.events_written;
    emit_(ClockEvent{st.value()});
  }
  log_state(st.value(), force, now);
}

void ClockWatch::log_state(const ClockState& st, bool force, Clock::time_point now) {
  // Where to look and what to change, in every warning: the log may be all a person reads.
  static constexpr std::string_view kWhatToDo =
      "discipline the clock with chrony + gpsd + PPS (docs/clock.md), or relax the rule "
      "(clock.require_sync, clock.max_error_s)";
  switch (warning_.update(clock_ok(st, cfg_), now, force)) {
    case ClockWarningSchedule::Say::nothing:
      return;
    case ClockWarningSchedule::Say::ok:
      spdlog::info("clock: synchronised={} esterror={} s: samples accepted", st.synchronised,
                   st.esterror_s);
      return;
    case ClockWarningSchedule::Say::warn:
      spdlog::warn("clock: synchronised={} esterror={} s: samples are rejected (clock); {}",
                   st.synchronised, st.esterror_s, kWhatToDo);
      return;
    case ClockWarningSchedule::Say::warn_again: {
      const auto failing = warning_.failing_for(now).value_or(std::chrono::nanoseconds{0});
      spdlog::warn(
          "clock: still failing the rule after {:.0f} min (synchronised={} esterror={} s): "
          "samples are rejected (clock); {}",
          std::chrono::duration<double>(failing).count() / 60.0, st.synchronised, st.esterror_s,
          kWhatToDo);
      return;
    }
  }
}

void ClockWatch::check_pps() {
  if (!pps_) return;
  auto s = pps_->latest();
  if (!s) {
    pps_error_ = s.error().message;
    return;
  }
  if (s.value()) pps_last_ = s.value();
}

StatusClock ClockWatch::status() const {
  StatusClock c;
  if (latest_) {
    c.synchronised = latest_->synchronised;
    c.ok = clock_ok(*latest_, cfg_);
    c.state = std::string(clock_state_name(latest_->state));
    c.esterror_s = latest_->esterror_s;
    c.maxerror_s = latest_->maxerror_s;
    c.offset_s = latest_->offset_s;
    c.frequency_ppm = latest_->frequency_ppm;
    c.events_written = counters_.events_written;
  }
  c.read_errors = counters_.read_errors;
  c.steps = step_detector_.steps();
  c.step_threshold_s = cfg_.step_threshold_s;
  if (const auto& last = step_detector_.last_step()) {
    c.last_step_s = last->step_s;
    c.last_step_utc = format_utc_iso(last->now);
  }
  return c;
}

std::optional<StatusPps> ClockWatch::pps_status() const {
  if (cfg_.pps_device.empty()) return std::nullopt;
  StatusPps p;
  p.device = cfg_.pps_device;
  p.open = pps_ != nullptr;
  p.error = pps_error_;
  if (pps_last_) {
    p.sequence = pps_last_->sequence;
    p.offset_s = pps_last_->offset_s;
    p.assert_utc = format_utc_iso(pps_last_->assert_time);
  }
  return p;
}

}  // namespace nightsky
