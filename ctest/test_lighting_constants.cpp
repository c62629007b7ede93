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

// The crown's layer constants (canopy::leafStackLayer) through T_n (canopy::leafStackTransmittance)
// against the adding recurrence of one-dimensional diffuse transport, T_{k+1} = T_k T / (1 - R_k R),
// R_{k+1} = R_k + T_k^2 R / (1 - R_k R), at whole n; and the closed form's ends.
TEST(LightingConstants, LeafStackAgainstTheAddingRecurrence) {
    const glm::vec3 reflectance(0.25f, 0.5f, 0.15f), transmittance = 0.4f * reflectance;
    const canopy::layout::LeafStackLayer layer = canopy::leafStackLayer(reflectance, transmittance);
    glm::dvec3 Rn(0.0), Tn(1.0);
    for (int n = 0; n <= 12; ++n) {
        const glm::vec3 closed = canopy::leafStackTransmittance(layer, float(n));
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(closed[c], Tn[c], 2e-6 + 1e-5 * Tn[c]) << n << " layers, channel " << c;
        const glm::dvec3 bounce = 1.0 / (1.0 - Rn * glm::dvec3(reflectance));
        Rn = Rn + Tn * Tn * glm::dvec3(reflectance) * bounce;
        Tn = Tn * glm::dvec3(transmittance) * bounce;
    }
    EXPECT_EQ(canopy::leafStackTransmittance(layer, std::numeric_limits<float>::infinity()), glm::vec3(0.f));
    EXPECT_EQ(canopy::leafStackTransmittance(layer, std::numeric_limits<float>::quiet_NaN()), glm::vec3(1.f));
    EXPECT_EQ(canopy::leafStackTransmittance(layer, -2.f), glm::vec3(1.f));
}

// The layer's clamps (the layers create no light) and that no input gives a NaN.
TEST(LightingConstants, LeafStackLayerGuards) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const canopy::layout::LeafStackLayer l = canopy::leafStackLayer(glm::vec3(1.5f, nan, -1.f), glm::vec3(0.8f, 0.5f, nan));
    EXPECT_FLOAT_EQ(l.reflectance.x, 0.999f);
    EXPECT_EQ(l.transmittance.x, 0.f);  // 0.999 - R = 0 left for T
    EXPECT_EQ(l.reflectance.y, 0.f);
    EXPECT_FLOAT_EQ(l.transmittance.y, 0.5f);
    EXPECT_EQ(l.reflectance.z, 0.f);
    EXPECT_EQ(l.transmittance.z, 0.f);
    for (float n : {0.f, 1.f, 7.5f, 1e30f}) {
        const glm::vec3 t = canopy::leafStackTransmittance(l, n);
        for (int c = 0; c < 3; ++c) EXPECT_TRUE(std::isfinite(t[c]) && t[c] >= 0.f && t[c] <= 1.f) << n << " layers, channel " << c;
    }
    // R = 0: T_n = T^n exactly.
    const canopy::layout::LeafStackLayer clear = canopy::leafStackLayer(glm::vec3(0.f), glm::vec3(0.5f));
    EXPECT_NEAR(canopy::leafStackTransmittance(clear, 3.f).x, 0.125f, 1e-6f);
}
