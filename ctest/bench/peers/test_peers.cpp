// canopy_peers' light passes and lookups (the code the tool runs) on a case with a closed-form answer:
// four large horizontal leaf layers under a light straight down. At points between the layers and
// below them, every method's value is computed here on the CPU from its paper's formula (what its
// maps hold at that texel: the layers' depths and optical depths) and compared with what the GPU
// passes + peers_eval.comp give; below all layers the opacity methods must give the exact product
// of the transparencies. Catches a wrong slice, layer or coefficient encoding, a wrong interpolation,
// a map not started empty, or a wrong depth bias.
#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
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

PeerScene stackOfLayers() {
    PeerScene s;
    s.name = "stack";
    scene::Primitive p;
    p.name = "layers";
    p.surface = scene::SurfaceClass::Foliage;
    for (double y : kLayerHeights) {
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
    const PeerScene scene = stackOfLayers();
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
