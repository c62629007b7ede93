// `canopy animate [SCENE] -o DIR/ --frames N --fps F [--wind STRENGTH[,DIR]] ...`: the tree in the
// wind, frame by frame (docs/wind.md). One SceneRenderer with RenderSettings::wind; per frame the
// time advances by 1/F, Canopy's light pass re-rasterises the light map of that pose (setWind marks
// it stale) and the main pass draws the same pose; DIR/frame_NNNN.png per frame and an animated WebP
// preview (DIR/preview.webp unless --preview names another). The baked ambient is the rest pose's,
// unless --rebake-per-frame N re-bakes every pose at resolution N (render::PoseBaker: one bake over
// host buffers, re-recorded per frame) and prints what it cost.
// Beside the wind, a sequence can move the sun (--light-turn: light 0's direction turned about the
// vertical, degrees per frame, from --light-dir), orbit the camera (--camera-orbit: the camera's
// position turned about the vertical through its target, degrees per frame, from --camera-pos /
// --camera-target), read the light map through --light-lookup, blend V with its reprojected history
// (--temporal, RenderSettings::temporalV) and write each frame's AOVs (--aov: DIR/aov_NNNN.exr and
// .json, the writer of `canopy render --aov`), then print the foliage's flicker: the mean |V0(f+1) -
// V0(f)| over the pixels that are foliage in both frames (docs/lights.md, "Temporal V").
#include <canopy/gltf.h>
#include <canopy/scene.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "aov_output.h"
#include "commands.h"
#include "image_io.h"
#include "light_options.h"
#include "pose_bake.h"
#include "scene_bake.h"
#include "scene_renderer.h"
#include "vulkan_host.h"
#include "webp_animation.h"
#include "wind_options.h"

namespace {

using namespace canopy;

struct AnimateOptions {
    std::string scenePath, outDir, preview;
    uint32_t frames = 24, width = 320, height = 240, leaves = 4000, seed = 1;
    float fps = 24.f;
    bool noGround = false, noBake = false, validation = false;
    uint32_t bakeResolution = 256, rebakePerFrame = 0;
    std::string device;
    runner::WindOptions wind;
    std::string lightDir, cameraPos, cameraTarget, lightLookup = "nearest";
    float lightTurn = 0.f, cameraOrbit = 0.f;  // degrees per frame about the vertical
    bool temporal = false, aov = false;
    float temporalAlpha = render::RenderSettings{}.temporalAlpha, temporalReject = render::RenderSettings{}.temporalRejectPixels;
};

int fail(const std::string& message) {
    std::fprintf(stderr, "canopy animate: error: %s\n", message.c_str());
    return 1;
}

bool loadAnimatedScene(const AnimateOptions& o, scene::Scene* scene, std::string* error) {
    if (o.scenePath.empty()) {
        *scene = scene::makeProceduralTree({.seed = o.seed, .leafCount = o.leaves, .ground = !o.noGround});
        return true;
    }
    if (gltf::loadScene(o.scenePath, {}, scene, error) != Result::Success) return false;
    if (!scene->hasFoliage()) return (*error = o.scenePath + ": " + scene::noFoliageMessage(*scene)), false;
    return true;
}

// Everything checked before any work; the output folder made when missing.
bool prepareOutputs(AnimateOptions& o, std::string* error) {
    std::error_code ec;
    std::filesystem::create_directories(o.outDir, ec);
    if (!std::filesystem::is_directory(o.outDir))
        return (*error = "-o " + o.outDir + ": not a directory and could not be made (" + ec.message() + ")"), false;
    if (o.preview.empty()) o.preview = (std::filesystem::path(o.outDir) / "preview.webp").string();
    if (o.preview != "none" && image::extensionOf(o.preview) != ".webp")
        return (*error = "--preview " + o.preview + ": the preview is an animated .webp (or 'none')"), false;
    if (!(o.fps > 0.f && o.fps <= 1000.f)) return (*error = "--fps must be in (0, 1000]"), false;
    return true;
}

// The sequence's motion and light-pass options into the settings; a bad value is refused naming its
// option (NaN and infinities included, which CLI11's ranges let through).
bool sequenceSettingsFrom(const AnimateOptions& o, render::RenderSettings* settings, std::string* error) {
    if (!(std::abs(o.lightTurn) <= 180.f)) return (*error = "--light-turn must be a finite number of degrees per frame in [-180, 180]"), false;
    if (!(std::abs(o.cameraOrbit) <= 180.f))
        return (*error = "--camera-orbit must be a finite number of degrees per frame in [-180, 180]"), false;
    if (!(o.temporalAlpha >= 1e-3f && o.temporalAlpha <= 1.f)) return (*error = "--temporal-alpha must be in [0.001, 1]"), false;
    if (!(o.temporalReject >= 0.f && o.temporalReject <= 1e6f))
        return (*error = "--temporal-reject must be a finite number of pixel footprints >= 0"), false;
    if (!runner::viewFromOptions({o.lightDir, o.cameraPos, o.cameraTarget}, settings, error)) return false;
    settings->lightLookup = runner::lightLookupFromName(o.lightLookup);
    settings->temporalV = o.temporal;
    settings->temporalAlpha = o.temporalAlpha;
    settings->temporalRejectPixels = o.temporalReject;
    settings->aovs = o.aov;
    return true;
}

// Light 0's V frame to frame: the sum of |V0(f+1) - V0(f)| over the pixels that are foliage in both.
struct Flicker {
    std::vector<float> previousV, previousClass;
    double sum = 0;
    size_t pixels = 0, pairs = 0;

    void add(const render::AovImages& aov) {
        std::vector<float> v(size_t(aov.width) * aov.height), surface(v.size());
        for (size_t i = 0; i < v.size(); ++i) {
            v[i] = aov.v(uint32_t(i % aov.width), uint32_t(i / aov.width), 0);
            surface[i] = aov.position[i * 4 + 3];
        }
        if (previousV.size() == v.size()) {
            for (size_t i = 0; i < v.size(); ++i) {
                if (std::lround(surface[i]) != 1 || std::lround(previousClass[i]) != 1) continue;
                sum += std::abs(double(v[i]) - double(previousV[i]));
                ++pixels;
            }
            ++pairs;
        }
        previousV = std::move(v);
        previousClass = std::move(surface);
    }
};

// Frame f's sun and camera: the start's turned about the vertical by f steps.
void moveFrame(const AnimateOptions& o, uint32_t f, const glm::vec3& startLight, const render::Camera& startCamera,
               render::FrameParams* frame) {
    const glm::vec3 up(0.f, 1.f, 0.f);
    const glm::mat4 sunTurn = glm::rotate(glm::mat4(1.f), glm::radians(o.lightTurn * float(f)), up);
    frame->lightDirection = glm::vec3(sunTurn * glm::vec4(startLight, 0.f));
    const glm::mat4 orbit = glm::rotate(glm::mat4(1.f), glm::radians(o.cameraOrbit * float(f)), up);
    frame->camera.position = startCamera.target + glm::vec3(orbit * glm::vec4(startCamera.position - startCamera.target, 0.f));
}

std::unique_ptr<host::VulkanHost> makeHost(const AnimateOptions& o, int* validationErrors, std::string* error) {
    if (!o.device.empty()) setenv("CANOPY_VK_DEVICE", o.device.c_str(), 1);
    host::HostOptions options;
    options.validation = o.validation;
    options.preferCpuDevice = false;
    options.onValidationMessage = [validationErrors](VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* id, const char* message) {
        if (!(severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) || std::string(message).rfind("loader_", 0) == 0) return;
        ++*validationErrors;
        std::fprintf(stderr, "canopy animate: validation ERROR [%s] %s\n", id, message);
    };
    auto host = host::VulkanHost::create(options, error);
    if (!host) *error = "no usable Vulkan device: " + *error;
    return host;
}

struct RebakeTotals {
    double gpuMs = 0, wallMs = 0;
    uint32_t frames = 0;
};

// What every frame needs beside the renderer: the scene and settings (for the AOV files), the
// rest-pose sun and camera the motion starts from, and the sums it adds to.
struct Sequence {
    const scene::Scene& scene;
    const render::RenderSettings& settings;
    glm::vec3 startLight;
    render::Camera startCamera;
    render::PoseBaker* baker = nullptr;
    RebakeTotals rebake;
    Flicker flicker;
    std::vector<std::vector<uint8_t>> previewFrames;
};

std::string frameName(const char* stem, uint32_t f, const char* extension) {
    char name[48];
    std::snprintf(name, sizeof name, "%s_%04u%s", stem, f, extension);
    return name;
}

// Frame f's AOV.exr and .json (the lights as this frame gave them), and its V into the flicker.
bool writeFrameAovs(const AnimateOptions& o, uint32_t f, const render::FrameParams& frame, const render::RenderedImage& image,
                    Sequence* sequence, std::string* error) {
    std::vector<render::SceneLight> lights;
    if (!render::frameLights(render::createdLights(sequence->settings), frame, &lights, error)) return false;
    const std::string path = (std::filesystem::path(o.outDir) / frameName("aov", f, ".exr")).string();
    if (!runner::writeAovs(path, sequence->scene, sequence->settings, {image, lights, frame.camera}, nullptr, error)) return false;
    sequence->flicker.add(image.aov);
    return true;
}

// One frame: the pose's re-bake when asked, the sun and camera moved, the render, the PNG (and AOVs).
bool animateFrame(const AnimateOptions& o, uint32_t f, render::SceneRenderer& renderer, render::FrameParams& frame, Sequence* sequence,
                  std::string* error) {
    frame.wind.time = o.wind.time + double(f) / double(o.fps);
    moveFrame(o, f, sequence->startLight, sequence->startCamera, &frame);
    if (sequence->baker) {
        scene::Scene posed;
        render::PoseBakeTiming timing;
        if (!sequence->baker->bake(frame.wind, &posed, nullptr, &timing, error) || !renderer.updateBakedAmbient(posed)) return false;
        sequence->rebake.gpuMs += timing.gpuRasterMs + timing.gpuCountMs;
        sequence->rebake.wallMs += timing.wallMs;
        ++sequence->rebake.frames;
    }
    render::RenderedImage image;
    if (!renderer.renderFrame(frame, &image, nullptr, error)) return false;
    if (!image::writePng((std::filesystem::path(o.outDir) / frameName("frame", f, ".png")).string(), image.width, image.height,
                         image.rgba8.data(), error))
        return false;
    if (o.aov && !writeFrameAovs(o, f, frame, image, sequence, error)) return false;
    sequence->previewFrames.push_back(std::move(image.rgba8));
    return true;
}

// What the run did, on stderr: the frames, the motion, temporal V, the flicker, the re-bake's cost.
void printSummary(const AnimateOptions& o, const Sequence& s, const host::VulkanHost& host) {
    std::fprintf(stderr, "canopy animate: %u frames of %ux%u at %g fps (wind %s, gust %g, from t = %g s) in %s%s%s\n", o.frames, o.width,
                 o.height, double(o.fps), o.wind.wind.c_str(), double(o.wind.gust), o.wind.time, o.outDir.c_str(),
                 o.preview != "none" ? "; preview " : "", o.preview != "none" ? o.preview.c_str() : "");
    std::fprintf(stderr, "canopy animate: sun turning %g deg a frame, camera orbiting %g deg a frame, light lookup %s, temporal V %s",
                 double(o.lightTurn), double(o.cameraOrbit), o.lightLookup.c_str(), o.temporal ? "on" : "off");
    if (o.temporal) std::fprintf(stderr, " (alpha %g, reject %g px)", double(o.temporalAlpha), double(o.temporalReject));
    std::fprintf(stderr, "\n");
    if (o.aov)
        std::fprintf(stderr, "canopy animate: wrote aov_NNNN.exr and .json per frame; foliage flicker: mean |V0(f+1) - V0(f)| = %.5f "
                             "over %zu pixel pairs of %zu frame pairs\n",
                     s.flicker.pixels ? s.flicker.sum / double(s.flicker.pixels) : 0.0, s.flicker.pixels, s.flicker.pairs);
    if (s.rebake.frames > 0)
        std::fprintf(stderr, "canopy animate: re-bake per frame at N = %u: GPU %.2f ms, whole re-bake %.2f ms per frame (mean of %u; %s)\n",
                     o.rebakePerFrame, s.rebake.gpuMs / s.rebake.frames, s.rebake.wallMs / s.rebake.frames, s.rebake.frames,
                     host.deviceDescription().c_str());
}

int runAnimate(AnimateOptions o) {
    std::string error;
    render::RenderSettings settings;
    settings.width = o.width;
    settings.height = o.height;
    settings.wind = true;
    if (!o.wind.enabled()) o.wind.wind = "1";
    if (!sequenceSettingsFrom(o, &settings, &error) || !runner::windFromOptions(o.wind, &settings.windDesc, &error) ||
        !prepareOutputs(o, &error))
        return fail(error);
    scene::Scene scene;
    if (!loadAnimatedScene(o, &scene, &error)) return fail(error);
    int validationErrors = 0;
    std::unique_ptr<host::VulkanHost> host = makeHost(o, &validationErrors, &error);
    if (!host) return fail(error);
    render::SceneBakeSettings bake;
    bake.resolution = o.bakeResolution;
    bake.ambientColor = glm::dvec3(settings.ambientColor);
    bake.leafBounce = render::bakesLeafBounce(settings);
    bake.leafNeighbourRays = render::bakesLeafNeighbourRays(settings);
    if (!o.noBake && !scene.hasBakedAmbient() && !render::bakeSceneInPlace(*host, scene, bake, nullptr, &error))
        return fail("rest-pose bake: " + error);
    std::unique_ptr<render::PoseBaker> baker;
    if (o.rebakePerFrame > 0) {
        bake.resolution = o.rebakePerFrame;
        baker = render::PoseBaker::create(*host, scene, bake, settings.windDesc, &error);
        if (!baker) return fail("--rebake-per-frame: " + error);
    }
    std::unique_ptr<render::SceneRenderer> renderer = render::SceneRenderer::create(*host, scene, settings, &error);
    render::FrameParams frame;
    if (!renderer || !renderer->frameFromSettings(&frame, &error)) return fail(error);
    Sequence sequence{scene, settings, frame.lightDirection, frame.camera, baker.get()};
    for (uint32_t f = 0; f < o.frames; ++f)
        if (!animateFrame(o, f, *renderer, frame, &sequence, &error)) return fail(error);
    if (validationErrors > 0) return fail(std::to_string(validationErrors) + " validation error(s) while rendering");
    if (o.preview != "none" && !runner::writeWebpAnimation(o.preview, o.width, o.height, sequence.previewFrames, {o.fps, 80.f}, &error))
        return fail(error);
    printSummary(o, sequence, *host);
    return 0;
}

}  // namespace

void addAnimateCommand(CLI::App& app) {
    auto o = std::make_shared<AnimateOptions>();
    CLI::App* cmd = app.add_subcommand("animate", "Render the tree in the wind: PNG frames and an animated WebP preview (docs/wind.md)");
    cmd->add_option("scene", o->scenePath, "glTF scene (.gltf/.glb). Omitted: the embedded procedural tree")->check(CLI::ExistingFile);
    cmd->add_option("-o,--output", o->outDir, "Output folder DIR/ (made when missing): frame_NNNN.png and preview.webp")->required();
    cmd->add_option("--frames", o->frames, "Number of frames")->check(CLI::Range(1u, 10000u))->capture_default_str();
    cmd->add_option("--fps", o->fps, "Frames per second (the time step is 1/F)")->capture_default_str();
    cmd->add_option("--width", o->width, "Frame width in pixels")->check(CLI::Range(1u, 4096u))->capture_default_str();
    cmd->add_option("--height", o->height, "Frame height in pixels")->check(CLI::Range(1u, 4096u))->capture_default_str();
    cmd->add_option("--preview", o->preview, "Animated WebP preview (default DIR/preview.webp; 'none' for frames only)");
    runner::addWindOptions(cmd, &o->wind);
    cmd->add_option("--rebake-per-frame", o->rebakePerFrame,
                    "Re-bake the ambient at every pose at resolution N (0 = the rest pose's bake for every frame)")
        ->check(CLI::Range(0u, 0u) | CLI::Range(kMinBakeResolution, kMaxBakeResolution));
    cmd->add_option("--bake-resolution", o->bakeResolution, "N of the rest-pose bake")
        ->check(CLI::Range(kMinBakeResolution, kMaxBakeResolution))->capture_default_str();
    cmd->add_flag("--no-bake", o->noBake, "No ambient bake (constant ambient)");
    cmd->add_option("--leaves", o->leaves, "Embedded tree: number of leaves")->check(CLI::Range(1u, 2000000u))->capture_default_str();
    cmd->add_option("--seed", o->seed, "Embedded tree: random seed")->capture_default_str();
    cmd->add_flag("--no-ground", o->noGround, "Embedded tree: leave out the ground plane");
    cmd->add_option("--light-dir", o->lightDir, "Direction the sun travels in frame 0, x,y,z (default -0.45,-1,-0.35)");
    cmd->add_option("--light-turn", o->lightTurn,
                    "The sun's direction turned about the vertical (+Y) by this many degrees every frame, [-180, 180] (default 0)");
    cmd->add_option("--camera-pos", o->cameraPos, "Camera position in frame 0, x,y,z (default: the 3/4 view framing the scene)");
    cmd->add_option("--camera-target", o->cameraTarget, "Point the camera looks at, x,y,z (default: scene centre)");
    cmd->add_option("--camera-orbit", o->cameraOrbit,
                    "Camera path: the camera's position turned about the vertical through its target by this many degrees every "
                    "frame, [-180, 180] (default 0: a still camera)");
    runner::addLightLookupOption(cmd, &o->lightLookup);
    CLI::Option* temporal = cmd->add_flag("--temporal", o->temporal,
                                          "Temporal V: blend each pixel's V with its history reprojected from the last frame "
                                          "(docs/lights.md, \"Temporal V\")");
    cmd->add_option("--temporal-alpha", o->temporalAlpha, "--temporal: weight of the new frame's V, [0.001, 1]")
        ->needs(temporal)->capture_default_str();
    cmd->add_option("--temporal-reject", o->temporalReject,
                    "--temporal: a history texel is used only within this many pixel footprints of the same surface point (>= 0)")
        ->needs(temporal)->capture_default_str();
    cmd->add_flag("--aov", o->aov,
                  "Write each frame's AOVs to DIR/aov_NNNN.exr and .json (the channels of canopy render --aov) and print the "
                  "foliage's flicker, the mean |V0(f+1) - V0(f)|");
    cmd->add_option("--device", o->device, "Vulkan device: index or name substring (default: first GPU, else CPU)");
    cmd->add_flag("--validation", o->validation, "Enable VK_LAYER_KHRONOS_validation; any validation error fails the run");
    cmd->callback([o] {
        if (o->rebakePerFrame > 0 && o->rebakePerFrame < 16) {
            canopy::runner::setExitCode(fail("--rebake-per-frame " + std::to_string(o->rebakePerFrame) + " is below 16"));
            return;
        }
        canopy::runner::setExitCode(runAnimate(*o));
    });
}
