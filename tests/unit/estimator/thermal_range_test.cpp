// The detector temperature's range kept by the thermal accumulator (the campaign table's
// per-night range, read without a per-sample hook).
#include <gtest/gtest.h>

#include "nightsky/estimator/error_classes.hpp"

namespace nightsky {
namespace {

TEST(ThermalSlopeRange, LowestAndHighestTemperatureAdded) {
  ThermalSlope s;
  EXPECT_FALSE(s.temperature_range_degC());
  s.add(Vec3::Zero(), 12.5);
  ASSERT_TRUE(s.temperature_range_degC());
  EXPECT_EQ(*s.temperature_range_degC(), (std::array<double, 2>{12.5, 12.5}));
  for (const double t : {11.0, 14.25, -3.5, 0.0, 14.0}) s.add(Vec3(1e-6, 0.0, 0.0), t);
  EXPECT_EQ(*s.temperature_range_degC(), (std::array<double, 2>{-3.5, 14.25}));
  // Through many block merges (more than max_blocks blocks).
  ThermalSlope m(4);
  for (int i = 0; i < 10000; ++i) m.add(Vec3::Zero(), 20.0 - 0.001 * i);
  EXPECT_EQ((*m.temperature_range_degC())[0], 20.0 - 0.001 * 9999);
  EXPECT_EQ((*m.temperature_range_degC())[1], 20.0);
}

}  // namespace
}  // namespace nightsky
