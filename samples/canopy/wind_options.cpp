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

bool savePosedScene(const scene::Scene& scene, const WindDesc& wind, const std::string& path, std::string* error) {
    const scene::Scene posed = scene::poseScene(scene, scene::computeWindWeights(scene), wind);
    char note[160];
    std::snprintf(note, sizeof note, "posed by canopy_wind.glsl's CPU twin: strength %g, gust %g, t = %.9g s", double(wind.strength),
                  double(wind.gust), wind.time);
    if (gltf::saveSceneGeometry(posed, path, note, error) != Result::Success) return false;
    std::fprintf(stderr, "canopy: wrote the posed scene %s (%s)\n", path.c_str(), note);
    return true;
}

}  // namespace canopy::runner
