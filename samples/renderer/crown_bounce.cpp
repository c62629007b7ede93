#include "crown_bounce.h"

#include "scene_geometry.h"

#include <cmath>

namespace canopy::render {

CrownBounce crownBounceOf(const scene::Scene& scene) {
    CrownBounce crown;
    crown.record = scene.leafBounce;
    crown.leafVectorAreas.assign(scene.leaves.size(), glm::vec3(0.f));
    for (const scene::Primitive& p : scene.primitives) {
        if (p.surface != scene::SurfaceClass::Foliage || p.instanceSet >= 0 || p.leafIds.size() != p.positions.size()) continue;
        for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
            const uint32_t id = p.leafIds[p.indices[t]];
            if (id == 0 || id > crown.leafVectorAreas.size()) continue;
            const glm::dvec3 a(p.positions[p.indices[t]]), b(p.positions[p.indices[t + 1]]), c(p.positions[p.indices[t + 2]]);
            const glm::dvec3 cross = glm::cross(b - a, c - a);
            crown.leafVectorAreas[id - 1] += glm::vec3(0.5 * cross);
            crown.leafArea += 0.5 * glm::length(cross);
        }
    }
    float unusedLeavesOnRay = 0.f;
    crown.crownRadius = crownSphereOf(scene, &unusedLeavesOnRay).w;
    return crown;
}

double crownFirstScatter(const CrownBounce& crown, const glm::vec3& toLight) {
    const double length = glm::length(glm::dvec3(toLight));
    if (!(crown.leafArea > 0.0) || !(crown.crownRadius > 0.0) || !(length > 0.0)) return 0.0;
    const glm::dvec3 l = glm::dvec3(toLight) / length;
    double projected = 0.0;
    for (const glm::vec3& a : crown.leafVectorAreas) projected += std::abs(glm::dot(glm::dvec3(a), l));
    const double section = 3.14159265358979323846 * crown.crownRadius * crown.crownRadius;
    return section * (1.0 - std::exp(-projected / section)) / (2.0 * crown.leafArea);
}

glm::vec4 crownNeighboursFactor(const CrownBounce& crown, const glm::vec3& toLight) {
    if (!crown.record.valid) return glm::vec4(0.f);
    const double firstScatter = crownFirstScatter(crown, toLight);
    glm::vec4 factor(0.f);
    for (int c = 0; c < 3; ++c) {
        const double openSky = double(crown.record.sky[c]) - double(crown.record.radiance[c]);
        if (openSky > 1e-9) factor[c] = float(double(crown.record.gain[c]) * firstScatter / openSky);
    }
    return factor;
}

}  // namespace canopy::render
