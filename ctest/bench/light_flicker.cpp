// canopy_light_flicker: how much the transmittance of the foliage shimmers while the sun turns, and
// how many lit leaves get dotted dark (acne), measured on the sample renderer's per-pixel AOVs
// against the exact ray cast at the same pixels (issue 15 item 3).
//
//   canopy_light_flicker [--leaves N --seed S --no-ground] [--width W --height H] [--light-map-size N]
//                        [--frames F] [--step DEGREES] [--light-dir x,y,z] [--lighting canopy|baseline]
//                        [--model NAME] [--lookup nearest|filtered|smooth] [--close-up | --camera-pos x,y,z --camera-target x,y,z]
//                        [--stride K] [--self-distance D]
//                        [--temporal [--temporal-alpha A] [--temporal-reject PIXELS]] [--warm-up N] [--camera-orbit DEG]
//                        [--timed]
//
// The camera stays fixed (the default framing, or a close-up of the front of the crown); the light
// turns by --step degrees per frame about the vertical, starting from --light-dir. Every frame is
// rendered with AOVs (P, class, V of light 0). From every foliage pixel's P a ray goes towards that
// frame's light through the same scene (ctest/aov_reference.h): exact V. --temporal renders with
// RenderSettings::temporalV (V blended with its reprojected history, weight A); --warm-up renders N
// frames before the measured ones (the sun reaching the first measured frame's direction, so the
// measured frames see the same sun as without it, each with a history behind it); --camera-orbit
// turns the camera about the vertical through its target by DEG every frame (the history's rejection
// at work: foliage MAE shows any ghosting). Printed:
//   flicker ... v_flicker=X exact_flicker=X foliage_flicker_vs_exact=R
//       mean |V(f + 1) - V(f)| over the frame pairs and the pixels that are foliage in both frames,
//       for the rendered V and for the exact V at the same pixels, and their ratio;
//   acne ... lit_pixels=N dark_pixels=N acne_fraction=X
//       of the foliage pixels (every frame) whose exact V is 1 (nothing between them and the light),
//       the fraction whose rendered V is below 0.9;
//   self_shadow ... shadowed_pixels=N mean_exact=X mean_v=X mae=X
//       the foliage pixels whose exact V is below 1: what a bias against acne would cost shows here
//       as mean_v rising above mean_exact;
//   foliage ... mae=X   every foliage pixel of every frame;
//   picture ... mean_abs_255=X jumps_over_32_pct=X
//       the colour image's own change per frame (8-bit, every pixel), as a user sees it;
//   timing ... main_pass_ms_median=X   (--timed) the main pass's GPU time, the median over every frame.
// Deterministic on lavapipe. A measurement tool: the smoke test checks the form of the output only.
#include <canopy/scene.h>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aov_reference.h"
#include "bench_common.h"
#include "scene_renderer.h"
#include "vulkan_host.h"

using namespace canopy;

namespace {

struct Options {
    uint32_t leaves = 4000, seed = 1, width = 320, height = 240, lightMapSize = 1024, frames = 8, stride = 1, warmUp = 0;
    bool noGround = false, closeUp = false, temporal = false, timed = false;
    double stepDegrees = 0.25, selfDistance = 1e-3, orbitDegrees = 0.0;
    float temporalAlpha = render::RenderSettings{}.temporalAlpha, temporalReject = render::RenderSettings{}.temporalRejectPixels;
    glm::vec3 lightDirection{-0.45f, -1.0f, -0.35f};
    std::string lighting = "canopy", model, lookup;
    std::optional<glm::vec3> cameraPosition, cameraTarget;
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ToolApp app{"the foliage transmittance's change per frame under a turning sun and the acne on lit leaves, from the "
                 "renderer's AOVs against the exact ray cast",
                 "canopy_light_flicker"};
    bench::addUint(app, "--leaves", &o->leaves, 1, 2000000, "leaves of the default tree");
    bench::addUint(app, "--seed", &o->seed, 0, 0xFFFFFFFFu, "seed of the default tree");
    app.add_flag("--no-ground", o->noGround, "the default tree without its ground");
    bench::addUint(app, "--width", &o->width, 8, 4096, "image width");
    bench::addUint(app, "--height", &o->height, 8, 4096, "image height");
    app.add_flag("--close-up", o->closeUp, "the camera close to the front of the crown");
    bench::addPoint(app, "--camera-pos", &o->cameraPosition, "camera position x,y,z (default: the renderer's)");
    bench::addPoint(app, "--camera-target", &o->cameraTarget, "camera target x,y,z (default: the renderer's)");
    app.add_option("--lighting", o->lighting, "canopy or baseline")->check(CLI::IsMember({"canopy", "baseline"}))->capture_default_str();
    app.add_option("--model", o->model, "the self-shadowing model")
        ->check(CLI::IsMember(std::vector<std::string>{render::modelName(render::Model::Paper),
                                                       render::modelName(render::Model::Transmittance)}));
    app.add_option("--lookup", o->lookup, "the light-map lookup")->check(CLI::IsMember({"nearest", "filtered", "smooth"}));
    bench::addUint(app, "--light-map-size", &o->lightMapSize, 16, 8192, "light-map size");
    bench::addDirection(app, "--light-dir", &o->lightDirection, "the sun's direction at frame 0, x,y,z");
    bench::addUint(app, "--frames", &o->frames, 2, 1000, "frames of the sequence");
    bench::addNumber(app, "--step", &o->stepDegrees, -90.0, 90.0, "the sun's turn per frame, degrees");
    bench::addNumber(app, "--camera-orbit", &o->orbitDegrees, -90.0, 90.0, "the camera's orbit per frame, degrees");
    bench::addUint(app, "--warm-up", &o->warmUp, 0, 1000, "frames rendered before the first measured one");
    app.add_flag("--temporal", o->temporal, "temporal V (the renderer's history of V)");
    bench::addFloat(app, "--temporal-alpha", &o->temporalAlpha, 1e-3f, 1.f, "temporal V's blend weight of the new frame");
    bench::addFloat(app, "--temporal-reject", &o->temporalReject, 0.f, 1e6f, "temporal V's rejection distance, pixels");
    bench::addUint(app, "--stride", &o->stride, 1, 64, "every K-th pixel in x and y");
    bench::addNumber(app, "--self-distance", &o->selfDistance, 0.0, 1e3, "the ray's start off the surface, m");
    app.add_flag("--timed", o->timed, "also time every frame");
    return bench::parseCommandLine(app, argc, argv);
}

bool modelFromName(const std::string& name, render::Model* out) {
    for (render::Model m : {render::Model::Paper, render::Model::Transmittance})
        if (name == render::modelName(m)) return (*out = m), true;
    return false;
}

bool settingsFrom(const Options& o, render::RenderSettings* s, std::string* error) {
    s->width = o.width;
    s->height = o.height;
    s->lightMapSize = o.lightMapSize;
    s->lighting = o.lighting == "canopy" ? render::Lighting::Canopy : render::Lighting::Baseline;
    // V against the exact ray cast of the leaf transparency alpha: the paper's leaf (its light map passes
    // alpha straight; the physical leaf's V is its holes' alone, docs/lighting.md "The leaf").
    s->leafModel = render::LeafModel::Paper;
    if (!o.model.empty() && !modelFromName(o.model, &s->model)) return (*error = "--model " + o.model + ": unknown model"), false;
    if (!o.lookup.empty())
        s->lightLookup = o.lookup == "smooth"     ? render::LightLookup::Smooth
                         : o.lookup == "filtered" ? render::LightLookup::Filtered
                                                  : render::LightLookup::Nearest;
    s->aovs = true;
    s->temporalV = o.temporal;
    s->temporalAlpha = o.temporalAlpha;
    s->temporalRejectPixels = o.temporalReject;
    if (o.cameraPosition) s->cameraPosition = o.cameraPosition;
    if (o.cameraTarget) s->cameraTarget = o.cameraTarget;
    return true;
}

// The close-up: from the default camera's side, a third of the way to the crown's centre, looking at
// the front of the crown (the lit leaves nearest the camera).
void closeUp(const scene::Scene& tree, render::RenderSettings* s) {
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const scene::Primitive& p : tree.primitives)
        if (p.surface == scene::SurfaceClass::Foliage)
            for (const glm::vec3& q : p.positions) lo = glm::min(lo, q), hi = glm::max(hi, q);
    const glm::vec3 centre = 0.5f * (lo + hi);
    const float radius = 0.5f * glm::length(hi - lo);
    const glm::vec3 from = glm::normalize(glm::vec3(0.6f, 0.35f, 0.75f));
    s->cameraTarget = centre + from * (0.55f * radius);
    s->cameraPosition = centre + from * (1.25f * radius);
}

struct FrameData {
    std::vector<glm::vec4> positionClass;
    std::vector<float> v, exact;   // exact: NaN where not foliage
    std::vector<uint8_t> rgba8;
};

FrameData frameData(const render::RenderedImage& image, const reference::LightCasters& casters, const glm::dvec3& light,
                    const Options& o) {
    FrameData f;
    const render::AovImages& aov = image.aov;
    const size_t pixels = size_t(aov.width) * aov.height;
    f.positionClass.resize(pixels);
    f.v.resize(pixels);
    f.exact.assign(pixels, NAN);
    for (size_t i = 0; i < pixels; ++i) {
        f.positionClass[i] = glm::vec4(aov.position[i * 4], aov.position[i * 4 + 1], aov.position[i * 4 + 2], aov.position[i * 4 + 3]);
        f.v[i] = aov.visibility[i * 4];
        const uint32_t x = uint32_t(i % aov.width), y = uint32_t(i / aov.width);
        if (x % o.stride || y % o.stride || std::lround(f.positionClass[i].w) != 1) continue;
        f.exact[i] = float(casters.transmittance(glm::dvec3(f.positionClass[i]), light, o.selfDistance));
    }
    f.rgba8 = image.rgba8;
    return f;
}

struct Sums {
    double vFlicker = 0, exactFlicker = 0;
    size_t flickerPixels = 0;
    size_t lit = 0, dark = 0, shadowed = 0, foliage = 0;
    double shadowedExact = 0, shadowedV = 0, shadowedError = 0, foliageError = 0;
    double pictureChange = 0;
    size_t pictureJumps = 0, picturePixels = 0;
};

void addFrame(const FrameData& f, Sums* s) {
    for (size_t i = 0; i < f.v.size(); ++i) {
        if (std::isnan(f.exact[i])) continue;
        const double v = f.v[i], e = f.exact[i];
        ++s->foliage;
        s->foliageError += std::abs(v - e);
        if (e >= 1.0 - 1e-9) {
            ++s->lit;
            s->dark += v < 0.9;
        } else {
            ++s->shadowed;
            s->shadowedExact += e;
            s->shadowedV += v;
            s->shadowedError += std::abs(v - e);
        }
    }
}

void addPair(const FrameData& a, const FrameData& b, Sums* s) {
    for (size_t i = 0; i < a.v.size(); ++i) {
        if (std::isnan(a.exact[i]) || std::isnan(b.exact[i])) continue;
        s->vFlicker += std::abs(double(b.v[i]) - double(a.v[i]));
        s->exactFlicker += std::abs(double(b.exact[i]) - double(a.exact[i]));
        ++s->flickerPixels;
    }
    for (size_t i = 0; i + 3 < a.rgba8.size() && i + 3 < b.rgba8.size(); i += 4) {
        int worst = 0;
        for (int c = 0; c < 3; ++c) {
            const int d = std::abs(int(a.rgba8[i + c]) - int(b.rgba8[i + c]));
            s->pictureChange += d / 3.0;
            worst = std::max(worst, d);
        }
        s->pictureJumps += worst > 32;
        ++s->picturePixels;
    }
}

double ratio(double a, double b) { return b > 0.0 ? a / b : 0.0; }

void print(const Options& o, const render::RenderSettings& settings, const Sums& s) {
    const char* model = settings.lighting == render::Lighting::Baseline ? "baseline" : render::modelName(settings.model);
    const double vf = ratio(s.vFlicker, double(s.flickerPixels)), ef = ratio(s.exactFlicker, double(s.flickerPixels));
    char temporal[32] = "off";
    if (o.temporal) std::snprintf(temporal, sizeof temporal, "%g", double(o.temporalAlpha));
    std::printf("flicker lighting=%s model=%s view=%s frames=%u step_deg=%g map=%u pixels=%zu v_flicker=%.5f exact_flicker=%.5f "
                "foliage_flicker_vs_exact=%.3f lookup=%s temporal=%s warm_up=%u orbit_deg=%g\n",
                o.lighting.c_str(), model, o.closeUp ? "close_up" : "default", o.frames, o.stepDegrees, o.lightMapSize,
                s.flickerPixels, vf, ef, ratio(vf, ef), o.lookup.empty() ? "nearest" : o.lookup.c_str(), temporal, o.warmUp,
                o.orbitDegrees);
    std::printf("acne lighting=%s model=%s view=%s lit_pixels=%zu dark_pixels=%zu acne_fraction=%.5f\n", o.lighting.c_str(), model,
                o.closeUp ? "close_up" : "default", s.lit, s.dark, ratio(double(s.dark), double(s.lit)));
    std::printf("self_shadow lighting=%s model=%s view=%s shadowed_pixels=%zu mean_exact=%.4f mean_v=%.4f mae=%.4f\n",
                o.lighting.c_str(), model, o.closeUp ? "close_up" : "default", s.shadowed,
                ratio(s.shadowedExact, double(s.shadowed)), ratio(s.shadowedV, double(s.shadowed)),
                ratio(s.shadowedError, double(s.shadowed)));
    std::printf("foliage lighting=%s model=%s view=%s pixels=%zu mae=%.4f\n", o.lighting.c_str(), model,
                o.closeUp ? "close_up" : "default", s.foliage, ratio(s.foliageError, double(s.foliage)));
    std::printf("picture lighting=%s model=%s view=%s mean_abs_255=%.4f jumps_over_32_pct=%.4f\n", o.lighting.c_str(), model,
                o.closeUp ? "close_up" : "default", ratio(s.pictureChange, double(s.picturePixels)),
                100.0 * ratio(double(s.pictureJumps), double(s.picturePixels)));
}

int validationErrors = 0;

}  // namespace

int main(int argc, char** argv) {
    Options o;
    if (!parseArgs(argc, argv, &o)) return 2;
    render::RenderSettings settings;
    std::string error;
    if (!settingsFrom(o, &settings, &error)) return std::fprintf(stderr, "canopy_light_flicker: error: %s\n", error.c_str()), 2;

    host::HostOptions hostOptions;
    const char* validation = std::getenv("CANOPY_VALIDATION");
    hostOptions.validation = validation && std::strcmp(validation, "1") == 0;
    hostOptions.onValidationMessage = [](VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* id, const char* message) {
        if (std::string(message).rfind("loader_", 0) == 0) return;
        const bool isError = severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
        validationErrors += isError;
        std::fprintf(stderr, "validation %s [%s] %s\n", isError ? "ERROR" : "warning", id, message);
    };
    auto host = host::VulkanHost::create(hostOptions, &error);
    if (!host) {
        std::printf("CANOPY_NO_DEVICE: %s\n", error.c_str());
        return 0;
    }
    std::printf("device: %s\n", host->deviceDescription().c_str());

    scene::ProceduralTreeParams params;
    params.leafCount = o.leaves;
    params.seed = o.seed;
    params.ground = !o.noGround;
    const scene::Scene tree = scene::makeProceduralTree(params);
    if (o.closeUp) closeUp(tree, &settings);
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(tree);
    std::unique_ptr<render::SceneRenderer> renderer = render::SceneRenderer::create(*host, tree, settings, &error);
    render::FrameParams frame;
    if (!renderer || !renderer->frameFromSettings(&frame, &error))
        return std::fprintf(stderr, "canopy_light_flicker: error: %s\n", error.c_str()), 1;

    Sums sums;
    FrameData previous;
    std::vector<double> mainPassMs;
    const render::Camera startCamera = frame.camera;
    for (uint32_t f = 0; f < o.warmUp + o.frames; ++f) {
        // The sun turns about the vertical (the first measured frame at --light-dir), the camera
        // about the vertical through its target (--camera-orbit).
        const double step = double(f) - double(o.warmUp);
        const glm::mat4 sunTurn = glm::rotate(glm::mat4(1.f), float(glm::radians(o.stepDegrees * step)), glm::vec3(0, 1, 0));
        frame.lightDirection = glm::vec3(sunTurn * glm::vec4(o.lightDirection, 0.f));
        const glm::mat4 orbit = glm::rotate(glm::mat4(1.f), float(glm::radians(o.orbitDegrees * step)), glm::vec3(0, 1, 0));
        frame.camera.position = startCamera.target + glm::vec3(orbit * glm::vec4(startCamera.position - startCamera.target, 0.f));
        frame.readBack = f >= o.warmUp;
        frame.timed = o.timed;
        render::RenderedImage image;
        render::FrameTiming timing;
        if (!renderer->renderFrame(frame, &image, &timing, &error))
            return std::fprintf(stderr, "canopy_light_flicker: error: %s\n", error.c_str()), 1;
        mainPassMs.push_back(timing.mainPassNs * 1e-6);
        if (f < o.warmUp) continue;
        FrameData data = frameData(image, *casters, glm::dvec3(frame.lightDirection), o);
        addFrame(data, &sums);
        if (f > o.warmUp) addPair(previous, data, &sums);
        previous = std::move(data);
    }
    const glm::vec3 c = startCamera.position, t = startCamera.target;
    std::printf("scene: default tree leaves=%zu image=%ux%u camera=(%.3f,%.3f,%.3f)->(%.3f,%.3f,%.3f) light=(%.3f,%.3f,%.3f)\n",
                tree.leaves.size(), o.width, o.height, c.x, c.y, c.z, t.x, t.y, t.z, o.lightDirection.x, o.lightDirection.y,
                o.lightDirection.z);
    print(o, settings, sums);
    if (o.timed) {
        std::sort(mainPassMs.begin(), mainPassMs.end());
        std::printf("timing lighting=%s temporal=%s frames=%zu main_pass_ms_median=%.3f\n", o.lighting.c_str(), o.temporal ? "on" : "off",
                    mainPassMs.size(), mainPassMs[mainPassMs.size() / 2]);
    }
    if (validationErrors > 0) return std::fprintf(stderr, "canopy_light_flicker: %d validation error(s)\n", validationErrors), 1;
    return 0;
}
