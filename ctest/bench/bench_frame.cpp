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
// (bench::medianOfPairedRatios: both configurations of one repetition ran back to back). Prints per size:
//   size=WxH config=canopy light_pass_ms=.. depth_pass_ms=.. main_pass_ms=.. frame_ms=..
//   size=WxH config=shadowmap light_pass_ms=.. depth_pass_ms=.. main_pass_ms=.. frame_ms=..
//   size=WxH lit_frame_vs_shadowmap_frame: R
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

struct Size {
    uint32_t width, height;
};

struct Options {
    std::vector<Size> sizes{{1280, 720}, {640, 360}};
    uint32_t reps = 5, frames = 3, leaves = 0;
    uint32_t lightMapSize = 1024, shadowMapSize = 1024;
    bool occluderShadows = false;  // the renderer's default
    bool variants = false;   // also time canopy WITH the occluder depth map
};

bool parseUint(const char* text, const char* what, uint32_t lo, uint32_t hi, uint32_t* out) {
    char* end = nullptr;
    const unsigned long v = std::strtoul(text, &end, 10);
    if (!text[0] || *end != '\0' || v < lo || v > hi) {
        std::fprintf(stderr, "canopy_bench_frame: error: %s '%s' must be an integer in %u..%u\n", what, text, lo, hi);
        return false;
    }
    *out = uint32_t(v);
    return true;
}

bool parseSizes(const std::string& text, std::vector<Size>* out) {
    out->clear();
    size_t pos = 0;
    while (pos <= text.size()) {
        const size_t comma = std::min(text.find(',', pos), text.size());
        const std::string item = text.substr(pos, comma - pos);
        unsigned w = 0, h = 0;
        char tail = 0;
        if (std::sscanf(item.c_str(), "%ux%u%c", &w, &h, &tail) != 2 || w < 8 || h < 8 || w > 8192 || h > 8192) {
            std::fprintf(stderr, "canopy_bench_frame: error: --sizes '%s': expected WxH[,WxH...] with 8..8192 per side\n",
                         text.c_str());
            return false;
        }
        out->push_back({w, h});
        pos = comma + 1;
    }
    return !out->empty();
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto value = [&](const char* name) -> const char* {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "canopy_bench_frame: error: %s needs a value\n", name);
                std::exit(2);
            }
            return argv[++i];
        };
        bool ok = true;
        if (a == "--sizes") ok = parseSizes(value("--sizes"), &o.sizes);
        else if (a == "--reps") ok = parseUint(value("--reps"), "--reps", 1, 1000, &o.reps);
        else if (a == "--frames") ok = parseUint(value("--frames"), "--frames", 1, 1000, &o.frames);
        else if (a == "--leaves") ok = parseUint(value("--leaves"), "--leaves", 1, 2000000, &o.leaves);
        else if (a == "--light-map-size") ok = parseUint(value("--light-map-size"), "--light-map-size", 16, 8192, &o.lightMapSize);
        else if (a == "--shadow-map-size") ok = parseUint(value("--shadow-map-size"), "--shadow-map-size", 16, 8192, &o.shadowMapSize);
        else if (a == "--occluder-shadows") o.occluderShadows = true;
        else if (a == "--variants") o.variants = true;
        else if (a == "--help" || a == "-h") {
            std::printf("usage: canopy_bench_frame [--sizes 1280x720,640x360] [--reps 5] [--frames 3] [--leaves N]\n"
                        "       [--light-map-size 1024] [--shadow-map-size 1024] [--occluder-shadows] [--variants]\n");
            return 0;
        } else {
            std::fprintf(stderr, "canopy_bench_frame: error: unknown argument '%s'\n", a.c_str());
            ok = false;
        }
        if (!ok) return 2;
    }

    std::unique_ptr<host::VulkanHost> host = bench::makeHostOrSkip();
    if (!host) return 0;
    std::string error;

    scene::ProceduralTreeParams params;
    if (o.leaves > 0) params.leafCount = o.leaves;
    scene::Scene tree = scene::makeProceduralTree(params);
    render::SceneBakeStats bakeStats;
    if (!render::bakeSceneInPlace(*host, tree, {}, &bakeStats, &error)) {
        std::fprintf(stderr, "canopy_bench_frame: error: bake: %s\n", error.c_str());
        return 1;
    }
    size_t triangles = 0;
    for (const scene::Primitive& p : tree.primitives) triangles += p.indices.size() / 3;
    std::printf("scene: default tree leaves=%zu triangles=%zu light_map=%u shadow_map=%u reps=%u frames=%u\n",
                tree.leaves.size(), triangles, o.lightMapSize, o.shadowMapSize, o.reps, o.frames);

    struct Config {
        const char* name;
        render::Lighting lighting;
        bool occluderShadows;
    };
    std::vector<Config> configs = {{"canopy", render::Lighting::Canopy, o.occluderShadows},
                                   {"shadowmap", render::Lighting::Baseline, true}};
    if (o.variants && !o.occluderShadows) configs.push_back({"canopy_occluder_map", render::Lighting::Canopy, true});

    for (const Size& size : o.sizes) {
        // One persistent renderer per configuration (created once, as an engine would); every
        // repetition renders one untimed frame and then --frames timed ones with it.
        std::vector<std::unique_ptr<render::SceneRenderer>> renderers;
        for (const Config& config : configs) {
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
            renderers.push_back(render::SceneRenderer::create(*host, tree, s, &error));
            if (!renderers.back()) {
                std::fprintf(stderr, "canopy_bench_frame: error: %s: %s\n", config.name, error.c_str());
                return 1;
            }
        }
        std::vector<bench::FrameTimes> parts(configs.size());
        for (uint32_t rep = 0; rep < o.reps; ++rep) {
            for (size_t k = 0; k < configs.size(); ++k) {
                // Alternate the order every repetition: a, b, (c), then (c), b, a, ...
                const size_t c = rep % 2 ? configs.size() - 1 - k : k;
                if (!bench::timeFrames(*renderers[c], o.frames, &parts[c], &error)) {
                    std::fprintf(stderr, "canopy_bench_frame: error: %s: %s\n", configs[c].name, error.c_str());
                    return 1;
                }
            }
        }
        for (size_t c = 0; c < configs.size(); ++c)
            std::printf("size=%ux%u config=%s light_pass_ms=%.3f depth_pass_ms=%.3f main_pass_ms=%.3f frame_ms=%.3f\n",
                        size.width, size.height, configs[c].name, bench::median(parts[c].light), bench::median(parts[c].depth),
                        bench::median(parts[c].main), bench::median(parts[c].total));
        std::printf("size=%ux%u lit_frame_vs_shadowmap_frame: %.3f\n", size.width, size.height,
                    bench::medianOfPairedRatios(parts[0].total, parts[1].total));
        if (configs.size() > 2)
            std::printf("size=%ux%u lit_frame_occluder_map_vs_shadowmap_frame: %.3f\n", size.width, size.height,
                        bench::medianOfPairedRatios(parts[2].total, parts[1].total));
        std::fflush(stdout);
    }
    return bench::exitStatus("canopy_bench_frame", true);
}
