// canopy_forest_rings: the foliage V error by distance from the camera on the embedded forest seen toward
// its edge (issue 24 item 3), LOD off and on, against the same tree standing alone near the camera.
//
// The forest (scene::makeProceduralForest, `canopy render --forest K`) is rendered through the sample
// renderer with AOVs, the camera --height metres up and --outside metres outside the forest's edge,
// looking at the forest's middle on the ground. From every --stride-th foliage pixel's P a ray goes to
// the light through the whole forest (every leaf, LOD or not: ctest/aov_reference.h); per ring of
// distance from the camera (0-20, 20-40, 40-60, 60-120, >120 m) it prints the foliage MAE of V and the
// mean V of the frame and of the exact cast:
//   forest_ring lod=off|on from=A to=B pixels=N mae=.. mean_v=.. mean_exact=..
// then the lone tree (the forest's first asset, alone on a ground, 12 m from the camera, its fitted map):
//   forest_ring_tree lod=off|on pixels=N mae=.. mean_v=.. mean_exact=..
// and per LOD setting the worst ring against the goals (MAE within 1.5x the tree's + 0.01, mean within 0.02):
//   forest_ring_goal lod=.. worst_mae_ratio=.. worst_mean_gap=..
// With --buckets K1,K2,.. also the per-asset self-shadow study (bucketStudy below), per ring:
//   forest_self_study lod=.. buckets=K lookup=nearest|blended|leaf from=A pixels=N mae=.. mean_v=.. mean_exact=..
//                     mean_others=.. others_shadowed=.. wood_skipped=..
// Options: --trees K (2500) --leaves N (1000) --size WxH (960x540) --map M (1024) --stride S (2)
//          --lod off|on|both (both) --height H (40) --outside D (30) --look-in L (60: the camera looks at the ground L m inside the edge)
//          --buckets K,.. --light x,y,z (the renderer's default sun) --model paper|transmittance|stepped
//          --self-maps on|off (on) --self-buckets K (128) --self-size S (512) --self-blend on|off (off): the renderer's self-shadow maps;
//          --lod-light shading|full (shading): LOD in the light pass; --impostors PX (0: off): with LOD, the far tier;
//          --impostor-buckets B (8): its atlas' light buckets.
#include <canopy/scene.h>

#include <CLI/CLI.hpp>

#include <glm/glm.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "aov_reference.h"
#include "bench_common.h"
#include "renderer_figures.h"
#include "scene_renderer.h"

using namespace canopy;

namespace {

struct Options {
    uint32_t trees = 2500, leaves = 1000, width = 960, height = 540, map = 1024, stride = 2;
    std::string lod = "both", model = "stepped", size = "960x540";
    float cameraHeight = 40.f, outside = 30.f, lookIn = 60.f;
    std::vector<float> light;       // --light x,y,z: the way the sun travels (empty: the renderer's default)
    std::vector<uint32_t> buckets;  // --buckets: the per-asset self-shadow study's bucket counts (none: no study)
    std::string selfMaps = "on";    // --self-maps on|off: RenderSettings::selfShadowMaps
    std::string lodLight = "shading";  // --lod-light shading|full: RenderSettings::lodLightFullDetail
    uint32_t selfBuckets = 128, selfSize = 512;  // --self-buckets, --self-size
    std::string selfBlend = "off";  // --self-blend on|off: RenderSettings::selfShadowBlend
    float impostors = 0.f;          // --impostors PX: with LOD, the far tier below PX pixels (0: off)
    uint32_t impostorBuckets = 8;   // --impostor-buckets B: RenderSettings::impostorLightBuckets
};

bool parseArgs(int argc, char** argv, Options* o) {
    CLI::App app{"canopy_forest_rings: foliage V error by distance ring on the embedded forest seen toward its edge"};
    app.add_option("--trees", o->trees, "trees in the embedded forest")->check(CLI::Range(1u, 100000u));
    app.add_option("--leaves", o->leaves, "leaves of the first tree asset")->check(CLI::Range(1u, 100000u));
    app.add_option("--size", o->size, "image WxH");
    app.add_option("--map", o->map, "light map size per cascade")->check(CLI::Range(16u, 8192u));
    app.add_option("--stride", o->stride, "ray-cast every S-th pixel in x and y")->check(CLI::Range(1u, 64u));
    app.add_option("--lod", o->lod, "level of detail")->check(CLI::IsMember({"off", "on", "both"}));
    app.add_option("--model", o->model, "self-shadowing model")->check(CLI::IsMember({"paper", "transmittance", "stepped"}));
    app.add_option("--height", o->cameraHeight, "camera height (m)")->check(CLI::Range(0.5f, 1000.f));
    app.add_option("--outside", o->outside, "camera distance outside the forest's edge (m)")->check(CLI::Range(0.f, 10000.f));
    app.add_option("--look-in", o->lookIn, "the camera looks at the ground this far inside the edge (m)")->check(CLI::Range(0.f, 100000.f));
    app.add_option("--light", o->light, "the way the sun travels, x,y,z (downwards)")->delimiter(',')->expected(3);
    app.add_option("--buckets", o->buckets, "self-shadow study: light-direction bucket counts, e.g. 8,16,32")
        ->delimiter(',')
        ->check(CLI::Range(1u, 4096u));
    app.add_option("--lod-light", o->lodLight, "LOD in the light pass: the shading level or every leaf")
        ->check(CLI::IsMember({"shading", "full"}));
    app.add_option("--impostors", o->impostors, "with LOD, trees below this many pixels across as impostors (0: off)")
        ->check(CLI::Range(0.f, 100000.f));
    app.add_option("--impostor-buckets", o->impostorBuckets, "the far tier's light buckets per atlas")->check(CLI::Range(1u, 256u));
    app.add_option("--self-maps", o->selfMaps, "per-asset self-shadow maps in the renderer")->check(CLI::IsMember({"on", "off"}));
    app.add_option("--self-buckets", o->selfBuckets, "self-shadow maps: azimuth buckets")->check(CLI::Range(1u, 256u));
    app.add_option("--self-size", o->selfSize, "self-shadow maps: map size")->check(CLI::Range(8u, 8192u));
    app.add_option("--self-blend", o->selfBlend, "self-shadow maps: the two nearest buckets blended (on) or the nearest (off)")
        ->check(CLI::IsMember({"on", "off"}));
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return false;
    }
    if (!o->light.empty() && !(o->light[1] < 0.f && std::isfinite(o->light[0]) && std::isfinite(o->light[2]))) {
        std::fprintf(stderr, "canopy_forest_rings: error: --light must be finite and point down (y < 0)\n");
        return false;
    }
    if (std::sscanf(o->size.c_str(), "%ux%u", &o->width, &o->height) != 2 || o->width < 8 || o->height < 8 || o->width > 4096 ||
        o->height > 4096) {
        std::fprintf(stderr, "canopy_forest_rings: error: --size %s is not WxH with 8..4096 each\n", o->size.c_str());
        return false;
    }
    return true;
}

render::Model modelOf(const std::string& name) {
    return name == "paper" ? render::Model::Paper : name == "transmittance" ? render::Model::Transmittance : render::Model::Stepped;
}

constexpr std::array<float, 6> kRingEdges = {0.f, 20.f, 40.f, 60.f, 120.f, 1e30f};
constexpr size_t kRings = kRingEdges.size() - 1;

// The ring of a distance from the camera (the last one past every edge).
size_t ringOf(float distance) {
    size_t ring = 0;
    while (ring + 1 < kRings && !(distance < kRingEdges[ring + 1])) ++ring;
    return ring;
}

struct Accumulated {
    size_t pixels = 0;
    double error = 0.0, rendered = 0.0, exact = 0.0;
    void add(double v, double e) { ++pixels, error += std::abs(v - e), rendered += v, exact += e; }
    double mae() const { return pixels ? error / double(pixels) : 0.0; }
    double meanV() const { return pixels ? rendered / double(pixels) : 0.0; }
    double meanExact() const { return pixels ? exact / double(pixels) : 0.0; }
};

// Every stride-th foliage pixel of the frame against the exact cast, in the ring of its distance from `eye`.
std::array<Accumulated, kRings> ringErrors(const render::RenderedImage& img, const reference::LightCasters& casters,
                                           const glm::dvec3& light, const glm::vec3& eye, uint32_t stride, size_t* nonFinite) {
    std::array<Accumulated, kRings> rings{};
    const test::AovPlanes planes = bench::aovPlanesOf(img.aov);
    for (uint32_t y = 0; y < planes.height; y += stride)
        for (uint32_t x = 0; x < planes.width; x += stride) {
            const size_t i = size_t(y) * planes.width + x;
            const glm::vec4& pc = planes.positionClass[i];
            if (std::lround(pc.w) != 1) continue;
            const double v = planes.v[i];
            if (!std::isfinite(v)) {
                ++*nonFinite;
                continue;
            }
            rings[ringOf(glm::distance(glm::vec3(pc), eye))].add(v, casters.transmittance(glm::dvec3(pc), light, 1e-3));
        }
    return rings;
}

// ---- the per-asset self-shadow study (--buckets) ----
// What a self-shadow map per asset and light-direction bucket could reach at best: the exact V split
// exactly into the own tree's part and the others' (each leaf belongs to one tree, so V = V_own x
// V_others), the own part cast in the asset's object space along the bucket's direction instead of the
// light's (the nearest of K azimuths about the object's up axis at the light's elevation, or the two
// nearest blended linearly), the others' part kept exact. Its MAE against the exact is the error the
// bucketing alone adds, with maps as sharp as the ray cast.
struct Placed {
    uint32_t asset;
    glm::dmat4 objectToWorld, worldToObject;
};

std::vector<Placed> placements(const scene::Scene& forest) {
    std::vector<Placed> out;
    for (size_t a = 0; a < forest.instanceSets.size(); ++a)
        for (const glm::mat4& m : forest.instanceSets[a].transforms) out.push_back({uint32_t(a), glm::dmat4(m), glm::inverse(glm::dmat4(m))});
    return out;
}

// The forest with asset `a` alone, once, at the origin (object space).
scene::Scene assetAlone(const scene::Scene& forest, size_t a) {
    scene::Scene s = forest;
    for (size_t k = 0; k < s.instanceSets.size(); ++k) s.instanceSets[k].transforms = k == a ? std::vector<glm::mat4>{glm::mat4(1.f)} : std::vector<glm::mat4>{};
    return s;
}

// The tree whose trunk is nearest to p on the ground (crowns 6 m apart, 2.6 m in radius: its own).
const Placed& ownerOf(const std::vector<Placed>& trees, const glm::dvec3& p) {
    size_t best = 0;
    double bestDistance = 1e300;
    for (size_t i = 0; i < trees.size(); ++i) {
        const glm::dvec3 t(trees[i].objectToWorld[3]);
        const double d = (t.x - p.x) * (t.x - p.x) + (t.z - p.z) * (t.z - p.z);
        if (d < bestDistance) bestDistance = d, best = i;
    }
    return trees[best];
}

// The own tree's V at the object-space point along `objectLight` turned to bucket azimuths: the nearest
// of `buckets`, or the two nearest blended by angle.
double bucketedOwnV(const reference::LightCasters& asset, const glm::dvec3& objectPoint, const glm::dvec3& objectLight, uint32_t buckets,
                    bool blended) {
    const double kTau = 6.283185307179586, step = kTau / double(buckets);
    const double azimuth = std::atan2(objectLight.z, objectLight.x), horizontal = std::hypot(objectLight.x, objectLight.z);
    const double at = azimuth / step, lower = std::floor(at), w = at - lower;
    const auto along = [&](double k) {
        const glm::dvec3 d(horizontal * std::cos(k * step), objectLight.y, horizontal * std::sin(k * step));
        return asset.transmittance(objectPoint, d, 1e-3);
    };
    if (!blended) return along(std::round(at));
    return (1.0 - w) * along(lower) + w * along(lower + 1.0);
}

// The asset's own leaves in object space, as the study reads them: its casters and each leaf's centre
// (the mean of its vertices).
struct AssetAlone {
    std::unique_ptr<reference::LightCasters> casters;
    std::vector<glm::dvec3> leafCentres;
};

AssetAlone assetAloneOf(const scene::Scene& forest, size_t a) {
    AssetAlone out{test::castersOf(assetAlone(forest, a)), {}};
    std::vector<glm::dvec4> sums(forest.leaves.size(), glm::dvec4(0.0));
    for (const scene::Primitive& p : forest.primitives)
        if (p.instanceSet == int(a))
            for (size_t v = 0; v < p.leafIds.size() && v < p.positions.size(); ++v)
                if (p.leafIds[v] > 0 && p.leafIds[v] <= sums.size()) sums[p.leafIds[v] - 1] += glm::dvec4(glm::dvec3(p.positions[v]), 1.0);
    for (const glm::dvec4& sum : sums)
        if (sum.w > 0.0) out.leafCentres.push_back(glm::dvec3(sum) / sum.w);
    return out;
}

glm::dvec3 nearestOf(const std::vector<glm::dvec3>& points, const glm::dvec3& p) {
    glm::dvec3 best = p;
    double bestDistance = 1e300;
    for (const glm::dvec3& q : points)
        if (const double d = glm::dot(q - p, q - p); d < bestDistance) bestDistance = d, best = q;
    return best;
}

// One foliage pixel of the study: its point and the light in its tree's object space, the exact V and
// the own tree's exact part.
struct StudyPixel {
    const AssetAlone* asset;
    glm::dvec3 objectPoint, objectLight, leafCentre;
    double exact, ownExact;
    size_t ring;
};

std::vector<StudyPixel> studyPixels(const render::RenderedImage& img, const std::vector<Placed>& trees, const std::vector<AssetAlone>& assets,
                                    const reference::LightCasters& forestCasters, const glm::dvec3& light, const glm::vec3& eye,
                                    uint32_t stride, size_t* wood) {
    std::vector<StudyPixel> out;
    const test::AovPlanes planes = bench::aovPlanesOf(img.aov);
    for (uint32_t y = 0; y < planes.height; y += stride)
        for (uint32_t x = 0; x < planes.width; x += stride) {
            const glm::vec4& pc = planes.positionClass[size_t(y) * planes.width + x];
            if (std::lround(pc.w) != 1) continue;
            const glm::dvec3 p(pc);
            const Placed& own = ownerOf(trees, p);
            StudyPixel s{&assets[own.asset], glm::dvec3(own.worldToObject * glm::dvec4(p, 1.0)),
                         glm::normalize(glm::dvec3(own.worldToObject * glm::dvec4(light, 0.0))), {}, 0.0, 0.0,
                         ringOf(glm::distance(glm::vec3(pc), eye))};
            s.ownExact = s.asset->casters->transmittance(s.objectPoint, s.objectLight, 1e-3);
            if (!(s.ownExact > 1e-9)) {  // wood on the ray: the others' part is not known from the split
                ++*wood;
                continue;
            }
            s.exact = forestCasters.transmittance(p, light, 1e-3);
            s.leafCentre = nearestOf(s.asset->leafCentres, s.objectPoint);
            out.push_back(s);
        }
    return out;
}

// Lookups: "nearest" (the nearest bucket at the pixel's point), "blended" (the two nearest, by angle),
// "leaf" (the nearest bucket at the centre of the pixel's leaf: one value per leaf and bucket).
void bucketStudy(const char* lodName, const render::RenderedImage& img, const scene::Scene& forest, const reference::LightCasters& forestCasters,
                 const glm::dvec3& light, const glm::vec3& eye, const Options& o) {
    const std::vector<Placed> trees = placements(forest);
    std::vector<AssetAlone> assets;
    for (size_t a = 0; a < forest.instanceSets.size(); ++a) assets.push_back(assetAloneOf(forest, a));
    size_t wood = 0;
    const std::vector<StudyPixel> pixels = studyPixels(img, trees, assets, forestCasters, light, eye, o.stride, &wood);
    for (const uint32_t k : o.buckets)
        for (const char* lookup : {"nearest", "blended", "leaf"}) {
            std::array<Accumulated, kRings> rings{}, others{};  // others: V_others, its share below 0.99 in the rendered slot
            for (const StudyPixel& s : pixels) {
                const bool atLeaf = lookup[0] == 'l';
                const double own = bucketedOwnV(*s.asset->casters, atLeaf ? s.leafCentre : s.objectPoint, s.objectLight, k, lookup[0] == 'b');
                rings[s.ring].add(own * (s.exact / s.ownExact), s.exact);
                others[s.ring].add(s.exact / s.ownExact < 0.99 ? 1.0 : 0.0, s.exact / s.ownExact);
            }
            for (size_t r = 0; r < kRings; ++r)
                if (rings[r].pixels)
                    std::printf("forest_self_study lod=%s buckets=%u lookup=%s from=%g pixels=%zu mae=%.4f mean_v=%.4f mean_exact=%.4f "
                                "mean_others=%.4f others_shadowed=%.3f wood_skipped=%zu\n",
                                lodName, k, lookup, double(kRingEdges[r]), rings[r].pixels, rings[r].mae(), rings[r].meanV(),
                                rings[r].meanExact(), others[r].meanExact(), others[r].meanV(), wood);
            std::fflush(stdout);
        }
}

render::RenderSettings settingsFor(const Options& o, bool lod, const glm::vec3& eye, const glm::vec3& target) {
    // The paper's leaf, direct only (V against the ray cast of the leaf transparency; the physical
    // leaf, the renderer's default, passes no light straight: docs/lighting.md "The leaf").
    render::RenderSettings s = bench::vAgainstRayCastSettings(o.width, o.height, o.map);
    s.model = modelOf(o.model);
    s.aovs = true;
    s.lod = lod;
    s.lodLightFullDetail = o.lodLight == "full";
    s.impostors = lod && o.impostors > 0.f;
    if (s.impostors) s.impostorPixels = o.impostors;
    s.impostorLightBuckets = o.impostorBuckets;
    s.selfShadowMaps = o.selfMaps == "on";
    s.selfShadowBuckets = o.selfBuckets;
    s.selfShadowMapSize = o.selfSize;
    s.selfShadowBlend = o.selfBlend == "on";
    s.cameraPosition = eye;
    s.cameraTarget = target;
    if (!o.light.empty()) s.lightDirection = glm::normalize(glm::vec3(o.light[0], o.light[1], o.light[2]));
    return s;
}

// The forest's reach from its middle on the ground: the farthest trunk, plus a crown.
float forestRadius(const scene::Scene& forest) {
    float reach = 0.f;
    for (const scene::InstanceSet& set : forest.instanceSets)
        for (const glm::mat4& m : set.transforms) reach = std::max(reach, glm::length(glm::vec2(m[3].x, m[3].z)));
    return reach;
}

bool lodRun(host::VulkanHost& host, const Options& o, bool lod, const scene::Scene& forest, const reference::LightCasters& forestCasters,
            const scene::Scene& tree, const reference::LightCasters& treeCasters, std::string* error) {
    const char* lodName = lod ? "on" : "off";
    const float radius = forestRadius(forest);
    const glm::vec3 eye(0.f, o.cameraHeight, radius + o.outside), target(0.f, 0.f, radius - o.lookIn);
    const render::RenderSettings forestSettings = settingsFor(o, lod, eye, target);
    render::RenderedImage img;
    render::RenderStats stats;
    if (!render::renderScene(host, forest, forestSettings, &img, &stats, error)) return false;
    const glm::dvec3 light(forestSettings.lightDirection);
    size_t nonFinite = img.nonFiniteValues;
    const std::array<Accumulated, kRings> rings = ringErrors(img, forestCasters, light, eye, o.stride, &nonFinite);
    if (!o.buckets.empty()) bucketStudy(lodName, img, forest, forestCasters, light, eye, o);

    // The same tree alone, near the camera: 12 m away, 5 m up, looking at its crown.
    const glm::vec3 treeEye(7.f, 6.f, 9.f), treeTarget(0.f, 3.f, 0.f);
    render::RenderedImage treeImg;
    if (!render::renderScene(host, tree, settingsFor(o, lod, treeEye, treeTarget), &treeImg, nullptr, error)) return false;
    nonFinite += treeImg.nonFiniteValues;
    Accumulated alone;
    for (const Accumulated& a : ringErrors(treeImg, treeCasters, light, treeEye, o.stride, &nonFinite)) {
        alone.pixels += a.pixels, alone.error += a.error, alone.rendered += a.rendered, alone.exact += a.exact;
    }
    double worstRatio = 0.0, worstGap = 0.0;
    for (size_t r = 0; r < kRings; ++r) {
        const Accumulated& a = rings[r];
        std::printf("forest_ring lod=%s from=%g to=%s pixels=%zu mae=%.4f mean_v=%.4f mean_exact=%.4f\n", lodName, double(kRingEdges[r]),
                    r + 1 < kRings ? std::to_string(int(kRingEdges[r + 1])).c_str() : "inf", a.pixels, a.mae(), a.meanV(), a.meanExact());
        if (a.pixels == 0) continue;
        worstRatio = std::max(worstRatio, a.mae() / (1.5 * alone.mae() + 0.01));
        worstGap = std::max(worstGap, std::abs(a.meanV() - a.meanExact()));
    }
    std::printf("forest_ring_tree lod=%s pixels=%zu mae=%.4f mean_v=%.4f mean_exact=%.4f\n", lodName, alone.pixels, alone.mae(),
                alone.meanV(), alone.meanExact());
    // worst_mae_ratio: a ring's MAE over the goal's bound (1.5x the tree's + 0.01): <= 1 meets it.
    std::printf("forest_ring_goal lod=%s worst_mae_ratio=%.3f worst_mean_gap=%.4f non_finite=%zu\n", lodName, worstRatio, worstGap,
                nonFinite);
    std::fflush(stdout);
    return true;
}

bool run(host::VulkanHost& host, const Options& o, std::string* error) {
    scene::ProceduralForestParams params;
    params.treeCount = o.trees;
    params.tree.leafCount = o.leaves;
    const scene::Scene forest = scene::makeProceduralForest(params);
    scene::ProceduralTreeParams treeParams = params.tree;  // the forest's first asset (seed + 0), on a ground
    treeParams.seed = params.seed;
    treeParams.ground = true;
    const scene::Scene tree = scene::makeProceduralTree(treeParams);
    const auto forestCasters = test::castersOf(forest), treeCasters = test::castersOf(tree);
    std::printf("forest_rings_scene trees=%u leaves=%u radius=%.1f size=%ux%u map=%u stride=%u model=%s camera_height=%g outside=%g "
                "self_maps=%s self_buckets=%u self_size=%u impostors=%g self_blend=%s impostor_buckets=%u\n",
                o.trees, o.leaves, double(forestRadius(forest)), o.width, o.height, o.map, o.stride, o.model.c_str(),
                double(o.cameraHeight), double(o.outside), o.selfMaps.c_str(), o.selfBuckets, o.selfSize, double(o.impostors), o.selfBlend.c_str(), o.impostorBuckets);
    for (const bool lod : {false, true})
        if ((o.lod == "both" || o.lod == (lod ? "on" : "off")) && !lodRun(host, o, lod, forest, *forestCasters, tree, *treeCasters, error))
            return false;
    return true;
}

}  // namespace

int main(int argc, char** argv) { return bench::runTool<Options>("canopy_forest_rings", argc, argv, parseArgs, run); }
