// `canopy bake [SCENE] [-o OUT.glb|OUT.gltf] [--report FILE.json] ...`: the per-vertex ambient bake
// (paper sect. 3.1): ID cube raster + count pass on the GPU (canopy::createBake), Eq. 3 on the CPU
// (canopy/ambient.h), written back per vertex into the glTF (COLOR_0/_CANOPY_AO, _CANOPY_AO_BACK,
// _CANOPY_VISIBILITY) and/or summarised in a JSON report.
#include <canopy/ambient.h>
#include <canopy/canopy.h>
#include <canopy/scene.h>
#ifdef CANOPY_RUNNER_HAS_GLTF
#include <canopy/gltf.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "image_io.h"
#include "vulkan_host.h"

namespace {

struct BakeOptions {
    std::string scenePath, output, report;
    uint32_t resolution = 256, supersample = 1;
    double exponent = 1.0;
    std::string normalisation = "per-leaf";
    double referenceCount = 0.0;
    std::string envPath, envColor = "1,1,1", frontColor = "1,1,1", backColor = "1,1,1";
    uint32_t envFaceSize = 8;
    uint32_t leaves = 4000, seed = 1;
    std::vector<std::string> foliage, occluder;
    std::string device;
    bool validation = false;
};

int fail(const std::string& message) {
    std::fprintf(stderr, "canopy bake: error: %s\n", message.c_str());
    return 1;
}

bool parseColor(const std::string& text, const char* option, glm::dvec3* out, std::string* error) {
    std::stringstream in(text);
    std::string part;
    double v[3];
    int n = 0;
    while (std::getline(in, part, ',')) {
        char* end = nullptr;
        if (n == 3) {
            n = 4;
            break;
        }
        v[n] = std::strtod(part.c_str(), &end);
        if (part.empty() || end == part.c_str() || *end != '\0' || !std::isfinite(v[n]) || v[n] < 0) {
            n = -1;
            break;
        }
        ++n;
    }
    if (n != 3 || std::count(text.begin(), text.end(), ',') != 2) {
        *error = std::string(option) + ": '" + text + "' is not three finite non-negative numbers r,g,b";
        return false;
    }
    *out = {v[0], v[1], v[2]};
    return true;
}

void messageToStderr(canopy::MessageSeverity severity, const char* message, void*) {
    std::fprintf(stderr, "canopy bake: canopy %s: %s\n", severity == canopy::MessageSeverity::Error ? "error" : "note", message);
}

std::string jsonNumber(double v) {
    if (!std::isfinite(v)) return "null";
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.9g", v);
    return buffer;
}

std::string jsonString(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        if (static_cast<unsigned char>(c) < 0x20) continue;
        out += c;
    }
    return out + "\"";
}

int runBake(const BakeOptions& o) {
    using namespace canopy;
    std::string error;
    // ---- validate before any work ----
    const std::string outExt = image::extensionOf(o.output);
    if (!o.output.empty()) {
        if (outExt != ".glb" && outExt != ".gltf") return fail("-o " + o.output + ": the output must end in .glb or .gltf");
        if (o.scenePath.empty())
            return fail("-o " + o.output + ": writing a baked glTF needs a glTF input SCENE (the embedded tree has no file "
                        "to re-write); use --report FILE.json for it");
        const std::filesystem::path dir = std::filesystem::path(o.output).parent_path();
        if (!dir.empty() && !std::filesystem::is_directory(dir))
            return fail("-o " + o.output + ": directory " + dir.string() + " does not exist");
    }
    if (!o.report.empty()) {
        if (image::extensionOf(o.report) != ".json") return fail("--report " + o.report + ": the report must end in .json");
        const std::filesystem::path dir = std::filesystem::path(o.report).parent_path();
        if (!dir.empty() && !std::filesystem::is_directory(dir))
            return fail("--report " + o.report + ": directory " + dir.string() + " does not exist");
    }
    if (!std::isfinite(o.exponent) || !(o.exponent > 0.0))
        return fail("--exponent " + jsonNumber(o.exponent) + ": n must be finite and > 0");
    AmbientParams params;
    params.exponent = o.exponent;
    if (o.normalisation == "per-leaf") params.normalisation = Normalisation::PerLeaf;
    else if (o.normalisation == "paper") params.normalisation = Normalisation::Paper;
    else return fail("--normalisation " + o.normalisation + ": expected per-leaf or paper");
    if (!std::isfinite(o.referenceCount) || o.referenceCount < 0)
        return fail("--reference-count: must be finite and >= 0 (0 = the median leaf)");
    params.referenceCount = o.referenceCount;
    if (!parseColor(o.frontColor, "--front-color", &params.frontColor, &error) ||
        !parseColor(o.backColor, "--back-color", &params.backColor, &error))
        return fail(error);
    Environment environment;
    if (o.envPath.empty()) {
        glm::dvec3 c;
        if (!parseColor(o.envColor, "--env-color", &c, &error)) return fail(error);
        environment = Environment::constant(c);
    } else {
        if (image::extensionOf(o.envPath) != ".exr") return fail("--env " + o.envPath + ": the environment must be an .exr");
        uint32_t w = 0, h = 0;
        std::vector<float> rgba;
        if (!image::readExr(o.envPath, &w, &h, &rgba, &error)) return fail(error);
        if (Environment::fromEquirect(rgba.data(), w, h, 4, o.envFaceSize, &environment, &error) != Result::Success)
            return fail("--env " + o.envPath + ": " + error);
    }

    // ---- the scene ----
    scene::Scene scene;
    if (o.scenePath.empty()) {
        scene::ProceduralTreeParams p;
        p.leafCount = o.leaves;
        p.seed = o.seed;
        scene = scene::makeProceduralTree(p);
    } else {
        if (!std::filesystem::exists(o.scenePath)) return fail(o.scenePath + ": no such file");
#ifdef CANOPY_RUNNER_HAS_GLTF
        gltf::LoadOptions load;
        if (!o.foliage.empty()) load.rules.foliage = o.foliage;
        if (!o.occluder.empty()) load.rules.occluder = o.occluder;
        if (gltf::loadScene(o.scenePath, load, &scene, &error) != Result::Success) {
            if (error.find(o.scenePath) == std::string::npos) error = o.scenePath + ": " + error;
            return fail(error);
        }
        for (const std::string& w : scene.warnings) std::fprintf(stderr, "canopy bake: warning: %s\n", w.c_str());
#else
        return fail(o.scenePath + ": this build has no glTF loader (canopy::gltf); only the embedded tree bakes");
#endif
    }
    const std::string label = o.scenePath.empty() ? scene.source : o.scenePath;
    if (!scene.hasFoliage())
        return fail(label + ": the scene has no foliage (name it with --foliage PATTERN)");
    const scene::CanopyGeometry geometry = scene::buildCanopyGeometry(scene, /*includeOccluders*/ true);

    // ---- the device and the bake ----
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
    auto host = host::VulkanHost::create(hostOptions, &error);
    if (!host) return fail("no usable Vulkan device: " + error);
    Context* contextRaw = nullptr;
    if (Result r = createContext(host->contextDesc(messageToStderr), &contextRaw); r != Result::Success)
        return fail(std::string("createContext: ") + resultString(r));
    std::unique_ptr<Context, void (*)(Context*)> context(contextRaw, [](Context* c) { destroyContext(c); });
    BakeDesc desc;
    desc.geometry = geometry.geometry();
    desc.masks = geometry.masks();
    desc.resolution = o.resolution;
    desc.supersample = o.supersample;
    Bake* bakeRaw = nullptr;
    if (Result r = createBake(context.get(), desc, &bakeRaw); r != Result::Success)
        return fail(std::string("createBake (--resolution ") + std::to_string(o.resolution) + ", --supersample " +
                    std::to_string(o.supersample) + "): " + resultString(r));
    std::unique_ptr<Bake, void (*)(Bake*)> bake(bakeRaw, [](Bake* b) { destroyBake(b); });
    Result recorded = Result::Success, copied = Result::Success;
    if (host->submitAndWait([&](VkCommandBuffer cmd) {
            recorded = recordBake(bake.get(), cmd);
            if (recorded == Result::Success) copied = recordBakeIdCopy(bake.get(), cmd);
        }) != VK_SUCCESS)
        return fail("the bake submission failed");
    if (recorded != Result::Success) return fail(std::string("recordBake: ") + resultString(recorded));
    if (copied != Result::Success) return fail(std::string("recordBakeIdCopy: ") + resultString(copied));
    std::vector<uint32_t> counts(2 * size_t(geometry.leafCount));
    if (Result r = readBakeCounts(bake.get(), counts.data(), counts.size()); r != Result::Success)
        return fail(std::string("readBakeCounts: ") + resultString(r));
    double rasterNs = 0, countNs = 0, copyNs = 0;
    readBakeTimings(bake.get(), &rasterNs, &countNs);
    readBakeIdCopyTiming(bake.get(), &copyNs);
    const BakeFraming framing = bakeFraming(bake.get());
    if (validationErrors > 0) return fail(std::to_string(validationErrors) + " validation error(s) during the bake; nothing written");

    // ---- per-leaf samples: vector area (normal * area) over the leaf's triangles ----
    std::vector<glm::dvec3> vectorArea(geometry.leafCount, glm::dvec3(0.0));
    std::vector<double> area(geometry.leafCount, 0.0);
    std::vector<uint32_t> leafMask(geometry.leafCount, kNoMask);
    for (size_t pi = 0; pi < scene.primitives.size(); ++pi) {
        const scene::Primitive& prim = scene.primitives[pi];
        if (prim.surface != scene::SurfaceClass::Foliage || prim.leafIds.size() != prim.positions.size()) continue;
        for (size_t t = 0; t + 2 < prim.indices.size(); t += 3) {
            const uint32_t i0 = prim.indices[t], i1 = prim.indices[t + 1], i2 = prim.indices[t + 2];
            const uint32_t id = prim.leafIds[i0];
            if (id == 0 || id > geometry.leafCount) continue;
            const glm::dvec3 a(prim.positions[i0]), b(prim.positions[i1]), c(prim.positions[i2]);
            const glm::dvec3 cross = glm::cross(b - a, c - a);
            vectorArea[id - 1] += 0.5 * cross;
            area[id - 1] += 0.5 * glm::length(cross);
            const uint32_t packed = geometry.primitiveFirstVertex[pi] + i0;
            if (packed < geometry.maskLayers.size()) leafMask[id - 1] = geometry.maskLayers[packed];
        }
    }
    // Mask coverage: the fraction of the leaf texture's texels the cutoff keeps (assumes the leaf's
    // texcoords span its texture, the usual leaf-card layout).
    std::vector<double> layerCoverage(geometry.maskLayersCount, 1.0);
    const size_t layerTexels = size_t(geometry.maskWidth) * geometry.maskHeight;
    for (uint32_t l = 0; l < geometry.maskLayersCount && layerTexels; ++l) {
        size_t kept = 0;
        for (size_t i = 0; i < layerTexels; ++i)
            kept += geometry.maskAlpha[l * layerTexels + i] >= uint8_t(std::lround(geometry.maskCutoff * 255.f));
        layerCoverage[l] = double(kept) / double(layerTexels);
    }
    std::vector<LeafSample> samples(geometry.leafCount);
    for (uint32_t l = 0; l < geometry.leafCount; ++l) {
        LeafSample& s = samples[l];
        s.visibleFront = counts[2 * l];
        s.visibleBack = counts[2 * l + 1];
        s.normal = vectorArea[l];
        s.area = area[l];
        s.maskCoverage = leafMask[l] < layerCoverage.size() ? layerCoverage[leafMask[l]] : 1.0;
        s.transparency = std::clamp(double(l < scene.leaves.size() ? scene.leaves[l].transparency : 0.f), 0.0, 1.0);
    }
    std::vector<AmbientTerm> terms;
    if (computeAmbient(params, environment, samples, framing.texelArea, &terms, &error) != Result::Success)
        return fail("Eq. 3: " + error);

    // ---- write back per vertex ----
    for (scene::Primitive& prim : scene.primitives) {
        if (prim.surface != scene::SurfaceClass::Foliage || prim.leafIds.size() != prim.positions.size()) continue;
        prim.ambientFront.assign(prim.positions.size(), glm::vec3(0.f));
        prim.ambientBack.assign(prim.positions.size(), glm::vec3(0.f));
        prim.visibility.assign(prim.positions.size(), glm::vec2(0.f));
        for (size_t v = 0; v < prim.positions.size(); ++v) {
            const uint32_t id = prim.leafIds[v];
            if (id == 0 || id > geometry.leafCount) continue;
            prim.ambientFront[v] = glm::vec3(terms[id - 1].front);
            prim.ambientBack[v] = glm::vec3(terms[id - 1].back);
            prim.visibility[v] = glm::vec2(float(counts[2 * (id - 1)]), float(counts[2 * (id - 1) + 1]));
        }
    }
#ifdef CANOPY_RUNNER_HAS_GLTF
    if (!o.output.empty() && gltf::saveScene(o.scenePath, scene, o.output, &error) != Result::Success) return fail(error);
#endif

    size_t seen = 0;
    double meanFront = 0, meanBack = 0;
    for (uint32_t l = 0; l < geometry.leafCount; ++l) {
        seen += (counts[2 * l] + counts[2 * l + 1]) > 0;
        meanFront += terms[l].ratioFront / geometry.leafCount;
        meanBack += terms[l].ratioBack / geometry.leafCount;
    }
    const double ratio = copyNs > 0 ? countNs / copyNs : 0.0;
    if (!o.report.empty()) {
        std::string j = "{\n";
        j += "  \"scene\": " + jsonString(label) + ",\n";
        j += "  \"device\": " + jsonString(host->deviceDescription()) + ",\n";
        j += "  \"resolution\": " + std::to_string(o.resolution) + ", \"supersample\": " + std::to_string(o.supersample) +
             ", \"face_size\": " + std::to_string(framing.faceSize) + ",\n";
        j += "  \"framing\": {\"center\": [" + jsonNumber(framing.center[0]) + ", " + jsonNumber(framing.center[1]) + ", " +
             jsonNumber(framing.center[2]) + "], \"half_extent\": " + jsonNumber(framing.halfExtent) +
             ", \"texel_area\": " + jsonNumber(framing.texelArea) + "},\n";
        j += "  \"exponent\": " + jsonNumber(o.exponent) + ", \"normalisation\": " + jsonString(o.normalisation) + ",\n";
        j += "  \"timing_ms\": {\"raster\": " + jsonNumber(rasterNs * 1e-6) + ", \"count\": " + jsonNumber(countNs * 1e-6) +
             ", \"id_copy\": " + jsonNumber(copyNs * 1e-6) + "},\n";
        j += "  \"bake_count_vs_copy\": " + jsonNumber(ratio) + ",\n";
        j += "  \"leaves\": " + std::to_string(geometry.leafCount) + ", \"leaves_seen\": " + std::to_string(seen) + ",\n";
        j += "  \"mean_ratio\": {\"front\": " + jsonNumber(meanFront) + ", \"back\": " + jsonNumber(meanBack) + "},\n";
        j += "  \"counts_front_back\": [";   // per leaf id 1.., [front, back] visible pixels
        for (uint32_t l = 0; l < geometry.leafCount; ++l)
            j += std::string(l ? ", " : "") + "[" + std::to_string(counts[2 * l]) + ", " + std::to_string(counts[2 * l + 1]) + "]";
        j += "]\n}\n";
        if (!image::writeTextFile(o.report, j, &error)) return fail(error);
    }
    std::fprintf(stderr, "canopy bake: device: %s\n", host->deviceDescription().c_str());
    std::fprintf(stderr, "canopy bake: %s: %u leaves (%zu seen), N=%u s=%u (%u px per face), texel area %.3g\n", label.c_str(),
                 geometry.leafCount, seen, o.resolution, o.supersample, framing.faceSize, double(framing.texelArea));
    std::fprintf(stderr, "canopy bake: GPU raster %.3f ms, count %.3f ms, ID copy %.3f ms (count/copy %.2f); mean V/V0 front %.3f back %.3f\n",
                 rasterNs * 1e-6, countNs * 1e-6, copyNs * 1e-6, ratio, meanFront, meanBack);
    if (!o.output.empty()) std::fprintf(stderr, "canopy bake: wrote %s\n", o.output.c_str());
    if (!o.report.empty()) std::fprintf(stderr, "canopy bake: wrote %s\n", o.report.c_str());
    return 0;
}

}  // namespace

void addBakeCommand(CLI::App& app) {
    auto options = std::make_shared<BakeOptions>();
    CLI::App* cmd = app.add_subcommand("bake", "Bake per-vertex ambient (paper sect. 3.1, Eq. 3) for a scene's foliage");
    cmd->add_option("scene", options->scenePath, "glTF scene (.gltf/.glb); default: the embedded procedural tree");
    cmd->add_option("-o,--output", options->output, "Write the scene with baked attributes: OUT.glb or OUT.gltf (glTF input only)");
    cmd->add_option("--report", options->report, "Write a JSON summary: framing, GPU timings, per-leaf counts");
    cmd->add_option("--resolution", options->resolution, "ID cube face resolution N (16..4096)")->capture_default_str();
    cmd->add_option("--supersample", options->supersample, "Supersampling s: faces are rasterised at N*s (N*s <= 8192)")
        ->capture_default_str();
    cmd->add_option("--exponent", options->exponent, "Eq. 3 darkening exponent n (> 0)")->capture_default_str();
    cmd->add_option("--normalisation", options->normalisation,
                    "V0 of Eq. 3: per-leaf (each leaf's own unoccluded count) or paper (one reference leaf)")
        ->capture_default_str();
    cmd->add_option("--reference-count", options->referenceCount, "paper: V0 in pixels (0 = the median leaf's own count)");
    cmd->add_option("--env", options->envPath, "Environment: equirectangular HDR FILE.exr (box-averaged to a cubemap)");
    cmd->add_option("--env-color", options->envColor, "Environment: constant colour r,g,b (when no --env)")->capture_default_str();
    cmd->add_option("--env-face-size", options->envFaceSize, "Environment cubemap face size (1..64)")->capture_default_str();
    cmd->add_option("--front-color", options->frontColor, "C: leaf front colour r,g,b")->capture_default_str();
    cmd->add_option("--back-color", options->backColor, "C': leaf back colour r,g,b")->capture_default_str();
    cmd->add_option("--leaves", options->leaves, "Embedded tree: number of leaves")->capture_default_str();
    cmd->add_option("--seed", options->seed, "Embedded tree: random seed")->capture_default_str();
    cmd->add_option("--foliage", options->foliage, "glTF: mesh/material name substring classed as foliage (repeatable)");
    cmd->add_option("--occluder", options->occluder, "glTF: mesh/material name substring classed as occluder (repeatable)");
    cmd->add_option("--device", options->device, "Vulkan device: index or name substring (default: first GPU, else CPU)");
    cmd->add_flag("--validation", options->validation, "Enable Vulkan validation (errors fail the bake)");
    cmd->callback([options] { canopy::runner::setExitCode(runBake(*options)); });
}
