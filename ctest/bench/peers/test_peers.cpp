// canopy_peers' light passes and lookups (the code the tool runs) on a case with a closed-form answer:
// four large horizontal leaf layers under a light straight down. At points between the layers and
// below them, every method's value is computed here on the CPU from its paper's formula (what its
// maps hold at that texel: the layers' depths and optical depths) and compared with what the GPU
// passes + peers_eval.comp give; below all layers the opacity methods must give the exact product
// of the transparencies. Catches a wrong slice, layer or coefficient encoding, a wrong interpolation,
// a map not started empty, or a wrong depth bias. The moment and hashed shadow maps (issue 27) are
// checked on the leaf stacks the issue names (one leaf, two leaves, a dense slab) against the exact
// product of the transparencies in front (and, for the moments, against their reconstruction done here).
#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "peer_gpu.h"
#include "peer_scene.h"
#include "test_host.h"

using namespace canopy;
using namespace canopy::peers;

namespace {

constexpr float kAlpha = 0.3f;                            // the layers' transparency (the default)
constexpr double kLayerHeights[] = {2.5, 2.0, 1.5, 1.0};  // nearest to the light first
constexpr double kTwoPi = 6.283185307179586;

// Horizontal square leaves (half side 2 m) at `heights`, transparency kAlpha each.
PeerScene stackOfLayers(const std::vector<double>& heights) {
    PeerScene s;
    s.name = "stack";
    scene::Primitive p;
    p.name = "layers";
    p.surface = scene::SurfaceClass::Foliage;
    for (double y : heights) {
        const uint32_t base = uint32_t(p.positions.size());
        for (const auto& c : {glm::vec2(-2, -2), glm::vec2(2, -2), glm::vec2(2, 2), glm::vec2(-2, 2)})
            p.positions.push_back(glm::vec3(c.x, float(y), c.y));
        p.texcoords.insert(p.texcoords.end(), {{0, 0}, {1, 0}, {1, 1}, {0, 1}});
        p.indices.insert(p.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
    s.scene.primitives.push_back(p);
    scene::splitLeaves(s.scene);
    for (scene::Leaf& l : s.scene.leaves) l.transparency = kAlpha;
    s.foliage = scene::buildCanopyGeometry(s.scene, false);
    s.sceneAlpha = kAlpha;
    return s;
}

double depthOf(const float m[16], const glm::dvec3& p) { return m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]; }

// ---- each method's formula on the CPU (the layers' depths z_l, optical depth tau each) ----
double tauOf() { return -std::log(double(kAlpha)); }

double slicesT(const std::vector<double>& layers, double z, uint32_t slices) {
    auto slice = [&](int k) {
        if (k < 0) return 0.0;
        double sum = 0;
        for (double zl : layers) sum += zl <= double(k + 1) / slices ? tauOf() : 0.0;
        return sum;
    };
    const double s = std::clamp(z, 0.0, 1.0) * slices;
    const int k = int(std::min(std::floor(s), double(slices) - 1));
    return std::exp(-(slice(k - 1) + (slice(k) - slice(k - 1)) * std::clamp(s - k, 0.0, 1.0)));
}

double deepT(const std::vector<double>& layers, double z, double layerSize) {
    const double z0 = layers.front();
    double cum[3] = {0, 0, 0};
    for (double zl : layers)
        for (int k = 0; k < 3; ++k) cum[k] += (k == 2 || (zl - z0) / layerSize <= k + 1) ? tauOf() : 0.0;
    const double t = (z - z0) / layerSize;
    const double tau = t <= 0 ? 0 : t < 1 ? cum[0] * t : t < 2 ? cum[0] + (cum[1] - cum[0]) * (t - 1)
                                 : t < 3 ? cum[1] + (cum[2] - cum[1]) * (t - 2) : cum[2];
    return std::exp(-tau);
}

double fourierT(const std::vector<double>& layers, double z) {
    const double d = std::clamp(z, 0.0, 1.0);
    double tau = 0;
    for (double zl : layers) {
        tau += tauOf() * d;  // a0 / 2 * d with a0 = 2 sum(tau)
        for (int k = 1; k <= 3; ++k) {
            const double w = kTwoPi * k, a = 2 * tauOf() * std::cos(w * zl), b = 2 * tauOf() * std::sin(w * zl);
            tau += (a * std::sin(w * d) + b * (1 - std::cos(w * d))) / w;
        }
    }
    return std::exp(-std::max(tau, 0.0));
}

// The stepped model at a receiver: none in front before Zn, all behind Zf, between the front leaf
// plus the others spread evenly, pulled towards whole leaves (smoothstep of the fraction).
double canopySteppedReceiverT(const std::vector<double>& layers, double z) {
    const double zn = layers.front(), zf = layers.back(), o = 1.0 - kAlpha, w = layers.size() * o;
    double front = 0.0;
    if (z >= zf) {
        front = w;
    } else if (z > zn) {
        const double k = (w - 2.0 * o) / o * (z - zn) / (zf - zn), whole = std::floor(k), f = k - whole;
        front = std::min(o * (1.0 + whole + f * f * (3.0 - 2.0 * f)), w);
    }
    return std::exp(front * std::log(double(kAlpha)) / o);
}

double canopyReceiverT(const std::vector<double>& layers, double z) {
    const double zn = layers.front(), zf = layers.back();
    const double f = z >= zf ? 1.0 : z <= zn ? 0.0 : (z - zn) / (zf - zn);
    const double w = layers.size() * (1.0 - kAlpha);
    return std::exp(w * f * std::log(double(kAlpha)) / (1.0 - kAlpha));
}

}  // namespace

TEST(PeerPasses, StackOfLayersMatchesEachMethodsFormula) {
    CANOPY_REQUIRE_DEVICE();
    host::VulkanHost& host = *test::testHost();
    test::ContextPtr context = test::makeContext();
    const PeerScene scene = stackOfLayers({std::begin(kLayerHeights), std::end(kLayerHeights)});
    ASSERT_EQ(scene.foliage.leafCount, 4u);

    // Receivers (no own leaf) at one spot: above, between the layers (in each of the deep opacity
    // maps' layers, 0.2 of the depth range = 30 cm each here) and below them all.
    std::vector<SamplePoint> points;
    for (double y : {3.0, 2.45, 2.4, 2.25, 2.1, 1.75, 1.25, 0.5})
        points.push_back({glm::dvec3(0.1037, y, -0.0713), PointKind::Ground, 0, 0, kAlpha});
    const double exactBelowAll = std::pow(double(kAlpha), 4.0);

    PeerOptions options;
    options.firstSize = 256;     // texels of 1.7 cm
    options.deepLayerSize = 0.2f;  // the layers fall into different deep-opacity layers
    const std::vector<MethodSpec>& methods = allMethods();
    PeerPasses passes(host, context.get(), scene, methods, options);
    ASSERT_TRUE(passes.ok());
    ASSERT_TRUE(passes.setLight(glm::dvec3(0, -1, 0)));
    PeerEvaluator evaluator(host, points, 256, kAlpha);

    std::vector<double> layers;
    for (double y : kLayerHeights) layers.push_back(depthOf(passes.worldToLight(), glm::dvec3(0, y, 0)));
    const double layerSize = passes.lookupParams().deepLayerSize;

    for (const MethodSpec& m : methods) {
        SCOPED_TRACE(m.name);
        // Twice: a map that is not started empty would hold both passes' sums.
        ASSERT_GE(passes.render(m), 0.0);
        ASSERT_GE(passes.render(m), 0.0);
        std::vector<float> values;
        ASSERT_TRUE(evaluator.evaluate(m, passes, true, &values));
        ASSERT_EQ(values.size(), points.size());
        for (size_t i = 0; i < points.size(); ++i) {
            SCOPED_TRACE("point at y = " + std::to_string(points[i].position.y));
            const double z = depthOf(passes.worldToLight(), points[i].position);
            double expected = 0;
            switch (m.technique) {
                case Technique::DepthPcf:  // binary: lit unless a layer lies more than the bias in front
                    expected = z - passes.lookupParams().depthBias <= layers.front() ? 1.0 : 0.0;
                    break;
                case Technique::OpacitySlices: expected = slicesT(layers, z, m.parameter); break;
                case Technique::DeepOpacity: expected = deepT(layers, z, layerSize); break;
                case Technique::Fourier: expected = fourierT(layers, z); break;
                case Technique::Canopy:
                    if (m.parameter == 1) continue;  // Eq. 4 is not a transmittance
                    expected = m.parameter == 2 ? canopySteppedReceiverT(layers, z) : canopyReceiverT(layers, z);
                    break;
                default: continue;
            }
            // RGBA16F sums of tau ~1.2 per layer: a few 1e-3 in optical depth.
            EXPECT_NEAR(values[i], expected, 0.01);
            // Behind every layer the opacity methods and Canopy hold the exact product.
            if (i + 1 == points.size() && m.technique != Technique::DepthPcf) {
                EXPECT_NEAR(values[i], exactBelowAll, 0.002);
            }
        }
    }
}

namespace {

// The leaf stacks of issue 27: one leaf, two leaves at known depths, a dense slab (ten leaves 10 cm
// apart). Test points are receivers on the light's axis side, between the leaves and below them.
struct LeafStack {
    const char* name;
    std::vector<double> heights;  // nearest to the light first
    std::vector<double> probes;   // heights of the test points
};
std::vector<LeafStack> leafStacks() {
    std::vector<double> slab;
    for (int k = 0; k < 10; ++k) slab.push_back(2.5 - 0.1 * k);
    return {{"one leaf", {2.0}, {2.6, 1.5}},
            {"two leaves", {2.5, 1.5}, {2.8, 2.0, 1.0}},
            {"dense slab", slab, {2.7, 2.25, 2.05, 1.75, 1.2}}};
}

// The exact transmittance below `y`: the product of the transparencies of the leaves above it.
double exactBelow(const std::vector<double>& heights, double y) {
    double t = 1.0;
    for (double h : heights) t *= h > y ? double(kAlpha) : 1.0;
    return t;
}

// Moment shadow maps on the CPU, in double, from the papers' equations: the moments of the stack's
// absorbance at depth z (Peters et al. 2016), the Hamburger 4MSM (Peters & Klein 2015, Algorithm 2)
// with the moment bias 3e-5 towards 0.5, the fraction in front between the bounds (Muenstermann et
// al. 2018: lower bound + overestimation x the weight at z), and T = exp(-b0 G). Written apart from the
// shader: Cramer's rule for the Hankel system, and the bounds by the CDF of the three-atom
// distribution (weights from its moments by solving the Vandermonde system) instead of closed forms.
double momentsT(const std::vector<double>& layers, double z, double overestimation) {
    const double b0 = tauOf() * double(layers.size());
    double b[4] = {0, 0, 0, 0};
    for (double zl : layers)
        for (int j = 0; j < 4; ++j) b[j] += tauOf() * std::pow(zl, j + 1) / b0;
    for (double& v : b) v = (1 - 3.0e-5) * v + 3.0e-5 * 0.5;
    const double zf = z;  // not clamped to [0, 1], as in peers.glsl
    auto det = [](const double m[3][3]) {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    // Solves M x = rhs by Cramer's rule.
    auto solve = [&det](const double M[3][3], const double rhs[3], double x[3]) {
        for (int col = 0; col < 3; ++col) {
            double m[3][3];
            for (int r = 0; r < 3; ++r)
                for (int k = 0; k < 3; ++k) m[r][k] = k == col ? rhs[r] : M[r][k];
            x[col] = det(m) / det(M);
        }
    };
    // B = [[1, b1, b2], [b1, b2, b3], [b2, b3, b4]], B c = (1, zf, zf^2).
    const double B[3][3] = {{1, b[0], b[1]}, {b[0], b[1], b[2]}, {b[1], b[2], b[3]}}, rhs[3] = {1, zf, zf * zf};
    double c[3];
    solve(B, rhs, c);
    const double disc = std::sqrt(std::max(c[1] * c[1] - 4 * c[2] * c[0], 0.0));
    const double support[3] = {zf, std::min((-c[1] - disc) / (2 * c[2]), (-c[1] + disc) / (2 * c[2])),
                               std::max((-c[1] - disc) / (2 * c[2]), (-c[1] + disc) / (2 * c[2]))};
    // The atoms' weights w reproduce (1, b1, b2): sum_i w_i support_i^k = b_k, k = 0, 1, 2.
    const double V[3][3] = {{1, 1, 1}, {support[0], support[1], support[2]},
                            {support[0] * support[0], support[1] * support[1], support[2] * support[2]}},
                 moments[3] = {1, b[0], b[1]};
    double w[3];
    solve(V, moments, w);
    double lower = 0;
    for (int i = 1; i < 3; ++i) lower += support[i] < zf ? w[i] : 0.0;
    return std::exp(-b0 * std::clamp(lower + overestimation * w[0], 0.0, 1.0));
}

const MethodSpec& methodNamed(const char* name) {
    for (const MethodSpec& m : allMethods())
        if (std::string(m.name) == name) return m;
    throw std::runtime_error(std::string("no method ") + name);
}

}  // namespace

TEST(PeerPasses, MomentShadowMapsOnLeafStacks) {
    CANOPY_REQUIRE_DEVICE();
    host::VulkanHost& host = *test::testHost();
    test::ContextPtr context = test::makeContext();
    const MethodSpec& lowerBound = methodNamed("moment_shadow_maps_4");
    const MethodSpec& interpolated = methodNamed("moment_shadow_maps_4_interp");
    const std::vector<MethodSpec> methods = {methodNamed("canopy_stepped"), lowerBound, interpolated};
    for (const LeafStack& stack : leafStacks()) {
        SCOPED_TRACE(stack.name);
        const PeerScene scene = stackOfLayers(stack.heights);
        std::vector<SamplePoint> points;
        for (double y : stack.probes) points.push_back({glm::dvec3(0.1037, y, -0.0713), PointKind::Ground, 0, 0, kAlpha});
        PeerOptions options;
        options.firstSize = 128;
        PeerPasses passes(host, context.get(), scene, methods, options);
        ASSERT_TRUE(passes.ok());
        ASSERT_TRUE(passes.setLight(glm::dvec3(0, -1, 0)));
        PeerEvaluator evaluator(host, points, 64, kAlpha);
        ASSERT_EQ(passes.lookupParams().momentOverestimation, 0.25f);  // Münstermann et al.'s weight, the default
        std::vector<double> layers;
        for (double y : stack.heights) layers.push_back(depthOf(passes.worldToLight(), glm::dvec3(0, y, 0)));
        std::vector<float> values[2];
        for (int row = 0; row < 2; ++row) {
            const MethodSpec& m = row == 0 ? lowerBound : interpolated;
            // Twice: a map that is not started empty would hold both passes' moments.
            ASSERT_GE(passes.render(m), 0.0);
            ASSERT_GE(passes.render(m), 0.0);
            ASSERT_TRUE(evaluator.evaluate(m, passes, true, &values[row]));
        }
        for (size_t i = 0; i < points.size(); ++i) {
            const double y = points[i].position.y, exact = exactBelow(stack.heights, y);
            const double z = depthOf(passes.worldToLight(), points[i].position);
            SCOPED_TRACE("point at y = " + std::to_string(y) + ", exact " + std::to_string(exact));
            // The reconstruction (32-bit moments on the GPU, double here).
            EXPECT_NEAR(values[0][i], momentsT(layers, z, 0.0), 0.01);
            EXPECT_NEAR(values[1][i], momentsT(layers, z, 0.25), 0.01);
            // With one or two leaves four moments pin the answer down (up to the bias), and the weight
            // of the reconstruction at a point off the leaves is 0: the overestimation changes nothing.
            // Below the whole slab both rows are exact too.
            const bool inFront = y > stack.heights.front(), behind = y < stack.heights.back();
            if (stack.heights.size() <= 2 || behind) {
                EXPECT_NEAR(values[0][i], exact, 0.01);
                EXPECT_NEAR(values[1][i], exact, 0.01);
            } else if (inFront) {
                // In front of the slab the lower bound is exact (1); the overestimation's cost: the
                // weight at the point is not 0 (0.036 here), a quarter of it darkens the point to 0.90.
                EXPECT_NEAR(values[0][i], exact, 0.01);
                EXPECT_LT(values[1][i], 0.95);
            } else {
                // Inside the slab the lower bound leaks light (0.61 behind three leaves, exact 0.027);
                // counting a quarter of the weight at the point moves it towards the exact answer.
                EXPECT_GT(values[0][i], exact);
                EXPECT_LT(std::abs(values[1][i] - exact), std::abs(values[0][i] - exact));
            }
        }
    }
}

// The hashed shadow map is random per texel: its mean over many points far apart (each 3x3 PCF
// footprint its own texels) must be the exact transmittance, and the temporal row's mean over its
// window of seeds must stay there while its spread about the exact answer shrinks.
TEST(PeerPasses, HashedShadowMapsOnLeafStacks) {
    CANOPY_REQUIRE_DEVICE();
    host::VulkanHost& host = *test::testHost();
    test::ContextPtr context = test::makeContext();
    const MethodSpec& hashed = methodNamed("hashed_shadow_map");
    const MethodSpec& temporal = methodNamed("hashed_shadow_map_temporal");
    const std::vector<MethodSpec> methods = {methodNamed("canopy_stepped"), hashed, temporal};
    for (const LeafStack& stack : leafStacks()) {
        SCOPED_TRACE(stack.name);
        const PeerScene scene = stackOfLayers(stack.heights);
        PeerOptions options;
        options.firstSize = 256;  // texels of 1.6 cm; the points below are 15 cm (9 texels) apart
        PeerPasses passes(host, context.get(), scene, methods, options);
        ASSERT_TRUE(passes.ok());
        ASSERT_TRUE(passes.setLight(glm::dvec3(0, -1, 0)));
        for (double y : stack.probes) {
            const double exact = exactBelow(stack.heights, y);
            SCOPED_TRACE("points at y = " + std::to_string(y) + ", exact " + std::to_string(exact));
            std::vector<SamplePoint> points;
            for (int i = 0; i < 24; ++i)
                for (int k = 0; k < 24; ++k)
                    points.push_back({glm::dvec3(-1.72 + 0.15 * i, y, -1.71 + 0.15 * k), PointKind::Ground, 0, 0, kAlpha});
            PeerEvaluator evaluator(host, points, 1024, kAlpha);
            std::vector<float> single, mean;
            ASSERT_GE(passes.render(hashed), 0.0);
            ASSERT_TRUE(evaluator.evaluate(hashed, passes, true, &single));
            TemporalWindow window;
            for (uint32_t f = 0; f < temporal.parameter; ++f) ASSERT_TRUE(window.frame(passes, evaluator, temporal, f, true, &mean));
            double singleMean = 0, temporalMean = 0, singleSpread = 0, temporalSpread = 0;
            for (size_t i = 0; i < points.size(); ++i) {
                singleMean += single[i] / double(points.size());
                temporalMean += mean[i] / double(points.size());
                singleSpread += (single[i] - exact) * (single[i] - exact) / double(points.size());
                temporalSpread += (mean[i] - exact) * (mean[i] - exact) / double(points.size());
            }
            // 576 points of ~9 texels each: the mean's standard error is ~0.01 at transmittance 0.3.
            EXPECT_NEAR(singleMean, exact, 0.03);
            EXPECT_NEAR(temporalMean, exact, 0.02);
            // Eight independent seeds: the spread shrinks by ~sqrt(8) where there is any (0 < T < 1).
            if (exact > 0.01 && exact < 0.99) {
                EXPECT_LT(std::sqrt(temporalSpread), 0.6 * std::sqrt(singleSpread));
            }
        }
    }
}
