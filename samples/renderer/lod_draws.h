// Foliage level of detail for one tree asset drawn by many instances (issue 17, docs/lod.md): per
// frame, each instance gets a shading level from its distance and projected leaf size, and a light
// level per cascade (never finer; coarser where the cascade's texels are large), and the instances
// are grouped so that each group is one draw: FoliageDraw (with cascadeDetail) for Canopy's light
// pass, and shading groups (index prefix, leaf growth) for the host's main pass. Nothing is
// re-uploaded: a level is an index prefix of the asset's reordered mesh (canopy/lod.h).
#pragma once

#include <canopy/canopy.h>
#include <canopy/lod.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace canopy::render {

// What the levels are chosen from: the camera and the image it renders.
struct LodView {
    glm::vec3 eye{0.f};
    float tanHalfFovY = 0.5f;
    float viewportHeight = 720.f;
    // The far tier (impostor_stage.h): per instance (in the order given) its impostor fade, or null.
    // An instance at fade 1 is drawn as its impostor only, so the light map has it at farLightLeaves
    // leaves in every layer (the leaf order's first k, grown and weighted to carry the crown's count:
    // canopy/lod.h's lodLevel) whatever its LOD level; 0 keeps its LOD level.
    const float* farTierFades = nullptr;
    uint32_t farLightLeaves = 0;
    // Per instance, or null: kFarCasterCulled where an instance at fade 1 shades nothing in view
    // through the light map (LodStage::build's far caster culling), kFarCasterTiled where its tile
    // casts it (far_caster_tiles.h); either way it is left out of these light draws.
    const uint8_t* farLightCulled = nullptr;
};
inline constexpr uint8_t kFarCasterCulled = 1, kFarCasterTiled = 2;

// The far tier's light level of an asset (LodView::farLightLeaves leaves, at most the settings'
// coarsest level's).
scene::LodLevel farLightLevel(const scene::FoliageLod& lod, const scene::LodSettings& settings, uint32_t farLightLeaves);

struct LodShadingGroup {
    scene::LodLevel level;        // index prefix, growth (the count weight is the light pass's)
    uint32_t firstInstance = 0;   // into shadingTransforms(), 12 floats each
    uint32_t instanceCount = 0;
};

class LodDraws {
public:
    // Regroups `count` instances of `mesh` (transforms: 12 floats each, row-major 3x4). `cascades`:
    // the light pass's last frame (its layers' texel sizes and windows depend only on the camera's
    // projection, so last frame's serve this one); null: no per-cascade levels, the light pass uses
    // the shading level. In layer c >= 1, an instance whose crown lies inside layer c - 1's window
    // (less its blend band) is never read from layer c (shading picks the finer layer there) and gets
    // the coarsest level. `enabled` false: every instance at full detail, one group (bit-identical to
    // drawing the mesh without LOD).
    void build(const scene::FoliageLod& lod, const scene::LodSettings& settings, const FoliageMesh* mesh, const float* transforms,
               uint32_t count, const LodView& view, const LightCascadesInfo* cascades, bool enabled);

    const std::vector<FoliageDraw>& lightDraws() const { return lightDraws_; }
    const std::vector<LodShadingGroup>& shadingGroups() const { return shadingGroups_; }
    const std::vector<float>& shadingTransforms() const { return shadingTransforms_; }
    // shadingTransforms()'s instances, as indices into the instances given (a host's own per-instance
    // records follow the same order).
    const std::vector<uint32_t>& shadingOrder() const { return shadingOrder_; }
    // Leaves the light pass draws in layer c, and shading draws, summed over the instances.
    uint64_t lightLeaves(uint32_t cascade) const { return cascade < lightLeaves_.size() ? lightLeaves_[cascade] : 0; }
    uint64_t shadingLeaves() const { return shadingLeaves_; }
    // Per instance (in the order given): its shading level's leaf count.
    const std::vector<uint32_t>& instanceLeaves() const { return instanceLeaves_; }
    // Far-tier instances the last build left out of the light draws as culled (kFarCasterCulled).
    uint32_t farLightCulled() const { return farLightCulled_; }

private:
    std::vector<FoliageDraw> lightDraws_;
    std::vector<std::vector<FoliageDetail>> lightDetails_;  // per light draw, one per cascade
    std::vector<float> lightTransforms_;
    std::vector<LodShadingGroup> shadingGroups_;
    std::vector<float> shadingTransforms_;
    std::vector<uint32_t> shadingOrder_;
    std::vector<uint64_t> lightLeaves_;
    uint64_t shadingLeaves_ = 0;
    std::vector<uint32_t> instanceLeaves_;
    uint32_t farLightCulled_ = 0;
};

}  // namespace canopy::render
