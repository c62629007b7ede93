#include "scene_bake.h"

#include <canopy/canopy.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

namespace canopy::render {

namespace {

void collect(MessageSeverity, const char* message, void* user) {
    auto* text = static_cast<std::string*>(user);
    if (!text->empty()) *text += "; ";
    *text += message;
}

// Bilinear alpha of one mask layer at uv (repeat addressing, texel centres at half-integers).
double maskAlpha(const scene::CanopyGeometry& g, uint32_t layer, glm::dvec2 uv) {
    const int64_t w = g.maskWidth, h = g.maskHeight;
    const uint8_t* texels = g.maskAlpha.data() + size_t(layer) * size_t(w) * size_t(h);
    const double x = uv.x * double(w) - 0.5, y = uv.y * double(h) - 0.5;
    const double fx = std::floor(x), fy = std::floor(y);
    const double tx = x - fx, ty = y - fy;
    auto at = [&](double cx, double cy) {
        const int64_t ix = ((int64_t(cx) % w) + w) % w, iy = ((int64_t(cy) % h) + h) % h;
        return double(texels[size_t(iy * w + ix)]) / 255.0;
    };
    return (1 - ty) * ((1 - tx) * at(fx, fy) + tx * at(fx + 1, fy)) + ty * ((1 - tx) * at(fx, fy + 1) + tx * at(fx + 1, fy + 1));
}

// Fraction of one triangle's area kept by the mask: k^2 equal sub-triangles, each sampled at its centroid.
std::pair<size_t, size_t> triangleCoverage(const scene::CanopyGeometry& g, uint32_t layer, glm::dvec2 t0, glm::dvec2 t1,
                                           glm::dvec2 t2) {
    constexpr int k = 12;
    const glm::dvec2 e1 = t1 - t0, e2 = t2 - t0;
    size_t kept = 0, total = 0;
    for (int i = 0; i < k; ++i)
        for (int j = 0; i + j < k; ++j)
            for (int down = 0; down < 2; ++down) {
                if (down && i + j + 1 >= k) continue;
                const double offset = down ? 2.0 / 3.0 : 1.0 / 3.0;
                const glm::dvec2 uv = t0 + ((i + offset) / k) * e1 + ((j + offset) / k) * e2;
                kept += maskAlpha(g, layer, uv) >= double(g.maskCutoff);
                ++total;
            }
    return {kept, total};
}

struct BakeDeleter {
    void operator()(Bake* b) const { destroyBake(b); }
};
struct ContextDeleter {
    void operator()(Context* c) const { destroyContext(c); }
};

}  // namespace

bool bakeSceneInPlace(host::VulkanHost& host, scene::Scene& scene, const SceneBakeSettings& settings,
                      SceneBakeStats* stats, std::string* error) {
    std::string localError;
    if (!error) error = &localError;
    SceneBakeStats localStats;
    if (!stats) stats = &localStats;
    *stats = {};
    const auto start = std::chrono::steady_clock::now();
    if (!scene.hasFoliage()) {
        *error = "the scene has no foliage to bake";
        return false;
    }
    if (settings.resolution < 16 || settings.resolution > 4096) {
        *error = "bake resolution " + std::to_string(settings.resolution) + " is out of range (16..4096)";
        return false;
    }
    if (settings.supersample < 1 || uint64_t(settings.resolution) * settings.supersample > 8192) {
        *error = "bake supersample " + std::to_string(settings.supersample) + " must be >= 1 with N * s <= 8192";
        return false;
    }
    const scene::CanopyGeometry geometry = scene::buildCanopyGeometry(scene, /*includeOccluders*/ true, settings.maskSize);
    const uint32_t leafCount = geometry.leafCount;

    std::string messages;
    Context* contextRaw = nullptr;
    if (Result r = createContext(host.contextDesc(collect, &messages), &contextRaw); r != Result::Success) {
        *error = std::string("canopy::createContext (") + resultString(r) + "): " + messages;
        return false;
    }
    std::unique_ptr<Context, ContextDeleter> context(contextRaw);
    BakeDesc desc;
    desc.geometry = geometry.geometry();
    desc.masks = geometry.masks();
    desc.resolution = settings.resolution;
    desc.supersample = settings.supersample;
    Bake* bakeRaw = nullptr;
    if (Result r = createBake(context.get(), desc, &bakeRaw); r != Result::Success) {
        *error = std::string("canopy::createBake (") + resultString(r) + "): " + messages;
        return false;
    }
    std::unique_ptr<Bake, BakeDeleter> bake(bakeRaw);
    Result recorded = Result::Success;
    if (VkResult vr = host.submitAndWait([&](VkCommandBuffer cmd) { recorded = recordBake(bake.get(), cmd); });
        vr != VK_SUCCESS || recorded != Result::Success) {
        *error = "the bake submission failed (" + std::string(resultString(recorded)) + ", VkResult " + std::to_string(vr) +
                 "): " + messages;
        return false;
    }
    std::vector<uint32_t> counts(size_t(leafCount) * 2);
    if (Result r = readBakeCounts(bake.get(), counts.data(), counts.size()); r != Result::Success) {
        *error = std::string("canopy::readBakeCounts (") + resultString(r) + "): " + messages;
        return false;
    }
    double rasterNs = 0.0, countNs = 0.0;
    if (readBakeTimings(bake.get(), &rasterNs, &countNs) == Result::Success) {
        stats->rasterMs = rasterNs * 1e-6;
        stats->countMs = countNs * 1e-6;
    }
    const BakeFraming framing = bakeFraming(bake.get());
    stats->faceSize = framing.faceSize;

    // ---- per-leaf samples from the leaf's own triangles ----
    std::vector<LeafSample> samples(leafCount);
    std::vector<glm::dvec3> leafColor(leafCount, glm::dvec3(1.0));
    for (uint32_t i = 0; i < leafCount && i < scene.leaves.size(); ++i) {
        const scene::Leaf& leaf = scene.leaves[i];
        if (leaf.primitive >= scene.primitives.size()) continue;
        const scene::Primitive& prim = scene.primitives[leaf.primitive];
        const uint32_t first = geometry.primitiveFirstVertex[leaf.primitive];
        glm::dvec3 normalSum(0.0);
        double area = 0.0, maskedArea = 0.0;
        for (uint32_t t = leaf.firstTriangle; t < leaf.firstTriangle + leaf.triangleCount; ++t) {
            if (3 * size_t(t) + 2 >= prim.indices.size()) break;
            const uint32_t a = prim.indices[3 * t], b = prim.indices[3 * t + 1], c = prim.indices[3 * t + 2];
            const glm::dvec3 cross = glm::cross(glm::dvec3(prim.positions[b] - prim.positions[a]),
                                                glm::dvec3(prim.positions[c] - prim.positions[a]));
            const double triangleArea = 0.5 * glm::length(cross);
            normalSum += cross;
            area += triangleArea;
            // The mask layer of the leaf's vertices (kNoMask: unmasked, fully covered).
            const uint32_t layer = first != kNoMask && first + a < geometry.maskLayers.size() ? geometry.maskLayers[first + a]
                                                                                             : kNoMask;
            if (layer == kNoMask || layer >= geometry.maskLayersCount || prim.texcoords.size() != prim.positions.size()) {
                maskedArea += triangleArea;
            } else {
                const auto [kept, total] = triangleCoverage(geometry, layer, prim.texcoords[a], prim.texcoords[b], prim.texcoords[c]);
                maskedArea += total ? triangleArea * double(kept) / double(total) : triangleArea;
            }
        }
        LeafSample& s = samples[i];
        s.visibleFront = counts[2 * size_t(i)];
        s.visibleBack = counts[2 * size_t(i) + 1];
        s.normal = normalSum;  // zero for a degenerate leaf: computeAmbient guards it
        s.area = area;
        s.maskCoverage = area > 0.0 ? std::clamp(maskedArea / area, 0.0, 1.0) : 1.0;
        s.transparency = std::clamp(double(leaf.transparency), 0.0, 1.0);
        if (prim.material >= 0 && size_t(prim.material) < scene.materials.size())
            leafColor[i] = glm::dvec3(glm::vec3(scene.materials[prim.material].baseColor));
    }

    // ---- Eq. 3 ----
    AmbientParams params;
    params.exponent = settings.exponent;
    params.normalisation = settings.normalisation;
    params.referenceCount = settings.referenceCount;
    // With C = C' (one material per leaf) Eq. 3 is linear in C: compute with C = 1 and scale per leaf.
    const bool perLeafColor = !settings.frontColor && !settings.backColor;
    params.frontColor = settings.frontColor.value_or(glm::dvec3(1.0));
    params.backColor = settings.backColor.value_or(params.frontColor);
    const Environment environment =
        settings.environment ? *settings.environment : Environment::constant(settings.ambientColor);
    std::vector<AmbientTerm> terms;
    if (Result r = computeAmbient(params, environment, samples, framing.texelArea, &terms, error); r != Result::Success) {
        *error = "Eq. 3 (computeAmbient) refused the bake: " + *error;
        return false;
    }

    // ---- per-vertex results ----
    for (scene::Primitive& prim : scene.primitives) {
        if (prim.surface != scene::SurfaceClass::Foliage) continue;
        const size_t n = prim.positions.size();
        prim.ambientFront.assign(n, glm::vec3(0.f));
        prim.ambientBack.assign(n, glm::vec3(0.f));
        prim.visibility.assign(n, glm::vec2(0.f));
        for (size_t v = 0; v < n && v < prim.leafIds.size(); ++v) {
            const uint32_t id = prim.leafIds[v];
            if (id == 0 || id > terms.size()) continue;
            const glm::dvec3 c = perLeafColor ? leafColor[id - 1] : glm::dvec3(1.0);
            prim.ambientFront[v] = glm::vec3(c * terms[id - 1].front);
            prim.ambientBack[v] = glm::vec3(c * terms[id - 1].back);
            prim.visibility[v] = glm::vec2(float(samples[id - 1].visibleFront), float(samples[id - 1].visibleBack));
        }
    }
    stats->leaves = leafCount;
    stats->wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return true;
}

}  // namespace canopy::render
