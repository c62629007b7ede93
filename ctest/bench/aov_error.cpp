// canopy_aov_error: the error of a frame's V against the exact ray cast, from the AOVs `canopy render
// --aov` wrote (issue 13 item 5, the yardstick of every lighting change).
//
//   canopy_aov_error AOV.exr [SCENE.gltf] [--leaves N --seed S --no-ground] [--forest K --forest-spacing D
//                    --forest-assets A] [--foliage/--occluder/--receiver NAME] [--stride K] [--self-distance D]
//
// The scene options are those the frame was rendered with (the same scene is rebuilt or reloaded).
// From every pixel's P (class foliage, occluder or receiver) a ray goes towards the light of AOV.json;
// the exact V is the product of the transparencies of the leaves it crosses, 0 if it crosses wood
// (ctest/reference/light_transmittance.h; alpha masks honoured). Prints per class the pixel count, the
// mean absolute error of V, its maximum and the mean V of both, one line each:
//   aov_error class=foliage pixels=... mae=... max=... mean_exact=... mean_v=...
#include <canopy/exr.h>
#include <canopy/gltf.h>
#include <canopy/scene.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "aov_reference.h"

using namespace canopy;

namespace {

struct Options {
    std::string aovPath, scenePath;
    uint32_t leaves = 4000, seed = 1, stride = 1, forest = 0, forestAssets = 3;
    float forestSpacing = 6.f;
    bool noGround = false;
    double selfDistance = 1e-3;
    std::vector<std::string> foliage, occluder, receiver;
};

bool parseArgs(int argc, char** argv, Options* o) {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto value = [&](const char* name) -> const char* {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "canopy_aov_error: %s needs a value\n", name);
                return nullptr;
            }
            return argv[++i];
        };
        const char* v = nullptr;
        if (a == "--leaves" || a == "--seed" || a == "--stride" || a == "--forest" || a == "--forest-assets") {
            if (!(v = value(a.c_str()))) return false;
            char* end = nullptr;
            const unsigned long n = std::strtoul(v, &end, 10);
            if (*end || n == 0 || n > 100000000ul) return std::fprintf(stderr, "canopy_aov_error: %s %s\n", a.c_str(), v), false;
            (a == "--leaves" ? o->leaves : a == "--seed" ? o->seed : a == "--stride" ? o->stride : a == "--forest" ? o->forest
                                                                                                        : o->forestAssets) = uint32_t(n);
        } else if (a == "--self-distance" || a == "--forest-spacing") {
            if (!(v = value(a.c_str()))) return false;
            if (a == "--self-distance") o->selfDistance = std::strtod(v, nullptr);
            else o->forestSpacing = float(std::strtod(v, nullptr));
        } else if (a == "--foliage" || a == "--occluder" || a == "--receiver") {
            if (!(v = value(a.c_str()))) return false;
            (a == "--foliage" ? o->foliage : a == "--occluder" ? o->occluder : o->receiver).push_back(v);
        } else if (a == "--no-ground") {
            o->noGround = true;
        } else if (!a.empty() && a[0] == '-') {
            return std::fprintf(stderr, "canopy_aov_error: unknown option %s\n", a.c_str()), false;
        } else if (o->aovPath.empty()) {
            o->aovPath = a;
        } else if (o->scenePath.empty()) {
            o->scenePath = a;
        } else {
            return std::fprintf(stderr, "canopy_aov_error: unexpected argument %s\n", a.c_str()), false;
        }
    }
    if (o->aovPath.empty()) std::fprintf(stderr, "usage: canopy_aov_error AOV.exr [SCENE.gltf | --leaves N --seed S --no-ground]\n");
    return !o->aovPath.empty();
}

bool loadScene(const Options& o, scene::Scene* s, std::string* error) {
    if (o.forest > 0) {  // as `canopy render --forest` builds it
        scene::ProceduralForestParams params;
        params.treeCount = o.forest;
        params.assets = o.forestAssets;
        params.spacing = o.forestSpacing;
        params.seed = o.seed;
        params.tree.leafCount = o.leaves;
        params.ground = !o.noGround;
        *s = scene::makeProceduralForest(params);
        return true;
    }
    if (o.scenePath.empty()) {
        scene::ProceduralTreeParams params;
        params.leafCount = o.leaves;
        params.seed = o.seed;
        params.ground = !o.noGround;
        *s = scene::makeProceduralTree(params);
        return true;
    }
    gltf::LoadOptions load;
    load.rules.addOverrides(o.foliage, o.occluder, o.receiver);
    return gltf::loadScene(o.scenePath, load, s, error) == Result::Success;
}

// AOV.exr's P, class and V, and the light of AOV.json beside it.
bool readAovs(const std::string& path, test::AovPlanes* aov, glm::dvec3* light, std::string* model, std::string* error) {
    uint32_t w = 0, h = 0;
    std::vector<float> data;
    if (exr::readExrChannels(path, {"P.X", "P.Y", "P.Z", "class", "V"}, &w, &h, &data, error) != Result::Success) return false;
    aov->width = w;
    aov->height = h;
    for (size_t i = 0; i < size_t(w) * h; ++i) {
        const float* p = &data[i * 5];
        aov->positionClass.emplace_back(p[0], p[1], p[2], p[3]);
        aov->v.push_back(p[4]);
    }
    const std::string jsonPath = std::filesystem::path(path).replace_extension(".json").string();
    std::ifstream in(jsonPath);
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.contains("lights") || !j["lights"].is_array() || j["lights"].empty()) {
        *error = jsonPath + ": missing or without \"lights\"";
        return false;
    }
    const nlohmann::json& d = j["lights"][0]["direction"];
    if (!d.is_array() || d.size() != 3) return (*error = jsonPath + ": lights[0].direction is not [x, y, z]"), false;
    *light = glm::dvec3(d[0].get<double>(), d[1].get<double>(), d[2].get<double>());
    *model = j.value("model", std::string("?"));
    return true;
}

void printClass(const char* name, const test::ClassError& e) {
    std::printf("aov_error class=%s pixels=%zu mae=%.4f max=%.4f mean_exact=%.4f mean_v=%.4f\n", name, e.pixels, e.meanAbsolute,
                e.maxAbsolute, e.meanExact, e.meanRendered);
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    if (!parseArgs(argc, argv, &o)) return 2;
    std::string error, model;
    test::AovPlanes aov;
    glm::dvec3 light;
    scene::Scene s;
    if (!readAovs(o.aovPath, &aov, &light, &model, &error) || !loadScene(o, &s, &error)) {
        std::fprintf(stderr, "canopy_aov_error: %s\n", error.c_str());
        return 1;
    }
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(s);
    const test::AovError e = test::aovError(aov, *casters, light, o.selfDistance, o.stride);
    std::printf("aov_error file=%s scene=%s model=%s image=%ux%u stride=%u light=(%.4f,%.4f,%.4f) casters=%zu\n", o.aovPath.c_str(),
                s.source.c_str(), model.c_str(), aov.width, aov.height, o.stride, light.x, light.y, light.z, casters->triangleCount());
    printClass("foliage", e.foliage);
    printClass("occluder", e.occluder);
    printClass("receiver", e.receiver);
    return 0;
}
