// Stiff and extreme cases of the light side (label `stability`):
//   * glsl/canopy_lighting.glsl evaluated on the GPU (ctest/glsl/lighting_eval.comp) at extreme
//     transparencies, thicknesses, counts beyond 2^24, Zf = Zn, empty texels, fragments and
//     receivers outside [Zn, Zf], a single leaf layer: finite, in [0, 1], monotone, exact limits;
//   * the light pass against the CPU ray reference (ctest/reference) at world scales 1e-3 .. 1e4 with
//     sub-texel leaves (errors measured and bounded), a column of 10^6 stacked leaves, a 10^6-leaf
//     procedural tree at 256x256, texel-boundary and coplanar leaves, degenerate and edge-on
//     triangles, no foliage. Every case is listed in docs/stability-cases.md.
#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "eval_checks.h"
#include "gpu_helpers.h"
#include "leaf_fixtures.h"
#include "light_map_compare.h"
#include "pass_fixtures.h"
#include "ray_cast.h"
#include "test_host.h"

using namespace canopy;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
const float kNaN = std::numeric_limits<float>::quiet_NaN();

// =============================================================================================
// GPU evaluator of canopy_lighting.glsl
// =============================================================================================
// The cases run through the shared evaluator of ctest/glsl/lighting_eval.comp (ctest/gpu_helpers.h).
using StiffCase = test::EvalCase;
using Op = test::EvalOp;
using enum test::EvalOp;
constexpr Op kLeafT = kLeafTransmittance, kReceiverT = kReceiverVisibility;

StiffCase args(Op op, float x, float y, float z) { return test::argsCase(op, x, y, z); }
// A light sample (Zn, Zf, count, Zx) with alpha.
StiffCase sample(Op op, float zn, float zf, float count, float zx, float alpha, bool inside = true) {
    return test::sampleCase(op, zn, zf, count, zx, alpha, inside);
}
constexpr auto eq6 = test::eq6Case;

// Runs cases through lighting_eval.comp; returns one float (result .x) per case.
std::vector<float> evaluate(const std::vector<StiffCase>& cases) {
    test::ShadingEvaluator evaluator(*test::testHost());
    const std::vector<glm::vec4> raw = evaluator.run(cases);
    std::vector<float> result(cases.size());
    for (size_t i = 0; i < cases.size(); ++i) result[i] = raw[2 * i].x;
    return result;
}

using Expect = test::EvalExpect;
// Each result finite and within absTol + relTol |expected| of its analytic value.
void checkAll(const std::vector<Expect>& expects, double relTol = 2e-6, double absTol = 2e-7) {
    test::ShadingEvaluator evaluator(*test::testHost());
    test::checkAgainstExpected(evaluator, expects, relTol, absTol);
}
// Every result finite and within [lo, hi].
void checkBounded(const std::vector<StiffCase>& cases, double lo, double hi, const char* what) {
    const std::vector<float> r = evaluate(cases);
    for (size_t i = 0; i < cases.size(); ++i) {
        ASSERT_TRUE(std::isfinite(r[i])) << what << " case " << i << " a=" << cases[i].a.x << "," << cases[i].a.y << ","
                                         << cases[i].a.z << "," << cases[i].a.w << " b=" << cases[i].b.x;
        EXPECT_GE(r[i], lo) << what << " case " << i;
        EXPECT_LE(r[i], hi) << what << " case " << i;
    }
}
double transmittanceRef(double w, double alpha, double f) { return std::pow(alpha, w / (1.0 - alpha) * f); }

class StiffShading : public ::testing::Test {
protected:
    void SetUp() override { CANOPY_REQUIRE_DEVICE(); }
};

// =============================================================================================
// Light pass helpers
// =============================================================================================
struct Foliage : test::LeafMesh {
    // A triangle leaf, or (with d) a quad a-b-c-d; returns its leaf id.
    uint32_t addTriangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, float alpha = 0.f) {
        const uint32_t id = ++leafCount;
        const uint32_t i = vertex(a, id), j = vertex(b, id), k = vertex(c, id);
        indices.insert(indices.end(), {i, j, k});
        transparency.push_back(alpha);
        return id;
    }
    uint32_t addQuad(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d, float alpha = 0.f) {
        const uint32_t id = ++leafCount;
        const uint32_t i = vertex(a, id), j = vertex(b, id), k = vertex(c, id), l = vertex(d, id);
        indices.insert(indices.end(), {i, j, k, i, k, l});
        transparency.push_back(alpha);
        return id;
    }
};

// `count` random square leaves with centres in [-1, 1]^3 + offset, half edges in [hmin, hmax], all scaled by `scale`.
Foliage randomLeaves(uint32_t count, uint32_t seed, double hmin, double hmax, double scale = 1.0,
                     glm::dvec3 offset = glm::dvec3(0.0)) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(-1.0, 1.0), size(hmin, hmax), alpha(0.0, 0.9);
    std::normal_distribution<double> g;
    Foliage f;
    for (uint32_t i = 0; i < count; ++i) {
        const glm::dvec3 c(unit(rng), unit(rng), unit(rng));
        glm::dvec3 n;
        do n = glm::dvec3(g(rng), g(rng), g(rng));
        while (glm::length(n) < 1e-3);
        n = glm::normalize(n);
        const glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        const glm::dvec3 u = glm::normalize(glm::cross(n, helper)), v = glm::cross(n, u);
        const double s = size(rng);
        const float a = i % 4 == 0 ? 0.f : float(alpha(rng));
        f.addQuad(scale * (offset + c - s * u - s * v), scale * (offset + c + s * u - s * v), scale * (offset + c + s * u + s * v),
                  scale * (offset + c - s * u + s * v), a);
    }
    return f;
}

using test::SingleTreePassPtr;

SingleTreePassPtr makePass(Context* context, const GeometryDesc& geometry, uint32_t w, uint32_t h, glm::vec3 direction,
                      LightMapFit fit = LightMapFit::Bounds, LightMapEncoding encoding = LightMapEncoding::Rgba32f) {
    SingleTreePassPtr pass = test::makeLightPass(context, {.geometry = geometry, .width = w, .height = h, .fit = fit,
                                                      .encoding = encoding});
    if (!pass) return nullptr;
    DirectionalLight light;
    light.direction[0] = direction.x, light.direction[1] = direction.y, light.direction[2] = direction.z;
    EXPECT_EQ(setLight(pass.get(), light), Result::Success);
    return pass;
}

using test::kTransferConsumer;
using test::renderMap;

using test::isEmptyTexel;
using test::matrixOf;

// World position of texel coordinates (tx, ty) (pixel i spans [i, i+1)) at light depth z.
glm::dvec3 worldAt(const LightMapInfo& info, double tx, double ty, double z) {
    const glm::dmat4 inv = glm::inverse(matrixOf(info));
    return glm::dvec3(inv * glm::dvec4(2.0 * tx / info.extent.width - 1.0, 2.0 * ty / info.extent.height - 1.0, z, 1.0));
}

// Finite, Zn/Zf in [0, 1], Zn <= Zf and count >= 0 on every non-empty texel.
void expectSaneMap(const std::vector<float>& texels) {
    for (size_t i = 0; i < texels.size(); i += 4) {
        const float* t = &texels[i];
        ASSERT_TRUE(std::isfinite(t[0]) && std::isfinite(t[1]) && std::isfinite(t[2]) && std::isfinite(t[3])) << "texel " << i / 4;
        if (isEmptyTexel(t)) continue;
        EXPECT_GE(t[0], 0.f) << i / 4;
        EXPECT_LE(1.f - t[1], 1.f) << i / 4;
        EXPECT_LE(t[0], 1.f - t[1] + 1e-7f) << "Zn <= Zf at texel " << i / 4;
        EXPECT_GE(t[3], 0.f) << i / 4;
    }
}

// The decoded map against the ray reference at every texel centre, centres within the rasteriser's
// vertex snap (2^-subPixelPrecisionBits texel) of an edge excluded. Measures instead of asserting.
struct Measured {
    uint32_t compared = 0, nonEmpty = 0, excluded = 0, emptyMismatch = 0, countMismatch = 0;
    double maxDepthError = 0.0;  // in light depth units = relative to the fitted depth range
    double maxWeightError = 0.0;
};
Measured measureAgainstReference(const Foliage& f, const LightMapInfo& info, const std::vector<float>& texels) {
    const std::vector<reference::Triangle> tris = reference::trianglesFrom(f.positions, f.indices, f.leafIds);
    const glm::dmat4 m = matrixOf(info), inv = glm::inverse(m);
    const uint32_t W = info.extent.width, H = info.extent.height;
    struct Tri2 {
        glm::dvec2 p[3];
        glm::dvec2 lo, hi;
    };
    std::vector<Tri2> tris2;
    for (const reference::Triangle& t : tris) {
        Tri2 q;
        const glm::dvec3 v[3] = {t.a, t.b, t.c};
        for (int k = 0; k < 3; ++k) {
            const glm::dvec4 c = m * glm::dvec4(v[k], 1.0);
            q.p[k] = {(c.x + 1.0) * 0.5 * W, (c.y + 1.0) * 0.5 * H};
        }
        q.lo = glm::min(q.p[0], glm::min(q.p[1], q.p[2]));
        q.hi = glm::max(q.p[0], glm::max(q.p[1], q.p[2]));
        tris2.push_back(q);
    }
    const double band = std::max(1e-4, std::ldexp(1.0, -int(test::testHost()->properties().limits.subPixelPrecisionBits)));
    const glm::dvec3 direction = glm::dvec3(inv * glm::dvec4(0, 0, 1, 0));
    Measured s;
    for (uint32_t y = 0; y < H; ++y) {
        for (uint32_t x = 0; x < W; ++x) {
            const glm::dvec2 centre(x + 0.5, y + 0.5);
            const bool nearEdge = std::any_of(tris2.begin(), tris2.end(), [&](const Tri2& t) {
                // Outside the triangle's box grown by `band` no edge is that near: the distances are skipped.
                if (centre.x < t.lo.x - band || centre.y < t.lo.y - band || centre.x > t.hi.x + band || centre.y > t.hi.y + band)
                    return false;
                return test::nearTriangleEdge(centre, t.p, band);
            });
            if (nearEdge) {
                ++s.excluded;
                continue;
            }
            ++s.compared;
            const glm::dvec3 origin = glm::dvec3(inv * glm::dvec4(-1.0 + (2.0 * x + 1.0) / W, -1.0 + (2.0 * y + 1.0) / H, -0.5, 1.0));
            const std::vector<reference::Hit> hits = reference::allHits(origin, direction, tris);
            const float* t = &texels[4 * (size_t(y) * W + x)];
            if (hits.empty()) {
                if (!isEmptyTexel(t)) ++s.emptyMismatch;
                continue;
            }
            ++s.nonEmpty;
            if (isEmptyTexel(t)) {
                ++s.emptyMismatch;
                continue;
            }
            double zNear = 2, zFar = -2, weight = 0;
            for (const reference::Hit& hit : hits) {
                zNear = std::min(zNear, -0.5 + hit.t);
                zFar = std::max(zFar, -0.5 + hit.t);
                weight += 1.0 - double(f.transparency[hit.leafId - 1]);
            }
            s.maxDepthError = std::max({s.maxDepthError, std::abs(double(t[0]) - zNear), std::abs(1.0 - double(t[1]) - zFar)});
            s.maxWeightError = std::max(s.maxWeightError, std::abs(double(t[3]) - weight));
            if (std::abs(double(t[3]) - weight) > 1e-5 * double(hits.size())) ++s.countMismatch;
        }
    }
    return s;
}

class StiffLight : public test::ContextTest {};

}  // namespace

// =============================================================================================
// canopy_lighting.glsl on the GPU
// =============================================================================================

// Opaque leaves (alpha 0 is clamped to 1e-6): T = 1e-6^(W f / (1 - 1e-6)); tiny, never NaN, 0 past underflow.
TEST_F(StiffShading, TransmittanceAlphaZero) {
    const double l = std::log(1e-6) / (1.0 - 1e-6);
    checkAll({
        {args(kTransmittance, 1.f, 0.f, 1.f), std::exp(l), "one opaque leaf in front"},
        {args(kTransmittance, 2.f, 0.f, 0.5f), std::exp(l), "half of two opaque leaves"},
        {args(kTransmittance, 7.f, 0.f, 1.f), 0.0, "seven opaque leaves: exp(-96.7) -> exactly 0"},
        {args(kTransmittance, 1e6f, 0.f, 1.f), 0.0, "a million"},
        {args(kTransmittance, 1.f, 0.f, 0.f), 1.0, "fragment at Zn"},
    }, 2e-5, 1e-12);
}
TEST_F(StiffShading, TransmittanceAlphaOneInAMillion) {
    checkAll({
        {args(kTransmittance, 1.f - 1e-6f, 1e-6f, 1.f), 1e-6, "one leaf of alpha 1e-6 passes 1e-6"},
        {args(kTransmittance, 0.5f, 1e-6f, 1.f), transmittanceRef(0.5, 1e-6, 1.0), "half a leaf"},
        {args(kTransmittance, 3.f, 1e-6f, 1.f), 0.0, "three: 1e-18 underflows the -87 guard -> 0"},
    }, 2e-5, 1e-12);
}
TEST_F(StiffShading, TransmittanceAlphaHalf) {
    checkAll({
        {args(kTransmittance, 0.5f, 0.5f, 1.f), 0.5, "one leaf"},
        {args(kTransmittance, 5.f, 0.5f, 1.f), std::pow(0.5, 10.0), "ten leaves"},
        {args(kTransmittance, 5.f, 0.5f, 0.3f), std::pow(0.5, 3.0), "three in front"},
        {args(kTransmittance, 62.f, 0.5f, 1.f), 0.0, "124 leaves: 2^-124 below the guard -> 0"},
    }, 2e-6, 1e-12);
}
// alpha = 1 and just below: T = exp(-W f) (the series branch), continuous across the branch at 1 - 1e-2.
TEST_F(StiffShading, TransmittanceAlphaOneAndNearOne) {
    std::vector<Expect> e = {
        {args(kTransmittance, 2.f, 1.f, 1.f), std::exp(-2.0), "alpha 1: limit exp(-W)"},
        {args(kTransmittance, 0.f, 1.f, 1.f), 1.0, "alpha 1, W 0: no 0/0"},
    };
    for (float a : {0.98f, 0.99f, 0.9899999f, 0.9900001f, 0.999f, 0.99999f, 1.f - 1e-7f})
        e.push_back({args(kTransmittance, 3.f, a, 0.8f), transmittanceRef(3.0, double(a), 0.8), "near 1"});
    checkAll(e, 5e-6, 1e-9);
}
// Weighted counts far above 2^24: transmittance 0 (or 1 at f = 0), Eq. 4 finite, never NaN/Inf.
TEST_F(StiffShading, WeightedCountsBeyond2To24) {
    std::vector<StiffCase> t, eq4;
    std::vector<double> expected;
    for (float w : {16777216.f, 16777217.f, 33554432.f, 1e9f, 1e20f, 3.4e38f, kInf}) {
        for (float a : {0.f, 1e-6f, 0.5f, 0.999f, 1.f}) {
            for (float f : {0.f, 1e-7f, 0.5f, 1.f}) {
                t.push_back(args(kTransmittance, w, a, f));
                expected.push_back(f == 0.f ? 1.0 : 0.0);
            }
            eq4.push_back(sample(kEq4, 0.1f, 0.9f, w, 0.2f, a));
        }
    }
    const std::vector<float> r = evaluate(t);
    for (size_t i = 0; i < t.size(); ++i) {
        EXPECT_TRUE(std::isfinite(r[i])) << i;
        // f = 1e-7 with W = 2^24 and alpha near 1: exp(-1.68 * ...) is not yet 0; bound instead.
        if (t[i].a.z == 1e-7f && t[i].a.x < 1e9f) {
            EXPECT_GE(r[i], 0.f);
            EXPECT_LE(r[i], 1.f);
        } else {
            EXPECT_EQ(r[i], expected[i]) << "W=" << t[i].a.x << " alpha=" << t[i].a.y << " f=" << t[i].a.z;
        }
    }
    const std::vector<float> r4 = evaluate(eq4);
    for (size_t i = 0; i < eq4.size(); ++i) {
        EXPECT_TRUE(std::isfinite(r4[i])) << "Eq. 4 with W=" << eq4[i].a.z;
        EXPECT_GE(r4[i], 0.f);
    }
}
// Around 2^24 the float count stops growing by 1; T must stay monotone (non-increasing) anyway.
TEST_F(StiffShading, MonotoneAcross2To24) {
    std::vector<StiffCase> cases;
    const float base = 16777216.f;
    for (float alpha : {0.9999f, 1.f})
        for (int k = -8; k <= 8; ++k) cases.push_back(args(kTransmittance, (base + float(k) * 2.f) * 1e-7f, alpha, 1.f));
    const std::vector<float> r = evaluate(cases);
    for (size_t i = 1; i < cases.size(); ++i)
        if (i % 17 != 0) {
            EXPECT_LE(r[i], r[i - 1]) << i;
        }
    for (float v : r) EXPECT_TRUE(std::isfinite(v) && v >= 0.f && v <= 1.f);
}
// Eq. 4 as written, at alpha 0, 1e-6, 0.5, 1: alpha Nc (1 - f), finite.
TEST_F(StiffShading, Eq4AtExtremeTransparencies) {
    checkAll({
        {sample(kEq4, 0.2f, 0.6f, 8.f, 0.3f, 0.f), 0.0, "alpha 0"},
        {sample(kEq4, 0.2f, 0.6f, 8.f, 0.3f, 1e-6f), 1e-6 * 8 * 0.75, "alpha 1e-6"},
        {sample(kEq4, 0.2f, 0.6f, 8.f, 0.3f, 0.5f), 0.5 * 8 * 0.75, "alpha 0.5"},
        {sample(kEq4, 0.2f, 0.6f, 8.f, 0.3f, 1.f), 8 * 0.75, "alpha 1"},
        {sample(kEq4, 0.2f, 0.6f, 8.f, 0.3f, -1.f), 0.0, "alpha < 0 clamps"},
        {sample(kEq4, 0.2f, 0.6f, 8.f, 0.3f, kNaN), 0.0, "alpha NaN -> 0"},
        {sample(kEq4, 0.2f, 0.6f, kInf, 0.3f, 1.f), 3.0e38 * 0.75, "infinite count capped"},
    }, 2e-6, 1e-12);
}
// Eq. 6 with thickness 0: the transmitted factor is exactly 1.
TEST_F(StiffShading, Eq6ThicknessZero) {
    const glm::vec3 n(0, 0, 1), w(0.f, 0.6f, 0.8f);
    checkAll({
        {eq6(1.f, n, w, 0.f, 0.f), 2.0 * 0.8, "lit side: (1 + 1) L N.w'"},
        {eq6(1.f, -n, w, 0.f, 0.f), 0.8, "far side: L |N.w'|"},
        {eq6(0.5f, n, w, 0.f, 0.f), 0.8, "half light"},
    });
}
// Eq. 6 with very large thickness / outgoing distance: exp underflows, the transmitted part is exactly 0.
TEST_F(StiffShading, Eq6HugeThicknessUnderflowsToZero) {
    const glm::vec3 n(0, 0, 1), w(0.f, 0.6f, 0.8f);
    std::vector<Expect> e;
    for (float s : {104.f, 1e3f, 1e30f, 3.4e38f, kInf}) {
        e.push_back({eq6(1.f, -n, w, s, 0.f), 0.0, "far side, thick"});
        e.push_back({eq6(1.f, -n, w, 0.f, s), 0.0, "far side, long way out"});
        e.push_back({eq6(1.f, n, w, s, s), 0.8, "lit side keeps L N.w'"});
    }
    e.push_back({eq6(1.f, -n, w, 60.f, 60.f), 0.0, "two factors of e^-60 underflow their product"});
    std::vector<StiffCase> cases;
    for (const Expect& x : e) cases.push_back(x.c);
    const std::vector<float> r = evaluate(cases);
    for (size_t i = 0; i < e.size(); ++i) {
        ASSERT_TRUE(std::isfinite(r[i])) << e[i].what;
        if (e[i].expected == 0.0) EXPECT_EQ(r[i], 0.f) << e[i].what << " #" << i;   // exactly 0
        else EXPECT_NEAR(r[i], e[i].expected, 1e-6) << e[i].what;
    }
}
// Eq. 6 over a grid of extreme inputs: finite, in [0, 2 L].
TEST_F(StiffShading, Eq6GridFiniteAndBounded) {
    std::vector<StiffCase> cases;
    const glm::vec3 normals[] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, glm::normalize(glm::vec3(1, 1, 1))};
    for (float s : {-1e30f, 0.f, 1e-30f, 1.f, 88.f, 104.f, 1e30f, kInf})
        for (float o : {0.f, 1.f, 1e30f, kInf})
            for (const glm::vec3& nn : normals) cases.push_back(eq6(1.f, nn, glm::vec3(0.f, 0.6f, 0.8f), s, o));
    checkBounded(cases, 0.0, 2.0, "Eq. 6 grid");
}
// Zf == Zn (one layer): leaf fraction 0, receiver a step at that depth (at the layer counts as behind).
TEST_F(StiffShading, ZfEqualsZn) {
    checkAll({
        {args(kDepthFraction, 0.4f, 0.4f, 0.4f), 0.0, "leaf at the layer"},
        {args(kDepthFraction, 0.9f, 0.4f, 0.4f), 0.0, "leaf behind a one-layer texel is still the front"},
        {args(kReceiverFraction, 0.4f, 0.4f, 0.4f), 1.0, "receiver at the layer depth: behind"},
        {args(kReceiverFraction, 0.3999999f, 0.4f, 0.4f), 0.0, "receiver just in front"},
        {sample(kLeafT, 0.4f, 0.4f, 3.f, 0.9f, 0.3f), 1.0, "leaf transmittance with Zf = Zn"},
        {sample(kReceiverT, 0.4f, 0.4f, 1.4f, 0.9f, 0.3f), transmittanceRef(1.4, 0.3, 1.0), "receiver behind"},
    }, 2e-6, 1e-9);
}
// Empty texels (Zn = 1 > Zf = 0, count 0) and fragments outside the map: every function gives 1.
TEST_F(StiffShading, EmptyTexelsAreUnshadowed) {
    std::vector<Expect> e;
    for (float zx : {-1e30f, 0.f, 0.5f, 1.f, 1e30f, kNaN}) {
        e.push_back({sample(kLeafT, 1.f, 0.f, 0.f, zx, 0.3f), 1.0, "leaf on an empty texel"});
        e.push_back({sample(kReceiverT, 1.f, 0.f, 0.f, zx, 0.3f), 1.0, "receiver on an empty texel"});
        e.push_back({sample(kEq4, 1.f, 0.f, 0.f, zx, 0.3f), 1.0, "Eq. 4 on an empty texel"});
        e.push_back({sample(kIsEmpty, 1.f, 0.f, 0.f, zx, 0.3f), 1.0, "isEmpty"});
        e.push_back({sample(kReceiverT, 0.2f, 0.6f, 5.f, zx, 0.3f, false), 1.0, "outside the map"});
    }
    checkAll(e, 0.0, 0.0);
}
// Leaf fragments outside [Zn, Zf] clamp: in front -> 1, behind -> T over the whole count.
TEST_F(StiffShading, LeafFragmentsOutsideDepthRange) {
    const double behind = transmittanceRef(2.0, 0.5, 1.0);
    checkAll({
        {sample(kLeafT, 0.3f, 0.6f, 2.f, 0.f, 0.5f), 1.0, "in front (Zx = 0)"},
        {sample(kLeafT, 0.3f, 0.6f, 2.f, -1e30f, 0.5f), 1.0, "far in front"},
        {sample(kLeafT, 0.3f, 0.6f, 2.f, -kInf, 0.5f), 1.0, "-inf"},
        {sample(kLeafT, 0.3f, 0.6f, 2.f, 1.f, 0.5f), behind, "behind (Zx = 1)"},
        {sample(kLeafT, 0.3f, 0.6f, 2.f, 1e30f, 0.5f), behind, "far behind"},
        {sample(kLeafT, 0.3f, 0.6f, 2.f, kInf, 0.5f), behind, "+inf"},
        {sample(kLeafT, 0.3f, 0.6f, 2.f, kNaN, 0.5f), 1.0, "NaN depth: fraction 0"},
    }, 2e-6, 1e-9);
}
TEST_F(StiffShading, ReceiversOutsideDepthRange) {
    const double behind = transmittanceRef(2.0, 0.5, 1.0);
    checkAll({
        {sample(kReceiverT, 0.3f, 0.6f, 2.f, 0.1f, 0.5f), 1.0, "receiver in front"},
        {sample(kReceiverT, 0.3f, 0.6f, 2.f, -1e30f, 0.5f), 1.0, "far in front"},
        {sample(kReceiverT, 0.3f, 0.6f, 2.f, 0.6f, 0.5f), behind, "at Zf"},
        {sample(kReceiverT, 0.3f, 0.6f, 2.f, 2.f, 0.5f), behind, "outside [0, 1] behind"},
        {sample(kReceiverT, 0.3f, 0.6f, 2.f, kInf, 0.5f), behind, "+inf"},
        {sample(kReceiverT, 0.3f, 0.6f, 2.f, kNaN, 0.5f), 1.0, "NaN depth"},
    }, 2e-6, 1e-9);
}
// A single leaf layer (one leaf of transparency alpha): a receiver behind it gets exactly alpha, the leaf itself 1.
TEST_F(StiffShading, SingleLeafLayer) {
    std::vector<Expect> e;
    for (float a : {1e-6f, 0.01f, 0.3f, 0.5f, 0.9f, 0.999f}) {
        e.push_back({sample(kReceiverT, 0.5f, 0.5f, 1.f - a, 0.8f, a), double(a), "receiver behind one leaf"});
        e.push_back({sample(kLeafT, 0.5f, 0.5f, 1.f - a, 0.5f, a), 1.0, "the leaf itself"});
        e.push_back({sample(kReceiverT, 0.5f, 0.5f, 1.f - a, 0.2f, a), 1.0, "receiver in front of it"});
    }
    e.push_back({sample(kReceiverT, 0.5f, 0.5f, 0.f, 0.8f, 1.f), 1.0, "fully transparent leaf: depth but count 0"});
    e.push_back({sample(kIsEmpty, 0.5f, 0.5f, 0.f, 0.8f, 1.f), 0.0, "... which is not an empty texel"});
    e.push_back({sample(kReceiverT, 0.5f, 0.5f, 1.f, 0.8f, 0.f), 1e-6, "opaque leaf (clamped to 1e-6)"});
    checkAll(e, 3e-5, 1e-12);
}
// Hair-thin and inverted depth ranges: fractions in [0, 1], finite.
TEST_F(StiffShading, HairThinAndInvertedDepthRanges) {
    std::vector<StiffCase> cases;
    for (float zn : {0.f, 0.5f, 1.f - 6e-8f})
        for (float dz : {0.f, 1e-45f, 6e-8f, 1e-7f, -1e-7f, -1.f})
            for (float zx : {zn - 1e-7f, zn, zn + 3e-8f, zn + 1e-7f, 2.f}) {
                cases.push_back(args(kDepthFraction, zx, zn, zn + dz));
                cases.push_back(args(kReceiverFraction, zx, zn, zn + dz));
            }
    checkBounded(cases, 0.0, 1.0, "thin ranges");
}
// Transmittance over a grid mixing every extreme: finite and in [0, 1].
TEST_F(StiffShading, TransmittanceExtremeGrid) {
    std::vector<StiffCase> cases;
    for (float w : {-kInf, -1.f, 0.f, 1e-45f, 1e-30f, 1.f, 16777216.f, 1e30f, kInf, kNaN})
        for (float a : {-kInf, -1.f, 0.f, 1e-45f, 1e-6f, 0.5f, 0.99f, 1.f - 6e-8f, 1.f, 2.f, kInf, kNaN})
            for (float f : {-1.f, 0.f, 1e-45f, 0.5f, 1.f, 2.f, kInf, kNaN}) cases.push_back(args(kTransmittance, w, a, f));
    checkBounded(cases, 0.0, 1.0, "transmittance grid");
}

// ---- the stepped model (canopySteppedLeafFront / canopySteppedReceiverFront) ----
StiffCase stepped(Op op, float zn, float zf, float count, float zLeaf, float tolerance, float alpha, bool inside = true) {
    return test::steppedCase(op, zn, zf, count, zLeaf, tolerance, alpha, inside);
}
constexpr Op kSteppedLeafT = kSteppedLeaf, kSteppedReceiverT = kSteppedReceiver;

// One leaf layer (Zn == Zf): the leaf is its front, lit at any depth it reports; a receiver behind
// gets alpha, one in front or at the layer's front 1.
TEST_F(StiffShading, SteppedOneLayer) {
    std::vector<Expect> e;
    for (float a : {1e-6f, 0.3f, 0.5f, 0.999f}) {
        for (float z : {0.5f, 0.5f + 1e-7f, 0.9f, 1e30f})
            e.push_back({stepped(kSteppedLeafT, 0.5f, 0.5f, 1.f - a, z, 1e-6f, a), 1.0, "the one leaf"});
        e.push_back({sample(kSteppedReceiverT, 0.5f, 0.5f, 1.f - a, 0.8f, a), double(a), "receiver behind"});
        e.push_back({sample(kSteppedReceiverT, 0.5f, 0.5f, 1.f - a, 0.2f, a), 1.0, "receiver in front"});
    }
    // Several coplanar leaves in one layer: a leaf there is at Zn (lit); a receiver behind sees all.
    e.push_back({stepped(kSteppedLeafT, 0.5f, 0.5f, 3.f * 0.7f, 0.5f, 1e-6f, 0.3f), 1.0, "coplanar stack, leaf"});
    e.push_back({sample(kSteppedReceiverT, 0.5f, 0.5f, 3.f * 0.7f, 0.8f, 0.3f), 0.3 * 0.3 * 0.3, "coplanar stack, receiver"});
    checkAll(e, 3e-5, 1e-12);
}
// Empty texels and fragments outside the map: 1 at any depth and tolerance.
TEST_F(StiffShading, SteppedEmptyTexel) {
    std::vector<Expect> e;
    for (float z : {-1e30f, 0.f, 0.5f, 1.f, 1e30f, kNaN, kInf}) {
        for (float tol : {0.f, 1e-6f, kInf, kNaN})
            e.push_back({stepped(kSteppedLeafT, 1.f, 0.f, 0.f, z, tol, 0.3f), 1.0, "leaf on an empty texel"});
        e.push_back({sample(kSteppedReceiverT, 1.f, 0.f, 0.f, z, 0.3f), 1.0, "receiver on an empty texel"});
        e.push_back({stepped(kSteppedLeafT, 0.2f, 0.6f, 5.f, z, 1e-6f, 0.3f, false), 1.0, "leaf outside the map"});
        e.push_back({sample(kSteppedReceiverT, 0.2f, 0.6f, 5.f, z, 0.3f, false), 1.0, "receiver outside the map"});
    }
    checkAll(e, 0.0, 0.0);
}
// Counts beyond 2^24 (float sums stop growing by one) up to infinity: the front leaf stays lit, a leaf
// or receiver behind it gets exactly 0, and one more leaf never brightens across 2^24.
TEST_F(StiffShading, SteppedHugeCounts) {
    std::vector<Expect> e;
    for (float w : {16777216.f, 16777217.f, 33554432.f, 1e9f, 1e20f, 3.4e38f, kInf})
        for (float a : {0.f, 1e-6f, 0.5f, 0.999f, 1.f}) {
            e.push_back({stepped(kSteppedLeafT, 0.1f, 0.9f, w, 0.1f, 1e-6f, a), 1.0, "front leaf of a huge count"});
            e.push_back({stepped(kSteppedLeafT, 0.1f, 0.9f, w, 0.5f, 1e-6f, a), 0.0, "middle leaf"});
            e.push_back({stepped(kSteppedLeafT, 0.1f, 0.9f, w, 0.9f, 1e-6f, a), 0.0, "back leaf"});
            e.push_back({sample(kSteppedReceiverT, 0.1f, 0.9f, w, 0.95f, a), 0.0, "receiver behind"});
            e.push_back({sample(kSteppedReceiverT, 0.1f, 0.9f, w, 0.05f, a), 1.0, "receiver in front"});
        }
    checkAll(e, 0.0, 0.0);
    // Monotone across 2^24 with the fraction small enough that the light is not yet 0: alpha 0.999999.
    std::vector<StiffCase> run;
    for (int k = -8; k <= 8; ++k)
        run.push_back(stepped(kSteppedLeafT, 0.1f, 0.9f, 16777216.f + 2.f * float(k), 0.1f + 1e-6f, 1e-7f, 0.9999999f));
    const std::vector<float> r = evaluate(run);
    for (size_t i = 1; i < r.size(); ++i) {
        EXPECT_TRUE(std::isfinite(r[i]));
        EXPECT_LE(r[i], r[i - 1]) << "brighter with more leaves at step " << i;
    }
}
// Every extreme mixed: finite and in [0, 1].
TEST_F(StiffShading, SteppedExtremeGrid) {
    std::vector<StiffCase> cases;
    for (float w : {-kInf, -1.f, 0.f, 1e-45f, 0.7f, 1.f, 2.1f, 16777216.f, 1e30f, kInf, kNaN})
        for (float a : {-1.f, 0.f, 1e-6f, 0.5f, 1.f - 6e-8f, 1.f, 2.f, kNaN})
            for (float z : {-kInf, 0.f, 0.2f, 0.2f + 1e-7f, 0.4f, 0.6f, 1.f, kInf, kNaN})
                for (float tol : {0.f, 1e-6f, 0.5f, kInf, kNaN}) {
                    cases.push_back(stepped(kSteppedLeafT, 0.2f, 0.6f, w, z, tol, a));
                    cases.push_back(stepped(kSteppedLeafT, 0.4f, 0.4f, w, z, tol, a));   // one layer
                    cases.push_back(stepped(kSteppedLeafT, 0.6f, 0.2f, w, z, tol, a));   // inverted range
                    cases.push_back(sample(kSteppedReceiverT, 0.2f, 0.6f, w, z, a));
                }
    checkBounded(cases, 0.0, 1.0, "stepped grid");
}

// =============================================================================================
// Light pass
// =============================================================================================

TEST_F(StiffLight, NoFoliageRefusedWithMessage) {
    Foliage occluders = randomLeaves(5, 1, 0.1, 0.2);
    std::fill(occluders.leafIds.begin(), occluders.leafIds.end(), 0u);
    LightPassDesc desc;
    desc.geometry = occluders.desc();
    desc.geometry.leafCount = 0;
    desc.geometry.leafTransparency = nullptr;
    desc.width = desc.height = 16;
    SingleTreeLightPass* raw = nullptr;
    test::clearCanopyMessages();
    EXPECT_EQ(createLightPass(context.get(), desc, &raw), Result::InvalidArgument);
    EXPECT_EQ(raw, nullptr);
    EXPECT_TRUE(test::canopyMessageContains("foliage")) << "the message names the missing foliage";

    // A procedural tree stripped of its leaves, through buildCanopyGeometry (foliage only): empty arrays.
    scene::ProceduralTreeParams params;
    params.leafCount = 10;
    scene::Scene tree = scene::makeProceduralTree(params);
    for (scene::Primitive& p : tree.primitives)
        if (p.surface == scene::SurfaceClass::Foliage) p.surface = scene::SurfaceClass::Occluder;
    tree.leaves.clear();
    const scene::CanopyGeometry g = scene::buildCanopyGeometry(tree, false);
    desc.geometry = g.geometry();
    test::clearCanopyMessages();
    EXPECT_EQ(createLightPass(context.get(), desc, &raw), Result::InvalidArgument);
    EXPECT_EQ(raw, nullptr);
    EXPECT_FALSE(test::canopyMessages().empty()) << "refusal without a message";
}

TEST_F(StiffLight, SingleLeafFlatDepthRange) {
    Foliage f;
    f.addQuad({-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}, 0.25f);   // horizontal, light straight down
    SingleTreePassPtr pass = makePass(context.get(), f.desc(), 16, 16, {0, -1, 0});
    ASSERT_TRUE(pass);
    const std::vector<float> texels = renderMap(pass.get());
    const LightMapInfo info = lightMapInfo(pass.get());
    for (float v : info.worldToLight) EXPECT_TRUE(std::isfinite(v));
    expectSaneMap(texels);
    const Measured m = measureAgainstReference(f, info, texels);
    EXPECT_EQ(m.emptyMismatch, 0u);
    EXPECT_EQ(m.countMismatch, 0u);
    EXPECT_LT(m.maxDepthError, 1e-5);
    EXPECT_GT(m.nonEmpty, 100u);
    for (size_t i = 0; i < texels.size(); i += 4)
        if (!isEmptyTexel(&texels[i])) {
            EXPECT_EQ(texels[i], 1.f - texels[i + 1]) << "Zn == Zf for one layer";
            EXPECT_EQ(texels[i + 3], 0.75f);
        }
}

// The same random set of sub-texel to 2-texel leaves at world scales 1e-3 .. 1e4, 64x64, vs the ray reference.
class StiffLightScale : public StiffLight, public ::testing::WithParamInterface<double> {};
TEST_P(StiffLightScale, MatchesRayReference) {
    const double scale = GetParam();
    // Texel ~ 2.2 / 60 world units at scale 1: half edges 0.004 .. 0.035 = 0.1 .. 1 texel.
    const Foliage f = randomLeaves(400, 77, 0.004, 0.035, scale, {0.5, 0.25, -0.75});
    SingleTreePassPtr pass = makePass(context.get(), f.desc(), 64, 64, {0.3f, -0.8f, 0.5f});
    ASSERT_TRUE(pass);
    const std::vector<float> texels = renderMap(pass.get());
    expectSaneMap(texels);
    const Measured m = measureAgainstReference(f, lightMapInfo(pass.get()), texels);
    std::printf("STIFF light scale %g: compared %u (non-empty %u, excluded %u), empty mismatches %u, count mismatches %u, "
                "max depth error %.3g (of the range), max weight error %.3g\n",
                scale, m.compared, m.nonEmpty, m.excluded, m.emptyMismatch, m.countMismatch, m.maxDepthError, m.maxWeightError);
    EXPECT_GT(m.nonEmpty, 80u) << "sub-texel leaves: about 100 centres hit at every scale";
    EXPECT_LE(m.emptyMismatch, 0u);
    EXPECT_LE(m.countMismatch, 0u);
    EXPECT_LT(m.maxDepthError, 3e-6) << "measured <= 1.42e-6 at every scale";
    EXPECT_LT(m.maxWeightError, 2e-6);
}
std::string scaleName(const ::testing::TestParamInfo<double>& info) {
    static const char* const kNames[] = {"1em3", "1em2", "1em1", "1", "1e1", "1e2", "1e3", "1e4"};
    return kNames[info.index];
}
INSTANTIATE_TEST_SUITE_P(Scales, StiffLightScale, ::testing::Values(1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4), scaleName);

// 10^6 leaves stacked on the light rays of a tiny map: the count is exact (10^6 < 2^24). Then with
// transparency 0.9 (weight 0.1 each) the float sum's rounding is measured.
TEST_F(StiffLight, MillionLeafColumnCountIsExact) {
    constexpr uint32_t kLeaves = 1000000;
    for (float alpha : {0.f, 0.5f, 0.9f}) {
        Foliage f;
        f.positions.reserve(size_t(kLeaves) * 9);
        f.texcoords.reserve(size_t(kLeaves) * 6);
        f.leafIds.reserve(size_t(kLeaves) * 3);
        f.indices.reserve(size_t(kLeaves) * 3);
        for (uint32_t i = 0; i < kLeaves; ++i) {
            const double y = 1.0 - 2.0 * double(i) / kLeaves;   // one leaf per depth step, light along -y
            f.addTriangle({0, y, 0}, {0, y, 1}, {1, y, 0}, alpha);
        }
        SingleTreePassPtr pass = makePass(context.get(), f.desc(), 8, 8, {0, -1, 0});
        ASSERT_TRUE(pass);
        const auto start = std::chrono::steady_clock::now();
        const std::vector<float> texels = renderMap(pass.get());
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        expectSaneMap(texels);
        const LightMapInfo info = lightMapInfo(pass.get());
        const glm::dmat4 m = matrixOf(info);
        const double expected = double(kLeaves) * (1.0 - double(float(1.f - alpha) == 1.f ? 0.f : alpha));
        uint32_t inside = 0;
        double worst = 0;
        for (uint32_t ty = 0; ty < 8; ++ty)
            for (uint32_t tx = 0; tx < 8; ++tx) {
                const glm::dvec3 p = worldAt(info, tx + 0.5, ty + 0.5, 0.5);
                // Texel centre clearly inside the triangle x >= 0, z >= 0, x + z <= 1 (world, any depth).
                const double margin = 0.02;
                if (!(p.x > margin && p.z > margin && p.x + p.z < 1.0 - margin)) continue;
                ++inside;
                const float* t = &texels[4 * (ty * 8 + tx)];
                worst = std::max(worst, std::abs(double(t[3]) - double(kLeaves) * double(1.f - alpha)));
                if (alpha != 0.9f) {
                    EXPECT_EQ(double(t[3]), double(kLeaves) * double(1.f - alpha)) << "texel " << tx << "," << ty;
                }
                EXPECT_NEAR(t[0], 0.0, 1e-3) << "Zn: the first leaf";
                EXPECT_NEAR(1.0 - t[1], 1.0, 1e-3) << "Zf: the last leaf";
            }
        (void)m;
        (void)expected;
        std::printf("STIFF column of %u leaves, alpha %g: %u texels checked, max |count - exact| = %.6g (relative %.3g), "
                    "render %.2f s\n", kLeaves, alpha, inside, worst, worst / (double(kLeaves) * double(1.f - alpha)), seconds);
        EXPECT_GE(inside, 4u);
        if (alpha == 0.9f) {
            EXPECT_LT(worst / (double(kLeaves) * double(1.f - alpha)), 0.02) << "float rounding of 10^6 x 0.1";
        }
    }
}

// makeProceduralTree(leafCount = 10^6) through the light pass at 256x256 in one process. No ray
// reference at this size: the map's sum of weights times the texel area must equal the analytic
// sum over leaves of (1 - alpha) x projected area; and everything is finite and ordered.
TEST_F(StiffLight, MillionLeafProceduralTree) {
    const auto t0 = std::chrono::steady_clock::now();
    scene::ProceduralTreeParams params;
    params.leafCount = 1000000;
    const scene::Scene tree = scene::makeProceduralTree(params);
    const scene::CanopyGeometry g = scene::buildCanopyGeometry(tree, false);
    ASSERT_EQ(g.leafCount, 1000000u);
    const glm::vec3 direction = glm::normalize(glm::vec3(0.3f, -0.8f, 0.5f));
    const auto t1 = std::chrono::steady_clock::now();
    SingleTreePassPtr pass = makePass(context.get(), g.geometry(), 256, 256, direction);
    ASSERT_TRUE(pass);
    const std::vector<float> texels = renderMap(pass.get());
    const auto t2 = std::chrono::steady_clock::now();
    expectSaneMap(texels);
    const LightMapInfo info = lightMapInfo(pass.get());
    const glm::dmat4 m = matrixOf(info);
    // Texel footprint in world units from the matrix rows (orthographic).
    const double sx = glm::length(glm::dvec3(m[0][0], m[1][0], m[2][0])), sy = glm::length(glm::dvec3(m[0][1], m[1][1], m[2][1]));
    const double texelArea = (2.0 / (256.0 * sx)) * (2.0 / (256.0 * sy));
    double mapSum = 0, maxCount = 0;
    for (size_t i = 0; i < texels.size(); i += 4) {
        mapSum += texels[i + 3];
        maxCount = std::max(maxCount, double(texels[i + 3]));
    }
    const glm::dvec3 d(direction);
    double analytic = 0;
    for (size_t t = 0; t + 2 < g.indices.size(); t += 3) {
        glm::dvec3 p[3];
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = g.indices[t + k];
            p[k] = {g.positions[3 * v], g.positions[3 * v + 1], g.positions[3 * v + 2]};
        }
        const uint32_t leaf = g.leafIds[g.indices[t]];
        const double opacity = 1.0 - double(g.leafTransparency.empty() ? 0.f : g.leafTransparency[leaf - 1]);
        analytic += opacity * 0.5 * std::abs(glm::dot(glm::cross(p[1] - p[0], p[2] - p[0]), d));
    }
    const double relative = std::abs(mapSum * texelArea - analytic) / analytic;
    std::printf("STIFF procedural tree 10^6 leaves, 256x256: sum(weights) x texel area = %.6g, analytic = %.6g, relative "
                "error %.3g, max count %.1f; build %.1f s, create+render %.1f s\n",
                mapSum * texelArea, analytic, relative, maxCount, std::chrono::duration<double>(t1 - t0).count(),
                std::chrono::duration<double>(t2 - t1).count());
    EXPECT_LT(relative, 5e-3);
    EXPECT_LE(maxCount, 1e6);
    EXPECT_GT(maxCount, 10.0);
}

// Two leaves sharing an edge, their edges and diagonals passing exactly through texel centres: by the
// top-left rule every centre is counted exactly once (sum of counts = covered centres, none twice).
TEST_F(StiffLight, LeavesOnTexelCentresCountedOnce) {
    const glm::vec3 direction(0.f, -1.f, 0.f);
    Foliage anchors;
    anchors.addTriangle({-1, 1, -1}, {-0.999, 1, -1}, {-1, 1, -0.999});
    anchors.addTriangle({1, -1, 1}, {0.999, -1, 1}, {1, -1, 0.999});
    SingleTreePassPtr probe = makePass(context.get(), anchors.desc(), 64, 64, direction);
    ASSERT_TRUE(probe);
    const LightMapInfo probeInfo = lightMapInfo(probe.get());
    Foliage f = anchors;
    auto at = [&](double tx, double ty, double z) { return worldAt(probeInfo, tx, ty, z); };
    f.addQuad(at(10.5, 10.5, 0.3), at(20.5, 10.5, 0.3), at(20.5, 20.5, 0.3), at(10.5, 20.5, 0.3));
    f.addQuad(at(20.5, 10.5, 0.6), at(30.5, 10.5, 0.6), at(30.5, 20.5, 0.6), at(20.5, 20.5, 0.6));
    SingleTreePassPtr pass = makePass(context.get(), f.desc(), 64, 64, direction);
    ASSERT_TRUE(pass);
    ASSERT_EQ(std::memcmp(lightMapInfo(pass.get()).worldToLight, probeInfo.worldToLight, 64), 0)
        << "precondition: same bounds, same fit";
    const std::vector<float> texels = renderMap(pass.get());
    expectSaneMap(texels);
    double sum = 0;
    uint32_t twice = 0, sharedColumn = 0;
    for (uint32_t y = 5; y < 26; ++y)
        for (uint32_t x = 5; x < 36; ++x) {
            const float c = texels[4 * (y * 64 + x) + 3];
            sum += c;
            twice += c > 1.f;
            if (x == 20 && y >= 11 && y <= 19) sharedColumn += c == 1.f;
        }
    EXPECT_EQ(sum, 200.0) << "20 x 10 centres covered";
    EXPECT_EQ(twice, 0u) << "a centre on the shared edge counted by both leaves";
    EXPECT_EQ(sharedColumn, 9u) << "centres on the shared edge counted by exactly one leaf";
}

// Coplanar identical leaves: both are counted (additive blend), Zn == Zf, against the ray reference.
TEST_F(StiffLight, CoplanarOverlappingLeavesBothCount) {
    Foliage f = randomLeaves(30, 5, 0.1, 0.3);
    const Foliage copy = f;
    for (uint32_t l = 0; l < 10; ++l) {   // duplicate the first 10 leaves exactly
        const uint32_t* idx = &copy.indices[6 * l];
        glm::dvec3 p[4];
        for (int k = 0; k < 4; ++k) {
            const uint32_t v = idx[k == 3 ? 5 : k];
            p[k] = {copy.positions[3 * v], copy.positions[3 * v + 1], copy.positions[3 * v + 2]};
        }
        f.addQuad(p[0], p[1], p[2], p[3], 0.5f);
    }
    SingleTreePassPtr pass = makePass(context.get(), f.desc(), 64, 64, {0.3f, -0.8f, 0.5f});
    ASSERT_TRUE(pass);
    const std::vector<float> texels = renderMap(pass.get());
    const Measured m = measureAgainstReference(f, lightMapInfo(pass.get()), texels);
    EXPECT_EQ(m.emptyMismatch, 0u);
    EXPECT_EQ(m.countMismatch, 0u);
    EXPECT_LT(m.maxDepthError, 2e-6);
}

// Zero-area leaf triangles (collinear, repeated vertices) and edge-on leaves: no crash, no contribution.
TEST_F(StiffLight, DegenerateAndEdgeOnTrianglesContributeNothing) {
    Foliage f = randomLeaves(40, 9, 0.1, 0.3);
    f.addTriangle({0, 0, 0}, {0.5, 0.5, 0.5}, {1, 1, 1});           // collinear
    f.addTriangle({0.2, 0.3, 0.1}, {0.2, 0.3, 0.1}, {0.2, 0.3, 0.1}); // a point
    f.addTriangle({-0.5, 0.9, 0}, {-0.5, 0.9, 0}, {0.4, -0.2, 0.3});  // repeated vertex
    const glm::dvec3 d = glm::normalize(glm::dvec3(0.3, -0.8, 0.5));
    f.addQuad({0, 0, 0}, glm::dvec3(0.3, 0, 0), glm::dvec3(0.3, 0, 0) + 0.5 * d, 0.5 * d);   // contains the light direction
    SingleTreePassPtr pass = makePass(context.get(), f.desc(), 64, 64, glm::vec3(d));
    ASSERT_TRUE(pass);
    const std::vector<float> texels = renderMap(pass.get());
    expectSaneMap(texels);
    const Measured m = measureAgainstReference(f, lightMapInfo(pass.get()), texels);
    EXPECT_EQ(m.emptyMismatch, 0u);
    EXPECT_EQ(m.countMismatch, 0u);

    // Only degenerate foliage: accepted (bounds are finite) and the map stays empty.
    Foliage only;
    only.addTriangle({0, 0, 0}, {1, 1, 1}, {2, 2, 2});
    only.addTriangle({0, 1, 0}, {0, 1, 0}, {0, 1, 0});
    SingleTreePassPtr degenerate = makePass(context.get(), only.desc(), 16, 16, {0, -1, 0});
    ASSERT_TRUE(degenerate);
    const std::vector<float> empty = renderMap(degenerate.get());
    for (size_t i = 0; i < empty.size(); i += 4) EXPECT_TRUE(isEmptyTexel(&empty[i])) << "texel " << i / 4;
}

// Foliage that is a plane containing the light direction: the light-space window is zero wide on one
// axis (floored), the matrix finite, the map empty.
TEST_F(StiffLight, FoliagePlaneAlongTheLight) {
    Foliage f;
    for (int i = 0; i < 5; ++i) f.addQuad({i * 0.1, -1, 0}, {i * 0.1 + 0.05, -1, 0}, {i * 0.1 + 0.05, 1, 0}, {i * 0.1, 1, 0});
    SingleTreePassPtr pass = makePass(context.get(), f.desc(), 16, 16, {0, -1, 0});
    ASSERT_TRUE(pass);
    for (float v : lightMapInfo(pass.get()).worldToLight) EXPECT_TRUE(std::isfinite(v));
    const std::vector<float> texels = renderMap(pass.get());
    for (size_t i = 0; i < texels.size(); i += 4) EXPECT_TRUE(isEmptyTexel(&texels[i])) << i / 4;
}

// A stack of leaves with transparency 0, 1e-6, 0.5 and 1: weight 1 + (1 - 1e-6) + 0.5 + 0, depths include the
// fully transparent leaf; against the ray reference.
TEST_F(StiffLight, TransparencyStackWeights) {
    Foliage f;
    const float alphas[] = {0.f, 1e-6f, 0.5f, 1.f};
    for (int i = 0; i < 4; ++i) {
        const double y = 0.9 - 0.6 * i;
        f.addQuad({-1, y, -1}, {1, y, -1}, {1, y, 1}, {-1, y, 1}, alphas[i]);
    }
    SingleTreePassPtr pass = makePass(context.get(), f.desc(), 16, 16, {0, -1, 0});
    ASSERT_TRUE(pass);
    const std::vector<float> texels = renderMap(pass.get());
    const Measured m = measureAgainstReference(f, lightMapInfo(pass.get()), texels);
    EXPECT_EQ(m.countMismatch, 0u);
    EXPECT_EQ(m.emptyMismatch, 0u);
    EXPECT_LT(m.maxWeightError, 1e-6);
    EXPECT_GT(m.nonEmpty, 50u);
    const float* centre = &texels[4 * (8 * 16 + 8)];
    EXPECT_NEAR(centre[3], 1.0 + (1.0 - 1e-6) + 0.5, 1e-6);
    EXPECT_LT(centre[0], 0.01f);
    EXPECT_GT(1.f - centre[1], 0.99f) << "the alpha-1 leaf still sets Zf";
}

// LightMapFit::Foliage on degenerate sets: one flat leaf facing the light, a plane containing the
// light direction, a micro-triangle, and sub-texel leaves at world scales 1e-3 and 1e4. The
// outline's cells collapse to zero width on a flat axis: the matrix stays finite and the map matches
// the ray reference.
TEST_F(StiffLight, FoliageFitDegenerateSets) {
    Foliage flat;
    flat.addQuad({-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}, 0.25f);
    Foliage alongLight;
    for (int i = 0; i < 5; ++i) alongLight.addQuad({i * 0.1, -1, 0}, {i * 0.1 + 0.05, -1, 0}, {i * 0.1 + 0.05, 1, 0}, {i * 0.1, 1, 0});
    Foliage point;
    point.addTriangle({0.3, 0.3, 0.3}, {0.3 + 1e-6, 0.3, 0.3}, {0.3, 0.3 + 1e-6, 0.3});
    struct Case {
        const char* name;
        const Foliage* foliage;
        glm::vec3 direction;
    };
    for (const Case& c : {Case{"flat leaf", &flat, {0, -1, 0}}, Case{"flat leaf, oblique light", &flat, {0.3f, -0.8f, 0.5f}},
                          Case{"plane along the light", &alongLight, {0, -1, 0}}, Case{"point", &point, {0.2f, -1.f, 0.1f}}}) {
        SCOPED_TRACE(c.name);
        SingleTreePassPtr pass = makePass(context.get(), c.foliage->desc(), 16, 16, c.direction, LightMapFit::Foliage);
        ASSERT_TRUE(pass);
        const std::vector<float> texels = renderMap(pass.get());
        for (float v : lightMapInfo(pass.get()).worldToLight) EXPECT_TRUE(std::isfinite(v));
        expectSaneMap(texels);
        // A micro-triangle 1e-6 wide at 0.3 spans ~30 float steps of its coordinates: the fit is
        // finite and the map sane, but a 16-texel raster of it is below float resolution.
        if (c.foliage == &point) continue;
        const Measured m = measureAgainstReference(*c.foliage, lightMapInfo(pass.get()), texels);
        EXPECT_EQ(m.emptyMismatch, 0u);
        EXPECT_EQ(m.countMismatch, 0u);
        EXPECT_LT(m.maxDepthError, 1e-5);
    }
    for (double scale : {1e-3, 1e4}) {
        SCOPED_TRACE(testing::Message() << "scale " << scale);
        const Foliage f = randomLeaves(400, 77, 0.004, 0.035, scale, {0.5, 0.25, -0.75});
        SingleTreePassPtr pass = makePass(context.get(), f.desc(), 64, 64, {0.3f, -0.8f, 0.5f}, LightMapFit::Foliage);
        ASSERT_TRUE(pass);
        const std::vector<float> texels = renderMap(pass.get());
        expectSaneMap(texels);
        const Measured m = measureAgainstReference(f, lightMapInfo(pass.get()), texels);
        EXPECT_GT(m.nonEmpty, 80u);
        EXPECT_EQ(m.emptyMismatch, 0u);
        EXPECT_EQ(m.countMismatch, 0u);
        EXPECT_LT(m.maxDepthError, 3e-6);
    }
}

// Counts at the limits of each encoding (LightMapEncoding): a column of K opaque leaves stacked on the
// rays of an 8x8 map. Rg32fStencil clamps at 255 (INCREMENT_AND_CLAMP, never wraps to 0),
// Rgba16Unorm's A saturates at 255 leaves (UNORM 1.0), Rgba16f is exact up to 2048 and stops growing
// there (2048 + 1 rounds back to 2048 in half floats), Rgba32f stays exact.
TEST_F(StiffLight, EncodingCountLimits) {
    struct Expectation {
        LightMapEncoding encoding;
        uint32_t leaves;
        double count;
    };
    const Expectation cases[] = {
        {LightMapEncoding::Rg32fStencil, 254, 254.0}, {LightMapEncoding::Rg32fStencil, 255, 255.0},
        {LightMapEncoding::Rg32fStencil, 256, 255.0}, {LightMapEncoding::Rg32fStencil, 300, 255.0},
        {LightMapEncoding::Rg32fStencil, 1000, 255.0}, {LightMapEncoding::Rg16UnormStencil, 300, 255.0},
        {LightMapEncoding::Rgba16Unorm, 255, 255.0},
        {LightMapEncoding::Rgba16Unorm, 300, 255.0},  {LightMapEncoding::Rgba16f, 2048, 2048.0},
        {LightMapEncoding::Rgba16f, 3000, 2048.0},    {LightMapEncoding::Rgba32f, 3000, 3000.0},
    };
    for (const Expectation& c : cases) {
        SCOPED_TRACE(testing::Message() << "encoding " << uint32_t(c.encoding) << ", " << c.leaves << " leaves");
        Foliage f;
        for (uint32_t i = 0; i < c.leaves; ++i) {
            const double y = 1.0 - 2.0 * double(i) / c.leaves;
            f.addTriangle({0, y, 0}, {0, y, 1}, {1, y, 0}, 0.f);
        }
        SingleTreePassPtr pass = makePass(context.get(), f.desc(), 8, 8, {0, -1, 0}, LightMapFit::Bounds, c.encoding);
        ASSERT_TRUE(pass);
        const std::vector<float> texels = renderMap(pass.get());
        expectSaneMap(texels);
        const LightMapInfo info = lightMapInfo(pass.get());
        uint32_t inside = 0;
        for (uint32_t ty = 0; ty < 8; ++ty)
            for (uint32_t tx = 0; tx < 8; ++tx) {
                const glm::dvec3 p = worldAt(info, tx + 0.5, ty + 0.5, 0.5);
                if (!(p.x > 0.02 && p.z > 0.02 && p.x + p.z < 0.98)) continue;
                ++inside;
                const float* t = &texels[4 * (ty * 8 + tx)];
                EXPECT_NEAR(t[3], c.count, 1e-3) << "count at texel " << tx << "," << ty;
                EXPECT_NEAR(t[0], 0.0, 1e-3) << "Zn: the first leaf";
                EXPECT_NEAR(1.0 - t[1], 1.0, 1e-3) << "Zf: the last leaf";
            }
        EXPECT_GE(inside, 4u);
    }
}
