// canopy_forest_vista (issue 24 item 4; docs/lod.md "The vista"): the embedded forest seen toward its
// edge through the sample renderer, the camera --height metres up and --outside metres outside the
// forest's near edge, looking in (down by --height over --look-in metres), so that a larger forest
// reaches further toward the horizon while the near view stays the same:
//   forest_vista_frame_growth_10x_trees: the frame (light + depth + main pass, GPU) of 10 x --trees
//       trees over that of --trees trees, level of detail and the far tier on (goal <= 1.5);
//   lod_vista_speedup: at --trees trees, the frame with level of detail and the far tier both off over
//       the frame with both on (goal >= 10).
// Each ratio is paired: per repetition one timed frame of each renderer back to back (the renderers
// made once), the median of the per-repetition ratios and their spread (bench::pairedText).
// Options: --trees N (10000) --leaves L (1000) --size WxH (960x540) --impostors PX (12) --reps R (3)
//          --shadow-distance D (0: the far plane; with LOD on only) --map N (1024) --impostor-cell C (32)
//          --assets A (3) --inner-cascades-reach R (-1: from the view; 0: none; with LOD on only)
//          --far-caster-tiles N (64; 0: off) --height H (40) --outside D (30) --look-in L (330) --speedup on|off (on: the both-off frame,
//          which draws every leaf of every tree, is the slow part).
// Prints `vista_frame` rows (trees config light_ms depth_ms main_pass_ms frame_ms cpu_ms), then the
// headlines; the first line is `device: ...`.
// Stable in motion (issue 24 item 5), --fly N (0: off): a forest of --fly-trees trees (900), LOD and the
// far tier on, V against the exact ray cast (bench::vAgainstRayCastSettings: the paper's leaf, direct
// light); the camera flies in over the forest 0.5 m a frame for N frames. Per distance ring of the
// foliage pixels (0-20, 20-40, 40-60, 60-120, >120 m), the mean frame-to-frame change of V at a pixel
// (every --fly-stride-th pixel that is foliage in both frames), the renderer's and the exact's:
// `vista_motion` rows (from to pixels change exact_change ratio) and `vista_motion_far_rings
// worst_ratio=` over the rings beyond 60 m (goal of the issue: <= 1.5). Instead of the timing runs.
// With it, per ring over every frame's foliage pixels, V's MAE against the exact and both means
// (`vista_light` rows: the light with LOD, the far tier and --inner-cascades-reach as set).
#include <canopy/scene.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "aov_reference.h"
#include "bench_cli.h"
#include "bench_common.h"
#include "renderer_figures.h"
#include "scene_renderer.h"

using namespace canopy;

namespace {

struct Options {
    uint32_t trees = 10000, leaves = 1000, reps = 3, assets = scene::ProceduralForestParams{}.assets;
    uint32_t map = render::RenderSettings{}.lightMapSize, impostorCell = render::RenderSettings{}.impostorCell;
    bench::ImageSize size{960, 540};
    float impostorPixels = 12.f, height = 40.f, outside = 30.f, lookIn = 330.f, shadowDistance = 0.f;
    float innerCascadesReach = render::RenderSettings{}.innerCascadesReach;
    uint32_t farCasterTiles = render::RenderSettings{}.farCasterTiles;
    bool speedup = true;
    uint32_t fly = 0, flyTrees = 900, flyStride = 2;
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app("The embedded forest seen toward its edge: the frame's growth with 10x the trees, and LOD with the far "
                       "tier against neither (docs/lod.md)",
                       "canopy_forest_vista");
    bench::addUint(app, "--trees", &o->trees, 1, 10000, "trees of the smaller forest (the larger has 10x)");
    bench::addUint(app, "--leaves", &o->leaves, 1, 100000, "leaves of the first tree asset");
    bench::addUint(app, "--assets", &o->assets, 1, 16, "procedural tree assets (each has its impostor atlas baked per renderer)");
    bench::addUint(app, "--reps", &o->reps, 1, 100, "timed frames of each renderer, paired");
    bench::addImageSize(app, "--size", &o->size, "image WxH");
    bench::addUint(app, "--map", &o->map, 16, 8192, "light map size per cascade (the impostor atlases are baked at it too)");
    bench::addUint(app, "--impostor-cell", &o->impostorCell, 4, 256, "the impostor atlas's cell, texels a side");
    bench::addFloat(app, "--impostors", &o->impostorPixels, 0.01f, 1e6f, "the far tier's switch: crowns below PX pixels");
    bench::addFloat(app, "--height", &o->height, 0.5f, 1000.f, "camera height (m)");
    bench::addFloat(app, "--outside", &o->outside, 0.f, 10000.f, "camera distance outside the forest's near edge (m)");
    bench::addFloat(app, "--look-in", &o->lookIn, 1.f, 100000.f, "the camera looks at the ground this far ahead (m)");
    bench::addChoice(app, "--speedup", &o->speedup, {{"on", true}, {"off", false}},
                     "also time the frame with LOD and the far tier off (every leaf of every tree)");
    bench::addFloat(app, "--shadow-distance", &o->shadowDistance, 0.f, 1e6f,
                    "how far the cascades reach with LOD on (RenderSettings::shadowDistance; 0: the camera's far plane)");
    bench::addFloat(app, "--inner-cascades-reach", &o->innerCascadesReach, -1.f, 1e6f,
                    "where the cascades before the last end with LOD on (RenderSettings::innerCascadesReach; -1: from the "
                    "view, 0: none, every split following the shadow distance)");
    bench::addUint(app, "--far-caster-tiles", &o->farCasterTiles, 0, 1000000,
                   "with LOD on: the far casters cast per ground tile of about N trees (RenderSettings::farCasterTiles; 0: off)");
    bench::addUint(app, "--fly", &o->fly, 0, 1000, "stable in motion: N frames flying in 0.5 m a frame, V against the exact (0: off)");
    bench::addUint(app, "--fly-trees", &o->flyTrees, 1, 100000, "trees of the fly-over's forest");
    bench::addUint(app, "--fly-stride", &o->flyStride, 1, 64, "the fly-over compares every S-th pixel in x and y");
    return bench::parseCommandLine(app, argc, argv);
}

// The forest's near edge on the -z side: the smallest tree z (the forest is a square grid about the origin).
float nearEdge(const scene::Scene& forest) {
    float edge = 0.f;
    for (const scene::InstanceSet& set : forest.instanceSets)
        for (const glm::mat4& m : set.transforms) edge = std::min(edge, m[3].z);
    return edge;
}

struct Vista {
    std::string label;
    uint32_t trees = 0;
    std::unique_ptr<render::SceneRenderer> renderer;
    render::FrameParams frame;
    std::vector<double> light, depth, mainPass, frameMs, cpuMs;
};

bool makeVista(host::VulkanHost& host, const Options& o, uint32_t trees, bool lod, Vista* v, std::string* error) {
    const scene::Scene forest = bench::embeddedForest(trees, o.leaves, o.assets);
    const glm::vec3 eye(0.f, o.height, nearEdge(forest) - o.outside);
    render::RenderSettings s;
    s.width = o.size.width, s.height = o.size.height;
    s.cameraPosition = eye;
    s.cameraTarget = eye + glm::vec3(0.f, -o.height, o.lookIn);
    s.lod = s.impostors = lod;
    s.impostorPixels = o.impostorPixels;
    s.lightMapSize = o.map;
    s.impostorCell = o.impostorCell;
    if (lod) s.shadowDistance = o.shadowDistance, s.innerCascadesReach = o.innerCascadesReach, s.farCasterTiles = o.farCasterTiles;
    v->trees = trees;
    v->label = lod ? "lod_far_tier" : "full_detail";
    v->renderer = render::SceneRenderer::create(host, forest, s, error);
    if (!v->renderer || !v->renderer->frameFromSettings(&v->frame, error)) return false;
    v->frame.readBack = false;
    // The untimed first frame: pipelines, uploads.
    return v->renderer->renderFrame(v->frame, nullptr, nullptr, error);
}

bool timeOnce(Vista* v, std::string* error) {
    render::FrameParams timed = v->frame;
    timed.timed = true;
    render::FrameTiming t;
    if (!v->renderer->renderFrame(timed, nullptr, &t, error)) return false;
    v->light.push_back(t.lightPassNs * 1e-6);
    v->depth.push_back(t.depthPassNs * 1e-6);
    v->mainPass.push_back(t.mainPassNs * 1e-6);
    v->frameMs.push_back(t.totalNs() * 1e-6);
    v->cpuMs.push_back((t.cpuPrepareNs + t.cpuRecordNs) * 1e-6);
    return true;
}

void printRow(const Vista& v) {
    std::printf("vista_frame trees=%u config=%s light_ms=%.2f depth_ms=%.2f main_pass_ms=%.2f frame_ms=%.2f cpu_ms=%.2f\n", v.trees,
                v.label.c_str(), bench::median(v.light), bench::median(v.depth), bench::median(v.mainPass), bench::median(v.frameMs),
                bench::median(v.cpuMs));
}

// The fly-over: per frame, per compared pixel, the ring of its foliage point (-1: not foliage), V and the exact V.
constexpr float kRingEdges[] = {0.f, 20.f, 40.f, 60.f, 120.f};
constexpr int kRings = 5;

struct FlyFrame {
    std::vector<int> ring;
    std::vector<double> v, exact;
};

int ringOf(float distance) {
    int r = 0;
    while (r + 1 < kRings && distance >= kRingEdges[r + 1]) ++r;
    return r;
}

FlyFrame flyFrame(const render::RenderedImage& img, const glm::vec3& eye, const reference::LightCasters& casters,
                  const test::AovLight& light, uint32_t stride) {
    FlyFrame f;
    const test::AovPlanes planes = bench::aovPlanesOf(img.aov, 0);
    for (uint32_t y = 0; y < planes.height; y += stride)
        for (uint32_t x = 0; x < planes.width; x += stride) {
            const size_t i = size_t(y) * planes.width + x;
            const glm::vec4 pc = planes.positionClass[i];
            double exact = 1.0;
            const bool foliage = pc.w == 1.f && light.exact(casters, glm::dvec3(glm::vec3(pc)), 1e-3, &exact);
            f.ring.push_back(foliage ? ringOf(glm::distance(glm::vec3(pc), eye)) : -1);
            f.v.push_back(double(planes.v[i]));
            f.exact.push_back(exact);
        }
    return f;
}

bool runFly(host::VulkanHost& host, const Options& o, std::string* error) {
    const scene::Scene forest = bench::embeddedForest(o.flyTrees, o.leaves, o.assets);
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(forest);
    render::RenderSettings s = bench::vAgainstRayCastSettings(o.size.width, o.size.height, o.map);
    s.impostorCell = o.impostorCell;
    s.aovs = true;
    s.lod = s.impostors = true;
    s.impostorPixels = o.impostorPixels;
    s.innerCascadesReach = o.innerCascadesReach;
    s.farCasterTiles = o.farCasterTiles;
    const glm::vec3 start(0.f, o.height, nearEdge(forest) - o.outside), look(0.f, -o.height, o.lookIn);
    s.cameraPosition = start;
    s.cameraTarget = start + look;
    std::unique_ptr<render::SceneRenderer> renderer = render::SceneRenderer::create(host, forest, s, error);
    render::FrameParams frame;
    if (!renderer || !renderer->frameFromSettings(&frame, error)) return false;
    const test::AovLight light = bench::aovLightOf(render::createdLights(s).front());
    std::vector<double> change(kRings, 0.0), exactChange(kRings, 0.0);
    std::vector<size_t> pixels(kRings, 0);
    std::vector<double> absError(kRings, 0.0), sumV(kRings, 0.0), sumExact(kRings, 0.0);
    std::vector<size_t> lit(kRings, 0);  // foliage pixels over every frame
    FlyFrame last;
    for (uint32_t f = 0; f <= o.fly; ++f) {
        frame.camera.position = start + glm::vec3(0.f, 0.f, 0.5f * float(f));
        frame.camera.target = frame.camera.position + look;
        render::RenderedImage img;
        if (!renderer->renderFrame(frame, &img, nullptr, error)) return false;
        FlyFrame now = flyFrame(img, frame.camera.position, *casters, light, o.flyStride);
        for (size_t i = 0; i < now.ring.size(); ++i) {
            if (now.ring[i] < 0) continue;
            const size_t r = size_t(now.ring[i]);
            absError[r] += std::abs(now.v[i] - now.exact[i]);
            sumV[r] += now.v[i];
            sumExact[r] += now.exact[i];
            lit[r]++;
        }
        for (size_t i = 0; f > 0 && i < now.ring.size(); ++i) {
            if (now.ring[i] < 0 || last.ring[i] < 0) continue;
            change[size_t(now.ring[i])] += std::abs(now.v[i] - last.v[i]);
            exactChange[size_t(now.ring[i])] += std::abs(now.exact[i] - last.exact[i]);
            pixels[size_t(now.ring[i])]++;
        }
        last = std::move(now);
    }
    double worst = 0.0;
    for (int r = 0; r < kRings; ++r) {
        const double n = double(std::max<size_t>(pixels[size_t(r)], 1));
        const double c = change[size_t(r)] / n, e = exactChange[size_t(r)] / n;
        const double ratio = e > 0.0 ? c / e : 0.0;  // no exact change: no ratio to give (printed 0)
        if (kRingEdges[r] >= 60.f && pixels[size_t(r)] > 0) worst = std::max(worst, ratio);
        std::printf("vista_motion trees=%u frames=%u from=%.0f to=%s pixels=%zu change=%.4f exact_change=%.4f ratio=%.3f\n", o.flyTrees,
                    o.fly, double(kRingEdges[r]), r + 1 < kRings ? std::to_string(int(kRingEdges[r + 1])).c_str() : "inf",
                    pixels[size_t(r)], c, e, ratio);
    }
    std::printf("vista_motion_far_rings trees=%u frames=%u worst_ratio=%.3f\n", o.flyTrees, o.fly, worst);
    for (int r = 0; r < kRings; ++r) {
        const double n = double(std::max<size_t>(lit[size_t(r)], 1));
        std::printf("vista_light trees=%u frames=%u from=%.0f to=%s pixels=%zu mae=%.4f mean_v=%.4f mean_exact=%.4f\n", o.flyTrees,
                    o.fly + 1, double(kRingEdges[r]), r + 1 < kRings ? std::to_string(int(kRingEdges[r + 1])).c_str() : "inf",
                    lit[size_t(r)], absError[size_t(r)] / n, sumV[size_t(r)] / n, sumExact[size_t(r)] / n);
    }
    return true;
}

bool run(host::VulkanHost& host, const Options& o, std::string* error) {
    if (o.fly > 0) return runFly(host, o, error);
    std::vector<Vista> vistas(o.speedup ? 3 : 2);
    if (!makeVista(host, o, o.trees, true, &vistas[0], error) || !makeVista(host, o, 10 * o.trees, true, &vistas[1], error) ||
        (o.speedup && !makeVista(host, o, o.trees, false, &vistas[2], error)))
        return false;
    for (uint32_t r = 0; r < o.reps; ++r)
        for (Vista& v : vistas)
            if (!timeOnce(&v, error)) return false;
    for (const Vista& v : vistas) printRow(v);
    const bench::PairedRatios growth = bench::pairedRatios(vistas[1].frameMs, vistas[0].frameMs);
    std::printf("vista_growth trees=%u to=%u %s forest_vista_frame_growth_10x_trees: %s\n", o.trees, 10 * o.trees,
                bench::pairedFields("ratio", growth).c_str(), bench::pairedText(growth).c_str());
    if (o.speedup) {
        const bench::PairedRatios speedup = bench::pairedRatios(vistas[2].frameMs, vistas[0].frameMs);
        std::printf("vista_speedup trees=%u %s lod_vista_speedup: %s\n", o.trees, bench::pairedFields("ratio", speedup).c_str(),
                    bench::pairedText(speedup).c_str());
    }
    return true;
}

}  // namespace

int main(int argc, char** argv) { return bench::runTool<Options>("canopy_forest_vista", argc, argv, parseArgs, run); }
