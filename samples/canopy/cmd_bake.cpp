// `canopy bake [SCENE] [-o OUT.glb|OUT.gltf] [--leaves-csv FILE.csv] [--report FILE.json] ...`: the
// per-vertex ambient bake (paper sect. 3.1): ID cube raster + count pass on the GPU
// (canopy::createBake), Eq. 3 on the CPU (canopy/ambient.h), written back per vertex into the glTF
// (COLOR_0 or _CANOPY_AO, _CANOPY_AO_BACK, _CANOPY_VISIBILITY), per leaf into a CSV and/or
// summarised in a JSON report. Every output is written to a temporary name first and renamed only
// once all of them were written, so a failure leaves none of them behind.
#include <canopy/ambient.h>
#include <canopy/canopy.h>
#include <canopy/diagnostics.h>
#include <canopy/exr.h>
#include <canopy/scene.h>
#ifdef CANOPY_RUNNER_HAS_GLTF
#include <canopy/gltf.h>
#endif

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "vulkan_host.h"

namespace {

namespace fs = std::filesystem;

struct BakeOptions {
    std::string scenePath, output, report, leavesCsv;
    uint32_t resolution = 256, supersample = 1;
    double exponent = 1.0;
    std::string normalisation = "per-leaf";
    double referenceCount = 0.0;
    double leafTransparency = 0.3;
    std::string envPath, ambient = "1,1,1", frontColor = "1,1,1", backColor = "1,1,1";
    uint32_t envFaceSize = 8;
    uint32_t maskSize = 256;
    uint32_t leaves = 4000, seed = 1;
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

std::string number(double v) {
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

// Outputs are first written to temporaries next to their final names; commit() renames them all
// once every one was written, and the destructor removes whatever was not committed.
class PendingOutputs {
public:
    ~PendingOutputs() {
        std::error_code ec;
        for (const Entry& e : entries_) fs::remove(e.temp, ec);
    }
    // A temporary path for `finalPath` keeping its extension (saveScene picks the format by it).
    std::string add(const std::string& finalPath) {
        const fs::path p(finalPath);
        const fs::path temp = p.parent_path() / ("." + p.stem().string() + ".partial-" + std::to_string(::getpid()) +
                                                 p.extension().string());
        entries_.push_back({temp.string(), finalPath});
        return temp.string();
    }
    bool commit(std::string* error) {
        for (const Entry& e : entries_) {
            std::error_code ec;
            fs::rename(e.temp, e.final, ec);
            if (ec) {
                *error = e.final + ": could not move the finished file into place: " + ec.message();
                return false;
            }
        }
        entries_.clear();
        return true;
    }

private:
    struct Entry {
        std::string temp, final;
    };
    std::vector<Entry> entries_;
};

bool writeText(const std::string& path, const std::string& label, const std::string& text, std::string* error) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (out) out.write(text.data(), std::streamsize(text.size()));
    if (out) out.close();
    if (!out) {
        *error = label + ": could not write the file";
        return false;
    }
    return true;
}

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

// Bilinear sample of one mask layer with REPEAT wrapping: the sampler the bake raster uses.
double sampleMask(const canopy::scene::CanopyGeometry& g, uint32_t layer, glm::dvec2 uv) {
    const uint32_t w = g.maskWidth, h = g.maskHeight;
    const uint8_t* texels = g.maskAlpha.data() + size_t(layer) * w * h;
    const double x = uv.x * w - 0.5, y = uv.y * h - 0.5;
    const double fx = std::floor(x), fy = std::floor(y);
    const double tx = x - fx, ty = y - fy;
    const auto at = [&](double cx, double cy) {
        const int64_t ix = ((int64_t(cx) % int64_t(w)) + w) % w, iy = ((int64_t(cy) % int64_t(h)) + h) % h;
        return double(texels[size_t(iy) * w + size_t(ix)]) / 255.0;
    };
    return (1 - ty) * ((1 - tx) * at(fx, fy) + tx * at(fx + 1, fy)) + ty * ((1 - tx) * at(fx, fy + 1) + tx * at(fx + 1, fy + 1));
}

// Fraction of a triangle's area whose mask sample passes the cutoff: a barycentric grid of
// k(k+1)/2 sub-triangle centres, k chosen from the triangle's footprint in mask texels.
double triangleMaskCoverage(const canopy::scene::CanopyGeometry& g, uint32_t layer, glm::dvec2 t0, glm::dvec2 t1, glm::dvec2 t2) {
    const glm::dvec2 e1 = t1 - t0, e2 = t2 - t0;
    const double texels = 0.5 * std::abs(e1.x * e2.y - e1.y * e2.x) * g.maskWidth * g.maskHeight;
    const int k = int(std::clamp(std::ceil(std::sqrt(2.0 * texels) * 2.0), 4.0, 96.0));
    size_t kept = 0, total = 0;
    // Sub-triangles of a k-grid: upward ones centred at ((i+1/3)/k, (j+1/3)/k), downward ones at
    // ((i+2/3)/k, (j+2/3)/k); together they tile the triangle in equal areas.
    for (int i = 0; i < k; ++i)
        for (int j = 0; i + j < k; ++j)
            for (int down = 0; down < 2; ++down) {
                if (down && i + j + 1 >= k) continue;
                const double off = down ? 2.0 / 3.0 : 1.0 / 3.0;
                const double a = (i + off) / k, b = (j + off) / k;
                const glm::dvec2 uv = t0 + a * e1 + b * e2;
                kept += sampleMask(g, layer, uv) >= double(g.maskCutoff);
                ++total;
            }
    return total ? double(kept) / double(total) : 1.0;
}

int runBake(const BakeOptions& o) {
    using namespace canopy;
    std::string error;
    const Progress progress(o.quiet);
    // ---- validate every argument before any work ----
    if (o.resolution < 16 || o.resolution > 4096)
        return fail("--resolution " + std::to_string(o.resolution) + ": N must be in 16..4096");
    if (o.supersample < 1 || uint64_t(o.resolution) * o.supersample > 8192)
        return fail("--supersample " + std::to_string(o.supersample) + ": must be >= 1 with resolution * supersample <= 8192");
    if (o.output.empty() && o.leavesCsv.empty() && o.report.empty())
        progress.step("note: no -o, --leaves-csv or --report given; baking without writing anything");
    if (!o.output.empty()) {
        const std::string ext = lowerExtension(o.output);
        if (ext != ".glb" && ext != ".gltf") return fail("-o " + o.output + ": the output must end in .glb or .gltf");
        if (o.scenePath.empty())
            return fail("-o " + o.output + ": writing a baked glTF needs a glTF input SCENE (the embedded tree has no file "
                        "to re-write); use --leaves-csv FILE.csv or --report FILE.json for it");
        if (!checkOutputDirectory(o.output, "-o", &error)) return fail(error);
    }
    if (!o.leavesCsv.empty() && !checkOutputDirectory(o.leavesCsv, "--leaves-csv", &error)) return fail(error);
    if (!o.report.empty()) {
        if (lowerExtension(o.report) != ".json") return fail("--report " + o.report + ": the report must end in .json");
        if (!checkOutputDirectory(o.report, "--report", &error)) return fail(error);
    }
    if (!std::isfinite(o.exponent) || !(o.exponent > 0.0))
        return fail("--exponent " + number(o.exponent) + ": n must be finite and > 0");
    if (!std::isfinite(o.leafTransparency) || o.leafTransparency < 0.0 || o.leafTransparency > 1.0)
        return fail("--leaf-transparency " + number(o.leafTransparency) + ": must be in [0, 1]");
    if (o.maskSize < 1 || o.maskSize > 4096) return fail("--mask-size " + std::to_string(o.maskSize) + ": must be in 1..4096");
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
        if (!parseColor(o.ambient, "--ambient", &c, &error)) return fail(error);
        environment = Environment::constant(c);
    } else {
        uint32_t w = 0, h = 0;
        std::vector<float> rgba;
        // readExr checks the magic bytes: a PNG or text file named .exr is refused by name too.
        if (exr::readExr(o.envPath, &w, &h, &rgba, &error) != Result::Success) {
            if (error.find(o.envPath) == std::string::npos) error = o.envPath + ": " + error;
            return fail("--env " + error + " (the environment must be an equirectangular OpenEXR image)");
        }
        if (Environment::fromEquirect(rgba.data(), w, h, 4, o.envFaceSize, &environment, &error) != Result::Success)
            return fail("--env " + o.envPath + ": " + error);
    }

    // ---- the scene ----
    scene::Scene scene;
    if (o.scenePath.empty()) {
        scene::ProceduralTreeParams p;
        p.leafCount = o.leaves;
        p.seed = o.seed;
        p.leafTransparency = float(o.leafTransparency);
        if (o.leaves < 1) return fail("--leaves: must be >= 1");
        scene = scene::makeProceduralTree(p);
    } else {
        std::error_code ec;
        if (!fs::exists(o.scenePath, ec)) return fail(o.scenePath + ": no such file");
        if (fs::is_directory(o.scenePath, ec)) return fail(o.scenePath + ": is a directory, not a glTF file");
#ifdef CANOPY_RUNNER_HAS_GLTF
        progress.step("loading " + o.scenePath);
        gltf::LoadOptions load;
        load.rules.addOverrides(o.foliage, o.occluder, o.receiver);
        load.defaultLeafTransparency = float(o.leafTransparency);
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
    std::fputs(scene::formatClassificationTable(scene, "canopy bake: ").c_str(), stderr);
    if (!scene.hasFoliage()) return fail(label + ": " + scene::noFoliageMessage(scene));
    const scene::CanopyGeometry geometry = scene::buildCanopyGeometry(scene, /*includeOccluders*/ true, o.maskSize);
    {
        size_t occluderPrims = 0;
        for (const scene::Primitive& p : scene.primitives) occluderPrims += p.surface == scene::SurfaceClass::Occluder;
        progress.step(std::to_string(geometry.leafCount) + " leaves, " + std::to_string(occluderPrims) + " occluder primitive(s), " +
                      std::to_string(geometry.indices.size() / 3) + " triangles in the bake set, " +
                      std::to_string(geometry.maskLayersCount) + " alpha mask(s)");
    }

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
    progress.step("device: " + host->deviceDescription());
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
    progress.step("rasterising six " + std::to_string(o.resolution * o.supersample) + "^2 ID views and counting");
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
    progress.step("GPU done: raster " + number(rasterNs * 1e-6) + " ms, count " + number(countNs * 1e-6) + " ms");

    // ---- per-leaf samples: vector area (normal * area) and mask coverage over the leaf's triangles ----
    std::vector<glm::dvec3> vectorArea(geometry.leafCount, glm::dvec3(0.0));
    std::vector<double> area(geometry.leafCount, 0.0), keptArea(geometry.leafCount, 0.0);
    for (size_t pi = 0; pi < scene.primitives.size(); ++pi) {
        const scene::Primitive& prim = scene.primitives[pi];
        if (prim.surface != scene::SurfaceClass::Foliage || prim.leafIds.size() != prim.positions.size()) continue;
        const uint32_t first = geometry.primitiveFirstVertex[pi];
        for (size_t t = 0; t + 2 < prim.indices.size(); t += 3) {
            const uint32_t i0 = prim.indices[t], i1 = prim.indices[t + 1], i2 = prim.indices[t + 2];
            const uint32_t id = prim.leafIds[i0];
            if (id == 0 || id > geometry.leafCount) continue;
            const glm::dvec3 a(prim.positions[i0]), b(prim.positions[i1]), c(prim.positions[i2]);
            const glm::dvec3 cross = glm::cross(b - a, c - a);
            const double triangleArea = 0.5 * glm::length(cross);
            vectorArea[id - 1] += 0.5 * cross;
            area[id - 1] += triangleArea;
            // The leaf's own uv footprint in its mask, sampled like the raster samples it.
            const uint32_t layer = first != kNoMask && first + i0 < geometry.maskLayers.size() ? geometry.maskLayers[first + i0] : kNoMask;
            double coverage = 1.0;
            if (layer != kNoMask && layer < geometry.maskLayersCount && prim.texcoords.size() == prim.positions.size())
                coverage = triangleMaskCoverage(geometry, layer, prim.texcoords[i0], prim.texcoords[i1], prim.texcoords[i2]);
            keptArea[id - 1] += coverage * triangleArea;
        }
    }
    std::vector<LeafSample> samples(geometry.leafCount);
    for (uint32_t l = 0; l < geometry.leafCount; ++l) {
        LeafSample& s = samples[l];
        s.visibleFront = counts[2 * l];
        s.visibleBack = counts[2 * l + 1];
        s.normal = vectorArea[l];
        s.area = area[l];
        s.maskCoverage = area[l] > 0 ? std::clamp(keptArea[l] / area[l], 0.0, 1.0) : 1.0;
        s.transparency = std::clamp(double(l < scene.leaves.size() ? scene.leaves[l].transparency : 0.f), 0.0, 1.0);
    }
    std::vector<AmbientTerm> terms;
    if (computeAmbient(params, environment, samples, framing.texelArea, &terms, &error) != Result::Success)
        return fail("Eq. 3: " + error);

    // ---- write back per vertex (the values stored are the floats of the terms, as in the CSV) ----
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

    // ---- outputs: all to temporaries, renamed together ----
    PendingOutputs pending;
    if (!o.output.empty()) {
#ifdef CANOPY_RUNNER_HAS_GLTF
        progress.step("writing " + o.output);
        const std::string temp = pending.add(o.output);
        gltf::SaveOptions save;
        save.finalPath = o.output;  // the .bin beside a .gltf is named after it, and staged with the others
        save.stageSideFile = [&pending](const std::string& path) { return pending.add(path); };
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
#endif
    }
    const double texelArea = framing.texelArea;
    if (!o.leavesCsv.empty()) {
        std::string csv =
            "leaf,mesh,primitive,first_triangle,triangles,visible_front_px,visible_back_px,visible_front_area,visible_back_area,"
            "unoccluded_area,ao_front_r,ao_front_g,ao_front_b,ao_back_r,ao_back_g,ao_back_b\n";
        char line[512];
        for (uint32_t l = 0; l < geometry.leafCount; ++l) {
            const scene::Leaf& leaf = scene.leaves[l];
            const scene::Primitive& prim = scene.primitives[leaf.primitive];
            // Stored values are floats (glTF VEC3 float): print those floats exactly (%.9g round-trips).
            const glm::vec3 f(terms[l].front), b(terms[l].back);
            std::snprintf(line, sizeof line, "%u,%d,%d,%u,%u,%u,%u,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", l + 1,
                          prim.gltfMesh, prim.gltfPrimitive, leaf.firstTriangle, leaf.triangleCount, counts[2 * l],
                          counts[2 * l + 1], counts[2 * l] * texelArea, counts[2 * l + 1] * texelArea,
                          unoccludedPixelCount(samples[l], texelArea) * texelArea, double(f.x), double(f.y), double(f.z),
                          double(b.x), double(b.y), double(b.z));
            csv += line;
        }
        if (!writeText(pending.add(o.leavesCsv), o.leavesCsv, csv, &error)) return fail(error);
    }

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
        j += "  \"framing\": {\"center\": [" + number(framing.center[0]) + ", " + number(framing.center[1]) + ", " +
             number(framing.center[2]) + "], \"half_extent\": " + number(framing.halfExtent) +
             ", \"texel_area\": " + number(framing.texelArea) + "},\n";
        j += "  \"exponent\": " + number(o.exponent) + ", \"normalisation\": " + jsonString(o.normalisation) + ",\n";
        j += "  \"timing_ms\": {\"raster\": " + number(rasterNs * 1e-6) + ", \"count\": " + number(countNs * 1e-6) +
             ", \"id_copy\": " + number(copyNs * 1e-6) + "},\n";
        j += "  \"bake_count_vs_copy\": " + number(ratio) + ",\n";
        j += "  \"leaves\": " + std::to_string(geometry.leafCount) + ", \"leaves_seen\": " + std::to_string(seen) + ",\n";
        j += "  \"mean_ratio\": {\"front\": " + number(meanFront) + ", \"back\": " + number(meanBack) + "},\n";
        j += "  \"counts_front_back\": [";   // per leaf id 1.., [front, back] visible pixels
        for (uint32_t l = 0; l < geometry.leafCount; ++l)
            j += std::string(l ? ", " : "") + "[" + std::to_string(counts[2 * l]) + ", " + std::to_string(counts[2 * l + 1]) + "]";
        j += "]\n}\n";
        if (!writeText(pending.add(o.report), o.report, j, &error)) return fail(error);
    }
    if (!pending.commit(&error)) return fail(error);

    std::fprintf(stderr, "canopy bake: %s: %u leaves (%zu seen), N=%u s=%u (%u px per face), texel area %.3g\n", label.c_str(),
                 geometry.leafCount, seen, o.resolution, o.supersample, framing.faceSize, double(framing.texelArea));
    std::fprintf(stderr, "canopy bake: GPU raster %.3f ms, count %.3f ms, ID copy %.3f ms (count/copy %.2f); mean V/V0 front %.3f back %.3f\n",
                 rasterNs * 1e-6, countNs * 1e-6, copyNs * 1e-6, ratio, meanFront, meanBack);
    for (const std::string* out : {&o.output, &o.leavesCsv, &o.report})
        if (!out->empty()) std::fprintf(stderr, "canopy bake: wrote %s\n", out->c_str());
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
    cmd->add_option("--ambient,--env-color", options->ambient, "Environment: constant colour r,g,b (when no --env)")
        ->capture_default_str();
    cmd->add_option("--env", options->envPath, "Environment: equirectangular HDR FILE.exr (box-averaged to a cubemap)");
    cmd->add_option("--env-face-size", options->envFaceSize, "Environment cubemap face size (1..64)")->capture_default_str();
    cmd->add_option("--leaf-transparency", options->leafTransparency,
                    "alpha of Eq. 3 for foliage materials without KHR_materials_diffuse_transmission (which wins), [0,1]")
        ->capture_default_str();
    cmd->add_option("--front-color", options->frontColor, "C: leaf front colour r,g,b")->capture_default_str();
    cmd->add_option("--back-color", options->backColor, "C': leaf back colour r,g,b")->capture_default_str();
    cmd->add_option("--mask-size", options->maskSize, "Alpha masks are resampled to this size (1..4096)")->capture_default_str();
    cmd->add_option("--leaves", options->leaves, "Embedded tree: number of leaves")->capture_default_str();
    cmd->add_option("--seed", options->seed, "Embedded tree: random seed")->capture_default_str();
    cmd->add_option("--foliage", options->foliage,
                    "glTF: force meshes/materials whose name contains NAME to foliage (repeatable; docs/assets.md)");
    cmd->add_option("--occluder", options->occluder, "glTF: force names containing NAME to occluder (repeatable)");
    cmd->add_option("--receiver", options->receiver, "glTF: force names containing NAME to receiver (repeatable)");
    cmd->add_option("--device", options->device, "Vulkan device: index or name substring (default: first GPU, else CPU)");
    cmd->add_flag("--validation", options->validation, "Enable Vulkan validation (errors fail the bake)");
    cmd->add_flag("-q,--quiet", options->quiet, "No progress lines");
    cmd->callback([options] { canopy::runner::setExitCode(runBake(*options)); });
}
