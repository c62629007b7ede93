// The scene's foliage as Canopy's light pass takes it (issue 13): one canopy::FoliageMesh per tree
// asset, in object space, uploaded once however many instances draw it, and one canopy::FoliageDraw
// per asset with its instances' transforms. World-space foliage (a single tree, or a loader's
// flattened instances) is one more asset drawn once with the identity. Made once per scene.
#pragma once

#include <canopy/canopy.h>
#include <canopy/scene.h>
#include <canopy/scene_wind.h>

#include <cstdint>
#include <string>
#include <vector>

#include "frame_plan.h"

namespace canopy::render {

class FoliageAssets {
public:
    // Creates the meshes on `context` and adds their memory (per asset) to `report`. Throws
    // std::runtime_error naming the asset when Canopy refuses one (`messages`: Canopy's sentences).
    // `wind` (scene::computeWindWeights of `scene`, or null): the meshes' GeometryDesc::wind.
    // `leafGrowth`: the instanced assets' meshes keep a leaf-centre stream (level of detail grows their leaves).
    // `opaqueLamina`: the physical leaf, whose lamina passes no light straight: every leaf weighs 1 in
    // the map (transparency 0 to Canopy; its holes are the alpha mask's).
    // `packed`: its instance records (PackedScene::instances, mapped) are the draws' transforms and
    // must outlive the assets.
    FoliageAssets(Context* context, const scene::Scene& scene, const PackedScene& packed, bool forceCountWeighting,
                  const scene::SceneWind* wind, bool leafGrowth, bool opaqueLamina, FeatureReport* report, const std::string* messages);
    ~FoliageAssets();
    FoliageAssets(const FoliageAssets&) = delete;
    FoliageAssets& operator=(const FoliageAssets&) = delete;

    // One draw per asset with instances (their transforms stay valid for the assets' life).
    const std::vector<FoliageDraw>& draws() const { return draws_; }
    uint32_t instanceCount() const { return instances_; }  // summed over the draws
    // The instance set draw k draws (-1: the world-space foliage).
    int drawSet(size_t k) const { return drawSets_[k]; }
    size_t meshCount() const { return meshes_.size(); }
    // The light-pass variant the meshes ask for: opacity-weighted counts, alpha masks.
    bool countWeighting() const { return countWeighting_; }
    bool alphaMasks() const { return alphaMasks_; }
    // Self-shadow maps: each instanced asset's draw names its instance set's index as its slot (sets
    // from kMaxSelfShadowAssets on get none), as scene_geometry's instance records do. Returns the
    // slots a pass needs (the highest slot + 1; 0: no instanced asset).
    uint32_t assignSelfShadowSlots();

private:
    std::vector<FoliageMesh*> meshes_;
    std::vector<FoliageDraw> draws_;
    std::vector<int> drawSets_;
    uint32_t instances_ = 0;
    bool countWeighting_ = false, alphaMasks_ = false;
};


// GeometryDesc (CpuArrays) over one mesh's packed arrays: 3 floats a vertex of `positions`, 2 of
// `texcoords`, the leaf ids 1..leafCount with their transparencies, triangles of `indices`.
GeometryDesc foliageArrays(const std::vector<float>& positions, const std::vector<float>& texcoords, const std::vector<uint32_t>& leafIds,
                           const std::vector<uint32_t>& maskLayers, const std::vector<uint32_t>& indices, uint32_t leafCount,
                           const float* leafTransparency);

}  // namespace canopy::render
