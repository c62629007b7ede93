// Eq. 3 (canopy/ambient.h) against values computed by hand, including the guarded extremes.
#include <canopy/ambient.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ambient_fixtures.h"

using namespace canopy;

namespace {

void expectNear(const glm::dvec3& actual, const glm::dvec3& expected, double tolerance = 1e-12) {
    EXPECT_NEAR(actual.x, expected.x, tolerance);
    EXPECT_NEAR(actual.y, expected.y, tolerance);
    EXPECT_NEAR(actual.z, expected.z, tolerance);
}

using test::flatLeaf;  // with texelArea 0.01: V0 = 100

std::vector<AmbientTerm> compute(const AmbientParams& p, const Environment& e, std::vector<LeafSample> leaves,
                                 double texelArea = 0.01) {
    std::vector<AmbientTerm> out;
    std::string error;
    EXPECT_EQ(computeAmbient(p, e, leaves, texelArea, &out, &error), Result::Success) << error;
    return out;
}

}  // namespace

TEST(Ambient, HandComputedBothSides) {
    AmbientParams p;
    p.exponent = 2.0;
    p.frontColor = {1.0, 0.5, 0.25};
    p.backColor = {0.2, 0.4, 0.8};
    const Environment env = Environment::constant({0.5, 1.0, 2.0});
    const auto out = compute(p, env, {flatLeaf(25, 100, 0.3)});
    ASSERT_EQ(out.size(), 1u);
    // ratio front 25/100 -> ^2 = 0.0625; back 100/100 -> 1. C*I = (0.5,0.5,0.5), C'*I = (0.1,0.4,1.6).
    expectNear(out[0].front, {0.03125 + 0.03, 0.03125 + 0.12, 0.03125 + 0.48});
    expectNear(out[0].back, {0.1 + 0.3 * 0.03125, 0.4 + 0.3 * 0.03125, 1.6 + 0.3 * 0.03125});
    EXPECT_DOUBLE_EQ(out[0].ratioFront, 0.25);
    EXPECT_DOUBLE_EQ(out[0].ratioBack, 1.0);
    EXPECT_DOUBLE_EQ(out[0].referenceCount, 100.0);
}

TEST(Ambient, PerLeafReferenceIsProjectedAreaOverSixViews) {
    LeafSample s;
    s.normal = {3.0, 3.0, 0.0};   // not unit: only the direction matters
    s.area = 2.0;
    s.maskCoverage = 0.5;
    s.visibleFront = 1;
    // V0 = area * (|nx| + |ny| + |nz|) * coverage / texelArea = 2 * sqrt(2) * 0.5 / 0.5
    EXPECT_NEAR(unoccludedPixelCount(s, 0.5), 2.0 * std::sqrt(2.0), 1e-12);
    AmbientParams p;   // n = 1, colours 1
    const auto out = compute(p, Environment::constant({1, 1, 1}), {s}, 0.5);
    EXPECT_NEAR(out[0].ratioFront, 1.0 / (2.0 * std::sqrt(2.0)), 1e-12);
    expectNear(out[0].front, glm::dvec3(1.0 / (2.0 * std::sqrt(2.0))));
    expectNear(out[0].back, glm::dvec3(0.0));   // back unseen, alpha 0
}

TEST(Ambient, ExtremeExponentsStayFiniteAndExact) {
    AmbientParams p;
    const Environment env = Environment::constant({1, 1, 1});
    p.exponent = 1e-3;
    auto out = compute(p, env, {flatLeaf(50, 0)});
    EXPECT_NEAR(out[0].front.x, std::pow(0.5, 1e-3), 1e-15);
    EXPECT_EQ(out[0].back.x, 0.0);   // V = 0: exactly 0 even though 0^0.001 is "almost" 0
    p.exponent = 1e3;
    out = compute(p, env, {flatLeaf(50, 99)});
    EXPECT_TRUE(std::isfinite(out[0].front.x));
    EXPECT_NEAR(out[0].front.x, std::pow(0.5, 1000.0), 1e-310);
    EXPECT_NEAR(out[0].back.x, std::pow(0.99, 1000.0), 1e-15);
    EXPECT_GT(out[0].back.x, 4.3e-5);
}

TEST(Ambient, ZeroCountsAndDegenerateReference) {
    AmbientParams p;
    p.exponent = 0.5;
    const Environment env = Environment::constant({1, 1, 1});
    LeafSample edgeOn = flatLeaf(0, 7);
    edgeOn.area = 0.0;   // V0 = 0
    LeafSample noNormal = flatLeaf(0, 0);
    noNormal.normal = {0, 0, 0};
    const auto out = compute(p, env, {flatLeaf(0, 0), edgeOn, noNormal});
    for (const AmbientTerm& t : out) {
        EXPECT_FALSE(std::isnan(t.front.x) || std::isnan(t.back.x));
    }
    expectNear(out[0].front, glm::dvec3(0.0));
    expectNear(out[0].back, glm::dvec3(0.0));
    EXPECT_EQ(out[1].ratioFront, 0.0);   // V0 = 0, V = 0 -> 0
    EXPECT_EQ(out[1].ratioBack, 1.0);    // V0 = 0, V > 0 -> fully visible (documented)
    expectNear(out[1].back, glm::dvec3(1.0));
    expectNear(out[2].front, glm::dvec3(0.0));
}

TEST(Ambient, PaperNormalisationUsesMedianLeafAndClamps) {
    AmbientParams p;
    p.normalisation = Normalisation::Paper;
    const Environment env = Environment::constant({1, 1, 1});
    // Per-leaf V0 of the three: 100, 200, 400 (areas 1, 2, 4 at texelArea 0.01) -> median 200.
    std::vector<LeafSample> leaves = {flatLeaf(50, 0), flatLeaf(300, 0), flatLeaf(0, 100)};
    leaves[1].area = 2.0;
    leaves[2].area = 4.0;
    auto out = compute(p, env, leaves);
    for (const AmbientTerm& t : out) EXPECT_DOUBLE_EQ(t.referenceCount, 200.0);
    EXPECT_DOUBLE_EQ(out[0].ratioFront, 0.25);
    EXPECT_DOUBLE_EQ(out[1].ratioFront, 1.0);   // 300 / 200 clamped
    EXPECT_DOUBLE_EQ(out[2].ratioBack, 0.5);
    p.referenceCount = 1000.0;
    out = compute(p, env, leaves);
    EXPECT_DOUBLE_EQ(out[1].ratioFront, 0.3);
}

TEST(Ambient, TransparencyMixesTheOppositeSide) {
    AmbientParams p;
    p.frontColor = {1.0, 0.0, 0.0};
    p.backColor = {0.0, 1.0, 0.0};
    const Environment env = Environment::constant({1, 1, 1});
    auto out = compute(p, env, {flatLeaf(100, 50, 0.0), flatLeaf(100, 50, 1.0)});
    expectNear(out[0].front, {1.0, 0.0, 0.0});
    expectNear(out[0].back, {0.0, 0.5, 0.0});
    expectNear(out[1].front, {1.0, 0.5, 0.0});
    expectNear(out[1].back, {1.0, 0.5, 0.0});
}

TEST(Ambient, RefusesBadExponentAndInputsWithClearMessages) {
    const Environment env = Environment::constant({1, 1, 1});
    std::vector<AmbientTerm> out;
    std::string error;
    for (double n : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
        AmbientParams p;
        p.exponent = n;
        error.clear();
        EXPECT_EQ(computeAmbient(p, env, std::vector<LeafSample>{flatLeaf(1, 1)}, 0.01, &out, &error), Result::InvalidArgument);
        EXPECT_NE(error.find("exponent"), std::string::npos) << error;
    }
    AmbientParams p;
    EXPECT_EQ(computeAmbient(p, env, std::vector<LeafSample>{flatLeaf(1, 1)}, 0.0, &out, &error), Result::InvalidArgument);
    EXPECT_NE(error.find("texelArea"), std::string::npos) << error;
    LeafSample bad = flatLeaf(1, 1);
    bad.transparency = 1.5;
    EXPECT_EQ(computeAmbient(p, env, std::vector<LeafSample>{flatLeaf(1, 1), bad}, 0.01, &out, &error), Result::InvalidArgument);
    EXPECT_NE(error.find("leaf sample 1"), std::string::npos) << error;
    EXPECT_NE(error.find("transparency"), std::string::npos) << error;
}

TEST(Ambient, EquirectEnvironmentHemispheres) {
    // Upper half of the image (+Y hemisphere) = (1, 2, 3), lower half 0.
    const uint32_t w = 64, h = 32;
    std::vector<float> pixels(w * h * 3, 0.f);
    for (uint32_t y = 0; y < h / 2; ++y)
        for (uint32_t x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) pixels[(y * w + x) * 3 + c] = float(c + 1);
    Environment env;
    std::string error;
    ASSERT_EQ(Environment::fromEquirect(pixels.data(), w, h, 3, 8, &env, &error), Result::Success) << error;
    expectNear(env.lookup({0, 1, 0}), {1, 2, 3});
    expectNear(env.lookup({0, -1, 0}), {0, 0, 0});
    expectNear(env.lookup({1, 0.1, 0.2}), {1, 2, 3});
    expectNear(env.lookup({-0.3, -0.1, 1}), {0, 0, 0});
    expectNear(env.lookup({0, 0, 0}), {0.5, 1.0, 1.5}, 1e-9);   // solid-angle mean
    // The back side looks along -normal.
    AmbientParams p;
    LeafSample s = flatLeaf(100, 100);
    s.normal = {0, 1, 0};
    const auto out = compute(p, env, {s});
    expectNear(out[0].front, {1, 2, 3});
    expectNear(out[0].back, {0, 0, 0});
}

TEST(Ambient, EquirectConstantAndTinySourcesNeverNaN) {
    std::vector<float> rgba(2 * 1 * 4, 0.25f);   // 2x1 RGBA: smaller than the cube, every texel sampled
    Environment env;
    std::string error;
    ASSERT_EQ(Environment::fromEquirect(rgba.data(), 2, 1, 4, 8, &env, &error), Result::Success) << error;
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    for (int i = 0; i < 200; ++i) expectNear(env.lookup({g(rng), g(rng), g(rng)}), glm::dvec3(0.25), 1e-7);
    EXPECT_EQ(Environment::fromEquirect(rgba.data(), 2, 1, 2, 8, &env, &error), Result::InvalidArgument);
    EXPECT_NE(error.find("channels"), std::string::npos);
    rgba[1] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(Environment::fromEquirect(rgba.data(), 2, 1, 4, 8, &env, &error), Result::InvalidArgument);
    EXPECT_NE(error.find("pixel (0, 0)"), std::string::npos) << error;
}
