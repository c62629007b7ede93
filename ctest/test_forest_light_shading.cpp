// glsl/canopy_cascades.glsl evaluated on the GPU (ctest/glsl/cascade_eval*.comp) in every encoding:
// the sample it decodes equals the layer read back and decoded on the CPU, and both models through
// the cascades equal their single-map formulas in double (docs/lighting.md).
#include "forest_light_helpers.h"

using namespace canopy::forest_test;  // and canopy, through it

namespace {

// CPU forms of canopy_lighting.glsl's formulas (docs/lighting.md), in double, for the sample the
// shader decoded: the cascade functions must be the single-map functions on the chosen layer (and
// the next one, mixed by the blend weight).
struct DecodedSample {
    double zNear, zFar, count, zx;
};
DecodedSample decodedOf(const glm::vec4& v) { return {v.x, v.y, v.z, v.w}; }
bool emptySample(const DecodedSample& s) { return s.zNear > s.zFar && !(s.count > 0.0); }
double logOverOpacity(double alpha) { return alpha >= 1.0 ? -1.0 : std::log(alpha) / (1.0 - alpha); }
double transmittanceK(double weight, double fraction, double k) {
    if (!(weight > 0.0) || !(fraction > 0.0)) return 1.0;
    const double e = weight * std::min(fraction, 1.0) * k;
    return e > -87.0 ? std::exp(e) : 0.0;
}
double depthFraction(double z, double zn, double zf) {
    if (!(zf > zn)) return 0.0;
    const double t = (z - zn) / (zf - zn);
    return t > 0.0 ? std::min(t, 1.0) : 0.0;
}
double receiverFraction(double z, double zn, double zf) { return z >= zf ? 1.0 : !(z > zn) ? 0.0 : depthFraction(z, zn, zf); }
double smoothWhole(double k) {
    const double w = std::floor(k), f = k - w;
    return w + f * f * (3.0 - 2.0 * f);
}
// canopySteppedLeafFront with every leaf of weight o, the leaf at depth z (tolerance tol).
double steppedLeafFront(const DecodedSample& s, double z, double tol, double o) {
    if (emptySample(s) || !(s.count > 0.0) || !(z > s.zNear + tol)) return 0.0;
    const double others = std::max(s.count - o, 0.0);
    if (!(s.zFar > s.zNear) || z >= s.zFar - tol) return others;
    const double between = std::max(others - 2.0 * o, 0.0) / o * ((z - s.zNear) / (s.zFar - s.zNear));
    return std::min(o * (1.0 + smoothWhole(between)), others);
}
double steppedReceiverFront(const DecodedSample& s, double o) {
    if (emptySample(s) || !(s.count > 0.0) || !(s.zx > s.zNear)) return 0.0;
    if (!(s.zFar > s.zNear) || s.zx >= s.zFar) return s.count;
    const double between = std::max(s.count - 2.0 * o, 0.0) / o * ((s.zx - s.zNear) / (s.zFar - s.zNear));
    return std::min(o * (1.0 + smoothWhole(between)), s.count);
}
// The GLSL's canopyLightMapDepthTolerance.
double depthStepOf(LightMapEncoding e) {
    if (e == LightMapEncoding::Rgba16Unorm || e == LightMapEncoding::Rg16UnormStencil) return 1.0 / 65535.0;
    return e == LightMapEncoding::Rgba16f ? 1.0 / 2048.0 : 0.0;
}

// The sample of layer `c` at `p` decoded on the CPU from the read-back layer (as canopy_cascades.glsl
// does: count x countScale in readEncodedLayer, one-layer texels restored within two steps). False
// when p lies within 1e-3 texel of a texel edge (float and double may pick different texels).
bool cpuSample(const LightCascadesInfo& info, const std::vector<float>& layer, uint32_t c, glm::dvec3 p, DecodedSample* out) {
    const glm::dvec4 clip = matrixOf(info.cascades[c].worldToLight) * glm::dvec4(p, 1.0);
    const double tx = (clip.x * 0.5 + 0.5) * info.extent.width, ty = (clip.y * 0.5 + 0.5) * info.extent.height;
    const double fx = tx - std::floor(tx), fy = ty - std::floor(ty);
    if (std::min({fx, 1.0 - fx, fy, 1.0 - fy}) < 1e-3) return false;
    const int x = int(std::floor(tx)), y = int(std::floor(ty));
    if (x < 0 || y < 0 || x >= int(info.extent.width) || y >= int(info.extent.height)) return false;
    const float* t = &layer[4 * (size_t(y) * info.extent.width + size_t(x))];
    *out = {t[0], 1.0 - double(t[1]), t[3], clip.z};
    const double step = depthStepOf(info.encoding);
    if (out->zFar >= out->zNear && out->zFar - out->zNear <= 2.0 * step) out->zFar = out->zNear;
    return true;
}

bool nearDepth(double z, double edge) { return std::abs(z - edge) < 2e-5; }

// canopyLeafDepthAtTexelCentreOfSize: the plane through p with normal n at the centre of layer c's
// texel, and its tolerance (plus the encoding's step).
glm::dvec2 leafDepthAtTexelCentre(const LightCascadesInfo& info, uint32_t c, glm::dvec3 p, glm::dvec3 n) {
    const glm::dmat4 m = matrixOf(info.cascades[c].worldToLight);
    const glm::dvec4 clip = m * glm::dvec4(p, 1.0);
    const glm::dvec2 size(info.extent.width, info.extent.height);
    const glm::dvec2 texelPos = (glm::dvec2(clip) * 0.5 + 0.5) * size;
    const glm::dvec2 toCentre = glm::floor(texelPos) + 0.5 - texelPos;
    glm::dvec3 nc;
    for (int r = 0; r < 3; ++r) {
        const glm::dvec3 row(m[0][r], m[1][r], m[2][r]);
        nc[r] = glm::dot(row, n) / glm::dot(row, row);
    }
    const double nz = std::abs(nc.z) > 1e-20 ? nc.z : 1e-20;
    const glm::dvec2 slope = glm::clamp(-(glm::dvec2(nc) / nz) * (2.0 / size), glm::dvec2(-0.5), glm::dvec2(0.5));
    return {clip.z + glm::dot(slope, toCentre),
            2e-6 + (std::abs(slope.x) + std::abs(slope.y)) / 128.0 + depthStepOf(info.encoding)};
}

}  // namespace

// canopy_cascades.glsl in every encoding (the *Stencil forms for the stencil ones): the sample it
// decodes for the chosen cascade and the next equals the layer read back and decoded on the CPU, and
// the transmittance variant and the stepped model through the cascades equal their single-map
// formulas (CPU forms above) on those samples, mixed by the blend weight.
TEST_F(ForestLight, ShadingDecodesEveryEncodingAndBothModels) {
    const test::LeafMesh leaves = test::crownLeaves(60, 4, 1.f, 0.1f, 0.25f, true);
    test::FoliageMeshPtr mesh = makeFoliageMesh(context.get(), leaves);
    ASSERT_TRUE(mesh);
    const std::vector<Transform34> transforms = grove(5, 3.0, glm::dvec3(-6.0, 0.0, 0.0), 5);
    const CascadeCamera camera = cameraAt({0.0, 1.0, -2.0}, {0.1, 0.0, 1.0}, 24.f);
    const FoliageDraw draw = cpuDraw(mesh.get(), transforms);
    const glm::vec3 light = glm::normalize(glm::vec3(0.2f, -1.f, 0.1f));
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> ux(-7.f, 9.f), uy(0.5f, 3.5f), uz(-1.f, 13.f);
    std::vector<glm::vec4> points;
    for (int i = 0; i < 400; ++i) points.push_back(glm::vec4(ux(rng), uy(rng), uz(rng), 0.3f));
    for (int i = 0; i < 64; ++i) points.push_back(glm::vec4(-6.f + 0.25f * float(i), -1.f, 6.f, 0.3f));
    const double alpha = 0.3, o = 1.0 - alpha, k = logOverOpacity(alpha);
    // A leaf tilted against the light: its plane is extrapolated to each layer's texel centre.
    const glm::vec3 leafNormal = glm::normalize(-light + glm::vec3(0.4f, 0.f, 0.3f));
    CascadeKernels kernels;
    for (LightMapEncoding encoding : kEncodings) {
        SCOPED_TRACE(testing::Message() << "encoding " << uint32_t(encoding));
        test::LightPassPtr pass = makePass(context.get(), 64, 3, 64, encoding);
        ASSERT_TRUE(pass);
        LightPassFrame frame = directionalFrame(light, &camera, &draw, 1);
        frame.consumer = kComputeSampledConsumer;
        Result r = Result::VulkanError;
        ASSERT_EQ(test::testHost()->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPassFrame(pass.get(), cmd, frame); }),
                  VK_SUCCESS);
        ASSERT_EQ(r, Result::Success);
        const LightCascadesInfo info = lightCascadesInfo(pass.get());
        const auto layers = readLayers(pass.get());
        const auto plain = evaluateCascades(kernels, info, points, CascadeEval::Transmittance);
        const auto stepped = evaluateCascades(kernels, info, points, CascadeEval::Stepped, leafNormal);
        const auto firsts = evaluateCascades(kernels, info, points, CascadeEval::FirstSample);
        const auto nexts = evaluateCascades(kernels, info, points, CascadeEval::NextSample);
        uint32_t compared = 0, shadowed = 0;
        for (size_t i = 0; i < points.size(); ++i) {
            const int c = int(plain[i].x);
            const float blend = plain[i].y;
            EXPECT_EQ(int(stepped[i].x), c);
            if (c < 0) continue;
            const DecodedSample first = decodedOf(firsts[i]), next = decodedOf(nexts[i]);
            DecodedSample cpuFirst, cpuNext;
            const bool nextLayer = blend > 0.f;
            if (!cpuSample(info, layers[c], uint32_t(c), glm::dvec3(points[i]), &cpuFirst) ||
                (nextLayer && !cpuSample(info, layers[c + 1], uint32_t(c + 1), glm::dvec3(points[i]), &cpuNext)))
                continue;
            if (!nextLayer) cpuNext = cpuFirst;
            for (auto [gpu, cpu] : {std::pair{first, cpuFirst}, std::pair{next, cpuNext}}) {
                EXPECT_NEAR(gpu.zNear, cpu.zNear, 1e-6) << "point " << i;
                EXPECT_NEAR(gpu.zFar, cpu.zFar, 1e-6) << "point " << i;
                EXPECT_NEAR(gpu.count, cpu.count, 1e-5 * (1.0 + cpu.count)) << "point " << i;
                EXPECT_NEAR(gpu.zx, cpu.zx, 1e-5) << "point " << i;
            }
            const glm::dvec2 leafDepth[2] = {leafDepthAtTexelCentre(info, uint32_t(c), glm::dvec3(points[i]), glm::dvec3(leafNormal)),
                                             leafDepthAtTexelCentre(info, uint32_t(nextLayer ? c + 1 : c), glm::dvec3(points[i]),
                                                                    glm::dvec3(leafNormal))};
            bool discontinuity = false;
            for (int j = 0; j < 2; ++j) {
                const DecodedSample& s = j == 0 ? first : next;
                const double z = leafDepth[j].x, t = leafDepth[j].y;
                discontinuity = discontinuity || nearDepth(s.zx, s.zNear) || nearDepth(s.zx, s.zFar) || nearDepth(z, s.zNear + t) ||
                                nearDepth(z, s.zFar - t);
            }
            if (discontinuity) continue;
            ++compared;
            auto blended = [&](auto f) { return (1.0 - blend) * f(first, leafDepth[0]) + blend * f(next, leafDepth[1]); };
            const double leafT = blended([&](const DecodedSample& s, glm::dvec2) {
                return emptySample(s) ? 1.0 : transmittanceK(s.count, depthFraction(s.zx, s.zNear, s.zFar), k);
            });
            const double receiverV = blended([&](const DecodedSample& s, glm::dvec2) {
                return emptySample(s) ? 1.0 : transmittanceK(s.count, receiverFraction(s.zx, s.zNear, s.zFar), k);
            });
            const double steppedT = blended(
                [&](const DecodedSample& s, glm::dvec2 z) { return transmittanceK(steppedLeafFront(s, z.x, z.y, o), 1.0, k); });
            const double steppedV =
                blended([&](const DecodedSample& s, glm::dvec2) { return transmittanceK(steppedReceiverFront(s, o), 1.0, k); });
            EXPECT_NEAR(plain[i].z, leafT, 1e-4) << "transmittance, point " << i;
            EXPECT_NEAR(plain[i].w, receiverV, 1e-4) << "receiver, point " << i;
            EXPECT_NEAR(stepped[i].z, steppedT, 1e-4) << "stepped leaf, point " << i;
            EXPECT_NEAR(stepped[i].w, steppedV, 1e-4) << "stepped receiver, point " << i;
            if (steppedV < 0.9) ++shadowed;
        }
        std::printf("encoding %u: %u points compared, %u shadowed under the stepped model\n", uint32_t(encoding), compared, shadowed);
        EXPECT_GT(compared, 250u);
        EXPECT_GT(shadowed, 30u) << "points inside and under the crowns are shadowed";
    }
}
