// The CPU per-draw constants of canopy_lighting.glsl (include/canopy/lighting.h) against their
// analytic definitions, including the guarded ends.
#include <canopy/lighting.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

TEST(LightingConstants, LogOverOpacityMatchesDefinition) {
    for (double a : {1e-6, 1e-3, 0.1, 0.3, 0.5, 0.9, 0.985}) {
        const double expected = std::log(a) / (1.0 - a);
        EXPECT_NEAR(canopy::leafLogOverOpacity(float(a)), expected, 1e-6 * std::abs(expected)) << "alpha " << a;
    }
}

TEST(LightingConstants, LogOverOpacitySeriesNearOneIsContinuous) {
    // Limit -1 at alpha = 1; -(1 + x/2 + x^2/3 ...) for x = 1 - alpha small.
    EXPECT_FLOAT_EQ(canopy::leafLogOverOpacity(1.f), -1.f);
    for (double x : {1e-7, 1e-4, 5e-3, 9.99e-3}) {
        const double exact = std::log1p(-x) / x;  // accurate reference in double
        EXPECT_NEAR(canopy::leafLogOverOpacity(float(1.0 - x)), exact, 2e-6) << "x " << x;
    }
    // Both sides of the switch at x = 1e-2 agree to float precision.
    EXPECT_NEAR(canopy::leafLogOverOpacity(0.99f), canopy::leafLogOverOpacity(0.9899999f), 1e-5);
}

TEST(LightingConstants, LogOverOpacityGuards) {
    const float atFloor = canopy::leafLogOverOpacity(1e-6f);
    EXPECT_FLOAT_EQ(canopy::leafLogOverOpacity(0.f), atFloor);
    EXPECT_FLOAT_EQ(canopy::leafLogOverOpacity(-3.f), atFloor);
    EXPECT_FLOAT_EQ(canopy::leafLogOverOpacity(std::numeric_limits<float>::quiet_NaN()), atFloor);
    EXPECT_FLOAT_EQ(canopy::leafLogOverOpacity(7.f), -1.f);
    EXPECT_TRUE(std::isfinite(atFloor));
    EXPECT_LT(atFloor, -13.f);  // log(1e-6) = -13.8
}

TEST(LightingConstants, TransmittedFraction) {
    EXPECT_FLOAT_EQ(canopy::leafTransmittedFraction(0.f, 0.f), 1.f);
    EXPECT_NEAR(canopy::leafTransmittedFraction(0.5f, 0.25f), std::exp(-0.75), 1e-7);
    EXPECT_FLOAT_EQ(canopy::leafTransmittedFraction(-1.f, -2.f), 1.f);
    EXPECT_EQ(canopy::leafTransmittedFraction(1e30f, 1.f), 0.f);  // underflow to exactly 0
    EXPECT_FLOAT_EQ(canopy::leafTransmittedFraction(std::numeric_limits<float>::quiet_NaN(), 0.f), 1.f);
}
