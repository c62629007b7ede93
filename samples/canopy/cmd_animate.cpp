// `canopy animate [SCENE] -o DIR/ --frames N --fps F [--wind STRENGTH[,DIR]] ...`: the tree in the
// wind, frame by frame (docs/wind.md). One SceneRenderer with RenderSettings::wind; per frame the
// time advances by 1/F, Canopy's light pass re-rasterises the light map of that pose (setWind marks
// it stale) and the main pass draws the same pose; DIR/frame_NNNN.png per frame and an animated WebP
// preview (DIR/preview.webp unless --preview names another). The baked ambient is the rest pose's,
// unless --rebake-per-frame N re-bakes every pose at resolution N (render::PoseBaker: one bake over
// host buffers, re-recorded per frame) and prints what it cost.
#include <canopy/gltf.h>
#include <canopy/scene.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "image_io.h"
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

// One frame: the pose's re-bake when asked, the render, the PNG.
bool animateFrame(const AnimateOptions& o, uint32_t f, render::SceneRenderer& renderer, render::FrameParams& frame,
                  render::PoseBaker* baker, RebakeTotals* rebake, std::vector<std::vector<uint8_t>>* previewFrames, std::string* error) {
    frame.wind.time = o.wind.time + double(f) / double(o.fps);
    if (baker) {
        scene::Scene posed;
        render::PoseBakeTiming timing;
        if (!baker->bake(frame.wind, &posed, nullptr, &timing, error) || !renderer.updateBakedAmbient(posed)) return false;
        rebake->gpuMs += timing.gpuRasterMs + timing.gpuCountMs;
        rebake->wallMs += timing.wallMs;
        ++rebake->frames;
    }
    render::RenderedImage image;
    if (!renderer.renderFrame(frame, &image, nullptr, error)) return false;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04u.png", f);
    if (!image::writePng((std::filesystem::path(o.outDir) / name).string(), image.width, image.height, image.rgba8.data(), error))
        return false;
    previewFrames->push_back(std::move(image.rgba8));
    return true;
}

int runAnimate(AnimateOptions o) {
    std::string error;
    if (!prepareOutputs(o, &error)) return fail(error);
    render::RenderSettings settings;
    settings.width = o.width;
    settings.height = o.height;
    settings.wind = true;
    if (!o.wind.enabled()) o.wind.wind = "1";
    if (!runner::windFromOptions(o.wind, &settings.windDesc, &error)) return fail(error);
    scene::Scene scene;
    if (!loadAnimatedScene(o, &scene, &error)) return fail(error);
    int validationErrors = 0;
    std::unique_ptr<host::VulkanHost> host = makeHost(o, &validationErrors, &error);
    if (!host) return fail(error);
    render::SceneBakeSettings bake;
    bake.resolution = o.bakeResolution;
    bake.ambientColor = glm::dvec3(settings.ambientColor);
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
    std::vector<std::vector<uint8_t>> previewFrames;
    RebakeTotals rebake;
    for (uint32_t f = 0; f < o.frames; ++f)
        if (!animateFrame(o, f, *renderer, frame, baker.get(), &rebake, &previewFrames, &error)) return fail(error);
    if (validationErrors > 0) return fail(std::to_string(validationErrors) + " validation error(s) while rendering");
    if (o.preview != "none" && !runner::writeWebpAnimation(o.preview, o.width, o.height, previewFrames, {o.fps, 80.f}, &error))
        return fail(error);
    std::fprintf(stderr, "canopy animate: %u frames of %ux%u at %g fps (wind %s, gust %g, from t = %g s) in %s%s%s\n", o.frames, o.width,
                 o.height, double(o.fps), o.wind.wind.c_str(), double(o.wind.gust), o.wind.time, o.outDir.c_str(),
                 o.preview != "none" ? "; preview " : "", o.preview != "none" ? o.preview.c_str() : "");
    if (rebake.frames > 0)
        std::fprintf(stderr, "canopy animate: re-bake per frame at N = %u: GPU %.2f ms, whole re-bake %.2f ms per frame (mean of %u; %s)\n",
                     o.rebakePerFrame, rebake.gpuMs / rebake.frames, rebake.wallMs / rebake.frames, rebake.frames,
                     host->deviceDescription().c_str());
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
