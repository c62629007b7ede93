// canopy_forest_figures: the forest figures of `canopy report` (issue 13), on the embedded forest
// (scene::makeProceduralForest, the scene of `canopy render --forest K`) through the sample renderer.
//
//   1. V against the exact ray cast: each frame's AOVs (RenderSettings::aovs) against
//      ctest/aov_reference.h from every pixel's P, for the forest and for the single default tree,
//      from a ground-level camera and from above; foliage and receiver MAE over the whole picture and,
//      for the ground views, over the pixels near the camera (P within --near metres):
//        forest_v_error scene=forest|tree view=ground|above foliage_pixels=.. foliage_mae=.. receiver_pixels=..
//                       receiver_mae=.. shadowed_receiver_pixels=.. shadowed_receiver_mae=.. near_foliage_pixels=..
//                       near_foliage_mae=.. near_receiver_pixels=.. near_receiver_mae=.. near_shadowed_receiver_mae=..
//        forest_v_error_vs_tree view=.. foliage=.. shadowed_receiver=.. receiver=..
//            (the forest's MAE, near the camera on the ground view, over the tree's; "shadowed": receivers
//            where the cast or the frame has V < 0.99, the open ground left out)
//   2. Geometry bytes against the instance count (the renderer's and Canopy's resources, created for
//      100 and 10,000 instances, less the per-instance records and the maps):
//        forest_memory instances=N geometry_bytes=.. instance_bytes=.. map_bytes=..
//        forest_geometry_bytes_growth_100x_instances: R
//   3. The frame against a cascaded shadow map with the same cascades and map size (an alpha-tested
//      depth-only caster pass per cascade, culled per cascade, one 3x3 PCF tap set; also one tap):
//        forest_frame config=canopy|shadowmap_pcf|shadowmap_one_tap light_pass_ms= depth_pass_ms= main_pass_ms= frame_ms=
//        forest_frame_vs_cascaded_shadowmap_frame: R        (against PCF; _one_tap: against one tap)
//   4. (--only bake, not in the default run) what one bake per tree asset loses (docs/bake.md): a
//      dense stand of 16 trees 3 m apart (--bake-spacing D) baked per asset (at the whole bake's texel size, and at the
//      renderer's 256) against the flattened stand baked whole at --bake-face (2048: a leaf ~17
//      texels wide); per leaf of every instance, its ambient (luminance of A front + back) alone and
//      together; the same for one tree alone, the comparison's noise floor:
//        forest_bake stand=dense|single_tree trees=.. spacing=.. leaves=.. whole_face=.. whole_texel=.. leaf=..
//                    per_asset_face=.. per_asset_texel=.. whole_raster_ms=.. per_asset_raster_ms=..
//        forest_bake_loss stand=.. per_asset=matched|default_256 leaves=.. loss=.. median_drop=.. p95_drop=..
//                         darker_10pct=.. lighter_10pct=..
// Options: --trees K (100) --leaves N (4000) --size WxH (480x320) --map M (1024) --reps R (5) --frames F (3)
//          --near D (15) --only v|memory|frame|bake --bake-face N (2048) --bake-spacing D (3)
//          --model paper|transmittance|stepped (the renderer's default) --quick. A measurement tool: the smoke test checks the form of its lines only.
#include <canopy/scene.h>

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "aov_reference.h"
#include "bench_common.h"
#include "renderer_figures.h"
#include "scene_bake.h"
#include "scene_renderer.h"

using namespace canopy;

namespace {

struct Options {
    uint32_t trees = 100, leaves = 4000, map = 1024, reps = 5, frames = 3;
    bench::ImageSize size{480, 320};
    float near = 15.f;
    uint32_t memorySmall = 100, memoryLarge = 10000;
    std::string only;  // "v", "memory" or "frame": that part alone
    bool occluderShadows = false;  // V: also the trunks' depth map (the exact cast has opaque wood)
    float shadowDistance = 0.f;    // RenderSettings::shadowDistance (0: the renderer's choice)
    uint32_t bakeFace = 2048;      // --only bake: the whole forest's bake resolution
    float bakeSpacing = 3.f;       // --only bake: metres between the stand's trees
    render::Model model = render::RenderSettings{}.model;  // --model: the renderer's default unless given
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"the report's forest figures: V against the ray cast, geometry bytes against the instance count, the "
                 "frame against a cascaded shadow map",
                 "canopy_forest_figures"};
    // First: CLI11 stores the options in the order they are added, so any option given beside --quick wins.
    app.add_flag_callback("--quick", [o] {
        o->trees = 25, o->leaves = 500, o->size = {160, 120}, o->map = 256, o->reps = 2, o->frames = 1;
        o->memorySmall = 10, o->memoryLarge = 1000;
    }, "a small forest and few repetitions (the smoke test)");
    const uint32_t most = 0xFFFFFFFFu;
    bench::addUint(app, "--trees", &o->trees, 1, most, "trees of the forest");
    bench::addUint(app, "--leaves", &o->leaves, 0, most, "leaves per tree");
    bench::addUint(app, "--map", &o->map, 16, most, "light-map size");
    bench::addUint(app, "--reps", &o->reps, 0, most, "timed repetitions");
    bench::addUint(app, "--frames", &o->frames, 0, most, "timed frames per repetition");
    bench::addUint(app, "--bake-face", &o->bakeFace, 16, 4096, "--only bake: the whole forest's bake resolution");
    bench::addFloat(app, "--near", &o->near, -1e30f, 1e30f, "the near band of the V figures, m");
    bench::addFloat(app, "--bake-spacing", &o->bakeSpacing, 1e-6f, 1e6f, "--only bake: metres between the stand's trees");
    bench::addFloat(app, "--shadow-distance", &o->shadowDistance, -1e30f, 1e30f, "RenderSettings::shadowDistance (0: the renderer's)");
    bench::addImageSize(app, "--size", &o->size, "the frames' image");
    app.add_option("--only", o->only, "that part alone")->check(CLI::IsMember({"v", "memory", "frame", "bake"}));
    bench::addChoice<render::Model>(
        app, "--model", &o->model,
        {{"paper", render::Model::Paper}, {"transmittance", render::Model::Transmittance}, {"stepped", render::Model::Stepped}},
        "the self-shadowing model (default: the renderer's)");
    app.add_flag("--occluder-shadows", o->occluderShadows, "V: also the trunks' depth map (the exact cast has opaque wood)");
    return bench::parseCommandLine(app, argc, argv);
}

struct View {
    const char* name;
    glm::vec3 position, target;
    bool near;  // also the near-camera figures
};

render::RenderSettings settingsFor(const Options& o, const View& v) {
    render::RenderSettings s = bench::vAgainstRayCastSettings(o.size.width, o.size.height, o.map);
    s.model = o.model;
    s.aovs = true;
    s.occluderShadows = o.occluderShadows;
    s.shadowDistance = o.shadowDistance;
    s.cameraPosition = v.position;
    s.cameraTarget = v.target;
    return s;
}

struct VError {
    test::AovError all, near;
    double nearReceiverTexel = 0.0;  // mean texel (world units) of the layers the near shadowed receivers read
};

// The layer a point reads: the first whose window holds it, two texels inside the edge (as
// canopy_cascades.glsl chooses; the blend band left aside); -1 outside all.
int layerHolding(const std::vector<render::FeatureReport::MapLayer>& layers, const glm::vec3& p, uint32_t mapSize) {
    for (size_t c = 0; c < layers.size(); ++c) {
        const glm::vec4 clip = glm::make_mat4(layers[c].worldToLight) * glm::vec4(p, 1.f);
        if (std::max(std::abs(clip.x), std::abs(clip.y)) < 1.f - 4.f / float(mapSize)) return int(c);
    }
    return -1;
}

// The shadowed receivers near the camera, by distance from it: where their error lies and which
// texels they read (docs/forest.md, "Receivers near the camera").
double printReceiverRings(const render::RenderedImage& img, const render::RenderStats& stats, const reference::LightCasters& casters,
                          const glm::dvec3& light, const char* sceneName, const View& v, const Options& o) {
    const float edges[4] = {0.f, 6.f, 10.f, 15.f};
    struct Ring {
        double pixels = 0, error = 0, tooLight = 0, tooDark = 0, texel = 0;
    } rings[3];
    const std::vector<render::FeatureReport::MapLayer>& layers = stats.features.firstLightLayers;
    for (uint32_t y = 0; y < img.aov.height; ++y)
        for (uint32_t x = 0; x < img.aov.width; ++x) {
            const size_t i = size_t(y) * img.aov.width + x;
            const glm::vec3 p(img.aov.position[4 * i], img.aov.position[4 * i + 1], img.aov.position[4 * i + 2]);
            const float d = glm::distance(p, v.position);
            if (std::lround(img.aov.position[4 * i + 3]) != 3 || !(d < edges[3])) continue;
            const double rendered = img.aov.v(x, y, 0), exact = casters.transmittance(glm::dvec3(p), light, 1e-3);
            if (!(rendered < 0.99 || exact < 0.99)) continue;
            Ring& r = rings[d < edges[1] ? 0 : d < edges[2] ? 1 : 2];
            const int layer = layerHolding(layers, p, o.map);
            r.pixels += 1;
            r.error += std::abs(rendered - exact);
            (rendered > exact ? r.tooLight : r.tooDark) += std::abs(rendered - exact);
            r.texel += layer < 0 ? 0.0 : layers[size_t(layer)].texelSize;
        }
    double pixels = 0, texel = 0;
    for (int k = 0; k < 3; ++k) {
        const Ring& r = rings[k];
        const double n = std::max(r.pixels, 1.0);
        std::printf("forest_receiver_ring scene=%s view=%s from=%g to=%g pixels=%.0f mae=%.4f too_light=%.4f too_dark=%.4f "
                    "mean_texel_cm=%.2f\n",
                    sceneName, v.name, edges[k], edges[k + 1], r.pixels, r.error / n, r.tooLight / n, r.tooDark / n, 100.0 * r.texel / n);
        pixels += r.pixels;
        texel += r.texel;
    }
    std::printf("forest_map_layers scene=%s view=%s map=%u layers=%zu", sceneName, v.name, o.map, layers.size());
    for (size_t c = 0; c < layers.size(); ++c)
        std::printf(" split%zu=%.2f texel%zu_cm=%.2f", c, layers[c].splitDistance, c, 100.0 * layers[c].texelSize);
    std::printf("\n");
    return pixels > 0 ? texel / pixels : 0.0;
}

bool measureV(host::VulkanHost& host, const Options& o, const scene::Scene& s, const reference::LightCasters& casters,
              const char* sceneName, const View& v, VError* out, std::string* error) {
    const render::RenderSettings settings = settingsFor(o, v);
    render::RenderedImage img;
    render::RenderStats stats;
    if (!render::renderScene(host, s, settings, &img, &stats, error)) return false;
    const glm::dvec3 light(settings.lightDirection);
    out->all = test::aovError(bench::aovPlanesOf(img.aov), casters, light, 1e-3);
    out->near = test::aovError(bench::aovPlanesOf(img.aov, 0, &v.position, o.near), casters, light, 1e-3);
    std::printf("forest_v_error scene=%s view=%s foliage_pixels=%zu foliage_mae=%.4f receiver_pixels=%zu receiver_mae=%.4f "
                "shadowed_receiver_pixels=%zu shadowed_receiver_mae=%.4f near_foliage_pixels=%zu near_foliage_mae=%.4f "
                "near_receiver_pixels=%zu near_receiver_mae=%.4f near_shadowed_receiver_mae=%.4f non_finite=%zu\n",
                sceneName, v.name, out->all.foliage.pixels, out->all.foliage.meanAbsolute, out->all.receiver.pixels,
                out->all.receiver.meanAbsolute, out->all.receiverShadowed.pixels, out->all.receiverShadowed.meanAbsolute,
                out->near.foliage.pixels, out->near.foliage.meanAbsolute, out->near.receiver.pixels,
                out->near.receiver.meanAbsolute, out->near.receiverShadowed.meanAbsolute, img.nonFiniteValues);
    if (v.near) out->nearReceiverTexel = printReceiverRings(img, stats, casters, light, sceneName, v, o);
    std::fflush(stdout);
    return true;
}

// The single tree again, its fitted map sized so that its texel is the mean texel the forest's near
// shadowed receivers read: what the forest does to the estimate at equal resolution, apart from
// what the cascades' coarser texels do (docs/forest.md, "Receivers near the camera").
bool texelMatched(host::VulkanHost& host, const Options& o, const scene::Scene& tree, const reference::LightCasters& casters,
                  const View& view, const VError& forestError, const VError& treeError, std::string* error) {
    if (!(forestError.nearReceiverTexel > 0.0) || !(treeError.nearReceiverTexel > 0.0)) return true;
    Options matched = o;
    matched.map = uint32_t(std::clamp(std::lround(o.map * treeError.nearReceiverTexel / forestError.nearReceiverTexel), 16l, 8192l));
    VError t;
    if (!measureV(host, matched, tree, casters, "tree_texel_matched", view, &t, error)) return false;
    const test::AovError& fe = forestError.near;
    std::printf("forest_v_error_vs_tree_texel_matched view=%s tree_map=%u tree_texel_cm=%.2f forest_near_texel_cm=%.2f foliage=%.3f "
                "shadowed_receiver=%.3f\n",
                view.name, matched.map, 100.0 * t.nearReceiverTexel, 100.0 * forestError.nearReceiverTexel,
                fe.foliage.meanAbsolute / t.all.foliage.meanAbsolute, fe.receiverShadowed.meanAbsolute / t.all.receiverShadowed.meanAbsolute);
    return true;
}

bool vErrors(host::VulkanHost& host, const Options& o, std::string* error) {
    const scene::Scene trees = bench::embeddedForest(o.trees, o.leaves);
    scene::ProceduralTreeParams params;
    params.leafCount = o.leaves;
    const scene::Scene tree = scene::makeProceduralTree(params);
    const auto forestCasters = test::castersOf(trees), treeCasters = test::castersOf(tree);
    // Ground level: eye height between four trees, looking across the forest / at the tree from 9 m.
    // Above: 37 degrees down, the forest's middle / the tree framed alike.
    const View forestViews[2] = {{"ground", {3.f, 1.7f, 3.f}, {-7.f, 3.f, -14.f}, true},
                                 {"above", {25.f, 35.f, 40.f}, {0.f, 0.f, 0.f}, false}};
    const View treeViews[2] = {{"ground", {6.f, 1.7f, 7.f}, {0.f, 3.5f, 0.f}, true}, {"above", {7.f, 10.f, 11.f}, {0.f, 3.f, 0.f}, false}};
    for (int k = 0; k < 2; ++k) {
        VError f, t;
        if (!measureV(host, o, trees, *forestCasters, "forest", forestViews[k], &f, error) ||
            !measureV(host, o, tree, *treeCasters, "tree", treeViews[k], &t, error))
            return false;
        // Near the camera on the ground; the whole picture from above (nothing is near there).
        // Receivers compared where light is lost: the open ground (both 1) would favour the lone tree.
        const test::AovError& fe = forestViews[k].near ? f.near : f.all;
        std::printf("forest_v_error_vs_tree view=%s foliage=%.3f shadowed_receiver=%.3f receiver=%.3f\n", forestViews[k].name,
                    fe.foliage.meanAbsolute / t.all.foliage.meanAbsolute,
                    fe.receiverShadowed.meanAbsolute / t.all.receiverShadowed.meanAbsolute,
                    fe.receiver.meanAbsolute / t.all.receiver.meanAbsolute);
        if (forestViews[k].near && !texelMatched(host, o, tree, *treeCasters, treeViews[k], f, t, error)) return false;
    }
    return true;
}

bool isPerInstance(const std::string& name) {
    return name == "renderer.instances" || name == "renderer.shadow_instances" || name == "canopy.light_pass.instance_ring";
}
bool isMap(const std::string& name) {
    return name.find("light_map") != std::string::npos || name.find("shadow_map") != std::string::npos;
}

bool geometryBytes(host::VulkanHost& host, const Options& o, std::string* error) {
    double bytes[2] = {};
    const uint32_t counts[2] = {o.memorySmall, o.memoryLarge};
    for (int k = 0; k < 2; ++k) {
        render::RenderSettings s;
        s.width = s.height = 16;
        s.lightMapSize = o.map;
        std::unique_ptr<render::SceneRenderer> r = render::SceneRenderer::create(host, bench::embeddedForest(counts[k], 500), s, error);
        if (!r) return false;
        uint64_t geometry = 0, instances = 0, maps = 0;
        for (const render::ResourceUse& u : r->featureReport().resources)
            (isPerInstance(u.name) ? instances : isMap(u.name) ? maps : geometry) += u.bytes;
        bytes[k] = double(geometry);
        std::printf("forest_memory instances=%u geometry_bytes=%llu instance_bytes=%llu map_bytes=%llu\n", counts[k],
                    (unsigned long long)geometry, (unsigned long long)instances, (unsigned long long)maps);
    }
    std::printf("forest_geometry_bytes_growth_100x_instances: %.3f\n", bytes[1] / bytes[0]);
    std::fflush(stdout);
    return true;
}

bool frameTimes(host::VulkanHost& host, const Options& o, std::string* error) {
    const scene::Scene trees = bench::embeddedForest(o.trees, o.leaves);
    const View ground{"ground", {3.f, 1.7f, 3.f}, {-7.f, 3.f, -14.f}, true};
    struct Config {
        const char* name;
        render::Lighting lighting;
        bool pcf;
    };
    const Config configs[3] = {{"canopy", render::Lighting::Canopy, false},
                               {"shadowmap_pcf", render::Lighting::Baseline, true},
                               {"shadowmap_one_tap", render::Lighting::Baseline, false}};
    std::vector<std::unique_ptr<render::SceneRenderer>> renderers;
    for (const Config& c : configs) {
        render::RenderSettings s = settingsFor(o, ground);
        s.aovs = false;
        s.terms = render::Terms::Complete;
        s.lighting = c.lighting;
        s.pcf = c.pcf;
        s.cascades = 3;
        s.shadowMapSize = s.lightMapSize = o.map;
        renderers.push_back(render::SceneRenderer::create(host, trees, s, error));
        if (!renderers.back()) return false;
    }
    bench::FrameTimes times[3];
    for (uint32_t rep = 0; rep < o.reps; ++rep)
        for (int k = 0; k < 3; ++k) {
            const int c = rep % 2 ? 2 - k : k;  // interleaved: drift lands on every configuration alike
            if (!bench::timeFrames(*renderers[size_t(c)], o.frames, &times[c], error)) return false;
        }
    for (int c = 0; c < 3; ++c)
        std::printf("forest_frame config=%s trees=%u size=%ux%u map=%u cascades=3 light_pass_ms=%.3f depth_pass_ms=%.3f "
                    "main_pass_ms=%.3f frame_ms=%.3f\n",
                    configs[c].name, o.trees, o.size.width, o.size.height, o.map, bench::median(times[c].light),
                    bench::median(times[c].depth), bench::median(times[c].main), bench::median(times[c].total));
    std::printf("forest_frame_vs_cascaded_shadowmap_frame: %s\n",
                bench::pairedText(bench::pairedRatios(times[0].total, times[1].total)).c_str());
    std::printf("forest_frame_vs_cascaded_shadowmap_frame_one_tap: %.3f\n",
                bench::medianOfPairedRatios(times[0].total, times[2].total));
    return true;
}

// ---- 4 (--only bake): what one bake per tree asset loses (docs/bake.md) ----

double luminance(const glm::dvec3& c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; }

// Per leaf of the flattened scene: (the asset's leaf id, the instance), from walking the copies'
// vertices beside their source's (expandInstances keeps the vertex order).
std::vector<std::pair<uint32_t, uint32_t>> expandedLeafOrigins(const scene::Scene& instanced, const scene::Scene& flat) {
    std::vector<std::pair<uint32_t, uint32_t>> origin(flat.leaves.size(), {0u, 0u});
    size_t at = 0;
    for (const scene::Primitive& p : instanced.primitives)
        for (size_t k = 0; k < instanced.instanceCount(p); ++k, ++at) {
            const scene::Primitive& copy = flat.primitives[at];
            for (size_t v = 0; v < copy.leafIds.size() && v < p.leafIds.size(); ++v)
                if (copy.leafIds[v] > 0 && copy.leafIds[v] <= origin.size()) origin[copy.leafIds[v] - 1] = {p.leafIds[v], uint32_t(k)};
        }
    return origin;
}

// Per forest leaf: the luminance of A (front + back) baked per asset (alone) and baked with the
// whole forest (together).
struct LeafPairs {
    std::vector<double> alone, together;
};

LeafPairs pairLeaves(const scene::SceneBakeResult& perAsset, const scene::SceneBakeResult& whole,
                     const std::vector<std::pair<uint32_t, uint32_t>>& origin) {
    LeafPairs pairs;
    for (size_t l = 0; l < whole.terms.size() && l < origin.size(); ++l) {
        const uint32_t assetLeaf = origin[l].first;
        if (assetLeaf == 0 || assetLeaf > perAsset.terms.size()) continue;
        const AmbientTerm &a = perAsset.terms[assetLeaf - 1], &w = whole.terms[l];
        pairs.alone.push_back(luminance(a.front) + luminance(a.back));
        pairs.together.push_back(luminance(w.front) + luminance(w.back));
    }
    return pairs;
}

// loss: the share of the foliage's ambient light (summed over the leaves) that the neighbours take
// away; per leaf, (alone - together) in units of the mean leaf's ambient alone: its median and
// 95th percentile, and the leaves more than 10 % of that darker or lighter together.
void printLoss(const char* stand, const char* perAsset, const LeafPairs& p) {
    double alone = 0.0, together = 0.0;
    for (size_t i = 0; i < p.alone.size(); ++i) alone += p.alone[i], together += p.together[i];
    const double meanAlone = alone / double(std::max<size_t>(p.alone.size(), 1));
    std::vector<double> drop;
    size_t darker = 0, lighter = 0;
    for (size_t i = 0; i < p.alone.size(); ++i) {
        drop.push_back(meanAlone > 0.0 ? (p.alone[i] - p.together[i]) / meanAlone : 0.0);
        darker += drop.back() > 0.1;
        lighter += drop.back() < -0.1;
    }
    const double n = double(std::max<size_t>(drop.size(), 1));
    std::printf("forest_bake_loss stand=%s per_asset=%s leaves=%zu loss=%.4f median_drop=%.4f p95_drop=%.4f "
                "darker_10pct=%.4f lighter_10pct=%.4f\n",
                stand, perAsset, drop.size(), alone > 0.0 ? 1.0 - together / alone : 0.0, bench::median(drop),
                bench::percentile(drop, 0.95), double(darker) / n, double(lighter) / n);
}

double largestEdge(const scene::Scene& s) {
    glm::vec3 lo, hi;
    s.bounds(scene::SurfaceClass::Foliage, &lo, &hi);
    return std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
}

// One stand baked per asset (at the texel size of the whole bake, and at the renderer's default 256)
// and baked whole at `wholeFace`; `stand` names it in the lines.
bool bakeStand(host::VulkanHost& host, const scene::ProceduralForestParams& params, uint32_t wholeFace, const char* stand,
               std::string* error) {
    scene::Scene instanced = scene::makeProceduralForest(params);
    const scene::Scene flatSource = scene::expandInstances(instanced);
    scene::Scene flat = flatSource;
    const double forestEdge = largestEdge(flat);
    const double treeEdge = largestEdge(scene::makeProceduralTree(params.tree)) * double(params.maxScale);
    const uint32_t matched = std::clamp(uint32_t(std::lround(double(wholeFace) * treeEdge / forestEdge)), 16u, 4096u);
    scene::SceneBakeResult asset256, assetMatched, whole;
    render::SceneBakeSettings bake;
    bake.resolution = 256;
    if (!render::bakeSceneInPlace(host, instanced, bake, nullptr, error, &asset256)) return false;
    bake.resolution = matched;
    if (!render::bakeSceneInPlace(host, instanced, bake, nullptr, error, &assetMatched)) return false;
    bake.resolution = wholeFace;
    if (!render::bakeSceneInPlace(host, flat, bake, nullptr, error, &whole)) return false;
    const auto origin = expandedLeafOrigins(instanced, flatSource);
    std::printf("forest_bake stand=%s trees=%u spacing=%.1f leaves=%zu whole_face=%u whole_texel=%.4f leaf=%.3f "
                "per_asset_face=%u per_asset_texel=%.4f whole_raster_ms=%.1f per_asset_raster_ms=%.1f\n",
                stand, params.treeCount, double(params.spacing), flat.leaves.size(), wholeFace, forestEdge / wholeFace,
                double(params.tree.leafSize * params.minScale), matched, treeEdge / matched, whole.rasterNs * 1e-6,
                assetMatched.rasterNs * 1e-6);
    printLoss(stand, "matched", pairLeaves(assetMatched, whole, origin));
    printLoss(stand, "default_256", pairLeaves(asset256, whole, origin));
    return true;
}

// The dense stand (crowns of 2.2 m radius 3 m apart, --bake-spacing, overlap their neighbours') and, as the noise
// floor of the comparison, one tree alone: baked whole or per asset it has no neighbours to lose.
bool bakeLoss(host::VulkanHost& host, const Options& o, std::string* error) {
    scene::ProceduralForestParams dense;
    dense.treeCount = 16;
    dense.spacing = o.bakeSpacing;
    dense.tree.leafCount = o.leaves;
    scene::ProceduralForestParams single = dense;
    single.treeCount = 1;
    single.assets = 1;
    const double denseEdge = largestEdge(scene::expandInstances(scene::makeProceduralForest(dense)));
    const double singleEdge = largestEdge(scene::expandInstances(scene::makeProceduralForest(single)));
    const uint32_t singleFace = std::clamp(uint32_t(std::lround(double(o.bakeFace) * singleEdge / denseEdge)), 16u, 4096u);
    return bakeStand(host, dense, o.bakeFace, "dense", error) && bakeStand(host, single, singleFace, "single_tree", error);
}

}  // namespace

int main(int argc, char** argv) {
    return bench::runTool<Options>("canopy_forest_figures", argc, argv, parseArgs,
                                   [](host::VulkanHost& host, const Options& o, std::string* error) {
        std::printf("forest_scene trees=%u leaves=%u spacing=6 assets=3 size=%ux%u map=%u model=%s\n", o.trees, o.leaves, o.size.width,
                    o.size.height, o.map, render::modelName(o.model));
        const auto part = [&](const char* name) { return o.only.empty() || o.only == name; };
        return (!part("v") || vErrors(host, o, error)) && (!part("memory") || geometryBytes(host, o, error)) &&
               (!part("frame") || frameTimes(host, o, error)) && (o.only != "bake" || bakeLoss(host, o, error));
    });
}
