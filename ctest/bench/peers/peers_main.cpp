// canopy_peers: Canopy against the published foliage/hair shadow techniques on the same foliage,
// light, map size and leaf transparency (docs/peers.md):
//   canopy_stepped, canopy_transmittance, canopy_eq4
//                                     Canopy's own light pass (the library), read through
//                                     glsl/canopy_lighting.glsl (the stepped model, the renderer's default;
//                                     the transmittance model; Eq. 4 as written)
//   shadow_map_pcf                    depth shadow map, alpha-tested leaves, 3x3 PCF (binary leaves)
//   opacity_shadow_maps_8, _16        Kim & Neumann 2001, K slices along the light
//   deep_opacity_maps_3               Yuksel & Keyser 2008, depth pass + 3 layers from the first depth
//   fourier_opacity_maps_7            Jansen & Bavoil 2010, 7 Fourier coefficients of the absorption
//   moment_shadow_maps_4              Peters et al. 2016, translucent occluders: 4 power moments + b0
//   moment_shadow_maps_4_interp       the same, G between the bounds, overestimation 0.25 (Münstermann et al. 2018)
//   hashed_shadow_map, _temporal      a depth map whose leaf fragments survive with probability opacity by
//                                     a stable hash (Wyman & McGuire 2017), 3x3 PCF; the temporal row is
//                                     the mean of 8 frames with their own seeds (as a TAA history holds)
// Each light pass is a real Vulkan pass (shaders in ctest/bench/peers/), timed with GPU timestamps;
// peers_eval.comp reads each method's maps at the points canopy_lighting_error uses (leaf points,
// ground grid, wood points) and compares the light transmittance with the exact ray cast
// (ctest/reference: the product of the transparencies of the leaves on the ray, wood opaque).
// The wood's opaque shadow is no method's: one shared occluder depth map multiplies every method's
// value alike (its cost is in the peers_wood line, in no method's time).
//
// Output (one line per measurement; `canopy report` reads them):
//   device: <name>
//   peers_scene scene=S leaves=N triangles=N wood_triangles=N masks=0|1 foliage_points=N receiver_points=N ...
//   peers_wood scene=S map=N occluder_map_ms=X floor_foliage_mae=X floor_receiver_mae=X
//   peer scene=S map=N method=M passes=N targets=N bytes_per_texel=N light_pass_ms=X shading_ms=X
//        foliage_mae=X foliage_rms=X foliage_p95=X receiver_mae=X receiver_rms=X receiver_p95=X
//        flicker=X exact_flicker=X
// flicker: mean |V(frame + 1) - V(frame)| over the leaf points while the light turns by --flicker-step
// degrees per frame about the vertical (foliage transmittance only, no wood), exact_flicker the same
// for the exact transmittance.
#include <glm/glm.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

#include "bench_common.h"
#include "peer_gpu.h"
#include "peer_scene.h"

using namespace canopy;
using namespace canopy::peers;

namespace {

struct Options {
    std::string scene = "default";
    uint32_t leaves = 0;
    std::vector<uint32_t> sizes{512, 1024, 2048};
    std::vector<std::string> methods;   // empty = all
    uint32_t pointsPerLeaf = 2, woodPoints = 2000;
    uint32_t reps = 5, warmup = 1;
    uint32_t shadeLookups = 1u << 20;
    uint32_t flickerFrames = 16;
    double flickerStepDegrees = 0.25;
    float light[3] = {bench::kDefaultLight[0], bench::kDefaultLight[1], bench::kDefaultLight[2]};
    PeerOptions peer;
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"Canopy against the peer techniques on the same foliage, light and map size: light-pass and shading GPU "
                 "time, light error against the exact ray cast, flicker under a turning light",
                 "canopy_peers"};
    app.add_option("--scene", o->scene,
                   "default (the procedural tree), birch (ctest/data/birch), forest (nine procedural trees 6 m apart; "
                   "--leaves per tree asset, default 2000), or a glTF file")
        ->capture_default_str();
    bench::addUint(app, "--leaves", &o->leaves, 0, 0xFFFFFFFFu, "leaves of the procedural tree (0: its default count)");
    bench::addList(app, "--sizes", &o->sizes, 8, 4096, "light map sizes");
    std::string methods;
    for (const MethodSpec& m : allMethods()) methods += std::string(methods.empty() ? "" : ", ") + m.name;
    app.add_option_function<std::string>(
        "--methods",
        [o](const std::string& text) {
            o->methods.clear();
            if (text == "all") return;
            std::stringstream names(text);
            std::string name;
            while (std::getline(names, name, ',')) {
                bool known = false;
                for (const MethodSpec& m : allMethods()) known = known || name == m.name;
                if (!known) throw CLI::ValidationError("--methods", "unknown method '" + name + "'");
                o->methods.push_back(name);
            }
        },
        "all, or a subset of the methods (at least one canopy_* method): " + methods);
    bench::addUint(app, "--points-per-leaf", &o->pointsPerLeaf, 0, 64, "random points per leaf, besides its centre");
    bench::addUint(app, "--wood-points", &o->woodPoints, 0, 1000000, "random receiver points on the trunk and branches");
    bench::addUint(app, "--reps", &o->reps, 1, 1000, "timed repetitions");
    bench::addUint(app, "--warmup", &o->warmup, 0, 0xFFFFFFFFu, "untimed repetitions first");
    bench::addUint(app, "--shade-lookups", &o->shadeLookups, 1, 1u << 24, "lookups per shading-time run (each method's lookup alone)");
    bench::addUint(app, "--flicker-frames", &o->flickerFrames, 0, 1000, "frames of the turning light (0: no flicker columns)");
    bench::addNumber(app, "--flicker-step", &o->flickerStepDegrees, 1e-4, 45.0, "the light's turn per frame, degrees");
    bench::addDirection(app, "--light", o->light, "light direction x,y,z");
    app.add_option_function<std::string>(
           "--maps", [o](const std::string& v) { o->peer.sixteenBitMaps = v == "16f"; },
           "the peers' colour maps in RGBA16F (default) or RGBA32F (moment shadow maps: always 32-bit)")
        ->check(CLI::IsMember({"16f", "32f"}));
    bench::addFloat(app, "--bias-texels", &o->peer.biasTexels, 0.f, 64.f, "depth maps: lookup bias in texel widths of depth");
    bench::addFloat(app, "--slope-bias", &o->peer.slopeBias, 0.f, 64.f, "depth maps: the rasteriser's slope-scaled depth bias");
    bench::addFloat(app, "--deep-layer", &o->peer.deepLayerSize, 1e-3f, 1.f, "deep opacity maps: layer size in light-clip depth");
    bench::addFloat(app, "--moment-overestimation", &o->peer.momentOverestimation, 0.f, 1.f,
                    "moment_shadow_maps_4_interp: the fraction in front = the lower bound + this x the reconstruction's weight");
    return bench::parseCommandLine(app, argc, argv);
}

std::vector<MethodSpec> selectedMethods(const Options& o) {
    std::vector<MethodSpec> out;
    for (const MethodSpec& m : allMethods())
        if (o.methods.empty() || std::find(o.methods.begin(), o.methods.end(), m.name) != o.methods.end()) out.push_back(m);
    return out;
}

glm::dvec3 turned(const glm::dvec3& light, double degrees) {
    const double r = degrees * 3.14159265358979323846 / 180.0, c = std::cos(r), s = std::sin(r);
    return glm::normalize(glm::dvec3(c * light.x + s * light.z, light.y, -s * light.x + c * light.z));
}

bench::ErrorStats errorOver(const std::vector<float>& value, const std::vector<double>& exact, size_t begin, size_t end) {
    std::vector<double> e;
    for (size_t i = begin; i < end; ++i) e.push_back(std::abs(double(value[i]) - exact[i]));
    return bench::errorStats(e);
}

// Mean |V(f+1) - V(f)| over frames and the first `count` points.
double flickerOf(const std::vector<std::vector<double>>& frames, size_t count) {
    double sum = 0;
    size_t n = 0;
    for (size_t f = 1; f < frames.size(); ++f)
        for (size_t i = 0; i < count; ++i, ++n) sum += std::abs(frames[f][i] - frames[f - 1][i]);
    return n ? sum / double(n) : 0.0;
}

struct Row {
    const MethodSpec* method;
    std::vector<double> lightNs, shadeNs;
    bench::ErrorStats foliage, receivers;
    std::vector<std::vector<double>> frames;   // flicker: V per frame at the leaf points
    TemporalWindow window;                     // hashed_shadow_map_temporal: its last frames
};

// The row's values at every point with the current light: one lookup of its maps, or for the
// temporal row the mean of its window, filled with the seeds firstSeed.. (each frame rendered).
bool evaluateRow(PeerPasses& passes, PeerEvaluator& evaluator, Row& r, uint32_t firstSeed, uint32_t frames, bool wood,
                 std::vector<float>* values) {
    if (r.method->technique != Technique::HashedTemporal) return evaluator.evaluate(*r.method, passes, wood, values);
    for (uint32_t f = 0; f < frames; ++f)
        if (!r.window.frame(passes, evaluator, *r.method, firstSeed + f, wood, values)) return false;
    return true;
}

// The inputs every map size shares: the scene, its points and their exact values.
struct Study {
    const Options& options;
    PeerScene scene;
    PointSet points;
    glm::dvec3 light;
    std::vector<double> exact, exactFoliage;      // at every point: wood opaque / foliage only
    std::vector<std::vector<double>> exactFrames; // flicker frames, leaf points, foliage only
};

// Renders the row's light pass unless an earlier row of this frame already rendered the same pass
// (Canopy's model rows read one map).
bool renderOnce(PeerPasses& passes, const std::vector<Row>& rows, size_t index) {
    const MethodSpec& m = *rows[index].method;
    for (size_t k = 0; k < index; ++k) {
        const MethodSpec& other = *rows[k].method;
        if (m.technique == Technique::Canopy && other.technique == Technique::Canopy && m.configure == other.configure)
            return true;
    }
    return passes.render(m) >= 0;
}

bool timeAndMeasure(const Study& st, PeerPasses& passes, PeerEvaluator& evaluator, std::vector<Row>& rows) {
    const Options& o = st.options;
    if (!passes.setLight(st.light)) return false;
    // Light passes, interleaved with the starting method rotating, so drift hits every method alike.
    for (uint32_t w = 0; w < o.warmup; ++w)
        for (Row& r : rows) passes.render(*r.method);
    for (uint32_t rep = 0; rep < o.reps; ++rep)
        for (size_t k = 0; k < rows.size(); ++k) {
            Row& r = rows[(k + rep) % rows.size()];
            r.lightNs.push_back(passes.render(*r.method));
        }
    std::vector<float> values;
    for (size_t k = 0; k < rows.size(); ++k) {
        Row& r = rows[k];
        // The temporal row converged: a full window of seeds 0..N-1 under this light.
        r.window.clear();
        if (!renderOnce(passes, rows, k) || !evaluateRow(passes, evaluator, r, 0, r.method->parameter, true, &values)) return false;
        const size_t leaves = st.points.leaves, all = st.points.points.size();
        r.foliage = errorOver(values, st.exact, 0, leaves);
        r.receivers = errorOver(values, st.exact, leaves, all);
        for (uint32_t rep = 0; rep < o.warmup + o.reps; ++rep) {
            const double ns = evaluator.timeShading(*r.method, passes, o.shadeLookups);
            if (rep >= o.warmup) r.shadeNs.push_back(ns);
        }
    }
    return true;
}

bool measureFlicker(const Study& st, PeerPasses& passes, PeerEvaluator& evaluator, std::vector<Row>& rows) {
    std::vector<float> values;
    for (Row& r : rows) r.window.clear();
    for (uint32_t f = 0; f < st.options.flickerFrames; ++f) {
        if (!passes.setLight(turned(st.light, f * st.options.flickerStepDegrees))) return false;
        for (size_t k = 0; k < rows.size(); ++k) {
            // The temporal row: a full window under the first light, then one new seed per frame
            // (its earlier frames, under the earlier lights, stay in the window as in a TAA history).
            const uint32_t window = rows[k].method->parameter;
            const uint32_t firstSeed = f == 0 ? 0 : window + f - 1, frames = f == 0 ? window : 1;
            if (!renderOnce(passes, rows, k) || !evaluateRow(passes, evaluator, rows[k], firstSeed, frames, false, &values))
                return false;
            rows[k].frames.emplace_back(values.begin(), values.begin() + long(st.points.leaves));
        }
    }
    return true;
}

void printRows(const Study& st, uint32_t size, const std::vector<Row>& rows) {
    const uint32_t colourBytes = st.options.peer.sixteenBitMaps ? 8 : 16;
    const double exactFlicker = flickerOf(st.exactFrames, st.points.leaves);
    for (const Row& r : rows) {
        if (r.method->technique == Technique::WoodOnly) continue;
        const MethodCost c = costOf(*r.method, colourBytes);
        std::printf("peer scene=%s map=%u method=%s passes=%u targets=%u bytes_per_texel=%u light_pass_ms=%.3f "
                    "shading_ms=%.3f foliage_mae=%.4f foliage_rms=%.4f foliage_p95=%.4f receiver_mae=%.4f "
                    "receiver_rms=%.4f receiver_p95=%.4f",
                    st.scene.name.c_str(), size, r.method->name, c.passes, c.targets, c.bytesPerTexel,
                    bench::median(r.lightNs) * 1e-6, bench::median(r.shadeNs) * 1e-6, r.foliage.mae, r.foliage.rms,
                    r.foliage.p95, r.receivers.mae, r.receivers.rms, r.receivers.p95);
        if (st.options.flickerFrames > 1)
            std::printf(" flicker=%.5f exact_flicker=%.5f", flickerOf(r.frames, st.points.leaves), exactFlicker);
        std::printf("\n");
    }
    std::fflush(stdout);
}

// The floor every method shares: the exact foliage transmittance times the occluder map's wood term.
void printWoodFloor(const Study& st, PeerPasses& passes, PeerEvaluator& evaluator, uint32_t size) {
    static const MethodSpec woodOnly{"wood_only", "wood only", Technique::WoodOnly, 0};
    std::vector<float> wood;
    if (!passes.setLight(st.light) || !evaluator.evaluate(woodOnly, passes, true, &wood)) return;
    std::vector<float> floorValues(wood.size());
    for (size_t i = 0; i < wood.size(); ++i) floorValues[i] = float(st.exactFoliage[i] * wood[i]);
    const bench::ErrorStats f = errorOver(floorValues, st.exact, 0, st.points.leaves);
    const bench::ErrorStats r = errorOver(floorValues, st.exact, st.points.leaves, st.points.points.size());
    std::printf("peers_wood scene=%s map=%u occluder_map_ms=%.3f floor_foliage_mae=%.4f floor_receiver_mae=%.4f\n",
                st.scene.name.c_str(), size, passes.woodNanoseconds() * 1e-6, f.mae, r.mae);
}

int runSizes(host::VulkanHost& host, Context* context, const Study& st) {
    const std::vector<MethodSpec> methods = selectedMethods(st.options);
    PeerOptions po = st.options.peer;
    po.firstSize = st.options.sizes.front();
    PeerPasses passes(host, context, st.scene, methods, po);
    if (!passes.ok()) return 1;
    PeerEvaluator evaluator(host, st.points.points, st.options.shadeLookups, st.scene.sceneAlpha);
    for (uint32_t size : st.options.sizes) {
        if (!passes.resize(size)) {
            std::fprintf(stderr, "error: resizing the maps to %u failed\n", size);
            return 1;
        }
        std::vector<Row> rows;
        for (const MethodSpec& m : methods) rows.push_back({&m, {}, {}, {}, {}, {}, {}});
        if (!timeAndMeasure(st, passes, evaluator, rows) || !measureFlicker(st, passes, evaluator, rows)) {
            std::fprintf(stderr, "error: a light pass or an evaluation failed at map %u\n", size);
            return 1;
        }
        for (const Row& r : rows)
            for (double t : r.lightNs)
                if (!(t >= 0)) {
                    std::fprintf(stderr, "error: a timed pass of %s failed at map %u\n", r.method->name, size);
                    return 1;
                }
        printWoodFloor(st, passes, evaluator, size);
        printRows(st, size, rows);
    }
    return 0;
}

void describe(const Study& st) {
    const auto& g = st.scene.foliage;
    double foliageMean = 0, receiverMean = 0;
    size_t woodShadowed = 0;
    for (size_t i = 0; i < st.points.points.size(); ++i) {
        (i < st.points.leaves ? foliageMean : receiverMean) += st.exact[i];
        if (i < st.points.leaves && st.exact[i] == 0.0 && st.exactFoliage[i] > 0.0) ++woodShadowed;
    }
    const size_t receivers = st.points.ground + st.points.wood;
    std::printf("peers_scene scene=%s leaves=%u triangles=%zu wood_triangles=%zu masks=%d foliage_points=%zu "
                "receiver_points=%zu ground_points=%zu wood_points=%zu scene_alpha=%.3f light=%.4f,%.4f,%.4f "
                "exact_foliage_mean=%.4f exact_receiver_mean=%.4f foliage_points_in_wood_shadow=%zu\n",
                st.scene.name.c_str(), g.leafCount, g.indices.size() / 3, st.scene.wood.size() / 3, g.maskLayersCount > 0 ? 1 : 0,
                st.points.leaves, receivers, st.points.ground, st.points.wood, st.scene.sceneAlpha, st.light.x, st.light.y,
                st.light.z, foliageMean / double(std::max<size_t>(st.points.leaves, 1)),
                receiverMean / double(std::max<size_t>(receivers, 1)), woodShadowed);
    std::fflush(stdout);
}

int run(const Options& options) {
    std::unique_ptr<host::VulkanHost> host = bench::makeHostOrSkip();
    if (!host) return 0;
    std::string error;
    bench::ContextPtr context = bench::makeContext(*host);
    if (!context) return 1;
    Study st{options, {}, {}, glm::normalize(glm::dvec3(options.light[0], options.light[1], options.light[2])), {}, {}, {}};
    if (!loadPeerScene(options.scene, options.leaves, &st.scene, &error)) {
        std::fprintf(stderr, "canopy_peers: error: %s\n", error.c_str());
        return 1;
    }
    st.points = makePoints(st.scene, st.light, options.pointsPerLeaf, options.woodPoints);
    const ExactReference exact(st.scene);
    exact.transmittance(st.light, st.points.points, &st.exact, &st.exactFoliage);
    const std::vector<SamplePoint> leafPoints(st.points.points.begin(), st.points.points.begin() + long(st.points.leaves));
    for (uint32_t f = 0; f < options.flickerFrames; ++f) {
        std::vector<double> withWood, foliage;
        exact.transmittance(turned(st.light, f * options.flickerStepDegrees), leafPoints, &withWood, &foliage);
        st.exactFrames.push_back(std::move(foliage));
    }
    describe(st);
    const int status = runSizes(*host, context.get(), st);
    context.reset();
    host.reset();  // the validation layer reports leaks at device destruction: count those too
    return bench::exitStatus("canopy_peers", status == 0);
}

}  // namespace

int main(int argc, char** argv) {
    Options options;
    if (!parseArgs(argc, argv, &options)) return 2;
    const auto start = std::chrono::steady_clock::now();
    int status = 1;
    try {
        status = run(options);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "canopy_peers: error: %s\n", e.what());
    }
    std::printf("total wall time %.1f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    return status;
}
