#include "aov_output.h"

#include <canopy/exr.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "image_io.h"

namespace canopy::runner {

namespace {

std::string jsonNumber(double v) {
    char number[64];
    std::snprintf(number, sizeof number, "%.9g", std::isfinite(v) ? v : 0.0);
    return number;
}

std::string jsonString(const std::string& text) {
    std::string out = "\"";
    for (char c : text) {
        if (c == '"' || c == '\\') out += '\\';
        if (static_cast<unsigned char>(c) >= 0x20) out += c;
    }
    return out + "\"";
}

// AOV.json: what the AOV channels need to be checked against a ray cast (docs/forest.md, "AOVs").
std::string jsonVector(const glm::vec3& v) { return "[" + jsonNumber(v.x) + ", " + jsonNumber(v.y) + ", " + jsonNumber(v.z) + "]"; }

// One light of AOV.json: its type, where it is, and the AOV channel holding its V.
std::string lightJson(const render::SceneLight& light, size_t k) {
    std::string json = "{\"type\": " + jsonString(render::lightTypeName(light.kind));
    if (light.kind != canopy::LightType::Point) json += ", \"direction\": " + jsonVector(glm::normalize(light.direction));
    if (light.kind != canopy::LightType::Directional) json += ", \"position\": " + jsonVector(light.position);
    if (light.kind == canopy::LightType::Spot) json += ", \"half_angle_degrees\": " + jsonNumber(light.halfAngleDegrees);
    if (light.range) json += ", \"range\": " + jsonNumber(*light.range);
    if (light.color) json += ", \"color\": " + jsonVector(*light.color);
    return json + ", \"channel\": \"V" + std::to_string(k) + "\"}";
}

std::string aovJson(const scene::Scene& scene, const render::RenderSettings& settings, const AovFrame& r) {
    std::string json = "{\n  \"lights\": [";
    for (size_t k = 0; k < r.lights.size(); ++k) json += (k ? ", " : "") + lightJson(r.lights[k], k);
    json += "],\n  \"leaf_transparency\": {";
    std::vector<std::string> named;
    for (const scene::Primitive& p : scene.primitives) {
        if (p.surface != scene::SurfaceClass::Foliage) continue;
        const scene::Material* m =
            p.material >= 0 && size_t(p.material) < scene.materials.size() ? &scene.materials[size_t(p.material)] : nullptr;
        const std::string name = m ? m->name : "default";
        if (std::find(named.begin(), named.end(), name) != named.end()) continue;
        json += std::string(named.empty() ? "" : ", ") + jsonString(name) + ": " + jsonNumber(m ? m->transparency : 0.3);
        named.push_back(name);
    }
    const bool baseline = settings.lighting == render::Lighting::Baseline;
    json += "},\n  \"model\": " + jsonString(baseline ? "baseline" : render::modelName(settings.model)) + ",\n";
    json += "  \"lighting\": " + jsonString(render::lightingName(settings.lighting)) + ",\n";
    json += "  \"terms\": " + jsonString(render::termsName(settings.terms)) + ",\n";
    json += "  \"image\": [" + std::to_string(r.image.aov.width) + ", " + std::to_string(r.image.aov.height) + "],\n";
    json += "  \"channels\": [\"P.X\", \"P.Y\", \"P.Z\", \"N.X\", \"N.Y\", \"N.Z\", \"class\"";
    for (size_t k = 0; k < r.lights.size(); ++k) json += ", \"V" + std::to_string(k) + "\"";
    json += "],\n";
    json += "  \"classes\": {\"nothing\": 0, \"foliage\": 1, \"occluder\": 2, \"receiver\": 3},\n";
    const render::Camera& c = r.camera;
    json += "  \"camera\": {\"position\": [" + jsonNumber(c.position.x) + ", " + jsonNumber(c.position.y) + ", " +
            jsonNumber(c.position.z) + "], \"target\": [" + jsonNumber(c.target.x) + ", " + jsonNumber(c.target.y) + ", " +
            jsonNumber(c.target.z) + "], \"fov_y_degrees\": " + jsonNumber(c.fovYDegrees) + "},\n";
    json += "  \"scene\": " + jsonString(scene.source) + "\n}\n";
    return json;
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
