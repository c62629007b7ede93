// glsl/canopy_lighting.glsl evaluated ON THE GPU (ctest/glsl/lighting_eval.comp) against analytic
// values computed here in double: Eq. 4, the transmittance model, Eq. 6, the receiver term, Eq. 2,
// the light-map fetch, every guarded case, monotonicity and finiteness.
#include <glm/glm.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#include "eval_checks.h"
#include "gpu_helpers.h"
#include "test_host.h"

using namespace canopy;

namespace {

using test::argsCase;
using test::EvalCase;
using test::sampleCase;
using test::steppedCase;
using Op = test::EvalOp;
using enum test::EvalOp;

constexpr float kInf = std::numeric_limits<float>::infinity();
const float kNaN = std::numeric_limits<float>::quiet_NaN();

// One evaluator per test (the fixture below): Vulkan objects must be gone before the host's device.
test::ShadingEvaluator* gEvaluator = nullptr;
test::ShadingEvaluator& evaluator() { return *gEvaluator; }

class LightingMath : public ::testing::Test {
protected:
    void SetUp() override {
        if (test::testHost()) gEvaluator = new test::ShadingEvaluator(*test::testHost());
    }
    void TearDown() override {
        delete gEvaluator;
        gEvaluator = nullptr;
    }
};

using Expect = test::EvalExpect;
void checkAll(const std::vector<Expect>& expects, double relTol = 2e-6, double absTol = 2e-7) {
    test::checkAgainstExpected(evaluator(), expects, relTol, absTol);
}

// Transmittance written the direct way, in double, for the cases where it is well defined.
double transmittanceRef(double weighted, double alpha, double f) { return std::pow(alpha, weighted / (1.0 - alpha) * f); }

}  // namespace

TEST_F(LightingMath, DepthFractionAndGuards) {
    CANOPY_REQUIRE_DEVICE();
    checkAll({
        {argsCase(kDepthFraction, 0.5f, 0.2f, 0.8f), 0.5, "middle"},
        {argsCase(kDepthFraction, 0.35f, 0.2f, 0.8f), 0.25, "quarter"},
        {argsCase(kDepthFraction, 0.1f, 0.2f, 0.8f), 0.0, "in front of Zn clamps to 0"},
        {argsCase(kDepthFraction, 0.9f, 0.2f, 0.8f), 1.0, "behind Zf clamps to 1"},
        {argsCase(kDepthFraction, 0.4f, 0.4f, 0.4f), 0.0, "Zf == Zn (one layer) gives 0"},
        {argsCase(kDepthFraction, 0.5f, 1.0f, 0.0f), 0.0, "empty texel (Zn > Zf) gives 0"},
        {argsCase(kDepthFraction, kNaN, 0.2f, 0.8f), 0.0, "NaN depth gives 0"},
        {argsCase(kDepthFraction, 0.5f, 0.5f, 0.5f + 1e-7f), 0.0, "Zx == Zn with a hair-thin range"},
        {argsCase(kReceiverFraction, 0.9f, 0.2f, 0.8f), 1.0, "receiver behind the foliage"},
        {argsCase(kReceiverFraction, 0.8f, 0.2f, 0.8f), 1.0, "receiver at Zf"},
        {argsCase(kReceiverFraction, 0.1f, 0.2f, 0.8f), 0.0, "receiver in front"},
        {argsCase(kReceiverFraction, 0.65f, 0.2f, 0.8f), 0.75, "receiver inside the crown"},
        {argsCase(kReceiverFraction, 0.5f, 0.4f, 0.4f), 1.0, "receiver behind a single layer"},
        {argsCase(kReceiverFraction, 0.3f, 0.4f, 0.4f), 0.0, "receiver in front of a single layer"},
    });
}

TEST_F(LightingMath, Eq4AsThePaperWritesIt) {
    CANOPY_REQUIRE_DEVICE();
    checkAll({
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.3f, 0.5f), 0.5 * 4 * (1 - 0.25), "alpha Nc (1 - f)"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.2f, 0.5f), 0.5 * 4, "front leaf: f = 0"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.6f, 0.5f), 0.0, "back leaf: f = 1"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.9f, 0.5f), 0.0, "beyond Zf clamps"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.0f, 0.5f), 2.0, "before Zn clamps"},
        {sampleCase(kEq4, 0.4f, 0.4f, 1.f, 0.4f, 0.25f), 0.25, "Zf == Zn: fraction 0"},
        {sampleCase(kEq4, 1.f, 0.f, 0.f, 0.5f, 0.5f), 1.0, "empty texel: unshadowed"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.3f, 0.5f, false), 1.0, "outside the map: unshadowed"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.3f, 0.0f), 0.0, "alpha 0"},
        {sampleCase(kEq4, 0.2f, 0.6f, 3.f, 0.5f, 1.0f), 3.0 * 0.25, "alpha 1"},
    });
}

TEST_F(LightingMath, TransmittanceModel) {
    CANOPY_REQUIRE_DEVICE();
    const double logE6 = std::log(1e-6) / (1.0 - 1e-6);
    checkAll({
        {argsCase(kTransmittance, 1.5f, 0.5f, 0.5f), transmittanceRef(1.5, 0.5, 0.5), "3 leaves of 0.5, half in front"},
        {argsCase(kTransmittance, 1.5f, 0.5f, 1.0f), 0.125, "3 leaves of 0.5 all in front"},
        {argsCase(kTransmittance, 0.8f, 0.2f, 0.25f), transmittanceRef(0.8, 0.2, 0.25), "1 leaf of 0.2, quarter"},
        {argsCase(kTransmittance, 2.7f, 0.1f, 0.6f), transmittanceRef(2.7, 0.1, 0.6), "3 leaves of 0.1"},
        {argsCase(kTransmittance, 0.05f, 0.995f, 0.7f), transmittanceRef(0.05, 0.995, 0.7), "series branch alpha 0.995"},
        {argsCase(kTransmittance, 0.5f, 0.9f, 1.0f), transmittanceRef(0.5, 0.9, 1.0), "log branch alpha 0.9"},
        {argsCase(kTransmittance, 0.f, 0.5f, 1.0f), 1.0, "no leaves"},
        {argsCase(kTransmittance, 5.f, 0.5f, 0.0f), 1.0, "front leaf (f = 0)"},
        {argsCase(kTransmittance, 2.f, 0.0f, 0.5f), std::exp(1.0 * logE6), "opaque, one leaf in front: ~1e-6"},
        {argsCase(kTransmittance, 100.f, 0.0f, 1.0f), 0.0, "opaque, 100 in front: 0"},
        {argsCase(kTransmittance, 0.f, 1.0f, 1.0f), 1.0, "alpha 1, W 0 (0/0): T = 1"},
        {argsCase(kTransmittance, 2.f, 1.0f, 0.5f), std::exp(-1.0), "alpha 1 limit: exp(-W f)"},
        {argsCase(kTransmittance, 1e30f, 0.5f, 0.5f), 0.0, "huge count: underflows to 0"},
        {argsCase(kTransmittance, kInf, 0.5f, 0.5f), 0.0, "infinite count"},
        {argsCase(kTransmittance, kInf, 0.5f, 0.0f), 1.0, "infinite count, f 0"},
        {argsCase(kTransmittance, kNaN, 0.5f, 0.5f), 1.0, "NaN count"},
        {argsCase(kTransmittance, -1.f, 0.5f, 0.5f), 1.0, "negative count"},
        {argsCase(kTransmittance, 1.5f, 0.5f, 7.0f), 0.125, "fraction above 1 clamps"},
        {argsCase(kTransmittance, 1.5f, -0.5f, 0.5f), std::exp(1.5 * 0.5 * logE6), "alpha below 0 clamps to 1e-6"},
        // Through the sample: f from the map.
        {sampleCase(kLeafTransmittance, 0.2f, 0.6f, 1.5f, 0.4f, 0.5f), transmittanceRef(1.5, 0.5, 0.5), "leaf mid crown"},
        {sampleCase(kLeafTransmittance, 0.2f, 0.6f, 1.5f, 0.2f, 0.5f), 1.0, "front leaf lit"},
        {sampleCase(kLeafTransmittance, 0.4f, 0.4f, 1.0f, 0.4f, 0.0f), 1.0, "single leaf on the texel: lit"},
        {sampleCase(kLeafTransmittance, 1.f, 0.f, 0.f, 0.4f, 0.5f), 1.0, "empty texel"},
        {sampleCase(kLeafTransmittance, 0.2f, 0.6f, 1.5f, 0.4f, 0.5f, false), 1.0, "outside the map"},
    });
}

TEST_F(LightingMath, ReceiverTerm) {
    CANOPY_REQUIRE_DEVICE();
    checkAll({
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 1.5f, 0.9f, 0.5f), 0.125, "ground behind: all W counts"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 1.5f, 0.4f, 0.5f), transmittanceRef(1.5, 0.5, 0.5), "trunk inside"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 1.5f, 0.1f, 0.5f), 1.0, "in front of the crown"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 1.5f, 0.2f, 0.5f), 1.0, "at Zn"},
        {sampleCase(kReceiverVisibility, 0.4f, 0.4f, 0.7f, 0.8f, 0.3f), 0.3, "behind one leaf of alpha 0.3"},
        {sampleCase(kReceiverVisibility, 1.f, 0.f, 0.f, 0.9f, 0.5f), 1.0, "empty texel"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 1.5f, 0.9f, 0.5f, false), 1.0, "outside the map"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 50.f, 0.9f, 0.0f), 0.0, "opaque crown: black"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 0.f, 0.9f, 1.0f), 1.0, "fully transparent crown"},
        {sampleCase(kIsEmpty, 1.f, 0.f, 0.f, 0.5f, 0.f), 1.0, "isEmpty: cleared texel"},
        {sampleCase(kIsEmpty, 0.3f, 0.3f, 1.f, 0.5f, 0.f), 0.0, "isEmpty: one leaf"},
        {sampleCase(kIsEmpty, 0.3f, 0.3f, 0.f, 0.5f, 0.f), 0.0, "isEmpty: one fully transparent leaf still has depth"},
    });
}

TEST_F(LightingMath, Eq6AndEq2) {
    CANOPY_REQUIRE_DEVICE();
    constexpr auto eq6 = test::eq6Case;
    const glm::vec3 up(0, 0, 1), down(0, 0, -1), toLight(0.f, 0.6f, 0.8f);
    const double tr = std::exp(-0.5) * std::exp(-0.25);
    std::vector<Expect> expects = {
        {eq6(0.7f, up, toLight, 0.5f, 0.25f), (1 + tr) * 0.7 * 0.8, "lit side"},
        {eq6(0.7f, down, toLight, 0.5f, 0.25f), tr * 0.7 * 0.8, "side away: transmitted only"},
        {eq6(0.7f, glm::vec3(1, 0, 0), glm::vec3(0, 1, 0), 0.5f, 0.25f), 0.0, "grazing"},
        {eq6(1.0f, up, toLight, 1e30f, 0.f), 0.8, "huge thickness: lit side = L N.w'"},
        {eq6(1.0f, down, toLight, 1e30f, 0.f), 0.0, "huge thickness: nothing through"},
        {eq6(1.0f, up, toLight, -3.f, -3.f), 2 * 0.8, "negative distances clamp to 0"},
        {eq6(0.0f, up, toLight, 0.5f, 0.25f), 0.0, "no light"},
        {eq6(-1.0f, up, toLight, 0.5f, 0.25f), 0.0, "negative light clamps"},
    };
    checkAll(expects);

    EvalCase front, back;
    front.a = {0.1f, 0.2f, 0.3f, 0.5f};
    front.b = {0.4f, 0.5f, 0.6f, 0.f};
    front.c = {1.f, 0.5f, 0.25f, 0.f};
    front.op = {kEq2, 1u, 0u, 0u};
    back = front;
    back.op.y = 0u;
    const std::vector<glm::vec4> r = evaluator().run({front, back});
    EXPECT_NEAR(r[0].x, 0.1 + 0.5, 1e-6);
    EXPECT_NEAR(r[0].y, 0.2 + 0.25, 1e-6);
    EXPECT_NEAR(r[0].z, 0.3 + 0.125, 1e-6);
    EXPECT_NEAR(r[2].x, 0.4 + 0.5, 1e-6);
    EXPECT_NEAR(r[2].y, 0.5 + 0.25, 1e-6);
    EXPECT_NEAR(r[2].z, 0.6 + 0.125, 1e-6);
}

TEST_F(LightingMath, FetchReadsTheTexelUnderTheFragment) {
    CANOPY_REQUIRE_DEVICE();
    test::ShadingEvaluator& ev = evaluator();
    std::vector<EvalCase> cases;
    struct Where {
        glm::vec3 world;
        int tx, ty;  // expected texel, -1 = outside
    };
    std::vector<Where> where;
    for (int ty = 0; ty < 4; ++ty)
        for (int tx = 0; tx < 4; ++tx)
            for (float du : {0.05f, 0.5f, 0.95f})  // anywhere inside the texel's area
                where.push_back({glm::vec3(2.f * (float(tx) + du), float(ty) + 1.f - du, 0.4f * float(tx) - 0.3f), tx, ty});
    where.push_back({glm::vec3(-0.1f, 1.5f, 0.f), -1, -1});
    where.push_back({glm::vec3(8.1f, 1.5f, 0.f), -1, -1});
    where.push_back({glm::vec3(3.f, -0.2f, 0.f), -1, -1});
    where.push_back({glm::vec3(3.f, 4.2f, 0.f), -1, -1});
    for (const Where& w : where) {
        EvalCase e;
        e.a = glm::vec4(w.world, 0.f);
        e.op.x = kFetch;
        cases.push_back(e);
    }
    const std::vector<glm::vec4> r = ev.run(cases);
    for (size_t i = 0; i < where.size(); ++i) {
        const Where& w = where[i];
        const glm::vec4 got = r[2 * i];
        const double zx = 0.25 * double(w.world.z) + 0.5;
        EXPECT_NEAR(got.w, zx, 1e-6) << "Zx " << i;
        if (w.tx < 0) {
            EXPECT_EQ(r[2 * i + 1].x, 0.f) << "outside flag " << i;
            EXPECT_EQ(r[2 * i + 1].y, 1.f) << "outside counts as empty " << i;
            continue;
        }
        const float* t = &ev.mapTexels[4 * (w.ty * 4 + w.tx)];
        EXPECT_EQ(r[2 * i + 1].x, 1.f) << "inside flag " << i;
        EXPECT_EQ(got.x, t[0]) << "Zn at texel " << w.tx << "," << w.ty;
        EXPECT_NEAR(got.y, 1.0 - double(t[1]), 1e-7) << "Zf at texel " << w.tx << "," << w.ty;
        EXPECT_EQ(got.z, t[3]) << "count at texel " << w.tx << "," << w.ty;
        EXPECT_EQ(r[2 * i + 1].y, (w.tx == 3 && w.ty == 3) ? 1.f : 0.f) << "empty flag " << i;
    }
}

// One more leaf in front never brightens; a deeper fragment is never brighter; everything finite.
TEST_F(LightingMath, MonotoneAndFinite) {
    CANOPY_REQUIRE_DEVICE();
    const float alphas[] = {0.f, 1e-7f, 0.1f, 0.5f, 0.9f, 0.99f, 0.999f, 0.99999f, 1.f};
    constexpr int kLeaves = 60, kDepths = 41;
    std::vector<EvalCase> byLeaves, byDepth, byDepthReceiver, byDepthEq4;
    for (float alpha : alphas) {
        // The map holds W = n (1 - alpha) for n identical leaves; the fragment sits at depth 0.7 of the crown.
        for (int n = 0; n <= kLeaves; ++n)
            byLeaves.push_back(sampleCase(kLeafTransmittance, 0.1f, 0.9f, float(n) * (1.f - alpha), 0.66f, alpha));
        for (int k = 0; k < kDepths; ++k) {
            const float zx = float(k) / float(kDepths - 1);
            byDepth.push_back(sampleCase(kLeafTransmittance, 0.1f, 0.9f, 12.f * (1.f - alpha) + 0.5f, zx, alpha));
            byDepthReceiver.push_back(sampleCase(kReceiverVisibility, 0.1f, 0.9f, 12.f * (1.f - alpha) + 0.5f, zx, alpha));
            byDepthEq4.push_back(sampleCase(kEq4, 0.1f, 0.9f, 12.f, zx, alpha));
        }
    }
    auto check = [&](const std::vector<EvalCase>& cases, int run, const char* what) {
        test::checkMonotoneRuns(evaluator(), cases, size_t(run), what);
    };
    check(byLeaves, kLeaves + 1, "one more leaf in front");
    check(byDepth, kDepths, "deeper leaf");
    check(byDepthReceiver, kDepths, "deeper receiver");
    check(byDepthEq4, kDepths, "deeper leaf, Eq. 4");

    // Transmittance stays in [0, 1] and finite over a grid that includes every edge value.
    std::vector<EvalCase> grid;
    for (float w : {0.f, 1e-30f, 1e-3f, 0.5f, 1.f, 7.f, 1e4f, 16777216.f, 1e30f, kInf, kNaN})
        for (float a : {-1.f, 0.f, 1e-6f, 0.3f, 0.999f, 1.f, 2.f, kNaN})
            for (float f : {0.f, 0.5f, 1.f, kNaN}) grid.push_back(argsCase(kTransmittance, w, a, f));
    const std::vector<glm::vec4> r = evaluator().run(grid);
    for (size_t i = 0; i < grid.size(); ++i) {
        EXPECT_TRUE(std::isfinite(r[2 * i].x)) << "transmittance W=" << grid[i].a.x << " alpha=" << grid[i].a.y
                                               << " f=" << grid[i].a.z;
        EXPECT_GE(r[2 * i].x, 0.f);
        EXPECT_LE(r[2 * i].x, 1.f);
    }
}

// ---- the stepped model (docs/lighting.md, "The stepped model") ----
namespace {
// 0.5^n, and the smoothed whole count floor(k) + smoothstep(fract(k)) written out.
double half(double n) { return std::pow(0.5, n); }
double smoothWhole(double k) {
    const double w = std::floor(k), f = k - w;
    return w + f * f * (3.0 - 2.0 * f);
}
}  // namespace

TEST_F(LightingMath, SmoothWholeLeaves) {
    CANOPY_REQUIRE_DEVICE();
    checkAll({
        {argsCase(kSmoothWholeLeaves, 0.f, 0.f, 0.f), 0.0, "0"},
        {argsCase(kSmoothWholeLeaves, 3.f, 0.f, 0.f), 3.0, "whole counts stay"},
        {argsCase(kSmoothWholeLeaves, 2.5f, 0.f, 0.f), 2.5, "half way stays"},
        {argsCase(kSmoothWholeLeaves, 1.25f, 0.f, 0.f), smoothWhole(1.25), "pulled down towards 1"},
        {argsCase(kSmoothWholeLeaves, 1.75f, 0.f, 0.f), smoothWhole(1.75), "pulled up towards 2"},
        {argsCase(kSmoothWholeLeaves, 1e6f + 0.5f, 0.f, 0.f), 1e6 + 0.5, "large"},
    });
}

// Five leaves of alpha 0.5 between Zn = 0.2 and Zf = 0.6 (W = 2.5): 0 in front of the front leaf,
// 4 of the back leaf, 1 + smoothWhole(2 t) between.
TEST_F(LightingMath, SteppedLeaf) {
    CANOPY_REQUIRE_DEVICE();
    const float tol = 1e-6f;
    checkAll({
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, 0.2f, tol, 0.5f), 1.0, "front leaf: lit"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, 0.2f + 0.5e-6f, tol, 0.5f), 1.0, "front leaf within the tolerance"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, 0.6f, tol, 0.5f), half(4), "back leaf: the 4 others"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, 0.6f - 0.5e-6f, tol, 0.5f), half(4), "back leaf within the tolerance"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, 0.4f, tol, 0.5f), half(1 + smoothWhole(1.0)), "middle: 2 in front"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, 0.3f, tol, 0.5f), half(1 + smoothWhole(0.5)), "quarter"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, 0.25f, tol, 0.5f), half(1 + smoothWhole(0.25)), "eighth"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, 0.9f, tol, 0.5f), half(4), "beyond Zf: the back leaf"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, 0.1f, tol, 0.5f), 1.0, "before Zn: the front leaf"},
        // Two leaves: the back one has the other in front, nothing lies between.
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 1.0f, 0.6f, tol, 0.5f), 0.5, "two leaves, back"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 1.0f, 0.4f, tol, 0.5f), 0.5, "two leaves, between (capped at the others)"},
        // One leaf (Zf == Zn): lit.
        {steppedCase(kSteppedLeaf, 0.4f, 0.4f, 0.5f, 0.4f, tol, 0.5f), 1.0, "one leaf"},
        {steppedCase(kSteppedLeaf, 0.4f, 0.4f, 0.5f, 0.45f, tol, 0.5f), 1.0, "one leaf, depth beyond: only itself"},
        // Mixed weights: this leaf weighs 0.8 (alpha 0.2), the map holds W = 3.0.
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 3.0f, 0.6f, tol, 0.2f), std::pow(0.2, 2.2 / 0.8), "back leaf, W - own weight"},
        {steppedCase(kSteppedLeafFront, 0.2f, 0.6f, 3.0f, 0.6f, tol, 0.8f), 2.2, "front count of the back leaf"},
        {steppedCase(kSteppedLeafFront, 0.2f, 0.6f, 3.0f, 0.4f, tol, 0.8f), 0.8 * (1 + smoothWhole(0.6 / 0.8 * 0.5)),
         "front count in the middle"},
        {steppedCase(kSteppedLeafFront, 0.2f, 0.6f, 3.0f, 0.2f, tol, 0.8f), 0.0, "front count of the front leaf"},
        // Guards.
        {steppedCase(kSteppedLeaf, 1.f, 0.f, 0.f, 0.4f, tol, 0.5f), 1.0, "empty texel"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, 0.4f, tol, 0.5f, false), 1.0, "outside the map"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 0.f, 0.4f, tol, 0.5f), 1.0, "fully transparent leaves: count 0"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 2.5f, kNaN, tol, 0.5f), 1.0, "NaN depth: the front leaf"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 3.0f, 0.4f, tol, 0.0f),
         std::exp(1.0 * std::log(1e-6) / (1.0 - 1e-6)), "opaque leaves, 3 on the ray: the front one"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, 1e30f, 0.6f, tol, 0.5f), 0.0, "huge count"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, kInf, 0.4f, tol, 0.5f), 0.0, "infinite count"},
        {steppedCase(kSteppedLeaf, 0.2f, 0.6f, kInf, 0.2f, tol, 0.5f), 1.0, "infinite count, front leaf"},
    });
}

TEST_F(LightingMath, SteppedReceiver) {
    CANOPY_REQUIRE_DEVICE();
    checkAll({
        {sampleCase(kSteppedReceiver, 0.2f, 0.6f, 2.5f, 0.9f, 0.5f), half(5), "ground behind: all 5"},
        {sampleCase(kSteppedReceiver, 0.2f, 0.6f, 2.5f, 0.6f, 0.5f), half(5), "at Zf: all 5"},
        {sampleCase(kSteppedReceiver, 0.2f, 0.6f, 2.5f, 0.2f, 0.5f), 1.0, "at Zn: none"},
        {sampleCase(kSteppedReceiver, 0.2f, 0.6f, 2.5f, 0.1f, 0.5f), 1.0, "in front"},
        {sampleCase(kSteppedReceiver, 0.2f, 0.6f, 2.5f, 0.4f, 0.5f), half(1 + smoothWhole(1.5)), "inside: 1 + 3 t"},
        {sampleCase(kSteppedReceiver, 0.2f, 0.6f, 2.5f, 0.2f + 1e-4f, 0.5f), half(1 + smoothWhole(3 * 2.5e-4)),
         "just behind the front leaf"},
        {sampleCase(kSteppedReceiver, 0.4f, 0.4f, 0.7f, 0.8f, 0.3f), 0.3, "behind one leaf of alpha 0.3"},
        {sampleCase(kSteppedReceiver, 1.f, 0.f, 0.f, 0.9f, 0.5f), 1.0, "empty texel"},
        {sampleCase(kSteppedReceiver, 0.2f, 0.6f, 2.5f, 0.9f, 0.5f, false), 1.0, "outside the map"},
        {sampleCase(kSteppedReceiverFront, 0.2f, 0.6f, 2.5f, 0.4f, 0.5f), 0.5 * (1 + smoothWhole(1.5)), "front count"},
        {sampleCase(kSteppedReceiverFront, 0.2f, 0.6f, 2.5f, 0.9f, 0.5f), 2.5, "front count behind: W"},
    });
}

// The leaf's plane extrapolated to the centre of the texel the point falls in, against the plane
// equation solved here in world space (the evaluator's map: texel = 2 x 1 world units in x, y,
// light depth = 0.25 z + 0.5). The cases keep the depth slope below the 0.5 per texel at which
// the function clamps (the edge-on case below).
TEST_F(LightingMath, LeafDepthAtTexelCentre) {
    CANOPY_REQUIRE_DEVICE();
    struct Case {
        glm::vec3 p, n;
    };
    const std::vector<Case> cases = {
        {{0.3f, 0.2f, 0.1f}, {0.f, 0.f, 1.f}},        // facing the light: depth unchanged
        {{0.3f, 0.2f, 0.1f}, {0.3f, -0.2f, 0.9f}},    // tilted
        {{5.9f, 3.95f, -0.4f}, {-0.5f, 0.4f, 0.9f}},  // steeper, far corner of its texel
        {{2.1f, 1.05f, 0.2f}, {0.2f, 0.3f, -0.9f}},   // back-facing normal: same plane
        {{4.0f, 2.5f, 0.f}, {0.1f, 0.1f, 1.f}},       // on a texel boundary in x
    };
    std::vector<EvalCase> evalCases;
    for (const Case& c : cases) {
        EvalCase e;
        e.a = glm::vec4(c.p, 0.f);
        e.b = glm::vec4(c.n, 0.f);
        e.op.x = kLeafDepthAtTexel;
        evalCases.push_back(e);
    }
    const std::vector<glm::vec4> r = evaluator().run(evalCases);
    for (size_t i = 0; i < cases.size(); ++i) {
        const glm::dvec3 p(cases[i].p), n(cases[i].n);
        // The centre of the texel: x texels are 2 units wide, y texels 1 unit.
        const double cx = 2.0 * (std::floor(p.x / 2.0) + 0.5), cy = std::floor(p.y) + 0.5;
        const double z = p.z - (n.x * (cx - p.x) + n.y * (cy - p.y)) / n.z;
        EXPECT_NEAR(r[2 * i].x, 0.25 * z + 0.5, 2e-6) << "case " << i;
        // Tolerance: 2e-6 + (|dz/dtexel x| + |dz/dtexel y|) / 128 in light depth units.
        const double slope = std::abs(0.25 * 2.0 * n.x / n.z) + std::abs(0.25 * 1.0 * n.y / n.z);
        EXPECT_NEAR(r[2 * i + 0].y, 2e-6 + slope / 128.0, 1e-7 + 1e-5 * slope) << "tolerance, case " << i;
    }
    // Edge-on (the plane contains the light direction): finite, moved at most half the depth range.
    EvalCase edgeOn;
    edgeOn.a = glm::vec4(0.3f, 0.2f, 0.1f, 0.f);
    edgeOn.b = glm::vec4(1.f, 0.f, 0.f, 0.f);
    edgeOn.op.x = kLeafDepthAtTexel;
    const glm::vec4 e = evaluator().run({edgeOn})[0];
    EXPECT_TRUE(std::isfinite(e.x) && std::isfinite(e.y));
    EXPECT_LE(std::abs(e.x - (0.25 * 0.1 + 0.5)), 0.5 * 0.5 + 1e-6);
}

// One more leaf on the ray never brightens a leaf or a receiver; a deeper one is never brighter.
TEST_F(LightingMath, SteppedMonotoneAndFinite) {
    CANOPY_REQUIRE_DEVICE();
    const float alphas[] = {0.f, 0.1f, 0.5f, 0.9f, 0.999f, 1.f};
    constexpr int kLeaves = 40, kDepths = 61;
    std::vector<EvalCase> byLeaves, byDepth, byDepthReceiver;
    for (float alpha : alphas) {
        const float o = 1.f - alpha;
        for (int n = 0; n <= kLeaves; ++n)
            byLeaves.push_back(steppedCase(kSteppedLeaf, 0.1f, 0.9f, float(n) * o, 0.66f, 1e-6f, alpha));
        for (int k = 0; k < kDepths; ++k) {
            const float z = float(k) / float(kDepths - 1);
            byDepth.push_back(steppedCase(kSteppedLeaf, 0.1f, 0.9f, 9.f * o + 0.25f, z, 1e-6f, alpha));
            byDepthReceiver.push_back(sampleCase(kSteppedReceiver, 0.1f, 0.9f, 9.f * o + 0.25f, z, alpha));
        }
    }
    auto check = [&](const std::vector<EvalCase>& cases, int run, const char* what) {
        test::checkMonotoneRuns(evaluator(), cases, size_t(run), what, 1.f);
    };
    check(byLeaves, kLeaves + 1, "stepped: one more leaf on the ray");
    check(byDepth, kDepths, "stepped: deeper leaf");
    check(byDepthReceiver, kDepths, "stepped: deeper receiver");
}

// The fetch of every light-map encoding (LightMapEncoding) against the texels the evaluator stored:
// RGBA16F and R16G16B16A16_UNORM decoded on the CPU from the stored 16-bit values (count = A x
// countScale), RG32F + S8_UINT stencil (count = N x countScale); empty texel and outside the map.
TEST_F(LightingMath, FetchEveryEncoding) {
    CANOPY_REQUIRE_DEVICE();
    test::ShadingEvaluator& ev = evaluator();
    struct Kind {
        const char* name;
        Op op;
        float map, countScale;
        const std::vector<float>* texels;
    };
    const Kind kinds[] = {{"RGBA32F", kFetchScaled, 0.f, 1.f, &ev.mapTexels},
                          {"RGBA16F", kFetchScaled, 1.f, 1.f, &ev.halfTexels},
                          {"R16G16B16A16_UNORM", kFetchScaled, 2.f, 255.f, &ev.unormTexels},
                          {"RG32F + S8 stencil", kFetchStencil, 0.f, 0.7f, &ev.mapTexels},
                          {"R16G16_UNORM + S8 stencil", kFetchStencil, 1.f, 0.7f, &ev.unormTexels}};
    for (const Kind& kind : kinds) {
        SCOPED_TRACE(kind.name);
        std::vector<EvalCase> cases;
        std::vector<glm::ivec2> texel;
        for (int ty = 0; ty < 4; ++ty)
            for (int tx = 0; tx < 4; ++tx) {
                EvalCase e;
                e.a = glm::vec4(2.f * (float(tx) + 0.3f), float(ty) + 0.6f, 0.1f * float(tx), kind.map);
                e.b.x = kind.countScale;
                e.op.x = kind.op;
                cases.push_back(e);
                texel.push_back({tx, ty});
            }
        EvalCase outside;
        outside.a = glm::vec4(-0.5f, 1.5f, 0.f, kind.map);
        outside.b.x = kind.countScale;
        outside.op.x = kind.op;
        cases.push_back(outside);
        const std::vector<glm::vec4> r = ev.run(cases);
        for (size_t i = 0; i < texel.size(); ++i) {
            const float* t = &(*kind.texels)[4 * (texel[i].y * 4 + texel[i].x)];
            const bool empty = texel[i] == glm::ivec2(3, 3);
            const double count = kind.op == kFetchStencil ? double(ev.mapTexels[4 * (texel[i].y * 4 + texel[i].x) + 3]) * 0.7
                                                          : double(t[3]) * kind.countScale;
            EXPECT_EQ(r[2 * i].x, t[0]) << "Zn at " << texel[i].x << "," << texel[i].y;
            EXPECT_NEAR(r[2 * i].y, 1.0 - double(t[1]), 1e-7) << "Zf at " << texel[i].x << "," << texel[i].y;
            EXPECT_NEAR(r[2 * i].z, count, 1e-6 * count) << "count at " << texel[i].x << "," << texel[i].y;
            EXPECT_EQ(r[2 * i + 1].x, 1.f) << "inside";
            EXPECT_EQ(r[2 * i + 1].y, empty ? 1.f : 0.f) << "empty flag at " << texel[i].x << "," << texel[i].y;
        }
        // The stored counts are whole numbers x + 4 y in every encoding (UNORM: k x 257 / 65535 x 255).
        if (kind.op != kFetchStencil)
            for (size_t i = 0; i < texel.size(); ++i)
                if (texel[i] != glm::ivec2(3, 3)) {
                    EXPECT_NEAR(r[2 * i].z, double(texel[i].x + 4 * texel[i].y), 1e-5) << "whole count in " << kind.name;
                }
        EXPECT_EQ(r[2 * texel.size() + 1].x, 0.f) << "outside flag";
        EXPECT_EQ(r[2 * texel.size() + 1].y, 1.f) << "outside counts as empty";
    }
}

// Mixed transparencies: this leaf weighs 0.8, the others are represented by the scene's 0.5.
TEST_F(LightingMath, SteppedLeafWithSceneRepresentative) {
    CANOPY_REQUIRE_DEVICE();
    auto mixed = [](float zLeaf, float count) {
        EvalCase e = steppedCase(kSteppedLeafFront, 0.2f, 0.6f, count, zLeaf, 1e-6f, 0.8f);
        e.b.w = 0.5f;  // othersOpacity
        e.op.z = 1u;   // the four-argument form
        return e;
    };
    checkAll({
        {mixed(0.2f, 2.3f), 0.0, "front leaf"},
        {mixed(0.6f, 2.3f), 1.5, "back leaf: W - own weight"},
        {mixed(0.4f, 2.3f), 0.5 * (1 + smoothWhole((1.5 - 1.0) / 0.5 * 0.5)), "middle: 1 + (others - 2 r) / r t, in r"},
        {mixed(0.25f, 2.3f), 0.5 * (1 + smoothWhole(1.0 * 0.125)), "eighth"},
        {mixed(0.4f, 1.3f), 0.5, "two leaves (0.8 + 0.5): the other one"},
    });
}
