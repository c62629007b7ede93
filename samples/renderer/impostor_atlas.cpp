#include "impostor_atlas.h"

#include <glm/gtc/packing.hpp>

#include <cmath>
#include <memory>
#include <unordered_map>

#include "scene_renderer.h"

namespace canopy::render {

namespace {

constexpr float kTwoPi = 6.28318530718f, kHalfPi = 1.57079632679f;
// The bake camera stands this many crown radii away: its rays are within 1.2 degrees of parallel, so
// the view is nearly the orthographic one the quad assumes.
constexpr float kBakeDistanceInRadii = 50.f;

// As impostorOctDecode (impostor_common.glsl) reads it.
glm::vec2 octEncode(glm::vec3 n) {
    const float sum = std::abs(n.x) + std::abs(n.y) + std::abs(n.z);
    if (!(sum > 0.f)) return glm::vec2(0.f, 0.f);
    n /= sum;
    if (n.z >= 0.f) return glm::vec2(n.x, n.y);
    return glm::vec2((1.f - std::abs(n.y)) * (n.x >= 0.f ? 1.f : -1.f), (1.f - std::abs(n.x)) * (n.y >= 0.f ? 1.f : -1.f));
}

// Light 0 toward the light, turned about +Y by bucket b's azimuth step (the same elevation).
glm::vec3 bucketToLight(const glm::vec3& toLight, uint32_t bucket, uint32_t buckets) {
    const float elevation = std::asin(glm::clamp(toLight.y, -1.f, 1.f));
    const float azimuth = std::atan2(toLight.z, toLight.x) + kTwoPi * float(bucket) / float(buckets);
    return glm::vec3(std::cos(elevation) * std::cos(azimuth), std::sin(elevation), std::cos(elevation) * std::sin(azimuth));
}

// The settings of one of the bake's renderers: the frame's lighting, the atlas cell as the image,
// the asset alone (no LOD, one fitted light map, light 0 only), the AOVs on.
RenderSettings bakeSettings(const RenderSettings& s, const ImpostorLayout& layout, Terms terms) {
    RenderSettings b = s;
    b.width = b.height = layout.cell;
    b.fovYDegrees = 2.f * glm::degrees(std::atan(1.f / kBakeDistanceInRadii));
    b.cameraPosition.reset();
    b.cameraTarget.reset();
    const std::vector<SceneLight> lights = createdLights(s);
    b.lights.clear();
    b.lightDirection = lights.front().direction;
    b.lightColor = lights.front().color.value_or(s.lightColor);
    b.terms = terms;
    b.aovs = true;
    // Nothing of the frame's that changes the asset or the map: no LOD, impostors, wind, history or capture.
    b.lod = b.impostors = b.temporalV = b.wind = b.captureLightMap = b.reuseLightMap = false;
    b.cascades = b.timedFrames = 0;
    b.shadowDistance = 0.f;
    return b;
}

struct BakeView {
    const ImpostorLayout& layout;
    glm::vec3 center;
    float radius;
};

// What the scattered sun of one bucket is measured against (writeViewDirect).
struct ScatterBake {
    bool scatteredSun = false;  // the physical leaf with crown_scatter or crown_neighbours on
    glm::vec3 toLight{0.f}, lightColor{0.f}, leafTransmission{0.f};
};

// One frame of `renderer` looking at the crown from view v (light 0 toward `toLight`).
bool renderView(SceneRenderer& renderer, const BakeView& bake, uint32_t view, const glm::vec3& toLight, RenderedImage* image,
                std::string* error) {
    FrameParams frame;
    if (!renderer.frameFromSettings(&frame, error)) return false;
    frame.camera.position = bake.center + impostorViewDirection(view, bake.layout) * (kBakeDistanceInRadii * bake.radius);
    frame.camera.target = bake.center;
    frame.camera.up = glm::vec3(0.f, 1.f, 0.f);
    frame.camera.fovYDegrees = renderer.settings().fovYDegrees;
    frame.lightDirection = -toLight;
    frame.captureLightMap = false;
    if (!renderer.renderFrame(frame, image, nullptr, error)) return false;
    if (image->nonFiniteValues != 0) {
        *error = "the impostor bake produced " + std::to_string(image->nonFiniteValues) + " non-finite values";
        return false;
    }
    return true;
}

std::unique_ptr<SceneRenderer> bakeRenderer(host::VulkanHost& host, const scene::Scene& asset, const RenderSettings& s,
                                            const ImpostorLayout& layout, Terms terms, std::string* error) {
    std::unique_ptr<SceneRenderer> r = SceneRenderer::create(host, asset, bakeSettings(s, layout, terms), error);
    if (!r && error) *error = "impostor bake: " + *error;
    return r;
}

// The view's texels from its albedo and ambient frames (the albedo frame's AOVs: point, normal, class).
void writeViewTexels(const RenderedImage& albedo, const RenderedImage& ambient, uint32_t view, ImpostorAtlas* out) {
    const uint32_t cell = out->layout.cell;
    for (uint32_t y = 0; y < cell; ++y)
        for (uint32_t x = 0; x < cell; ++x) {
            const size_t pixel = size_t(y) * cell + x;
            const size_t t = size_t(view) * cell * cell + pixel;
            const float* p = &albedo.aov.position[4 * pixel];
            const bool covered = std::lround(p[3]) == 1;  // foliage
            const float* n = &albedo.aov.normal[4 * pixel];
            const float* a = &albedo.rgba[4 * pixel];
            const float* m = &ambient.rgba[4 * pixel];
            uint32_t* w = &out->words[6 * t];
            w[0] = glm::packHalf2x16(glm::vec2(p[0], p[1]));
            w[1] = glm::packHalf2x16(glm::vec2(p[2], covered ? 1.f : 0.f));
            w[2] = glm::packSnorm2x16(octEncode(glm::vec3(n[0], n[1], n[2])));
            w[3] = glm::packHalf2x16(glm::vec2(a[0], a[1]));
            w[4] = glm::packHalf2x16(glm::vec2(a[2], m[0]));
            w[5] = glm::packHalf2x16(glm::vec2(m[1], m[2]));
        }
}

// What the leaves' direct light had beyond V x the leaf's own response (canopyLeafDirect: V n.l on the
// lit side, T V |n.l| on the other), per unit albedo and light colour: the crown's scattered sun
// (crown_scatter, crown_neighbours) as the direct frame showed it. The direct frame's colour is
// albedo x light x (leaf + scattered) and its AOVs hold the V and the normal the shader used, so the
// difference is the scattered part to rounding (clamped at 0; 0 where albedo or light is 0).
glm::vec3 scatteredBeyondV(const RenderedImage& direct, const RenderedImage& albedo, size_t pixel, const ScatterBake& scatter,
                           float v) {
    const float* n = &direct.aov.normal[4 * pixel];
    const float c = n[0] * scatter.toLight.x + n[1] * scatter.toLight.y + n[2] * scatter.toLight.z;
    const glm::vec3 leaf = c >= 0.f ? glm::vec3(v * c) : glm::max(scatter.leafTransmission, glm::vec3(0.f)) * (v * -c);
    glm::vec3 out(0.f);
    for (int k = 0; k < 3; ++k) {
        const float unit = albedo.rgba[4 * pixel + k] * scatter.lightColor[k];
        if (unit > 1e-6f) out[k] = std::max(direct.rgba[4 * pixel + k] / unit - leaf[k], 0.f);
    }
    return out;
}

// Bucket b's V of view v's texels (the direct frame's V AOV), two halves a word, and, for the physical
// leaf, the scattered sun beyond it (one shared-exponent word a texel: rgb9e5).
void writeViewDirect(const RenderedImage& direct, const RenderedImage& albedo, const ScatterBake& scatter, uint32_t view,
                     uint32_t bucket, ImpostorAtlas* out) {
    const uint32_t cell = out->layout.cell;
    const uint64_t texels = out->layout.texels();
    const uint64_t scatteredBase = out->layout.scatteredSunWord();
    for (uint32_t y = 0; y < cell; ++y)
        for (uint32_t x = 0; x < cell; ++x) {
            const size_t pixel = size_t(y) * cell + x;
            const uint64_t index = bucket * texels + uint64_t(view) * cell * cell + pixel;
            const float v = direct.aov.v(x, y, 0);
            const uint32_t half = glm::packHalf2x16(glm::vec2(v, 0.f)) & 0xffffu;
            uint32_t& word = out->words[6 * texels + index / 2];
            word = index % 2 == 0 ? (word & 0xffff0000u) | half : (word & 0xffffu) | (half << 16);
            const bool covered = std::lround(direct.aov.position[4 * pixel + 3]) == 1;  // foliage
            if (scatter.scatteredSun && covered)
                out->words[scatteredBase + index] = glm::packF3x9_E1x5(scatteredBeyondV(direct, albedo, pixel, scatter, v));
        }
}

}  // namespace

glm::vec3 impostorViewDirection(uint32_t view, const ImpostorLayout& layout) {
    const float a = kTwoPi * float(view % layout.azimuths) / float(layout.azimuths);
    const float e = kHalfPi * float(view / layout.azimuths) / float(layout.elevations);
    return glm::vec3(std::cos(e) * std::cos(a), std::sin(e), std::cos(e) * std::sin(a));
}

scene::Scene impostorAssetScene(const scene::Scene& scene, uint32_t foliagePrimitive) {
    scene::Scene out;
    out.source = scene.source + " (impostor asset)";
    out.materials = scene.materials;
    out.textures = scene.textures;
    scene::Primitive prim = scene.primitives[foliagePrimitive];
    prim.instanceSet = -1;
    prim.world = glm::mat4(1.f);
    // Leaf ids renumbered in first-use order; each leaf keeps its triangles and transparency.
    std::unordered_map<uint32_t, uint32_t> localId;
    for (uint32_t& id : prim.leafIds) {
        if (id == 0 || id > scene.leaves.size()) continue;
        auto [it, added] = localId.emplace(id, uint32_t(localId.size()) + 1);
        if (added) {
            scene::Leaf leaf = scene.leaves[id - 1];
            leaf.primitive = 0;
            out.leaves.push_back(leaf);
        }
        id = it->second;
    }
    out.primitives.push_back(std::move(prim));
    return out;
}

bool bakeImpostorAtlas(host::VulkanHost& host, const scene::Scene& asset, const RenderSettings& settings,
                       const ImpostorLayout& layout, ImpostorAtlas* out, std::string* error) {
    glm::vec3 lo, hi;
    asset.boundsAll(&lo, &hi);
    out->layout = layout;
    out->center = 0.5f * (lo + hi);
    out->radius = std::max(0.5f * glm::length(hi - lo), 1e-3f);
    out->words.assign(size_t(layout.words()), 0u);
    const std::vector<SceneLight> lights = createdLights(settings);
    const glm::vec3 toLight = -glm::normalize(lights.front().direction);
    out->lightAzimuth = std::atan2(toLight.z, toLight.x);
    std::unique_ptr<SceneRenderer> albedo = bakeRenderer(host, asset, settings, layout, Terms::None, error);
    std::unique_ptr<SceneRenderer> ambient = albedo ? bakeRenderer(host, asset, settings, layout, Terms::Ambient, error) : nullptr;
    std::unique_ptr<SceneRenderer> direct = ambient ? bakeRenderer(host, asset, settings, layout, Terms::Direct, error) : nullptr;
    if (!direct) return false;
    const BakeView bake{layout, out->center, out->radius};
    // The bake's light colour as bakeSettings gives it; the leaves' T as the impostor shades with it.
    ScatterBake scatter{settings.leafModel == LeafModel::Physical && (settings.crownScatter || settings.crownNeighbours), toLight,
                        lights.front().color.value_or(settings.lightColor), out->leafTransmission};
    RenderedImage a, m, d;
    for (uint32_t v = 0; v < layout.views(); ++v) {
        if (!renderView(*albedo, bake, v, toLight, &a, error) || !renderView(*ambient, bake, v, toLight, &m, error)) return false;
        writeViewTexels(a, m, v, out);
        for (uint32_t b = 0; b < layout.buckets; ++b) {
            scatter.toLight = bucketToLight(toLight, b, layout.buckets);
            if (!renderView(*direct, bake, v, scatter.toLight, &d, error)) return false;
            writeViewDirect(d, a, scatter, v, b, out);
        }
    }
    return true;
}

}  // namespace canopy::render
