#include "aov_output.h"

#include <canopy/exr.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "image_io.h"

namespace canopy::runner {

namespace {

using Json = nlohmann::ordered_json;  // keys in the order written

double finiteOrZero(double v) { return std::isfinite(v) ? v : 0.0; }
Json jsonVector(const glm::vec3& v) { return Json::array({finiteOrZero(v.x), finiteOrZero(v.y), finiteOrZero(v.z)}); }

// One light of AOV.json: its type, where it is, and the AOV channel holding its V.
// "V0", "V1", ...: the AOV file's channel of light k. Appended, not "V" + to_string(k): GCC 12 at -O3
// reports a false -Wrestrict inside that operator+.
std::string visibilityChannel(size_t k) {
    std::string name = "V";
    name += std::to_string(k);
    return name;
}

Json lightJson(const render::SceneLight& light, size_t k) {
    Json json;
    json["type"] = render::lightTypeName(light.kind);
    if (light.kind != canopy::LightType::Point) json["direction"] = jsonVector(glm::normalize(light.direction));
    if (light.kind != canopy::LightType::Directional) json["position"] = jsonVector(light.position);
    if (light.kind == canopy::LightType::Spot) json["half_angle_degrees"] = finiteOrZero(light.halfAngleDegrees);
    if (light.range) json["range"] = finiteOrZero(*light.range);
    if (light.color) json["color"] = jsonVector(*light.color);
    json["channel"] = visibilityChannel(k);
    return json;
}

// Each foliage material's leaf transparency, by name (materialless foliage: "default", 0.3).
Json leafTransparencyJson(const scene::Scene& scene) {
    Json json = Json::object();
    for (const scene::Primitive& p : scene.primitives) {
        if (p.surface != scene::SurfaceClass::Foliage) continue;
        const scene::Material* m =
            p.material >= 0 && size_t(p.material) < scene.materials.size() ? &scene.materials[size_t(p.material)] : nullptr;
        const std::string name = m ? m->name : "default";
        if (!json.contains(name)) json[name] = finiteOrZero(m ? m->transparency : 0.3);
    }
    return json;
}

// AOV.json: what the AOV channels need to be checked against a ray cast (docs/forest.md, "AOVs").
std::string aovJson(const scene::Scene& scene, const render::RenderSettings& settings, const AovFrame& r) {
    Json json;
    json["lights"] = Json::array();
    for (size_t k = 0; k < r.lights.size(); ++k) json["lights"].push_back(lightJson(r.lights[k], k));
    json["leaf_transparency"] = leafTransparencyJson(scene);
    const bool baseline = settings.lighting == render::Lighting::Baseline;
    json["model"] = baseline ? "baseline" : render::modelName(settings.model);
    json["lighting"] = render::lightingName(settings.lighting);
    json["terms"] = render::termsName(settings.terms);
    json["image"] = {r.image.aov.width, r.image.aov.height};
    json["channels"] = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "class"};
    for (size_t k = 0; k < r.lights.size(); ++k) json["channels"].push_back(visibilityChannel(k));
    json["classes"] = {{"nothing", 0}, {"foliage", 1}, {"occluder", 2}, {"receiver", 3}};
    const render::Camera& c = r.camera;
    json["camera"] = {{"position", jsonVector(c.position)}, {"target", jsonVector(c.target)}, {"fov_y_degrees", finiteOrZero(c.fovYDegrees)}};
    json["scene"] = scene.source;
    return json.dump(2) + "\n";
}

// AOV.exr (P.X P.Y P.Z N.X N.Y N.Z class V0 V1 ..., float: V of each light) and AOV.json beside it.
}  // namespace

bool writeAovs(const std::string& path, const scene::Scene& scene, const render::RenderSettings& settings, const AovFrame& r,
               const char* announce, std::string* error) {
    const render::AovImages& aov = r.image.aov;
    if (aov.empty()) return (*error = "--aov " + path + ": the renderer made no AOVs"), false;
    static const char* const kChannels[7 + render::kMaxSceneLights] = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "class",
                                                                       "V0",  "V1",  "V2",  "V3",  "V4",  "V5",  "V6", "V7"};
    const uint32_t lights = std::min<uint32_t>(aov.lightCount, render::kMaxSceneLights), channels = 7 + lights;
    const size_t pixels = size_t(aov.width) * aov.height;
    std::vector<float> data(pixels * channels);
    for (size_t i = 0; i < pixels; ++i) {
        float* out = &data[i * channels];
        for (int k = 0; k < 3; ++k) out[k] = aov.position[i * 4 + size_t(k)];
        for (int k = 0; k < 3; ++k) out[3 + k] = aov.normal[i * 4 + size_t(k)];
        out[6] = aov.position[i * 4 + 3];
        for (uint32_t k = 0; k < lights; ++k) out[7 + k] = aov.v(uint32_t(i % aov.width), uint32_t(i / aov.width), k);
    }
    const std::string jsonPath = std::filesystem::path(path).replace_extension(".json").string();
    if (exr::writeExr(path, aov.width, aov.height, channels, data.data(), kChannels, error) != Result::Success ||
        !image::writeTextFile(jsonPath, aovJson(scene, settings, r), error))
        return false;
    if (announce)
        std::fprintf(stderr, "%s: wrote AOVs %s (%ux%u: P, N, class, V0..V%u) and %s\n", announce, path.c_str(), aov.width,
                     aov.height, lights - 1, jsonPath.c_str());
    return true;
}

}  // namespace canopy::runner
