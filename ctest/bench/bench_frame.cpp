// canopy_bench_frame: the cost of a whole lit frame, Canopy versus a standard shadow map.
//
// The same frame (the procedural default tree + ground, default camera, default light) is rendered
//   (a) canopy:    Canopy light pass (+ the occluders-only depth map for the trunk's sharp shadow
//                  with --occluder-shadows; --variants times both) + the main pass with Canopy shading (one light-map
//                  texelFetch per fragment, transmittance model, baked per-vertex ambient);
//   (b) shadowmap: a depth pass over every caster (alpha-tested leaves + trunk) + the main pass with
//                  Lambert and ONE shadow-map tap (no PCF: one tap against one fetch);
// with GPU timestamps around each part (FrameParams::timed). Each configuration has one persistent
// SceneRenderer per size, created once. Repetitions are interleaved (a, b, b, a, a, b, ...) so drift
// (clocks, other load) hits both alike; each repetition renders --frames timed frames after one
// untimed one and keeps their median; the reported value is the
// median over --reps repetitions; the ratio is the median of the per-repetition ratios
// (bench::pairedRatios: both configurations of one repetition ran back to back), printed with its
// min-max and pair count. shading_lookup_vs_shadow_lookup is the floor of the shading: the main pass
// of (a) against the main pass of (b) of the same repetition, i.e. Canopy's shading (one light-map
// fetch, the stepped/transmittance term, the translucent BRDF) against Lambert with one shadow tap
// over the same pixels. Prints per size:
//   size=WxH config=canopy light_pass_ms=.. depth_pass_ms=.. main_pass_ms=.. frame_ms=..
//   size=WxH config=shadowmap light_pass_ms=.. depth_pass_ms=.. main_pass_ms=.. frame_ms=..
//   size=WxH lit_frame_vs_shadowmap_frame: R (MIN-MAX, N pairs) shading_lookup_vs_shadow_lookup: R (MIN-MAX, N pairs)
// With --growth L1,L2,...: the Canopy frame alone at the first size for a tree of each leaf count,
// every count timed in each repetition (the starting count rotating), so each decade is paired:
//   growth_frame leaves=N size=WxH frame_ms=.. main_pass_ms=..       (medians)
//   growth leaves=N to=M size=WxH ratio=R ratio_min=.. ratio_max=.. ratio_pairs=..   (frame time M / N)
// A measurement tool: the smoke test checks the form of the output, never a timing.
#include <canopy/scene.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "bench_common.h"
#include "renderer_figures.h"
#include "scene_bake.h"
#include "scene_renderer.h"
#include "vulkan_host.h"

using namespace canopy;

namespace {

using Size = bench::ImageSize;

struct Options {
    std::vector<Size> sizes{{1280, 720}, {640, 360}};
    uint32_t reps = 5, frames = 3, leaves = 0;
    uint32_t lightMapSize = 1024, shadowMapSize = 1024;
    bool occluderShadows = false;  // the renderer's default
    bool variants = false;   // also time canopy WITH the occluder depth map
    std::string crownTerms;  // --crown-terms: Canopy's scattered-light terms (empty: the renderer's defaults)
    std::vector<uint32_t> growth;  // --growth: leaf counts (empty: the configurations' comparison)
};

struct Config {
    const char* name;
    render::Lighting lighting;
    bool occluderShadows;
};

// The procedural default tree with `leaves` leaves (0: its default count), baked in place.
bool makeBakedTree(host::VulkanHost& host, uint32_t leaves, scene::Scene* tree, std::string* error) {
    scene::ProceduralTreeParams params;
    if (leaves > 0) params.leafCount = leaves;
    *tree = scene::makeProceduralTree(params);
    render::SceneBakeStats bakeStats;
    if (render::bakeSceneInPlace(host, *tree, {}, &bakeStats, error)) return true;
    *error = "bake: " + *error;
    return false;
}

std::unique_ptr<render::SceneRenderer> makeRenderer(host::VulkanHost& host, const scene::Scene& tree, const Size& size,
                                                    const Config& config, const Options& o, std::string* error) {
    render::RenderSettings s;
    s.width = size.width;
    s.height = size.height;
    s.lighting = config.lighting;
    s.model = render::Model::Transmittance;
    s.terms = render::Terms::Complete;
    s.pcf = false;
    s.occluderShadows = config.occluderShadows;
    s.lightMapSize = o.lightMapSize;
    s.shadowMapSize = o.shadowMapSize;
    std::string unknown;
    if (!o.crownTerms.empty() && !render::setCrownTerms(o.crownTerms, &s, &unknown)) {
        *error = "--crown-terms " + o.crownTerms + ": '" + unknown + "' is not scatter, transmission, sky, bounce, neighbours or none";
        return nullptr;
    }
    std::unique_ptr<render::SceneRenderer> r = render::SceneRenderer::create(host, tree, s, error);
    if (!r) *error = std::string(config.name) + ": " + *error;
    return r;
}

// --growth: one baked tree and Canopy renderer per leaf count, all timed in every repetition.
bool runGrowth(host::VulkanHost& host, const Options& o, std::string* error) {
    const Size size = o.sizes.front();
    const Config canopyConfig{"canopy", render::Lighting::Canopy, o.occluderShadows};
    std::vector<scene::Scene> trees(o.growth.size());
    std::vector<std::unique_ptr<render::SceneRenderer>> renderers;
    for (size_t i = 0; i < o.growth.size(); ++i) {
        if (!makeBakedTree(host, o.growth[i], &trees[i], error)) return false;
        renderers.push_back(makeRenderer(host, trees[i], size, canopyConfig, o, error));
        if (!renderers.back()) return false;
    }
    const size_t n = renderers.size();
    // One untimed round first: a renderer's first frames pay for its pipelines' JIT and uploads,
    // which would land in the first repetition's ratios only.
    bench::FrameTimes warmUp;
    for (size_t c = 0; c < n; ++c)
        if (!bench::timeFrames(*renderers[c], 1, &warmUp, error)) return false;
    std::vector<bench::FrameTimes> parts(n);
    for (uint32_t rep = 0; rep < o.reps; ++rep)
        for (size_t k = 0; k < n; ++k) {
            const size_t c = (k + rep) % n;
            if (!bench::timeFrames(*renderers[c], o.frames, &parts[c], error)) return false;
        }
    for (size_t c = 0; c < n; ++c)
        std::printf("growth_frame leaves=%zu size=%ux%u frame_ms=%.3f main_pass_ms=%.3f\n", trees[c].leaves.size(), size.width,
                    size.height, bench::median(parts[c].total), bench::median(parts[c].main));
    for (size_t c = 1; c < n; ++c)
        std::printf("growth leaves=%zu to=%zu size=%ux%u %s\n", trees[c - 1].leaves.size(), trees[c].leaves.size(), size.width,
                    size.height, bench::pairedFields("ratio", bench::pairedRatios(parts[c].total, parts[c - 1].total)).c_str());
    std::fflush(stdout);
    return true;
}

// The configurations side by side at every --sizes entry (the default mode).
bool runConfigurations(host::VulkanHost& host, const Options& o, std::string* error) {
    scene::Scene tree;
    if (!makeBakedTree(host, o.leaves, &tree, error)) return false;
    size_t triangles = 0;
    for (const scene::Primitive& p : tree.primitives) triangles += p.indices.size() / 3;
    std::printf("scene: default tree leaves=%zu triangles=%zu light_map=%u shadow_map=%u reps=%u frames=%u\n",
                tree.leaves.size(), triangles, o.lightMapSize, o.shadowMapSize, o.reps, o.frames);

    std::vector<Config> configs = {{"canopy", render::Lighting::Canopy, o.occluderShadows},
                                   {"shadowmap", render::Lighting::Baseline, true}};
    if (o.variants && !o.occluderShadows) configs.push_back({"canopy_occluder_map", render::Lighting::Canopy, true});

    for (const Size& size : o.sizes) {
        // One persistent renderer per configuration (created once, as an engine would); every
        // repetition renders one untimed frame and then --frames timed ones with it.
        std::vector<std::unique_ptr<render::SceneRenderer>> renderers;
        for (const Config& config : configs) {
            renderers.push_back(makeRenderer(host, tree, size, config, o, error));
            if (!renderers.back()) return false;
        }
        std::vector<bench::FrameTimes> parts(configs.size());
        for (uint32_t rep = 0; rep < o.reps; ++rep) {
            for (size_t k = 0; k < configs.size(); ++k) {
                // Alternate the order every repetition: a, b, (c), then (c), b, a, ...
                const size_t c = rep % 2 ? configs.size() - 1 - k : k;
                if (!bench::timeFrames(*renderers[c], o.frames, &parts[c], error)) {
                    *error = std::string(configs[c].name) + ": " + *error;
                    return false;
                }
            }
        }
        for (size_t c = 0; c < configs.size(); ++c)
            std::printf("size=%ux%u config=%s light_pass_ms=%.3f depth_pass_ms=%.3f main_pass_ms=%.3f frame_ms=%.3f\n",
                        size.width, size.height, configs[c].name, bench::median(parts[c].light), bench::median(parts[c].depth),
                        bench::median(parts[c].main), bench::median(parts[c].total));
        std::printf("size=%ux%u lit_frame_vs_shadowmap_frame: %s shading_lookup_vs_shadow_lookup: %s\n", size.width, size.height,
                    bench::pairedText(bench::pairedRatios(parts[0].total, parts[1].total)).c_str(),
                    bench::pairedText(bench::pairedRatios(parts[0].main, parts[1].main)).c_str());
        if (configs.size() > 2)
            std::printf("size=%ux%u lit_frame_occluder_map_vs_shadowmap_frame: %s\n", size.width, size.height,
                        bench::pairedText(bench::pairedRatios(parts[2].total, parts[1].total)).c_str());
        std::fflush(stdout);
    }
    return true;
}


bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"whole-frame cost, Canopy (light pass + canopy shading) against a standard shadow map (depth pass + one tap)",
                 "canopy_bench_frame"};
    bench::addImageSizes(app, "--sizes", &o->sizes, "frame sizes WxH");
    bench::addUint(app, "--reps", &o->reps, 1, 1000, "repetitions (the median is printed)");
    bench::addUint(app, "--frames", &o->frames, 1, 1000, "timed frames per repetition");
    bench::addUint(app, "--leaves", &o->leaves, 1, 2000000, "leaves of the default tree (default: its count)");
    bench::addList(app, "--growth", &o->growth, 1, 2000000, "leaf counts: the Canopy frame per count, paired decades")
        ->check([](const std::string& text) {
            return text.find(',') == std::string::npos ? std::string("needs two leaf counts or more") : std::string();
        });
    bench::addUint(app, "--light-map-size", &o->lightMapSize, 16, 8192, "Canopy's light-map size");
    bench::addUint(app, "--shadow-map-size", &o->shadowMapSize, 16, 8192, "the shadow map's size");
    app.add_flag("--occluder-shadows", o->occluderShadows, "Canopy with the occluder depth map");
    app.add_flag("--variants", o->variants, "also time Canopy with the occluder depth map");
    app.add_option("--crown-terms", o->crownTerms,
                   "the physical leaf's scattered-light terms: a comma list of scatter, transmission, sky, or none (default: all)");
    return bench::parseCommandLine(app, argc, argv);
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    if (!parseArgs(argc, argv, &o)) return 2;

    std::unique_ptr<host::VulkanHost> host = bench::makeHostOrSkip();
    if (!host) return 0;
    std::string error;
    const bool ok = o.growth.empty() ? runConfigurations(*host, o, &error) : runGrowth(*host, o, &error);
    if (!ok) std::fprintf(stderr, "canopy_bench_frame: error: %s\n", error.c_str());
    host.reset();  // the validation layer reports leaks at device destruction: count those too
    return bench::exitStatus("canopy_bench_frame", ok);
}
