// Foliage level of detail in the sample renderer (RenderSettings::lod, `canopy render --lod on`;
// docs/lod.md). Once per scene, orderSceneForLod reorders the triangles of every tree asset's
// foliage by its leaf order (canopy/lod.h), so that an index prefix of the renderer's own copy and
// of Canopy's FoliageMesh is the same prefix of leaves. Per frame, LodStage gives every instance a
// level from its projected leaf size (lod_draws.h) and groups the instances: the light stage draws
// the light pass's groups (FoliageDraw with index prefix, growth and count weight), the main pass
// the shading groups (the same prefix, the kept leaves grown about their centres in
// scene_main.vert from the growth in each instance record). Trunks, receivers and world-space
// foliage stay at full detail.
#pragma once

#include <canopy/lod.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

#include "camera.h"
#include "scene_geometry.h"
#include "lod_draws.h"

namespace canopy::render {

// The tree assets drawn with level of detail: instance sets whose foliage is one primitive.
struct SceneLod {
    struct Asset {
        uint32_t set = 0;               // Scene::instanceSets index
        uint32_t primitive = 0;         // its foliage primitive (triangles reordered by the leaf order)
        scene::FoliageLod lod;          // leaf ids local to the asset (1..lod.leafCount)
        std::vector<glm::vec3> leafCentres;  // per vertex of the primitive: its leaf's centre
    };
    std::vector<Asset> assets;
    std::vector<int> assetOfSet;        // per instance set: index into assets, -1 = full detail
    uint32_t setsAtFullDetail = 0;      // sets with foliage over several primitives (no common prefix)
};

// Reorders the foliage triangles of every eligible instance set of `scene` (vertices untouched).
SceneLod orderSceneForLod(scene::Scene& scene);

// What the far caster culling needs (LodStage::build): a tree drawn as its impostor alone is left out
// of the light draws when its light column shades nothing in view. Its column: the points of the
// scene's height range [lowestY, highestY] whose light-space position is within its crown's reach
// plus `margin` (the texels shading reads about a point: the filter's footprint and the texel grid;
// world units) of its crown's centre. Only those points read the light map where its leaves land,
// so a column outside the camera's frustum changes no pixel's light. Directional light only.
struct FarCasterView {
    ViewFrustum frustum;         // the camera's
    glm::vec3 lightDirection{0.f, -1.f, 0.f};  // the way the light travels (normalised; y < 0)
    float lowestY = 0.f, highestY = 0.f;
    float margin = 0.f;
};

class LodStage {
public:
    // Each asset's instances are `packed`'s records, read in place (its `instances` set and kept while
    // the stage lives): a forest's placements are not copied again here.
    LodStage(SceneLod lod, const PackedScene& packed, const scene::LodSettings& settings);

    // Per frame: every instance's level from the camera (the image is `viewportHeight` pixels high).
    // `farTierFades` (ImpostorStage::fades, per asset and instance, or null): the instances drawn as
    // impostors only are in the light draws at `farLightLeaves` leaves (LodView::farLightLeaves).
    // `farCasters` (or null: none culled): the far caster culling (FarCasterView). `layers` (or null:
    // every layer at the shading level): the light pass's last frame, whose layers' windows give an
    // instance whose crown lies inside a finer layer's window the coarsest level in the coarser layers
    // (LodDraws::build; shading reads the finer layer there). Its layer count must be the pass's.
    void build(const Camera& camera, float viewportHeight, const std::vector<std::vector<float>>* farTierFades = nullptr,
               uint32_t farLightLeaves = 0, const FarCasterView* farCasters = nullptr, const LightCascadesInfo* layers = nullptr);

    const SceneLod& scene() const { return lod_; }
    const scene::LodSettings& settings() const { return settings_; }
    // -1 when the set is drawn at full detail.
    int assetOfSet(int set) const {
        return set >= 0 && size_t(set) < lod_.assetOfSet.size() ? lod_.assetOfSet[size_t(set)] : -1;
    }
    // The last build's groups of asset a (light draws carry no mesh: the light stage sets its own).
    const LodDraws& draws(size_t asset) const { return draws_[asset]; }
    // Leaves over every LOD instance: at full detail, and as the last build's shading draws them.
    uint64_t fullDetailLeaves() const { return fullLeaves_; }
    uint64_t shadingLeaves() const;
    // Trees the last build left out of the light draws (far caster culling), over every asset.
    uint64_t farLightCulled() const;

    // The far casters' tiles (far_caster_tiles.h): per asset, its instances grouped by the cell of a
    // square grid over the ground holding about `treesPerTile` of them on average (0: no tiles).
    // Once, before the first build. Then build gives a tile whose trees are all drawn as their
    // impostor alone, one of them at least not culled, to its tile draw (drawnFarTiles) and leaves
    // its trees out of the light draws.
    void tileFarCasters(uint32_t treesPerTile);
    // Per tile of asset a: its instances (indices into the asset's instances, rows(a)).
    const std::vector<std::vector<uint32_t>>& farCasterTiles(size_t asset) const { return tiles_[asset]; }
    const std::vector<uint32_t>& drawnFarTiles(size_t asset) const { return drawnTiles_[asset]; }
    bool tiled() const { return !tiles_.empty(); }
    // Trees the last build gave to their tiles' draws, over every asset.
    uint64_t farLightTiled() const;
    // Asset a's instances as FoliageDraw::transforms (12 floats each).
    const float* rows(size_t asset) const { return rows_[asset]; }

private:
    SceneLod lod_;
    scene::LodSettings settings_;
    // Per asset: its first instance record's rows (12 floats an instance, FoliageDraw::transforms) and count.
    std::vector<const float*> rows_;
    std::vector<uint32_t> instanceCounts_;
    std::vector<LodDraws> draws_;
    std::vector<std::vector<uint8_t>> farCulled_;  // per asset and instance: LodView::farLightCulled
    std::vector<std::vector<std::vector<uint32_t>>> tiles_;  // per asset and tile: its instances
    std::vector<std::vector<uint32_t>> drawnTiles_;          // per asset: the last build's tile draws
    void markDrawnFarTiles(size_t asset, const float* fades);
    uint64_t fullLeaves_ = 0;
};

}  // namespace canopy::render
