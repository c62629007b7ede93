#include "crown_bounce.h"

#include "scene_geometry.h"

#include <canopy/leaf_neighbours.h>

#include <algorithm>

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

NeighbourSunStream::NeighbourSunStream(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed,
                                       const FramePlan& plan, const std::vector<SceneLight>& lights, FeatureReport* report)
    : objects_(host) {
    const size_t records = plan.neighbourSunLists ? 2 * packed.vertices.size() : 2;
    buffer_ = objects_.buffer(records * sizeof(glm::vec4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    auto* out = static_cast<glm::vec4*>(buffer_.mapped);
    std::fill(out, out + records, glm::vec4(0.f));
    if (plan.neighbourSunLists) {
        caster_ = std::make_unique<scene::NeighbourSunCaster>(scene, scene.leafBounce.network);
        vertexLeaf_.assign(packed.vertices.size(), 0u);
        for (const Draw& d : packed.draws) {
            const scene::Primitive& p = scene.primitives[d.primitive];
            if (p.surface != scene::SurfaceClass::Foliage || p.leafIds.size() != p.positions.size()) continue;
            for (size_t v = 0; v < p.leafIds.size(); ++v) vertexLeaf_[size_t(d.vertexOffset) + v] = p.leafIds[v];
        }
        write(-glm::dvec3(lights.front().direction));
    }
    report->resources.push_back({plan.neighbourSunLists ? "renderer.neighbour_sun" : "renderer.neighbour_sun (1 zero pair)",
                                 deviceBytes(objects_.device(), buffer_)});
}

NeighbourSunStream::~NeighbourSunStream() = default;

void NeighbourSunStream::write(const glm::dvec3& toLight) {
    const std::vector<glm::dvec3> sides = caster_->sun(toLight);
    auto* out = static_cast<glm::vec4*>(buffer_.mapped);
    for (size_t v = 0; v < vertexLeaf_.size(); ++v) {
        const size_t leaf = vertexLeaf_[v];
        if (leaf == 0 || 2 * leaf > sides.size()) continue;
        out[2 * v] = glm::vec4(glm::vec3(sides[2 * leaf - 2]), 0.f);
        out[2 * v + 1] = glm::vec4(glm::vec3(sides[2 * leaf - 1]), 0.f);
    }
    toLight_ = toLight;
}

bool NeighbourSunStream::follow(const glm::vec3& lightDirection) {
    if (!caster_) return false;
    const glm::dvec3 toLight = -glm::dvec3(lightDirection);
    const double lengths = glm::length(toLight) * glm::length(toLight_);
    if (!(lengths > 0.0)) return false;
    const double cosine = glm::dot(toLight, toLight_) / lengths;
    if (cosine >= std::cos(glm::radians(kNeighbourSunTurnDegrees))) return false;
    write(toLight);
    ++recomputations_;
    return true;
}

}  // namespace canopy::render
