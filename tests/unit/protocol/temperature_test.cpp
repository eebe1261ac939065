// The temperature readings of docs/protocol.md: nightsky's linear 0.1 deg C per count and the
// COSMOS driver's formulas, and the simulator's inverse of each.
#include "nightsky/protocol/temperature.hpp"

#include <gtest/gtest.h>

namespace nightsky::nsp {
namespace {

TEST(Temperature, CosmosFormulasAsTheDriverPrintsThem) {
  const TempConversion cosmos{TempFormula::cosmos, 1.0, 0.0};
  // (raw >> 4) / 16
  EXPECT_EQ(detector_temp_degC(cosmos, 3080), 12.0);    // 3080 >> 4 = 192
  EXPECT_EQ(detector_temp_degC(cosmos, 3087), 12.0);    // the low 4 bits are dropped
  EXPECT_EQ(detector_temp_degC(cosmos, -16), -0.0625);  // arithmetic shift
  EXPECT_EQ(detector_temp_degC(cosmos, -1), -0.0625);
  // 25 + (raw - 0x32) * 1.5
  EXPECT_EQ(processor_temp_degC(cosmos, 0x32), 25.0);
  EXPECT_EQ(processor_temp_degC(cosmos, 0x3C), 40.0);
  EXPECT_EQ(processor_temp_degC(cosmos, 0), -50.0);
}

TEST(Temperature, LinearIsScaleAndOffset) {
  const TempConversion tenth{TempFormula::linear, 0.1, 0.0};
  EXPECT_DOUBLE_EQ(detector_temp_degC(tenth, 120), 12.0);
  const TempConversion k{TempFormula::linear, 0.5, -273.15};
  EXPECT_NEAR(processor_temp_degC(k, 600), 26.85, 1e-12);
}

TEST(Temperature, TheSimulatorsRawCountsReadBackUnderTheSameReading) {
  const TempConversion cosmos{TempFormula::cosmos, 1.0, 0.0};
  const TempConversion tenth{TempFormula::linear, 0.1, 0.0};
  for (double t : {-20.0, -0.5, 0.0, 2.0, 11.97, 12.0, 35.0}) {
    EXPECT_NEAR(detector_temp_degC(cosmos, detector_temp_raw(cosmos, t)), t, 1.0 / 32) << t;
    EXPECT_NEAR(detector_temp_degC(tenth, detector_temp_raw(tenth, t)), t, 0.05) << t;
    EXPECT_NEAR(processor_temp_degC(cosmos, processor_temp_raw(cosmos, t + 10)), t + 10, 0.75);
  }
  // The same 12 deg C read under the other reading: the factor of ~25 of docs/protocol.md.
  EXPECT_NEAR(detector_temp_degC(tenth, detector_temp_raw(cosmos, 12.0)), 308.0, 0.1);
}

}  // namespace
}  // namespace nightsky::nsp
