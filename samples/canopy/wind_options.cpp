#include "wind_options.h"

#include <canopy/gltf.h>
#include <canopy/scene_wind.h>
#include <canopy/wind.h>

#include <cstdio>
#include <filesystem>

#include <cmath>
#include <cstdlib>

namespace canopy::runner {

void addWindOptions(CLI::App* cmd, WindOptions* o) {
    cmd->add_option("--wind", o->wind,
                    "Foliage that moves: STRENGTH[,DIR] (strength >= 0, 1 = a strong breeze, saturating at 4; DIR the angle in "
                    "degrees the wind blows towards, 0 = +X, 90 = +Z). Canopy's light pass and the main pass pose the tree alike");
    cmd->add_option("--gust", o->gust, "--wind: gust amount in [0, 1]: the strength varies up to STRENGTH * (1 + G)")
        ->check(CLI::Range(0.f, 1.f))->capture_default_str();
    cmd->add_option("--time", o->time, "--wind: the time in seconds (any finite value)")->capture_default_str();
}

namespace {

bool parseNumber(const std::string& text, double* out) {
    char* end = nullptr;
    *out = std::strtod(text.c_str(), &end);
    return !text.empty() && end != text.c_str() && *end == '\0' && std::isfinite(*out);
}

}  // namespace

bool windFromOptions(const WindOptions& o, WindDesc* out, std::string* error) {
    *out = {};
    if (!o.enabled()) return true;
    const size_t comma = o.wind.find(',');
    double strength = 0.0, angle = 0.0;
    if (!parseNumber(o.wind.substr(0, comma), &strength) || strength < 0.0 ||
        (comma != std::string::npos && !parseNumber(o.wind.substr(comma + 1), &angle))) {
        *error = "--wind " + o.wind + ": expected STRENGTH[,DIR] with a finite STRENGTH >= 0 and DIR in degrees";
        return false;
    }
    if (!std::isfinite(o.time)) return (*error = "--time must be finite"), false;
    const double radians = angle * 3.141592653589793 / 180.0;
    out->time = o.time;
    out->direction[0] = float(std::cos(radians));
    out->direction[1] = 0.f;
    out->direction[2] = float(std::sin(radians));
    out->strength = float(strength);
    out->gust = o.gust;
    if (const char* problem = wind::problem(*out)) return (*error = std::string("--wind: ") + problem), false;
    return true;
}

bool checkPosedPath(const std::string& path, std::string* error) {
    if (path.empty()) return true;
    const std::filesystem::path p(path);
    if (p.extension() != ".glb") return (*error = "--save-posed " + path + ": the posed scene is written as .glb"), false;
    if (!p.parent_path().empty() && !std::filesystem::is_directory(p.parent_path()))
        return (*error = "--save-posed " + path + ": directory " + p.parent_path().string() + " does not exist"), false;
    return true;
}

namespace {

// An instanced scene posed as the renderer draws it: each asset's vertices posed in object space
// with the wind turned into the instance's frame (canopyWindObjectDirection), then placed; the result
// is the flattened scene (expandInstances' order: primitive by primitive, instance by instance).
scene::Scene poseInstanced(const scene::Scene& scene, const scene::SceneWind& weights, const WindDesc& wind) {
    scene::Scene posed = scene::expandInstances(scene);
    const layout::WindFrame frame = wind::frameBlock(wind);
    size_t at = 0;
    for (size_t p = 0; p < scene.primitives.size(); ++p) {
        const scene::Primitive& source = scene.primitives[p];
        const int set = source.instanceSet;
        const bool instanced = set >= 0 && size_t(set) < scene.instanceSets.size();
        for (size_t k = 0; k < scene.instanceCount(source); ++k, ++at) {
            const glm::mat4 m = instanced ? scene.instanceSets[size_t(set)].transforms[k] : glm::mat4(1.f);
            const glm::vec4 row0(m[0][0], m[1][0], m[2][0], m[3][0]), row1(m[0][1], m[1][1], m[2][1], m[3][1]),
                row2(m[0][2], m[1][2], m[2][2], m[3][2]);
            const glm::vec3 direction = wind::objectDirection(row0, row1, row2, glm::vec3(frame.direction));
            std::vector<glm::vec3>& positions = posed.primitives[at].positions;
            const std::vector<layout::WindVertex>& w = weights.primitives[p];
            for (size_t v = 0; v < positions.size() && v < source.positions.size() && v < w.size(); ++v) {
                const glm::vec4 objectPosed(
                    wind::pose(source.positions[v], w[v].pivot, w[v].weights, direction, frame.direction.w, frame.phases), 1.f);
                positions[v] = glm::vec3(glm::dot(row0, objectPosed), glm::dot(row1, objectPosed), glm::dot(row2, objectPosed));
            }
        }
    }
    return posed;
}

}  // namespace

bool savePosedScene(const scene::Scene& scene, const WindDesc& wind, const std::string& path, std::string* error) {
    // The weights of the scene as the renderer computes them (the assets in object space).
    const scene::SceneWind weights = scene::computeWindWeights(scene);
    const scene::Scene posed = scene.instanceSets.empty() ? scene::poseScene(scene, weights, wind) : poseInstanced(scene, weights, wind);
    char note[160];
    std::snprintf(note, sizeof note, "posed by canopy_wind.glsl's CPU twin: strength %g, gust %g, t = %.9g s", double(wind.strength),
                  double(wind.gust), wind.time);
    if (gltf::saveSceneGeometry(posed, path, note, error) != Result::Success) return false;
    std::fprintf(stderr, "canopy: wrote the posed scene %s (%s)\n", path.c_str(), note);
    return true;
}

}  // namespace canopy::runner
