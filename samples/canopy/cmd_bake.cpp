// `canopy bake [SCENE] [-o OUT.glb|OUT.gltf] [--leaves-csv FILE.csv] [--report FILE.json] ...`: the
// per-vertex ambient bake (paper sect. 3.1) through the one bake driver (canopy/scene_bake.h: ID cube
// raster + count pass on the GPU, Eq. 3 on the CPU), written back per vertex into the glTF (COLOR_0 or
// _CANOPY_AO, _CANOPY_AO_BACK, _CANOPY_VISIBILITY), per leaf into a CSV and/or summarised in a JSON
// report. In order: the options are checked before any work, the scene is loaded, baked, and the
// outputs are written to temporaries and renamed only once all of them were written
// (canopy::files::StagedFiles), so a failure leaves none of them behind.
#include <canopy/ambient.h>
#include <canopy/atomic_file.h>
#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/exr.h>
#include <canopy/gltf.h>
#include <canopy/scene.h>
#include <canopy/scene_bake.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "commands.h"
#include "forest_options.h"
#include "scene_bake.h"
#include "text_fields.h"
#include "vulkan_host.h"

namespace {

namespace fs = std::filesystem;
using namespace canopy;

struct BakeOptions {
    std::string scenePath, output, report, leavesCsv;
    uint32_t resolution = 256, supersample = 1;
    double exponent = 1.0;
    std::string normalisation = "per-leaf";
    double referenceCount = 0.0;
    double leafTransparency = 0.3;
    // Empty colours: the defaults of the bake driver (the renderer's sky; each leaf's base colour factor).
    std::string envPath, ambient, frontColor, backColor;
    uint32_t envFaceSize = 8;
    uint32_t maskSize = 256;
    uint32_t leaves = 4000, seed = 1;
    canopy::runner::ForestOptions forest;
    std::vector<std::string> foliage, occluder, receiver;
    std::string device;
    bool validation = false, quiet = false;
};

int fail(const std::string& message) {
    std::fprintf(stderr, "canopy bake: error: %s\n", message.c_str());
    return 1;
}

std::string lowerExtension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

bool parseColor(const std::string& text, const char* option, glm::dvec3* out, std::string* error) {
    double v[3];
    if (!canopy::text::parseTriple(text, v) || v[0] < 0 || v[1] < 0 || v[2] < 0) {
        *error = std::string(option) + ": '" + text + "' is not three finite non-negative numbers r,g,b";
        return false;
    }
    *out = {v[0], v[1], v[2]};
    return true;
}

std::string number(double v) {
    if (!std::isfinite(v)) return "null";
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.9g", v);
    return buffer;
}

// Progress lines on stderr with the elapsed time, so a long bake shows where it is.
class Progress {
public:
    explicit Progress(bool quiet) : quiet_(quiet), start_(std::chrono::steady_clock::now()) {}
    void step(const std::string& what) const {
        if (quiet_) return;
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        std::fprintf(stderr, "canopy bake: [%6.2f s] %s\n", s, what.c_str());
    }

private:
    bool quiet_;
    std::chrono::steady_clock::time_point start_;
};

bool checkOutputDirectory(const std::string& path, const char* option, std::string* error) {
    const fs::path dir = fs::path(path).parent_path();
    std::error_code ec;
    if (!dir.empty() && !fs::is_directory(dir, ec)) {
        *error = std::string(option) + " " + path + ": directory " + dir.string() + " does not exist";
        return false;
    }
    if (fs::is_directory(path, ec)) {
        *error = std::string(option) + " " + path + ": is a directory";
        return false;
    }
    return true;
}


// "r,g,b" of a colour constant, for the help text.
std::string colorText(const glm::vec3& c) {
    char buffer[96];
    std::snprintf(buffer, sizeof buffer, "%g,%g,%g", double(c.x), double(c.y), double(c.z));
    return buffer;
}

// ---- validation of every option, before any work ----

int checkOutputs(const BakeOptions& o, const Progress& progress) {
    std::string error;
    if (o.output.empty() && o.leavesCsv.empty() && o.report.empty())
        progress.step("note: no -o, --leaves-csv or --report given; baking without writing anything");
    if (!o.output.empty()) {
        const std::string ext = lowerExtension(o.output);
        if (ext != ".glb" && ext != ".gltf") return fail("-o " + o.output + ": the output must end in .glb or .gltf");
        if (o.scenePath.empty())
            return fail("-o " + o.output + ": writing a baked glTF needs a glTF input SCENE (the embedded tree or forest has "
                        "no file to re-write); use --leaves-csv FILE.csv or --report FILE.json for it");
        if (!checkOutputDirectory(o.output, "-o", &error)) return fail(error);
    }
    if (!o.leavesCsv.empty() && !checkOutputDirectory(o.leavesCsv, "--leaves-csv", &error)) return fail(error);
    if (!o.report.empty()) {
        if (lowerExtension(o.report) != ".json") return fail("--report " + o.report + ": the report must end in .json");
        if (!checkOutputDirectory(o.report, "--report", &error)) return fail(error);
    }
    return 0;
}

// The environment of Eq. 3: --env FILE.exr, else the constant --ambient colour (set on `settings`).
int readEnvironment(const BakeOptions& o, scene::SceneBakeSettings* settings, Environment* environment) {
    std::string error;
    if (o.envPath.empty()) {
        if (!o.ambient.empty() && !parseColor(o.ambient, "--ambient", &settings->ambientColor, &error)) return fail(error);
        return 0;
    }
    uint32_t w = 0, h = 0;
    std::vector<float> rgba;
    // readExr checks the magic bytes: a PNG or text file named .exr is refused by name too.
    if (exr::readExr(o.envPath, &w, &h, &rgba, &error) != Result::Success) {
        if (error.find(o.envPath) == std::string::npos) error = o.envPath + ": " + error;
        return fail("--env " + error + " (the environment must be an equirectangular OpenEXR image)");
    }
    if (Environment::fromEquirect(rgba.data(), w, h, 4, o.envFaceSize, environment, &error) != Result::Success)
        return fail("--env " + o.envPath + ": " + error);
    settings->environment = environment;
    return 0;
}

// The driver's settings from the options; `environment` must outlive `settings`.
int bakeSettingsFrom(const BakeOptions& o, const Progress& progress, scene::SceneBakeSettings* settings,
                     Environment* environment) {
    if (o.resolution < kMinBakeResolution || o.resolution > kMaxBakeResolution)
        return fail("--resolution " + std::to_string(o.resolution) + ": N must be in " + std::to_string(kMinBakeResolution) +
                    ".." + std::to_string(kMaxBakeResolution));
    if (!bakeSizeSupported(o.resolution, o.supersample))
        return fail("--supersample " + std::to_string(o.supersample) + ": must be >= 1 with resolution * supersample <= " +
                    std::to_string(kMaxBakeFaceSize));
    if (!std::isfinite(o.exponent) || !(o.exponent > 0.0))
        return fail("--exponent " + number(o.exponent) + ": n must be finite and > 0");
    if (!std::isfinite(o.leafTransparency) || o.leafTransparency < 0.0 || o.leafTransparency > 1.0)
        return fail("--leaf-transparency " + number(o.leafTransparency) + ": must be in [0, 1]");
    if (o.maskSize < 1 || o.maskSize > kMaxAlphaMaskSize)
        return fail("--mask-size " + std::to_string(o.maskSize) + ": must be in 1.." + std::to_string(kMaxAlphaMaskSize));
    if (o.normalisation == "per-leaf") settings->normalisation = Normalisation::PerLeaf;
    else if (o.normalisation == "paper") settings->normalisation = Normalisation::Paper;
    else return fail("--normalisation " + o.normalisation + ": expected per-leaf or paper");
    if (!std::isfinite(o.referenceCount) || o.referenceCount < 0)
        return fail("--reference-count: must be finite and >= 0 (0 = the median leaf)");
    if (o.scenePath.empty() && o.leaves < 1) return fail("--leaves: must be >= 1");
    settings->resolution = o.resolution;
    settings->supersample = o.supersample;
    settings->maskSize = o.maskSize;
    settings->exponent = o.exponent;
    settings->referenceCount = o.referenceCount;
    settings->timeIdCopy = true;   // the report's bake_count_vs_copy
    settings->progress = [&progress](const std::string& what) { progress.step(what); };
    std::string error;
    for (const auto& [text, option, color] : {std::tuple{&o.frontColor, "--front-color", &settings->frontColor},
                                              std::tuple{&o.backColor, "--back-color", &settings->backColor}}) {
        if (text->empty()) continue;
        glm::dvec3 c;
        if (!parseColor(*text, option, &c, &error)) return fail(error);
        *color = c;
    }
    return readEnvironment(o, settings, environment);
}

// ---- the scene ----

int loadBakeScene(const BakeOptions& o, const Progress& progress, scene::Scene* out) {
    if (o.scenePath.empty()) {
        scene::ProceduralTreeParams p;
        p.leafCount = o.leaves;
        p.seed = o.seed;
        p.leafTransparency = float(o.leafTransparency);
        // A forest is baked per tree asset (bakeScene): the CSV and the report list each asset's leaves once.
        *out = o.forest.trees > 0 ? scene::makeProceduralForest(runner::forestParams(o.forest, p)) : scene::makeProceduralTree(p);
        return 0;
    }
    std::error_code ec;
    if (!fs::exists(o.scenePath, ec)) return fail(o.scenePath + ": no such file");
    if (fs::is_directory(o.scenePath, ec)) return fail(o.scenePath + ": is a directory, not a glTF file");
    progress.step("loading " + o.scenePath);
    gltf::LoadOptions load;
    load.rules.addOverrides(o.foliage, o.occluder, o.receiver);
    load.defaultLeafTransparency = float(o.leafTransparency);
    load.keepInstances = true;  // each tree asset baked once with its own occluders; its instances share it
    std::string error;
    if (gltf::loadScene(o.scenePath, load, out, &error) != Result::Success) {
        if (error.find(o.scenePath) == std::string::npos) error = o.scenePath + ": " + error;
        return fail(error);
    }
    for (const std::string& w : out->warnings) std::fprintf(stderr, "canopy bake: warning: %s\n", w.c_str());
    return 0;
}

// ---- the device and the bake ----

int bakeOnDevice(const BakeOptions& o, const Progress& progress, const scene::SceneBakeSettings& settings,
                 scene::Scene& scene, scene::SceneBakeResult* result, std::string* deviceName) {
    if (!o.device.empty()) setenv("CANOPY_VK_DEVICE", o.device.c_str(), 1);
    host::HostOptions hostOptions;
    hostOptions.validation = o.validation;
    hostOptions.preferCpuDevice = false;
    int validationErrors = 0;
    hostOptions.onValidationMessage = [&](VkDebugUtilsMessageSeverityFlagBitsEXT severity, const char* id, const char* message) {
        if (std::string(message).rfind("loader_", 0) == 0) return;
        const bool isError = severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
        validationErrors += isError;
        std::fprintf(stderr, "canopy bake: validation %s [%s] %s\n", isError ? "ERROR" : "warning", id, message);
    };
    std::string error;
    auto host = host::VulkanHost::create(hostOptions, &error);
    if (!host) return fail("no usable Vulkan device: " + error);
    *deviceName = host->deviceDescription();
    progress.step("device: " + *deviceName);
    if (!render::bakeSceneInPlace(*host, scene, settings, nullptr, &error, result))
        return fail("the bake (--resolution " + std::to_string(o.resolution) + ", --supersample " +
                    std::to_string(o.supersample) + ") failed: " + error);
    if (validationErrors > 0) return fail(std::to_string(validationErrors) + " validation error(s) during the bake; nothing written");
    progress.step("GPU done: raster " + number(result->rasterNs * 1e-6) + " ms, count " + number(result->countNs * 1e-6) + " ms");
    return 0;
}

// ---- the outputs ----

// One row per leaf; the AO columns are the floats stored per vertex (%.9g round-trips them exactly).
std::string leavesCsv(const scene::Scene& scene, const scene::SceneBakeResult& r) {
    std::string csv =
        "leaf,mesh,primitive,first_triangle,triangles,visible_front_px,visible_back_px,visible_front_area,visible_back_area,"
        "unoccluded_area,ao_front_r,ao_front_g,ao_front_b,ao_back_r,ao_back_g,ao_back_b\n";
    const double texelArea = r.framing.texelArea;
    char line[512];
    for (uint32_t l = 0; l < r.leafCount; ++l) {
        const scene::Leaf& leaf = scene.leaves[l];
        const scene::Primitive& prim = scene.primitives[leaf.primitive];
        const LeafSample& s = r.samples[l];
        const glm::vec3 f(r.terms[l].front), b(r.terms[l].back);
        std::snprintf(line, sizeof line, "%u,%d,%d,%u,%u,%u,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", l + 1,
                      prim.gltfMesh, prim.gltfPrimitive, leaf.firstTriangle, leaf.triangleCount, s.visibleFront,
                      s.visibleBack, s.visibleFront * texelArea, s.visibleBack * texelArea,
                      unoccludedPixelCount(s, texelArea) * texelArea, double(f.x), double(f.y), double(f.z), double(b.x),
                      double(b.y), double(b.z));
        csv += line;
    }
    return csv;
}

struct BakeSummary {
    size_t seen = 0;                       // leaves with any visible pixel
    double meanFront = 0, meanBack = 0;    // mean clamped V / V0
    double countVsCopy = 0;                // count pass / plain ID copy, GPU time
};

BakeSummary summarise(const scene::SceneBakeResult& r) {
    BakeSummary s;
    for (uint32_t l = 0; l < r.leafCount; ++l) {
        s.seen += (r.samples[l].visibleFront + r.samples[l].visibleBack) > 0;
        s.meanFront += r.terms[l].ratioFront / r.leafCount;
        s.meanBack += r.terms[l].ratioBack / r.leafCount;
    }
    s.countVsCopy = r.idCopyNs > 0 ? r.countNs / r.idCopyNs : 0.0;
    return s;
}

// The bake report (--report FILE.json), keys in the order written (ordered_json); a non-finite number is
// written null, as JSON has no NaN.
std::string reportJson(const BakeOptions& o, const std::string& label, const std::string& device,
                       const scene::SceneBakeResult& r, const BakeSummary& s) {
    using Json = nlohmann::ordered_json;
    auto finite = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
    const BakeFraming& f = r.framing;
    Json j;
    j["scene"] = label;
    j["device"] = device;
    j["resolution"] = o.resolution;
    j["supersample"] = o.supersample;
    j["face_size"] = f.faceSize;
    j["framing"] = {{"center", {finite(f.center[0]), finite(f.center[1]), finite(f.center[2])}},
                    {"half_extent", finite(f.halfExtent)},
                    {"texel_area", finite(f.texelArea)}};
    j["exponent"] = finite(o.exponent);
    j["normalisation"] = o.normalisation;
    j["timing_ms"] = {{"raster", finite(r.rasterNs * 1e-6)}, {"count", finite(r.countNs * 1e-6)}, {"id_copy", finite(r.idCopyNs * 1e-6)}};
    j["bake_count_vs_copy"] = finite(s.countVsCopy);
    j["leaves"] = r.leafCount;
    j["leaves_seen"] = s.seen;
    j["mean_ratio"] = {{"front", finite(s.meanFront)}, {"back", finite(s.meanBack)}};
    Json counts = Json::array();  // per leaf id 1.., [front, back] visible pixels
    for (uint32_t l = 0; l < r.leafCount; ++l) counts.push_back({r.samples[l].visibleFront, r.samples[l].visibleBack});
    j["counts_front_back"] = std::move(counts);
    return j.dump(2) + "\n";
}

// All outputs to temporaries, renamed together once every one was written.
int writeOutputs(const BakeOptions& o, const Progress& progress, const scene::Scene& scene, const std::string& label,
                 const std::string& device, const scene::SceneBakeResult& result, const BakeSummary& summary) {
    files::StagedFiles staged;
    std::string error;
    if (!o.output.empty()) {
        progress.step("writing " + o.output);
        const std::string temp = staged.stage(o.output);
        gltf::SaveOptions save;
        save.finalPath = o.output;  // the .bin beside a .gltf is named after it, and staged with the others
        save.stageSideFile = [&staged](const std::string& path) { return staged.stage(path); };
        save.bakeSettings = {{"resolution", std::to_string(o.resolution)}, {"supersample", std::to_string(o.supersample)},
                             {"exponent", number(o.exponent)}, {"normalisation", o.normalisation},
                             {"environment", o.envPath.empty() ? "[" + o.ambient + "]" : o.envPath},
                             {"leaf_transparency", number(o.leafTransparency)}, {"front_color", "[" + o.frontColor + "]"},
                             {"back_color", "[" + o.backColor + "]"}, {"mask_size", std::to_string(o.maskSize)}};
        if (gltf::saveScene(o.scenePath, scene, temp, save, &error) != Result::Success) {
            // saveScene names the temporary; name the file the user asked for.
            for (size_t at; (at = error.find(temp)) != std::string::npos;) error.replace(at, temp.size(), o.output);
            return fail(error);
        }
    }
    if (!o.leavesCsv.empty() && !staged.stageText(o.leavesCsv, leavesCsv(scene, result), &error)) return fail(error);
    if (!o.report.empty() && !staged.stageText(o.report, reportJson(o, label, device, result, summary), &error))
        return fail(error);
    return staged.commit(&error) ? 0 : fail(error);
}

void printSummary(const BakeOptions& o, const std::string& label, const scene::SceneBakeResult& r, const BakeSummary& s) {
    std::fprintf(stderr, "canopy bake: %s: %u leaves (%zu seen), N=%u s=%u (%u px per face), texel area %.3g\n", label.c_str(),
                 r.leafCount, s.seen, o.resolution, o.supersample, r.framing.faceSize, double(r.framing.texelArea));
    std::fprintf(stderr, "canopy bake: GPU raster %.3f ms, count %.3f ms, ID copy %.3f ms (count/copy %.2f); mean V/V0 front %.3f back %.3f\n",
                 r.rasterNs * 1e-6, r.countNs * 1e-6, r.idCopyNs * 1e-6, s.countVsCopy, s.meanFront, s.meanBack);
    for (const std::string* out : {&o.output, &o.leavesCsv, &o.report})
        if (!out->empty()) std::fprintf(stderr, "canopy bake: wrote %s\n", out->c_str());
}

int runBake(const BakeOptions& o) {
    const Progress progress(o.quiet);
    scene::SceneBakeSettings settings;
    Environment environment;
    if (std::string error; !runner::checkForestOptions(o.forest, !o.scenePath.empty(), &error)) return fail(error);
    if (int status = checkOutputs(o, progress)) return status;
    if (int status = bakeSettingsFrom(o, progress, &settings, &environment)) return status;
    scene::Scene scene;
    if (int status = loadBakeScene(o, progress, &scene)) return status;
    const std::string label = o.scenePath.empty() ? scene.source : o.scenePath;
    std::fputs(scene::formatClassificationTable(scene, "canopy bake: ").c_str(), stderr);
    if (!scene.hasFoliage()) return fail(label + ": " + scene::noFoliageMessage(scene));
    scene::SceneBakeResult result;
    std::string device;
    if (int status = bakeOnDevice(o, progress, settings, scene, &result, &device)) return status;
    const BakeSummary summary = summarise(result);
    if (int status = writeOutputs(o, progress, scene, label, device, result, summary)) return status;
    printSummary(o, label, result, summary);
    return 0;
}

}  // namespace

void addBakeCommand(CLI::App& app) {
    auto options = std::make_shared<BakeOptions>();
    CLI::App* cmd = app.add_subcommand("bake", "Bake per-vertex ambient (paper sect. 3.1, Eq. 3) for a scene's foliage");
    cmd->add_option("scene", options->scenePath, "glTF scene (.gltf/.glb); default: the embedded procedural tree");
    cmd->add_option("-o,--output", options->output,
                    "Write the scene with baked attributes: OUT.glb or OUT.gltf (needs a glTF SCENE; the embedded tree "
                    "writes only --leaves-csv / --report)");
    cmd->add_option("--leaves-csv", options->leavesCsv, "Write one CSV row per leaf: counts, areas (scene units^2), Eq. 3 terms");
    cmd->add_option("--report", options->report, "Write a JSON summary: framing, GPU timings, per-leaf counts");
    cmd->add_option("--resolution", options->resolution, "ID cube face resolution N (16..4096)")->capture_default_str();
    cmd->add_option("--supersample", options->supersample, "Supersampling s: faces are rasterised at N*s (N*s <= 8192)")
        ->capture_default_str();
    cmd->add_option("--exponent", options->exponent, "Eq. 3 darkening exponent n (> 0)")->capture_default_str();
    cmd->add_option("--normalisation", options->normalisation,
                    "V0 of Eq. 3: per-leaf (each leaf's own unoccluded count) or paper (one reference leaf)")
        ->capture_default_str();
    cmd->add_option("--reference-count", options->referenceCount, "paper: V0 in pixels (0 = the median leaf's own count)");
    cmd->add_option("--ambient,--env-color", options->ambient,
                    "Environment: constant colour r,g,b when no --env (default " + colorText(scene::kDefaultAmbientColor) +
                        ": the sky canopy render lights with, so a baked file renders like its scene)");
    cmd->add_option("--env", options->envPath, "Environment: equirectangular HDR FILE.exr (box-averaged to a cubemap)");
    cmd->add_option("--env-face-size", options->envFaceSize, "Environment cubemap face size (1..64)")->capture_default_str();
    cmd->add_option("--leaf-transparency", options->leafTransparency,
                    "alpha of Eq. 3 for foliage materials without KHR_materials_diffuse_transmission (which wins), [0,1]")
        ->capture_default_str();
    cmd->add_option("--front-color", options->frontColor, "C: leaf front colour r,g,b (default: the leaf material's base colour factor)");
    cmd->add_option("--back-color", options->backColor, "C': leaf back colour r,g,b (default: the leaf material's base colour factor)");
    cmd->add_option("--mask-size", options->maskSize, "Alpha masks are resampled to this size (1..4096)")->capture_default_str();
    cmd->add_option("--leaves", options->leaves, "Embedded tree: number of leaves")->capture_default_str();
    cmd->add_option("--seed", options->seed, "Embedded tree: random seed")->capture_default_str();
    canopy::runner::addForestOptions(cmd, &options->forest, "baked once per tree asset (--leaves-csv / --report)");
    cmd->add_option("--foliage", options->foliage,
                    "glTF: force meshes/materials whose name contains NAME to foliage (repeatable; docs/assets.md)");
    cmd->add_option("--occluder", options->occluder, "glTF: force names containing NAME to occluder (repeatable)");
    cmd->add_option("--receiver", options->receiver, "glTF: force names containing NAME to receiver (repeatable)");
    cmd->add_option("--device", options->device, "Vulkan device: index or name substring (default: first GPU, else CPU)");
    cmd->add_flag("--validation", options->validation, "Enable Vulkan validation (errors fail the bake)");
    cmd->add_flag("-q,--quiet", options->quiet, "No progress lines");
    cmd->callback([options] { canopy::runner::setExitCode(runBake(*options)); });
}
