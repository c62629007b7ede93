// Stiff and extreme cases of Eq. 3 (canopy/ambient.h), CPU, label `stability`.
// Every case states what must hold and can fail: finite, within [0, C I (1 + alpha)], monotone in V,
// the limits n -> 0 and n large, and exact hand values. Listed in docs/stability-cases.md.
#include <canopy/ambient.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "ambient_fixtures.h"

using namespace canopy;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// A flat leaf of area 1 at texel area 0.01: PerLeaf V0 = 100 exactly.
LeafSample leaf(uint32_t front, uint32_t back, double transparency = 0.0) { return test::flatLeaf(front, back, transparency); }

std::vector<AmbientTerm> run(const AmbientParams& p, const std::vector<LeafSample>& leaves, double texelArea = 0.01,
                             const Environment& env = Environment::constant({1, 1, 1})) {
    std::vector<AmbientTerm> out;
    std::string error;
    const Result r = computeAmbient(p, env, leaves, texelArea, &out, &error);
    EXPECT_EQ(r, Result::Success) << error;
    return out;
}

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Finite and within [0, (1 + alpha)] for unit colours and environment.
void expectBounded(const AmbientTerm& t, double alpha, const std::string& what) {
    EXPECT_TRUE(finite(t.front) && finite(t.back)) << what;
    for (int k = 0; k < 3; ++k) {
        EXPECT_GE(t.front[k], 0.0) << what;
        EXPECT_GE(t.back[k], 0.0) << what;
        EXPECT_LE(t.front[k], 1.0 + alpha + 1e-15) << what;
        EXPECT_LE(t.back[k], 1.0 + alpha + 1e-15) << what;
    }
    EXPECT_GE(t.ratioFront, 0.0);
    EXPECT_LE(t.ratioFront, 1.0);
    EXPECT_GE(t.ratioBack, 0.0);
    EXPECT_LE(t.ratioBack, 1.0);
}

// 25 exponents, logarithmically from 1e-3 to 1e3.
std::vector<double> exponents() {
    std::vector<double> n;
    for (int k = 0; k <= 24; ++k) n.push_back(std::pow(10.0, -3.0 + 0.25 * k));
    return n;
}

}  // namespace

TEST(StiffEq3, ExponentSweepFiniteAndBounded) {
    for (double n : exponents()) {
        AmbientParams p;
        p.exponent = n;
        std::vector<LeafSample> leaves;
        for (uint32_t v = 0; v <= 120; v += 3) leaves.push_back(leaf(v, 120 - v, 0.3));
        const auto out = run(p, leaves);
        for (size_t i = 0; i < out.size(); ++i) expectBounded(out[i], 0.3, "n=" + std::to_string(n) + " leaf " + std::to_string(i));
    }
}

TEST(StiffEq3, MonotoneInVisibleCount) {
    for (double n : exponents()) {
        AmbientParams p;
        p.exponent = n;
        std::vector<LeafSample> leaves;
        for (uint32_t v = 0; v <= 110; ++v) leaves.push_back(leaf(v, 0));
        const auto out = run(p, leaves);
        for (size_t i = 1; i < out.size(); ++i) EXPECT_GE(out[i].front.x, out[i - 1].front.x) << "n=" << n << " V=" << i;
        EXPECT_EQ(out[0].front.x, 0.0) << "V = 0 is exactly 0 for every n";
        EXPECT_EQ(out[100].front.x, 1.0) << "V = V0 is exactly 1 for every n";
    }
}

// n -> 0: (V/V0)^n -> 1 for every V > 0; the distance to 1 is at most n |ln(V/V0)|.
TEST(StiffEq3, SmallExponentLimitIsOneForVisibleSides) {
    for (double n : {1e-3, 1e-6, 1e-12, 1e-300, 5e-324}) {
        AmbientParams p;
        p.exponent = n;
        const auto out = run(p, {leaf(1, 50), leaf(0, 99)});
        EXPECT_NEAR(out[0].front.x, 1.0, n * std::log(100.0) * 1.0001 + 1e-15) << n;
        EXPECT_NEAR(out[0].back.x, 1.0, n * std::log(2.0) * 1.0001 + 1e-15) << n;
        EXPECT_EQ(out[1].front.x, 0.0) << "V = 0 stays exactly 0 as n -> 0 (no 0^0 = 1)";
        EXPECT_GT(out[1].back.x, 0.0);
    }
}

// n large: (V/V0)^n -> 0 for V < V0, exactly 1 at V = V0; underflow gives 0, never NaN.
TEST(StiffEq3, LargeExponentVanishesBelowReference) {
    for (double n : {1e2, 1e3, 1e6, 1e300, std::numeric_limits<double>::max()}) {
        AmbientParams p;
        p.exponent = n;
        const auto out = run(p, {leaf(99, 100), leaf(50, 1)});
        EXPECT_LE(out[0].front.x, std::pow(0.99, 100.0) + 1e-15) << n;   // 0.366 at n = 100, less beyond
        EXPECT_EQ(out[0].back.x, 1.0) << n;
        EXPECT_LT(out[1].front.x, 1e-30) << n;
        EXPECT_GE(out[1].back.x, 0.0);
        expectBounded(out[0], 0.0, "large n");
        expectBounded(out[1], 0.0, "large n");
    }
    AmbientParams p;
    p.exponent = 1e3;
    EXPECT_NEAR(run(p, {leaf(99, 0)})[0].front.x, std::pow(0.99, 1000.0), 1e-18);
}

TEST(StiffEq3, ExponentOneIsLinear) {
    AmbientParams p;
    const auto out = run(p, {leaf(37, 63)});
    EXPECT_DOUBLE_EQ(out[0].front.x, 0.37);
    EXPECT_DOUBLE_EQ(out[0].back.x, 0.63);
}

TEST(StiffEq3, NonPositiveOrNonFiniteExponentRefused) {
    for (double n : {0.0, -0.0, -1e-300, -1.0, kNaN, kInf, -kInf}) {
        AmbientParams p;
        p.exponent = n;
        std::vector<AmbientTerm> out;
        std::string error;
        EXPECT_EQ(computeAmbient(p, Environment::constant({1, 1, 1}), std::vector<LeafSample>{leaf(1, 1)}, 0.01, &out, &error),
                  Result::InvalidArgument)
            << n;
        EXPECT_NE(error.find("exponent"), std::string::npos) << error;
        EXPECT_EQ(error.find("nan)"), std::string::npos);
    }
}

// Eq. 3 back-side term at alpha = 0, 1e-6, 0.5, 1: A_front = f + alpha b, A_back = b + alpha f.
TEST(StiffEq3, TransparencyZero) {
    AmbientParams p;
    const auto out = run(p, {leaf(30, 80, 0.0)});
    EXPECT_DOUBLE_EQ(out[0].front.x, 0.3);
    EXPECT_DOUBLE_EQ(out[0].back.x, 0.8);
}
TEST(StiffEq3, TransparencyOneInAMillion) {
    AmbientParams p;
    const auto out = run(p, {leaf(30, 80, 1e-6)});
    EXPECT_NEAR(out[0].front.x, 0.3 + 1e-6 * 0.8, 1e-16);
    EXPECT_NEAR(out[0].back.x, 0.8 + 1e-6 * 0.3, 1e-16);
    EXPECT_GT(out[0].front.x, 0.3);
}
TEST(StiffEq3, TransparencyHalf) {
    AmbientParams p;
    p.exponent = 2.0;
    const auto out = run(p, {leaf(30, 80, 0.5)});
    EXPECT_NEAR(out[0].front.x, 0.09 + 0.5 * 0.64, 1e-15);
    EXPECT_NEAR(out[0].back.x, 0.64 + 0.5 * 0.09, 1e-15);
}
TEST(StiffEq3, TransparencyOneMakesBothSidesEqual) {
    AmbientParams p;
    p.exponent = 0.7;
    const auto out = run(p, {leaf(30, 80, 1.0), leaf(0, 100, 1.0)});
    EXPECT_DOUBLE_EQ(out[0].front.x, out[0].back.x);
    EXPECT_DOUBLE_EQ(out[1].front.x, 1.0);
    EXPECT_DOUBLE_EQ(out[1].back.x, 1.0);
    expectBounded(out[0], 1.0, "alpha 1");
}
TEST(StiffEq3, TransparencyOutsideUnitIntervalRefused) {
    for (double a : {-1e-12, 1.0 + 1e-12, kNaN, kInf}) {
        AmbientParams p;
        std::vector<AmbientTerm> out;
        std::string error;
        EXPECT_EQ(computeAmbient(p, Environment::constant({1, 1, 1}), std::vector<LeafSample>{leaf(1, 1, a)}, 0.01, &out, &error),
                  Result::InvalidArgument)
            << a;
        EXPECT_NE(error.find("transparency"), std::string::npos) << error;
    }
}

// V > V0 (raster rounding, or Paper normalisation) clamps to ratio 1; V = 2^32 - 1 stays finite.
TEST(StiffEq3, CountsAboveReferenceClampToOne) {
    AmbientParams p;
    p.exponent = 1e-3;
    const auto out = run(p, {leaf(101, UINT32_MAX)});
    EXPECT_EQ(out[0].ratioFront, 1.0);
    EXPECT_EQ(out[0].ratioBack, 1.0);
    EXPECT_EQ(out[0].front.x, 1.0);
}

// V0 from extreme areas / texel areas: 1e-300 .. 1e300 pixels, and an infinite V0 (area / denormal).
TEST(StiffEq3, ExtremeReferenceCountsStayFinite) {
    for (double area : {1e-300, 1e-30, 1e-3, 1e3, 1e30, 1e300}) {
        for (double texelArea : {1e-300, 1e-12, 1.0, 1e12, 5e-324}) {
            LeafSample s = leaf(1000, 7, 0.25);
            s.area = area;
            for (double n : {1e-3, 1.0, 1e3}) {
                AmbientParams p;
                p.exponent = n;
                const auto out = run(p, {s}, texelArea);
                expectBounded(out[0], 0.25, "area " + std::to_string(area) + " texel " + std::to_string(texelArea));
            }
        }
    }
}

// Edge-on / degenerate leaves: V0 = 0 (zero area or zero normal). Documented guard: ratio 0 when V = 0,
// 1 when the raster still saw pixels; never NaN.
TEST(StiffEq3, EdgeOnLeafZeroReferenceGuard) {
    LeafSample zeroArea = leaf(0, 5, 0.5);
    zeroArea.area = 0.0;
    LeafSample zeroNormal = leaf(3, 0, 0.5);
    zeroNormal.normal = {0, 0, 0};
    LeafSample tinyNormal = leaf(0, 0, 0.5);
    tinyNormal.normal = {1e-310, 0, 0};
    for (double n : {1e-3, 1.0, 1e3}) {
        AmbientParams p;
        p.exponent = n;
        const auto out = run(p, {zeroArea, zeroNormal, tinyNormal});
        EXPECT_EQ(out[0].ratioFront, 0.0);
        EXPECT_EQ(out[0].ratioBack, 1.0);
        EXPECT_EQ(out[1].ratioFront, 1.0);
        EXPECT_EQ(out[1].ratioBack, 0.0);
        EXPECT_EQ(out[2].front.x, 0.0);
        for (const AmbientTerm& t : out) expectBounded(t, 0.5, "degenerate");
    }
}

TEST(StiffEq3, PaperNormalisationWithExtremeSpreadOfLeafSizes) {
    std::vector<LeafSample> leaves;
    for (int k = -12; k <= 12; ++k) {
        LeafSample s = leaf(uint32_t(100 + k * 7), uint32_t(3 * (k + 12)), 0.1);
        s.area = std::pow(10.0, k);
        leaves.push_back(s);
    }
    for (double n : {1e-3, 1.0, 1e3}) {
        AmbientParams p;
        p.exponent = n;
        p.normalisation = Normalisation::Paper;
        const auto out = run(p, leaves);
        for (const AmbientTerm& t : out) {
            EXPECT_DOUBLE_EQ(t.referenceCount, 100.0) << "median leaf has area 1";
            expectBounded(t, 0.1, "paper");
        }
    }
}

// 20 000 random samples with every field at random extremes: finite, bounded, never NaN.
TEST(StiffEq3, RandomExtremeFuzzNeverNaN) {
    std::mt19937_64 rng(6);
    std::uniform_real_distribution<double> u(0.0, 1.0), e(-300.0, 300.0);
    std::vector<LeafSample> leaves;
    for (int i = 0; i < 20000; ++i) {
        LeafSample s;
        s.visibleFront = uint32_t(rng() >> (32 + (rng() % 32)));
        s.visibleBack = uint32_t(rng() >> (32 + (rng() % 32)));
        s.normal = {u(rng) - 0.5, (i % 7 == 0) ? 0.0 : std::pow(10.0, e(rng)), u(rng) < 0.1 ? 0.0 : u(rng)};
        s.area = (i % 11 == 0) ? 0.0 : std::pow(10.0, e(rng));
        s.maskCoverage = u(rng);
        s.transparency = (i % 3 == 0) ? double(i % 2) : u(rng);
        leaves.push_back(s);
    }
    for (double n : {1e-3, 0.37, 1.0, 8.0, 1e3}) {
        for (Normalisation norm : {Normalisation::PerLeaf, Normalisation::Paper}) {
            AmbientParams p;
            p.exponent = n;
            p.normalisation = norm;
            const auto out = run(p, leaves, 1e-4);
            for (size_t i = 0; i < out.size(); ++i) {
                expectBounded(out[i], leaves[i].transparency, "fuzz " + std::to_string(i));
                if (HasFailure()) return;
            }
        }
    }
}

// Environment with extreme but valid radiance: the result scales linearly and stays finite.
TEST(StiffEq3, ExtremeEnvironmentAndColours) {
    for (double radiance : {0.0, 1e-300, 1e300}) {
        AmbientParams p;
        p.frontColor = glm::dvec3(1.0);
        p.backColor = glm::dvec3(0.5);
        const auto out = run(p, {leaf(50, 100, 1.0)}, 0.01, Environment::constant(glm::dvec3(radiance)));
        EXPECT_TRUE(finite(out[0].front) && finite(out[0].back)) << radiance;
        EXPECT_NEAR(out[0].front.x, radiance * (0.5 + 0.5), radiance * 1e-15);
    }
    std::vector<float> pixels(4 * 2 * 3, 3e38f);   // near FLT_MAX, still finite
    Environment env;
    std::string error;
    ASSERT_EQ(Environment::fromEquirect(pixels.data(), 4, 2, 3, 4, &env, &error), Result::Success) << error;
    AmbientParams p;
    const auto out = run(p, {leaf(100, 100, 1.0)}, 0.01, env);
    EXPECT_TRUE(finite(out[0].front)) << "3e38 radiance x 2 must not overflow in double";
    EXPECT_NEAR(out[0].front.x, 2.0 * double(3e38f), 1e25);
}
