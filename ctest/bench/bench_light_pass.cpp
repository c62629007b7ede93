// canopy_bench_light: Canopy's light pass (min/max into R16G16_UNORM with blend MIN and the count in
// a stencil image, the renderer's default encoding; --encodings for the others, e.g. rgba32f's
// min/max/count in one RGBA32F target, blend MIN/ADD; no depth buffer) against a plain depth-only
// shadow pass written here on the host side: D32
// attachment only, depth test LESS + write, the same 32-byte vertex stream, the same alpha test
// (discard) when the foliage has masks, the same map size, foliage and light matrix
// (lightMapInfo().worldToLight). Both are timed with GPU timestamps around their raster pass,
// interleaved (order alternating every repetition), median of --reps repetitions, in one process;
// the ratio is the median of the per-repetition ratios (bench::pairedRatios), printed with its
// min-max and the pair count.
//
// The floor, timed in the same repetitions: a host pass over the same geometry, alpha test, map and
// layer that writes only what no min/max pass can avoid, the two depths (nearest z, 1 - farthest z)
// into R16G16_UNORM with blend MIN -- the default encoding's depth target without its count.
// light_pass_vs_floor is what Canopy adds beyond writing min and max.
//
// --variants adds host-side variants of the light pass that isolate what it costs (another target
// format, no blending, position-only input, a depth pass without early-z rejection) and the
// fragment counts of both passes from occlusion queries.
//
// Output lines (the smoke test checks their form):
//   device: <name>
//   tree leaves=<n> triangles=<n> map=<n> light_pass_ms=<x> depth_pass_ms=<x> floor_pass_ms=<x>
//        light_pass_vs_depth_pass: <r> (<min>-<max>, <n> pairs) light_pass_vs_floor: <r> (<min>-<max>, <n> pairs)
//   light_pass_memory leaves=<n> map=<n> bytes=<n>      (queryLightPassMemory total, for `canopy report`)
//   encoding leaves=<n> map=<n> name=<e> light_pass_ms=<x> vs_depth_pass=<r> vs_first=<r>   (two or more --encodings)
//   variant leaves=<n> map=<n> name=<name> ms=<x> vs_depth_pass=<r>
//   fragments leaves=<n> map=<n> rasterised=<n> depth_pass_passed=<n> ratio=<r>
// With --growth instead:
//   growth_time leaves=<n> map=<n> light_pass_ms=<x>           (median over the repetitions)
//   growth leaves=<n> to=<m> map=<n> ratio=<r> ratio_min=<r> ratio_max=<r> ratio_pairs=<n>
//                                      (median, min and max of per-repetition time(m)/time(n))
#include <canopy/canopy.h>
#include <canopy/canopy_layouts.h>

#include <glm/gtc/type_ptr.hpp>

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench_common.h"
#include "host_raster.h"

using namespace canopy;

namespace {

struct Options {
    std::vector<uint32_t> leaves{0, 40000};  // 0 = the default tree's count
    std::vector<uint32_t> sizes{1024, 2048};
    uint32_t reps = 7;
    uint32_t warmup = 2;
    bool variants = false;
    bool masks = false;
    bool growth = false;
    LightMapInit init = LightMapInit::Auto;  // how Canopy's pass starts the map empty (--init)
    // Canopy's pass in each of these encodings (--encodings), timed side by side; the first one
    // gives the light_pass_vs_depth_pass line. Default: the sample renderer's encoding
    // (render::kDefaultLightMapEncoding, stencil16), the one `canopy render` draws.
    std::vector<LightMapEncoding> encodings{LightMapEncoding::Rg16UnormStencil};
    LightMapFit fit = LightPassDesc{}.fit;  // the library's default
    float light[3] = {bench::kDefaultLight[0], bench::kDefaultLight[1], bench::kDefaultLight[2]};
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"Canopy's light pass against a depth-only shadow pass and the floor pass (the two depths alone)",
                 "canopy_bench_light"};
    bench::addList(app, "--leaves", &o->leaves, 0, 0xFFFFFFFFu, "leaf counts of the procedural default tree (0 = its default count)");
    bench::addList(app, "--sizes", &o->sizes, 8, 4096, "light map sizes (square)");
    bench::addUint(app, "--reps", &o->reps, 1, 1000, "timed repetitions per pass (the median is printed)");
    bench::addUint(app, "--warmup", &o->warmup, 0, 0xFFFFFFFFu, "untimed repetitions first");
    bench::addDirection(app, "--light", o->light, "light direction x,y,z");
    app.add_flag("--masks", o->masks, "give every leaf a synthetic elliptic alpha mask (both passes alpha-test)");
    app.add_flag("--variants", o->variants, "also time host-side variants of the light pass and count fragments");
    app.add_flag("--growth", o->growth,
                 "time only Canopy's pass for every --leaves count at the first --sizes, interleaved, and print the paired "
                 "ratio of consecutive counts");
    bench::addEncodings(app, "--encodings", &o->encodings,
                        "Canopy's pass in each light-map encoding, interleaved; the first gives light_pass_vs_depth_pass "
                        "(default stencil16, the sample renderer's)");
    bench::addFit(app, "--fit", &o->fit, "LightPassDesc::fit of Canopy's pass (the depth pass uses the same matrix)");
    bench::addChoice<LightMapInit>(app, "--init", &o->init,
                                   {{"auto", LightMapInit::Auto}, {"clear", LightMapInit::LoadOpClear}, {"draw", LightMapInit::Draw}},
                                   "how Canopy's pass starts the map empty (LightPassDesc::init)");
    return bench::parseCommandLine(app, argc, argv);
}

using bench::HostPasses;
using bench::RasterConfig;
using bench::kDepthPass;

// The floor of any min/max pass on this device: the two depths alone, R16G16_UNORM, blend MIN
// (the colour shader writes z and 1 - z to R and G), the same alpha test as the light pass.
const RasterConfig kFloorPass{"floor_rg16_min", VK_FORMAT_R16G16_UNORM, true};
using bench::addSyntheticMask;
using bench::meanOpacity;

const RasterConfig kVariants[] = {
    {"replica_rgba32f_min_add", VK_FORMAT_R32G32B32A32_SFLOAT, true},
    {"rgba32f_no_blend", VK_FORMAT_R32G32B32A32_SFLOAT, false},
    {"rgba16f_min_add", VK_FORMAT_R16G16B16A16_SFLOAT, true},
    {"r32f_min", VK_FORMAT_R32_SFLOAT, true},
    {"rgba32f_min_add_position_only", VK_FORMAT_R32G32B32A32_SFLOAT, true, VK_FORMAT_UNDEFINED, VK_COMPARE_OP_LESS, true},
    {"depth_always_no_early_z", VK_FORMAT_UNDEFINED, false, VK_FORMAT_D32_SFLOAT, VK_COMPARE_OP_ALWAYS, true, false},
    {"rgba32f_min_add_write_rga", VK_FORMAT_R32G32B32A32_SFLOAT, true, VK_FORMAT_UNDEFINED, VK_COMPARE_OP_LESS, false, true,
     VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_A_BIT},
    {"rg32f_min", VK_FORMAT_R32G32_SFLOAT, true},
    // A split count target (RG32F MIN + R32F ADD) needs independentBlend, which the host does not
    // enable: set countFormat on a variant only where it does.
};

// One recorded, submitted and timed light pass (GPU timestamps); -1 when anything failed.
double timeLightPass(host::VulkanHost& host, SingleTreeLightPass* pass, const ImageState& consumer) {
    return bench::submitAndTime(host, pass, [&](VkCommandBuffer cmd) { return recordLightPass(pass, cmd, consumer); });
}

// --growth: the cost of the pass as the leaves grow, measured side by side. Every leaf count has its
// own pass; each repetition times all of them back to back (the starting count rotates), so a slow
// stretch of the machine falls on neighbouring counts alike and the ratio time(10N)/time(N) of one
// repetition is a paired comparison (bench::medianOfPairedRatios), as the other headline ratios are.
// The pass uses the first of --encodings and --fit (so an instruction-count profile can isolate it).
int runGrowth(host::VulkanHost& host, Context* context, const Options& options, const ImageState& consumer) {
    struct Entry {
        bench::Foliage foliage;
        bench::SingleTreePassPtr pass;
        std::vector<double> ns;
    };
    const uint32_t size = options.sizes.front();
    std::vector<Entry> entries;
    for (uint32_t leafCount : options.leaves) {
        Entry e{bench::makeTree(leafCount), nullptr, {}};
        if (options.masks) addSyntheticMask(&e.foliage.geometry);
        LightPassDesc desc;
        desc.geometry = e.foliage.geometry.geometry();
        desc.masks = e.foliage.geometry.masks();
        desc.width = desc.height = size;
        desc.init = options.init;
        desc.fit = options.fit;
        desc.encoding = options.encodings.front();
        SingleTreeLightPass* rawPass = nullptr;
        if (createLightPass(context, desc, &rawPass) != Result::Success) {
            std::fprintf(stderr, "error: createLightPass failed for %u leaves\n", e.foliage.leafCount);
            return 1;
        }
        e.pass.reset(rawPass);
        DirectionalLight light;
        std::memcpy(light.direction, options.light, sizeof light.direction);
        if (setLight(e.pass.get(), light) != Result::Success) return 1;
        for (uint32_t w = 0; w < std::max(options.warmup, 1u); ++w) timeLightPass(host, e.pass.get(), consumer);
        entries.push_back(std::move(e));
    }
    const size_t n = entries.size();
    for (uint32_t rep = 0; rep < options.reps; ++rep)
        for (size_t k = 0; k < n; ++k) {
            Entry& e = entries[(k + rep) % n];
            e.ns.push_back(timeLightPass(host, e.pass.get(), consumer));
        }
    for (const Entry& e : entries) {
        for (double t : e.ns)
            if (!(t > 0)) {
                std::fprintf(stderr, "error: a timed pass failed (leaves %u)\n", e.foliage.leafCount);
                return 1;
            }
        std::printf("growth_time leaves=%u map=%u light_pass_ms=%.3f\n", e.foliage.leafCount, size,
                    bench::median(e.ns) * 1e-6);
    }
    for (size_t k = 1; k < n; ++k)
        std::printf("growth leaves=%u to=%u map=%u %s\n", entries[k - 1].foliage.leafCount, entries[k].foliage.leafCount,
                    size, bench::pairedFields("ratio", bench::pairedRatios(entries[k].ns, entries[k - 1].ns)).c_str());
    std::fflush(stdout);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Options options;
    if (!parseArgs(argc, argv, &options)) return 2;

    const char* threads = std::getenv("LP_NUM_THREADS");
    std::unique_ptr<host::VulkanHost> host =
        bench::makeHostOrSkip(std::string(" (LP_NUM_THREADS=") + (threads ? threads : "unset") + ")");
    if (!host) return 0;
    bench::ContextPtr context = bench::makeContext(*host);
    if (!context) return 1;
    std::printf("light direction: (%g, %g, %g), reps %u (median), warmup %u, masks %s\n", double(options.light[0]),
                double(options.light[1]), double(options.light[2]), options.reps, options.warmup,
                options.masks ? "synthetic ellipse" : "none (the default tree is opaque)");
    std::fflush(stdout);

    const ImageState consumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                              VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
    if (options.growth) {
        int status = runGrowth(*host, context.get(), options, consumer);
        context.reset();
        host.reset();
        const int errors = bench::validationErrors();
        if (errors > 0) std::fprintf(stderr, "error: %d validation error(s)\n", errors);
        return status != 0 || errors > 0 ? 1 : 0;
    }
    int failures = 0;
    for (uint32_t leafCount : options.leaves) {
        bench::Foliage foliage = bench::makeTree(leafCount);
        if (options.masks) addSyntheticMask(&foliage.geometry);
        const float opacity = meanOpacity(foliage.geometry);

        LightPassDesc desc;
        desc.geometry = foliage.geometry.geometry();
        desc.masks = foliage.geometry.masks();
        desc.width = desc.height = options.sizes.front();
        desc.init = options.init;
        desc.fit = options.fit;
        // One pass per encoding; they share the fit, so the depth pass's matrix is every pass's.
        std::vector<bench::SingleTreePassPtr> passes;
        for (LightMapEncoding encoding : options.encodings) {
            desc.encoding = encoding;
            SingleTreeLightPass* rawPass = nullptr;
            if (createLightPass(context.get(), desc, &rawPass) != Result::Success) {
                std::fprintf(stderr, "error: createLightPass failed for %u leaves (encoding %u)\n", foliage.leafCount,
                             uint32_t(encoding));
                return 1;
            }
            passes.emplace_back(rawPass);
            DirectionalLight light;
            std::memcpy(light.direction, options.light, sizeof light.direction);
            if (setLight(rawPass, light) != Result::Success) return 1;
        }
        desc.encoding = options.encodings.front();
        bench::SingleTreePassPtr& pass = passes.front();
        HostPasses hostPasses(*host, foliage, options.masks);

        for (uint32_t size : options.sizes) {
            for (bench::SingleTreePassPtr& p : passes)
                if (resizeLightMap(p.get(), size, size) != Result::Success) return 1;
            hostPasses.setMapSize(size);
            const LightMapInfo info = lightMapInfo(pass.get());
            std::vector<std::vector<double>> encodingNs(passes.size());
            // Canopy's passes in every encoding, the order rotating with the repetition.
            auto runEncodings = [&](uint32_t rep) {
                for (size_t k = 0; k < passes.size(); ++k) {
                    const size_t e = (k + rep) % passes.size();
                    encodingNs[e].push_back(timeLightPass(*host, passes[e].get(), consumer));
                }
            };
            // The depth pass first (every ratio's denominator), the floor second.
            std::vector<const RasterConfig*> configs{&kDepthPass, &kFloorPass};
            if (options.variants)
                for (const RasterConfig& v : kVariants) configs.push_back(&v);

            // Warm-up: the JIT happens at the first draw of each pipeline (and the upload).
            for (uint32_t w = 0; w < options.warmup; ++w) {
                runEncodings(w);
                for (const RasterConfig* c : configs) hostPasses.run(*c, info.worldToLight, opacity);
            }
            for (auto& ns : encodingNs) ns.clear();
            std::vector<std::vector<double>> hostNs(configs.size());
            for (uint32_t rep = 0; rep < options.reps; ++rep) {
                // Interleaved, order alternating, so drift (thermal, other load) hits both alike; the
                // floor sits next to Canopy's pass either way (canopy, floor, depth, ... / ..., depth,
                // floor, canopy), the depth pass one step further.
                const bool canopyFirst = rep % 2 == 0;
                if (canopyFirst) runEncodings(rep);
                for (size_t k = 0; k < configs.size(); ++k) {
                    const size_t step = canopyFirst ? k : configs.size() - 1 - k;
                    const size_t c = step < 2 ? 1 - step : step;  // floor (1) before depth (0), then the variants
                    hostNs[c].push_back(hostPasses.run(*configs[c], info.worldToLight, opacity));
                }
                if (!canopyFirst) runEncodings(rep);
            }
            const std::vector<double>& canopyNs = encodingNs.front();
            bool ok = true;
            for (const auto& ns : encodingNs)
                for (double t : ns) ok = ok && t > 0;
            for (auto& v : hostNs)
                for (double t : v) ok = ok && t > 0;
            if (!ok) {
                std::fprintf(stderr, "error: a timed pass failed (leaves %u, map %u)\n", foliage.leafCount, size);
                ++failures;
                continue;
            }
            const double lightMs = bench::median(canopyNs) * 1e-6;
            const double depthMs = bench::median(hostNs[0]) * 1e-6;
            std::printf("tree leaves=%u triangles=%u map=%u light_pass_ms=%.3f depth_pass_ms=%.3f floor_pass_ms=%.3f "
                        "light_pass_vs_depth_pass: %s light_pass_vs_floor: %s\n",
                        foliage.leafCount, foliage.triangleCount, size, lightMs, depthMs, bench::median(hostNs[1]) * 1e-6,
                        bench::pairedText(bench::pairedRatios(canopyNs, hostNs[0])).c_str(),
                        bench::pairedText(bench::pairedRatios(canopyNs, hostNs[1])).c_str());
            {
                // Canopy's own account of its memory at this map size (MemoryReport), for `canopy report`.
                LightPassDesc sized = desc;
                sized.width = sized.height = size;
                MemoryReport memory{};
                if (queryLightPassMemory(context.get(), sized, &memory) == Result::Success)
                    std::printf("light_pass_memory leaves=%u map=%u bytes=%llu\n", foliage.leafCount, size,
                                (unsigned long long)memory.totalBytes);
            }
            for (size_t e = 0; e < passes.size() && options.encodings.size() > 1; ++e)
                std::printf("encoding leaves=%u map=%u name=%s light_pass_ms=%.3f vs_depth_pass=%.3f vs_first=%.3f\n",
                            foliage.leafCount, size, bench::encodingName(options.encodings[e]),
                            bench::median(encodingNs[e]) * 1e-6, bench::medianOfPairedRatios(encodingNs[e], hostNs[0]),
                            bench::medianOfPairedRatios(encodingNs[e], encodingNs[0]));
            for (size_t c = 2; c < configs.size(); ++c) {
                const double ms = bench::median(hostNs[c]) * 1e-6;
                std::printf("variant leaves=%u map=%u name=%s ms=%.3f vs_depth_pass=%.3f\n", foliage.leafCount, size,
                            configs[c]->name, ms, ms / depthMs);
            }
            if (options.variants) {
                // Fragments: every rasterised fragment reaches the blend of the light pass (no
                // depth test); the depth pass shades / writes only those passing LESS.
                uint64_t rasterised = 0, passed = 0;
                hostPasses.run(kVariants[0], info.worldToLight, opacity, &rasterised);
                hostPasses.run(kDepthPass, info.worldToLight, opacity, &passed);
                std::printf("fragments leaves=%u map=%u rasterised=%llu depth_pass_passed=%llu ratio=%.3f\n",
                            foliage.leafCount, size, (unsigned long long)rasterised, (unsigned long long)passed,
                            passed ? double(rasterised) / double(passed) : 0.0);
            }
            std::fflush(stdout);
        }
    }
    context.reset();
    host.reset();  // the validation layer reports leaks at device destruction: count those too
    return bench::exitStatus("canopy_bench_light", failures == 0);
}
