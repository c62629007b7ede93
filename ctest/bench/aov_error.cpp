// canopy_aov_error: the error of a frame's V against the exact ray cast, from the AOVs `canopy render
// --aov` wrote (issue 13 item 5, the yardstick of every lighting change).
//
//   canopy_aov_error AOV.exr [SCENE.gltf] [--leaves N --seed S --no-ground] [--forest K --forest-spacing D
//                    --forest-assets A] [--foliage/--occluder/--receiver NAME] [--stride K] [--self-distance D]
//
// The scene options are those the frame was rendered with (the same scene is rebuilt or reloaded).
// For every light of AOV.json (its V in channel V<k>; files of one light may name it V), from every
// pixel's P (class foliage, occluder or receiver) a ray goes towards the light (a directional light's
// direction, or a spot or point light's position, up to it; a spot's pixels outside its cone and a
// local light's pixels beyond its range are left out); the exact V is the product of the
// transparencies of the leaves it crosses, 0 if it crosses wood (ctest/reference/light_transmittance.h;
// alpha masks honoured). Prints per light and class the pixel count, the mean absolute error of V, its
// maximum and the mean V of both, one line each:
//   aov_error light=K type=T class=foliage pixels=... mae=... max=... mean_exact=... mean_v=...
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
#include "bench_cli.h"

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
    bench::ToolApp app{"V of a frame's AOVs against the exact ray cast, per light and class", "canopy_aov_error"};
    const uint32_t most = 100000000u;
    app.add_option("aov", o->aovPath, "AOV.exr written by canopy render --aov (AOV.json beside it)")->required();
    app.add_option("scene", o->scenePath, "the glTF scene the frame was rendered from (default: the procedural tree)");
    bench::addUint(app, "--leaves", &o->leaves, 1, most, "leaves of the procedural tree");
    bench::addUint(app, "--seed", &o->seed, 1, most, "seed of the procedural tree or forest");
    app.add_flag("--no-ground", o->noGround, "the procedural scene without its ground");
    bench::addUint(app, "--forest", &o->forest, 1, most, "a procedural forest of K trees, as canopy render --forest");
    bench::addUint(app, "--forest-assets", &o->forestAssets, 1, most, "tree assets of the forest");
    bench::addFloat(app, "--forest-spacing", &o->forestSpacing, 0.f, 1e6f, "tree spacing of the forest, m");
    app.add_option("--foliage", o->foliage, "a glTF node or mesh name classed as foliage (repeatable)")
        ->allow_extra_args(false)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    app.add_option("--occluder", o->occluder, "... as occluder (repeatable)")
        ->allow_extra_args(false)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    app.add_option("--receiver", o->receiver, "... as receiver (repeatable)")
        ->allow_extra_args(false)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    bench::addUint(app, "--stride", &o->stride, 1, most, "every K-th pixel in x and y");
    bench::addNumber(app, "--self-distance", &o->selfDistance, 0.0, 1e3, "the ray's start off the surface, m");
    return bench::parseCommandLine(app, argc, argv);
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

// AOV.json's lights, beside AOV.exr.
bool readLights(const std::string& path, std::vector<test::AovLight>* lights, std::vector<std::string>* channels,
                std::vector<std::string>* types, std::string* model, std::string* error) {
    if (!std::filesystem::exists(path)) return (*error = path + ": no such file"), false;
    const std::string jsonPath = std::filesystem::path(path).replace_extension(".json").string();
    std::ifstream in(jsonPath);
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.contains("lights") || !j["lights"].is_array() || j["lights"].empty()) {
        *error = jsonPath + ": missing or without \"lights\"";
        return false;
    }
    auto vec = [](const nlohmann::json& v, glm::dvec3* out) {
        if (!v.is_array() || v.size() != 3) return false;
        *out = glm::dvec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
        return true;
    };
    for (size_t k = 0; k < j["lights"].size(); ++k) {
        const nlohmann::json& l = j["lights"][k];
        test::AovLight light;
        const std::string type = l.value("type", std::string("directional"));
        light.kind = type == "spot" ? test::AovLight::Kind::Spot : type == "point" ? test::AovLight::Kind::Point
                                                                                      : test::AovLight::Kind::Directional;
        const bool ok = (light.kind == test::AovLight::Kind::Point || vec(l.value("direction", nlohmann::json()), &light.direction)) &&
                        (light.kind == test::AovLight::Kind::Directional || vec(l.value("position", nlohmann::json()), &light.position));
        if (!ok) return (*error = jsonPath + ": lights[" + std::to_string(k) + "] lacks its direction or position"), false;
        light.halfAngleDegrees = l.value("half_angle_degrees", 90.0);
        light.range = l.value("range", 1e300);
        lights->push_back(light);
        channels->push_back(l.value("channel", j["lights"].size() == 1 ? std::string("V") : "V" + std::to_string(k)));
        types->push_back(type);
    }
    *model = j.value("model", std::string("?"));
    return true;
}

// AOV.exr's P and class, and the V of one light (channel `channel`).
bool readAovs(const std::string& path, const std::string& channel, test::AovPlanes* aov, std::string* error) {
    uint32_t w = 0, h = 0;
    std::vector<float> data;
    if (exr::readExrChannels(path, {"P.X", "P.Y", "P.Z", "class", channel}, &w, &h, &data, error) != Result::Success) return false;
    *aov = {};
    aov->width = w;
    aov->height = h;
    for (size_t i = 0; i < size_t(w) * h; ++i) {
        const float* p = &data[i * 5];
        aov->positionClass.emplace_back(p[0], p[1], p[2], p[3]);
        aov->v.push_back(p[4]);
    }
    return true;
}

void printClass(size_t light, const std::string& type, const char* name, const test::ClassError& e) {
    std::printf("aov_error light=%zu type=%s class=%s pixels=%zu mae=%.4f max=%.4f mean_exact=%.4f mean_v=%.4f\n", light, type.c_str(),
                name, e.pixels, e.meanAbsolute, e.maxAbsolute, e.meanExact, e.meanRendered);
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    if (!parseArgs(argc, argv, &o)) return 2;
    std::string error, model;
    std::vector<test::AovLight> lights;
    std::vector<std::string> channels, types;
    scene::Scene s;
    test::AovPlanes aov;
    if (!readLights(o.aovPath, &lights, &channels, &types, &model, &error) || !readAovs(o.aovPath, channels[0], &aov, &error) ||
        !loadScene(o, &s, &error)) {
        std::fprintf(stderr, "canopy_aov_error: %s\n", error.c_str());
        return 1;
    }
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(s);
    std::printf("aov_error file=%s scene=%s model=%s image=%ux%u stride=%u lights=%zu casters=%zu\n", o.aovPath.c_str(),
                s.source.c_str(), model.c_str(), aov.width, aov.height, o.stride, lights.size(), casters->triangleCount());
    for (size_t k = 0; k < lights.size(); ++k) {
        if (k > 0 && !readAovs(o.aovPath, channels[k], &aov, &error)) {
            std::fprintf(stderr, "canopy_aov_error: %s\n", error.c_str());
            return 1;
        }
        const test::AovError e = test::aovError(aov, *casters, lights[k], o.selfDistance, o.stride);
        printClass(k, types[k], "foliage", e.foliage);
        printClass(k, types[k], "occluder", e.occluder);
        printClass(k, types[k], "receiver", e.receiver);
    }
    return 0;
}
