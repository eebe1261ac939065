// Raw hardware-telemetry temperatures -> deg C, by the configured reading (protocol_config.hpp
// TempConversion; docs/protocol.md "Temperatures"). The public sources disagree on the unit, and
// the sky cannot decide it: it is configuration, recorded with every capture.
#pragma once

#include "nightsky/protocol/layer.hpp"

#include <cstdint>
#include <optional>
#include <string_view>

#include "nightsky/protocol/protocol_config.hpp"

namespace nightsky::nsp {

/// "linear", "cosmos".
std::string_view to_string(TempFormula f);
std::optional<TempFormula> parse_temp_formula(std::string_view s);

/// Detector temperature (telemetry +0x0C, i16) in deg C.
double detector_temp_degC(const TempConversion& c, std::int16_t raw) noexcept;
/// Processor temperature (telemetry +0x0E, u16) in deg C.
double processor_temp_degC(const TempConversion& c, std::uint16_t raw) noexcept;

// Simulator side: the raw count a sensor at degC reports under the reading (nearest count,
// clamped to the field's range).
std::int16_t detector_temp_raw(const TempConversion& c, double degC) noexcept;
std::uint16_t processor_temp_raw(const TempConversion& c, double degC) noexcept;

}  // namespace nightsky::nsp
