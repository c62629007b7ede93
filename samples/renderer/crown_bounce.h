// crown_neighbours' per-frame constant (docs/lighting.md, "The sun from the lit neighbours"): the
// sun's light that the leaves beside a leaf scatter to it, in the mean field of the bake's
// leaf-to-leaf light (canopy::leafBounceField, SceneBakeSettings::leafBounce).
//
// The bake found, per side, the blocked part 1 - v of its sky and the crown's mean leaf radiance L
// (the sky's); each side's baked ambient is then C (1 + t) I - C (I - L) [(1 - v_f) + t (1 - v_b)]
// (C = C', constant sky I), so the shader reads the side's blocked share back from A. The sun's first
// scatter lights the sides with the mean irradiance d = (the crown's intercepted area toward the sun)
// / (2 x its leaf area) per unit of the sun's radiance; the same mean field gives its scattered
// radiance gain x d, which a side receives through its blocked part as it receives L.
#pragma once

#include <canopy/leaf_neighbours.h>
#include <canopy/scene.h>

#include "device_objects.h"
#include "frame_plan.h"
#include "render_settings.h"
#include "scene_geometry.h"

#include <glm/glm.hpp>

#include <memory>
#include <vector>

namespace canopy::render {

struct CrownBounce {
    scene::LeafBounceRecord record;          // the bake's (invalid: no term)
    std::vector<glm::vec3> leafVectorAreas;  // per leaf of the world-space foliage: area x unit normal
    double leafArea = 0.0;                   // their one-sided area
    double crownRadius = 0.0;                // the crown's sphere (crownSphereOf)
};
CrownBounce crownBounceOf(const scene::Scene& scene);

// The crown's mean first-scatter irradiance on its leaves' sides per unit of the sun's radiance,
// for the sun towards `toLight`: the crown's sphere intercepts pi r^2 (1 - exp(-P / pi r^2)) of the
// beam (P the leaves' projected area, Beer's law over the sphere's cross-section), over 2 x the leaf area.
double crownFirstScatter(const CrownBounce& crown, const glm::vec3& toLight);

// FrameUniforms::crownNeighbours: rgb gain x d / (I - L), per unit of (1 + t) I - A / C; 0 where the
// record is invalid or I <= L.
glm::vec4 crownNeighboursFactor(const CrownBounce& crown, const glm::vec3& toLight);

// crown_neighbours = 2 (FramePlan::neighbourSunLists): the sun its neighbours scatter onto each leaf side,
// per side over the bake's neighbour lists (canopy::scene::NeighbourSunCaster, LeafBounceRecord::network),
// computed on the CPU when the renderer is built for the first light's direction and again whenever that
// light has turned by more than kNeighbourSunTurnDegrees since (follow, each frame: `canopy animate` with a
// turning sun); two vec4 per packed vertex, front then back, read by scene_main.vert. Without the plan's
// term: one zero pair keeps set 1 complete.
inline constexpr double kNeighbourSunTurnDegrees = 2.0;

class NeighbourSunStream {
public:
    NeighbourSunStream(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed, const FramePlan& plan,
                       const std::vector<SceneLight>& lights, FeatureReport* report);
    ~NeighbourSunStream();
    VkDescriptorBufferInfo binding() const { return {buffer_.buffer, 0, VK_WHOLE_SIZE}; }
    // Recomputes the stream when `lightDirection` (the way the first light travels) is more than
    // kNeighbourSunTurnDegrees from the one it holds; true when it did. Call while no frame reads it.
    bool follow(const glm::vec3& lightDirection);
    uint32_t recomputations() const { return recomputations_; }

private:
    void write(const glm::dvec3& toLight);
    DeviceObjects objects_;
    host::HostBuffer buffer_{};
    std::unique_ptr<scene::NeighbourSunCaster> caster_;   // null without the plan's term
    std::vector<uint32_t> vertexLeaf_;                    // per packed vertex its leaf id (0: no leaf)
    glm::dvec3 toLight_{0.0};                             // the direction the stream holds
    uint32_t recomputations_ = 0;
};

}  // namespace canopy::render
