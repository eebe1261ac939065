#include "nightsky/protocol/temperature.hpp"

#include <algorithm>
#include <cmath>

namespace nightsky::nsp {

std::string_view to_string(TempFormula f) {
  return f == TempFormula::cosmos ? "cosmos" : "linear";
}

std::optional<TempFormula> parse_temp_formula(std::string_view s) {
  if (s == "linear") return TempFormula::linear;
  if (s == "cosmos") return TempFormula::cosmos;
  return std::nullopt;
}

double detector_temp_degC(const TempConversion& c, std::int16_t raw) noexcept {
  if (c.formula == TempFormula::cosmos) {
    // (raw >> 4) / 16: an arithmetic shift of the signed count (floor division by 16).
    const int shifted = static_cast<int>(std::floor(raw / double{1 << kCosmosDetectorShift}));
    return shifted / kCosmosDetectorCountsPerDegC;
  }
  return c.scale_degC_per_count * raw + c.offset_degC;
}

double processor_temp_degC(const TempConversion& c, std::uint16_t raw) noexcept {
  if (c.formula == TempFormula::cosmos) {
    return kCosmosProcessorBaseDegC +
           (raw - kCosmosProcessorZeroCount) * kCosmosProcessorDegCPerCount;
  }
  return c.scale_degC_per_count * raw + c.offset_degC;
}

namespace {
long clamp_count(double counts, long lo, long hi) noexcept {
  if (!std::isfinite(counts)) return 0;
  return std::clamp(std::lround(counts), lo, hi);
}
}  // namespace

std::int16_t detector_temp_raw(const TempConversion& c, double degC) noexcept {
  double counts = 0.0;
  if (c.formula == TempFormula::cosmos) {
    // The middle of the 16 counts that read as the nearest 1/16 deg C.
    counts = std::round(degC * kCosmosDetectorCountsPerDegC) * (1 << kCosmosDetectorShift) + 8;
  } else {
    counts = (degC - c.offset_degC) / c.scale_degC_per_count;
  }
  return static_cast<std::int16_t>(clamp_count(counts, -32768L, 32767L));
}

std::uint16_t processor_temp_raw(const TempConversion& c, double degC) noexcept {
  double counts = 0.0;
  if (c.formula == TempFormula::cosmos) {
    counts = (degC - kCosmosProcessorBaseDegC) / kCosmosProcessorDegCPerCount +
             kCosmosProcessorZeroCount;
  } else {
    counts = (degC - c.offset_degC) / c.scale_degC_per_count;
  }
  return static_cast<std::uint16_t>(clamp_count(counts, 0L, 65535L));
}

}  // namespace nightsky::nsp
