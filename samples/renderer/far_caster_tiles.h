// The far tier's casters merged into tiles (RenderSettings::farCasterTiles; docs/lod.md "The vista",
// fourth round). On lavapipe the light pass's cost follows the instances it draws more than their
// triangles, and the last cascade holds every far tree in view (69,864 instances on the 100,000-tree
// vista). So the trees of one asset in one cell of a grid over the ground (LodStage::tileFarCasters)
// are also kept as one FoliageMesh in world space: each tree's far light level (the first
// impostorLightLeaves leaves of its leaf order, the leaves its own instance would draw), its leaves
// numbered apart so that each keeps its own centre. A tile whose trees are all drawn as their
// impostor alone (LodStage::build) is drawn as one instance, grown and weighted as the far level:
// the same leaves at the same places in the map, one instance instead of the tile's trees.
// The cost is memory: the tiles hold every LOD tree's far leaves (renderer.far_caster_tiles in
// --features-json).
#pragma once

#include <canopy/canopy.h>
#include <canopy/lod.h>
#include <canopy/scene.h>

#include <string>
#include <vector>

#include "frame_plan.h"

namespace canopy::render {

class LodStage;

class FarCasterTiles {
public:
    // Meshes on `context` for every tile of lod.farCasterTiles(a); `farLightLeaves`: the far level
    // (LodView::farLightLeaves). Throws std::runtime_error naming the tile when Canopy refuses one.
    FarCasterTiles(Context* context, const scene::Scene& scene, const LodStage& lod, uint32_t farLightLeaves, bool forceCountWeighting,
                   bool opaqueLamina, FeatureReport* report, const std::string* messages);
    ~FarCasterTiles();
    FarCasterTiles(const FarCasterTiles&) = delete;
    FarCasterTiles& operator=(const FarCasterTiles&) = delete;

    const std::vector<FoliageMesh*>& meshes() const { return meshes_; }
    // The draw of tile t of asset a: one instance, the far level in every layer.
    FoliageDraw draw(size_t asset, uint32_t tile) const;

private:
    std::vector<FoliageMesh*> meshes_;
    std::vector<uint32_t> firstMesh_;         // per asset: its tile 0's index into meshes_
    std::vector<scene::LodLevel> farLevels_;  // per asset: its far light level
};

}  // namespace canopy::render
