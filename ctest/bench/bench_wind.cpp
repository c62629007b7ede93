// canopy_bench_wind: what the wind costs and how wrong its approximations are (docs/wind.md; the
// report's wind section, samples/canopy/report_wind.cpp).
//
//   canopy_bench_wind [--leaves N] [--map M] [--reps R] [--strength S] [--frames F] [--fps F]
//                     [--bake-n N] [--rebake 32,64,128] [--size WxH] [--only light|v|bake]
//
//   light  Canopy's light pass on the default tree with the wind on and off (the same pass, setWind
//          between the records; the wind pipeline is the kSpecWind one), interleaved, R repetitions:
//          `wind kind=light_pass ... ratio=` and the headline `light_pass_wind_vs_rest:`.
//   v      V (the transmittance the frame applies to the direct light, the renderer's AOV) against the
//          exact ray cast (ctest/aov_reference.h) at the rest pose and at posed frames, the ray cast
//          made on the CPU-posed scene (canopy::scene::poseScene, the shaders' twin): per class the
//          mean absolute error; the headline `wind_posed_v_error_vs_rest:` (foliage).
//   bake   the baked ambient under wind: the rest pose's bake (N = bake-n) against a re-bake at every
//          pose of F frames at the same N (the reference), and per-frame low-resolution re-bakes
//          (render::PoseBaker: one bake over host buffers, re-recorded per pose) at each --rebake N
//          against the same reference; per leaf side the error of Eq. 3's term (luminance of A,
//          relative to the mean reference term): mean and p95, and each re-bake's cost.
#include <canopy/canopy.h>
#include <canopy/scene_wind.h>
#include <canopy/wind.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "aov_reference.h"
#include "leaf_fixtures.h"
#include "bench_common.h"
#include "pose_bake.h"
#include "scene_bake.h"
#include "scene_renderer.h"

using namespace canopy;

namespace {

struct Options {
    uint32_t leaves = 4000, map = 1024, reps = 5, frames = 24, bakeN = 256;
    bench::ImageSize size{320, 240};
    float strength = 1.f, fps = 24.f;
    std::vector<uint32_t> rebake{32, 64, 128};
    std::string only;
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"the light pass with the wind on / off, V posed and at rest against the exact ray cast, the rest-pose "
                 "bake's error over an animation and the per-frame re-bake's cost and error",
                 "canopy_bench_wind"};
    const uint32_t most = 0xFFFFFFFFu;
    bench::addUint(app, "--leaves", &o->leaves, 0, most, "leaves of the default tree");
    bench::addUint(app, "--map", &o->map, 8, 8192, "light-map size");
    bench::addUint(app, "--reps", &o->reps, 1, most, "timed repetitions");
    bench::addUint(app, "--frames", &o->frames, 1, most, "frames of the animation");
    bench::addUint(app, "--bake-n", &o->bakeN, 16, 4096, "the rest-pose bake's face size");
    bench::addList(app, "--rebake", &o->rebake, 16, 4096, "the per-frame re-bake's face sizes");
    bench::addFloat(app, "--strength", &o->strength, 0.f, 1e6f, "WindDesc::strength");
    bench::addFloat(app, "--fps", &o->fps, 1e-3f, 1e4f, "frames per second of the animation");
    bench::addImageSize(app, "--size", &o->size, "the V frames' image");
    app.add_option("--only", o->only, "that part alone")->check(CLI::IsMember({"light", "v", "bake"}));
    return bench::parseCommandLine(app, argc, argv);
}

WindDesc windAt(const Options& o, double time) {
    WindDesc w;
    w.time = time;
    w.strength = o.strength;
    w.gust = 0.3f;
    w.direction[0] = 0.94f, w.direction[2] = 0.34f;
    return w;
}

double readTiming(const LightPass* pass) {
    double ns = 0.0;
    return readLightPassTiming(pass, &ns) == Result::Success ? ns * 1e-6 : 0.0;
}

// ---- light pass: wind on / off ----
// One mesh (the default tree with its wind weights), one identity instance from a host buffer whose
// world bounds hold every pose, so both records fit the same map: the ratio is the vertex stage's
// wind code alone. (The single-tree layer grows its fit by the wind's reach instead, so there the
// posed map has larger texels and fewer fragments to blend: `fit_grown_ratio`, for information.)
struct LightPassRig {
    bench::ContextPtr context;
    test::FoliageMeshPtr mesh;
    bench::LightPassPtr pass;
    host::HostBuffer identity{};
    FoliageDraw draw;
};

bool makeRig(host::VulkanHost& host, const Options& o, const bench::Foliage& tree, float reach, LightPassRig* rig) {
    rig->context = bench::makeContext(host);
    if (!rig->context) return false;
    FoliageMeshDesc meshDesc;
    meshDesc.arrays = tree.geometry.geometry();
    FoliageMesh* mesh = nullptr;
    if (createFoliageMesh(rig->context.get(), meshDesc, &mesh) != Result::Success) return false;
    rig->mesh.reset(mesh);
    InstancedLightPassDesc passDesc;
    passDesc.width = passDesc.height = o.map;
    passDesc.cascadeCount = 1;
    passDesc.maxInstances = 0;
    LightPass* pass = nullptr;
    if (createInstancedLightPass(rig->context.get(), passDesc, &pass) != Result::Success) return false;
    rig->pass.reset(pass);
    rig->identity = host.createBuffer(48, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, true);
    const float rows[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    std::memcpy(rig->identity.mapped, rows, sizeof rows);
    rig->draw.mesh = mesh;
    rig->draw.instanceCount = 1;
    rig->draw.transformBuffer = rig->identity.buffer;
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (size_t v = 0; v < tree.geometry.positions.size() / 3; ++v) {
        const glm::vec3 p(tree.geometry.positions[3 * v], tree.geometry.positions[3 * v + 1], tree.geometry.positions[3 * v + 2]);
        lo = glm::min(lo, p), hi = glm::max(hi, p);
    }
    for (int k = 0; k < 3; ++k) rig->draw.worldBoundsMin[k] = lo[k] - reach, rig->draw.worldBoundsMax[k] = hi[k] + reach;
    return true;
}

bool measureLightPass(host::VulkanHost& host, const Options& o) {
    bench::Foliage tree = bench::makeTree(o.leaves);
    scene::attachWind(tree.geometry, tree.scene, scene::computeWindWeights(tree.scene));
    float reach = 0.f;
    for (size_t v = 0; v < tree.geometry.positions.size() / 3; ++v) {
        const float* w = &tree.geometry.wind[8 * v];
        const glm::vec3 p(tree.geometry.positions[3 * v], tree.geometry.positions[3 * v + 1], tree.geometry.positions[3 * v + 2]);
        reach = std::max(reach, wind::displacementBound(p, glm::vec4(w[0], w[1], w[2], w[3]), glm::vec4(w[4], w[5], w[6], w[7]),
                                                        wind::peakStrength(windAt(o, 0.0))));
    }
    LightPassRig rig;
    if (!makeRig(host, o, tree, reach, &rig)) return false;
    LightPassFrame frame;
    std::memcpy(frame.light.direction, bench::kDefaultLight, sizeof frame.light.direction);
    frame.draws = &rig.draw;
    frame.drawCount = 1;
    std::vector<double> rest, windy;
    float fit[16] = {};
    bool sameFit = true;  // every record fitted the same matrix (the rest record of repetition 0's)
    for (uint32_t r = 0; r <= o.reps; ++r) {  // repetition 0 warms both pipelines up
        for (const bool first : {false, true}) {
            const bool on = first == (r % 2 == 0);  // alternate which goes first: no order bias
            const WindDesc wind = windAt(o, 1.0 + r);
            frame.wind = on ? &wind : nullptr;
            host.submitAndWait([&](VkCommandBuffer cmd) { recordLightPassFrame(rig.pass.get(), cmd, frame); });
            if (r > 0) (on ? windy : rest).push_back(readTiming(rig.pass.get()));
            const LightCascadesInfo info = lightCascadesInfo(rig.pass.get());
            if (r == 0 && !on) std::memcpy(fit, info.cascades[0].worldToLight, sizeof fit);
            sameFit = sameFit && std::memcmp(fit, info.cascades[0].worldToLight, sizeof fit) == 0;
        }
    }
    const bench::PairedRatios paired = bench::pairedRatios(windy, rest);
    const double ratio = paired.median;
    std::printf("wind kind=light_pass leaves=%u map=%u reps=%u rest_ms=%.3f wind_ms=%.3f ratio=%.4f same_fit=%d\n", tree.leafCount, o.map,
                o.reps, bench::median(rest), bench::median(windy), ratio, sameFit ? 1 : 0);
    std::printf("light_pass_wind_vs_rest: %s\n", bench::pairedText(paired).c_str());
    rig.pass.reset();
    rig.mesh.reset();
    host.destroy(rig.identity);
    return true;
}

// ---- V against the exact ray cast, rest and posed ----
test::AovPlanes planesOf(const render::RenderedImage& image) {
    test::AovPlanes p;
    p.width = image.aov.width;
    p.height = image.aov.height;
    for (size_t i = 0; i < size_t(p.width) * p.height; ++i) {
        p.positionClass.emplace_back(image.aov.position[4 * i], image.aov.position[4 * i + 1], image.aov.position[4 * i + 2],
                                     image.aov.position[4 * i + 3]);
        p.v.push_back(image.aov.visibility[4 * i]);
    }
    return p;
}

void printV(const char* pose, double time, const test::AovError& e) {
    for (const auto& [name, c] : {std::pair{"foliage", &e.foliage}, std::pair{"receiver", &e.receiver}})
        std::printf("wind kind=v_error pose=%s time=%.3f class=%s pixels=%zu mae=%.5f mean_exact=%.4f mean_v=%.4f\n", pose, time, name,
                    c->pixels, c->meanAbsolute, c->meanExact, c->meanRendered);
}

bool measureV(host::VulkanHost& host, const Options& o) {
    scene::ProceduralTreeParams params;
    params.leafCount = o.leaves;
    const scene::Scene scene = scene::makeProceduralTree(params);
    const scene::SceneWind weights = scene::computeWindWeights(scene);
    render::RenderSettings s;
    // V against the exact ray cast of the leaf transparency alpha: the paper's leaf (its light map passes
    // alpha straight; the physical leaf's V is its holes' alone, docs/lighting.md "The leaf").
    s.leafModel = render::LeafModel::Paper;
    s.width = o.size.width;
    s.height = o.size.height;
    s.aovs = true;
    s.wind = true;
    s.lightMapSize = o.map;
    std::string error;
    std::unique_ptr<render::SceneRenderer> renderer = render::SceneRenderer::create(host, scene, s, &error);
    render::FrameParams frame;
    if (!renderer || !renderer->frameFromSettings(&frame, &error)) return std::fprintf(stderr, "canopy_bench_wind: %s\n", error.c_str()), false;
    const glm::dvec3 light = glm::normalize(glm::dvec3(frame.lightDirection));
    double restError = 0, posedError = 0;
    const double times[] = {0.0, 0.7, 1.9, 3.1, 4.6};  // 0: the rest pose (strength 0)
    for (double t : times) {
        frame.wind = windAt(o, t);
        if (t == 0.0) frame.wind.strength = 0.f;
        render::RenderedImage image;
        if (!renderer->renderFrame(frame, &image, nullptr, &error)) return std::fprintf(stderr, "canopy_bench_wind: %s\n", error.c_str()), false;
        const scene::Scene posed = scene::poseScene(scene, weights, frame.wind);
        const test::AovError e = test::aovError(planesOf(image), *test::castersOf(posed), light, 1e-3);
        printV(t == 0.0 ? "rest" : "posed", t, e);
        (t == 0.0 ? restError : posedError) += e.foliage.meanAbsolute;
    }
    posedError /= double(std::size(times) - 1);
    const double ratio = restError > 0 ? posedError / restError : 0.0;
    std::printf("wind kind=v_summary strength=%g map=%u size=%ux%u rest_mae=%.5f posed_mae=%.5f ratio=%.4f\n", double(o.strength), o.map,
                o.size.width, o.size.height, restError, posedError, ratio);
    std::printf("wind_posed_v_error_vs_rest: %.4f\n", ratio);
    return true;
}

// ---- the bake under wind ----
// Per leaf side the luminance of Eq. 3's term.
std::vector<double> termLuminance(const scene::SceneBakeResult& r) {
    std::vector<double> out;
    for (const AmbientTerm& t : r.terms)
        for (const glm::dvec3& a : {t.front, t.back}) out.push_back(0.2126 * a.x + 0.7152 * a.y + 0.0722 * a.z);
    return out;
}

struct Accumulated {
    std::vector<double> errors;  // relative to the mean reference term
    double rasterMs = 0, countMs = 0, wallMs = 0, eq3Ms = 0;
};

void accumulate(const std::vector<double>& value, const std::vector<double>& reference, Accumulated* acc) {
    double mean = 0;
    for (double r : reference) mean += r;
    mean = mean / double(std::max<size_t>(reference.size(), 1));
    for (size_t i = 0; i < value.size() && i < reference.size(); ++i) acc->errors.push_back(std::abs(value[i] - reference[i]) / mean);
}

void printBake(const char* source, uint32_t n, const Accumulated& a, uint32_t frames) {
    const bench::ErrorStats e = bench::errorStats(a.errors);
    std::printf("wind kind=bake_error source=%s n=%u frames=%u mean=%.5f p95=%.5f", source, n, frames, e.mae, e.p95);
    if (a.wallMs > 0)
        std::printf(" raster_ms=%.3f count_ms=%.3f eq3_ms=%.3f wall_ms=%.3f", a.rasterMs / frames, a.countMs / frames, a.eq3Ms / frames,
                    a.wallMs / frames);
    std::printf("\n");
}

// Every bake here is a PoseBaker (one bake over host buffers, its six views framing the rest bounds
// grown by the wind's reach), so the reference, the rest pose and the low-resolution re-bakes share
// one framing: the errors are the motion's and the resolution's, not a shifted texel grid's.
bool measureBake(host::VulkanHost& host, const Options& o) {
    scene::ProceduralTreeParams params;
    params.leafCount = o.leaves;
    const scene::Scene rest = scene::makeProceduralTree(params);
    render::SceneBakeSettings settings;
    settings.resolution = o.bakeN;
    std::string error;
    const std::unique_ptr<render::PoseBaker> reference = render::PoseBaker::create(host, rest, settings, windAt(o, 0.0), &error);
    if (!reference) return std::fprintf(stderr, "%s\n", error.c_str()), false;
    scene::SceneBakeResult restResult;
    scene::Scene restBaked;
    WindDesc calm = windAt(o, 0.0);
    calm.strength = 0.f;
    if (!reference->bake(calm, &restBaked, &restResult, nullptr, &error)) return std::fprintf(stderr, "%s\n", error.c_str()), false;
    const std::vector<double> restTerms = termLuminance(restResult);
    std::vector<std::unique_ptr<render::PoseBaker>> bakers;
    for (uint32_t n : o.rebake) {
        render::SceneBakeSettings low = settings;
        low.resolution = n;
        bakers.push_back(render::PoseBaker::create(host, rest, low, windAt(o, 0.0), &error));
        if (!bakers.back()) return std::fprintf(stderr, "%s\n", error.c_str()), false;
    }
    Accumulated atRest;
    std::vector<Accumulated> rebaked(o.rebake.size());
    for (uint32_t f = 0; f < o.frames; ++f) {
        const WindDesc wind = windAt(o, double(f) / double(o.fps));
        scene::Scene posed;
        scene::SceneBakeResult posedResult;
        if (!reference->bake(wind, &posed, &posedResult, nullptr, &error)) return std::fprintf(stderr, "%s\n", error.c_str()), false;
        const std::vector<double> referenceTerms = termLuminance(posedResult);
        accumulate(restTerms, referenceTerms, &atRest);
        for (size_t k = 0; k < bakers.size(); ++k) {
            scene::Scene lowPosed;
            scene::SceneBakeResult low;
            render::PoseBakeTiming timing;
            if (!bakers[k]->bake(wind, &lowPosed, &low, &timing, &error)) return std::fprintf(stderr, "%s\n", error.c_str()), false;
            accumulate(termLuminance(low), referenceTerms, &rebaked[k]);
            rebaked[k].rasterMs += timing.gpuRasterMs, rebaked[k].countMs += timing.gpuCountMs;
            rebaked[k].eq3Ms += timing.eq3Ms, rebaked[k].wallMs += timing.wallMs;
        }
    }
    printBake("rest_pose", o.bakeN, atRest, o.frames);
    size_t triangles = 0;
    for (const scene::Primitive& p : rest.primitives)
        if (p.surface != scene::SurfaceClass::Receiver) triangles += p.indices.size() / 3;
    for (size_t k = 0; k < bakers.size(); ++k) {
        printBake("rebake", o.rebake[k], rebaked[k], o.frames);
        const uint64_t texels = 6ull * o.rebake[k] * o.rebake[k];
        std::printf("wind kind=rebake_work n=%u triangles=%zu views=6 texels=%llu raster_ms=%.3f count_ms=%.3f\n", o.rebake[k], triangles,
                    static_cast<unsigned long long>(texels), rebaked[k].rasterMs / o.frames, rebaked[k].countMs / o.frames);
    }
    std::printf("wind kind=bake_setup leaves=%u strength=%g gust=0.3 fps=%g frames=%u reference_n=%u\n", o.leaves, double(o.strength),
                double(o.fps), o.frames, o.bakeN);
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    // The measurements print their own errors.
    return bench::runTool<Options>("canopy_bench_wind", argc, argv, parseArgs, [](host::VulkanHost& host, const Options& o, std::string*) {
        const auto part = [&](const char* name) { return o.only.empty() || o.only == name; };
        return (!part("light") || measureLightPass(host, o)) && (!part("v") || measureV(host, o)) &&
               (!part("bake") || measureBake(host, o));
    });
}
