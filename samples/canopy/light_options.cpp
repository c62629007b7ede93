#include "light_options.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace canopy::runner {

namespace {

std::vector<std::string> split(const std::string& text, char separator) {
    std::vector<std::string> parts;
    std::string part;
    std::stringstream in(text);
    while (std::getline(in, part, separator)) parts.push_back(part);
    if (!text.empty() && text.back() == separator) parts.emplace_back();
    return parts;
}

bool parseNumber(const std::string& text, float* out) {
    char* end = nullptr;
    *out = std::strtof(text.c_str(), &end);
    return !text.empty() && end != text.c_str() && *end == '\0' && std::isfinite(*out);
}

bool parseTriple(const std::string& text, glm::vec3* out) {
    const std::vector<std::string> parts = split(text, ',');
    if (parts.size() != 3) return false;
    for (int k = 0; k < 3; ++k)
        if (!parseNumber(parts[size_t(k)], &(*out)[k])) return false;
    return true;
}

const char* kForms = "directional:DIR[:RGB], spot:POS:DIR:HALF_ANGLE_DEGREES[:RGB] or point:POS[:RGB] (DIR, POS, RGB as x,y,z)";

}  // namespace

bool parseVec3Option(const std::string& text, const char* option, glm::vec3* out, std::string* error) {
    if (parseTriple(text, out)) return true;
    *error = std::string(option) + ": '" + text + "' is not three finite numbers x,y,z";
    return false;
}

bool innerReachFromText(const std::string& text, float* out) {
    if (text == "auto" || text == "off") {
        *out = text == "auto" ? -1.f : 0.f;
        return true;
    }
    float reach = 0.f;
    if (!parseNumber(text, &reach) || !(reach > 0.f)) return false;
    *out = reach;
    return true;
}

bool viewFromOptions(const ViewOptions& o, render::RenderSettings* settings, std::string* error) {
    glm::vec3 v;
    if (!o.cameraPos.empty()) {
        if (!parseVec3Option(o.cameraPos, "--camera-pos", &v, error)) return false;
        settings->cameraPosition = v;
    }
    if (!o.cameraTarget.empty()) {
        if (!parseVec3Option(o.cameraTarget, "--camera-target", &v, error)) return false;
        settings->cameraTarget = v;
    }
    if (settings->cameraPosition && settings->cameraTarget && glm::length(*settings->cameraPosition - *settings->cameraTarget) < 1e-6f)
        return (*error = "--camera-pos and --camera-target must differ"), false;
    if (o.lightDir.empty()) return true;
    if (!parseVec3Option(o.lightDir, "--light-dir", &v, error)) return false;
    if (glm::length(v) < 1e-6f) return (*error = "--light-dir: the direction must not be zero"), false;
    settings->lightDirection = v;
    return true;
}

void addLightLookupOption(CLI::App* cmd, std::string* value) {
    cmd->add_option("--light-lookup", *value,
                    "Canopy: how the sun's light map is read: nearest (default, the paper's one texel), filtered (the "
                    "model on 2x2 texels, blended) or smooth (4x4 texels, B-spline weights): less shimmer under a "
                    "moving sun; in every cascade of a forest too (docs/lights.md)")
        ->check(CLI::IsMember({"nearest", "filtered", "smooth"}))->capture_default_str();
}

render::LightLookup lightLookupFromName(const std::string& name) {
    if (name == "smooth") return render::LightLookup::Smooth;
    return name == "filtered" ? render::LightLookup::Filtered : render::LightLookup::Nearest;
}

bool parseLightOption(const std::string& text, render::SceneLight* out, std::string* error) {
    const std::vector<std::string> parts = split(text, ':');
    const std::string what = "--light " + text;
    auto bad = [&](const std::string& why) {
        *error = what + ": " + why;
        return false;
    };
    if (parts.empty()) return bad(std::string("expected ") + kForms);
    render::SceneLight light;
    size_t next = 1;
    auto triple = [&](const char* name, glm::vec3* v) {
        if (next >= parts.size()) return bad(std::string("missing ") + name + " (" + kForms + ")");
        if (!parseTriple(parts[next], v)) return bad(std::string(name) + " '" + parts[next] + "' is not three finite numbers x,y,z");
        ++next;
        return true;
    };
    if (parts[0] == "directional") {
        light.kind = canopy::LightType::Directional;
        if (!triple("DIR", &light.direction)) return false;
    } else if (parts[0] == "spot") {
        light.kind = canopy::LightType::Spot;
        if (!triple("POS", &light.position) || !triple("DIR", &light.direction)) return false;
        if (next >= parts.size()) return bad("missing HALF_ANGLE_DEGREES (spot:POS:DIR:HALF_ANGLE_DEGREES[:RGB])");
        if (!parseNumber(parts[next], &light.halfAngleDegrees))
            return bad("HALF_ANGLE_DEGREES '" + parts[next] + "' is not a finite number");
        ++next;
    } else if (parts[0] == "point") {
        light.kind = canopy::LightType::Point;
        if (!triple("POS", &light.position)) return false;
    } else {
        return bad("unknown light type '" + parts[0] + "': expected " + kForms);
    }
    if (next < parts.size()) {
        glm::vec3 rgb;
        if (!triple("RGB", &rgb)) return false;
        light.color = rgb;
    }
    if (next < parts.size()) return bad("unexpected '" + parts[next] + "' after the last field (" + kForms + ")");
    if (!render::checkSceneLight(light, what, error)) return false;
    *out = light;
    return true;
}

bool parseLightOptions(const std::vector<std::string>& texts, std::vector<render::SceneLight>* out, std::string* error) {
    out->clear();
    if (texts.size() > render::kMaxSceneLights) {
        *error = "--light: " + std::to_string(texts.size()) + " lights given; a frame shades at most " +
                 std::to_string(render::kMaxSceneLights);
        return false;
    }
    for (const std::string& text : texts) {
        render::SceneLight light;
        if (!parseLightOption(text, &light, error)) return false;
        out->push_back(light);
    }
    return true;
}

}  // namespace canopy::runner
