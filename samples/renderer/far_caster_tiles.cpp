#include "far_caster_tiles.h"

#include <algorithm>
#include <stdexcept>
#include <unordered_map>

#include "foliage_assets.h"
#include "lod_draws.h"
#include "lod_stage.h"

namespace canopy::render {

namespace {

// The far level's part of an asset's packed foliage: its vertices (indices into the scene's packed
// arrays), each one's leaf as a rank among the level's leaves, and its triangles over those vertices.
struct FarLeaves {
    std::vector<uint32_t> vertices, leafRank, indices;
    std::vector<float> transparency;  // per rank
    bool masked = false;
};

FarLeaves farLeavesOf(const scene::CanopyGeometry& g, uint32_t firstIndex, uint32_t indexCount, bool opaqueLamina) {
    FarLeaves out;
    std::unordered_map<uint32_t, uint32_t> vertexAt, rankOfLeaf;
    for (uint32_t k = firstIndex; k < firstIndex + indexCount; ++k) {
        const uint32_t v = g.indices[k];
        auto [it, added] = vertexAt.emplace(v, uint32_t(out.vertices.size()));
        if (added) {
            const uint32_t id = g.leafIds[v];
            auto [leaf, first] = rankOfLeaf.emplace(id, uint32_t(out.transparency.size()));
            if (first) out.transparency.push_back(opaqueLamina || id == 0 || id > g.leafCount ? 0.f : g.leafTransparency[id - 1]);
            out.vertices.push_back(v);
            out.leafRank.push_back(leaf->second);
            out.masked = out.masked || g.maskLayers[v] != kNoMask;
        }
        out.indices.push_back(it->second);
    }
    return out;
}

// One tile's world-space arrays: every member's far leaves under its transform, leaves numbered per
// member (member m's leaf of rank r is m * ranks + r + 1), so each leaf keeps its own centre.
struct TileArrays {
    std::vector<float> positions, texcoords, transparency;
    std::vector<uint32_t> leafIds, maskLayers, indices;
};

TileArrays tileArrays(const scene::CanopyGeometry& g, const FarLeaves& far, const float* rows,
                      const std::vector<uint32_t>& members) {
    TileArrays out;
    const uint32_t ranks = uint32_t(far.transparency.size());
    for (uint32_t m = 0; m < members.size(); ++m) {
        const float* t = rows + 12 * size_t(members[m]);
        const uint32_t base = uint32_t(out.leafIds.size());
        for (size_t k = 0; k < far.vertices.size(); ++k) {
            const uint32_t v = far.vertices[k];
            const float* p = &g.positions[3 * size_t(v)];
            for (int row = 0; row < 3; ++row)
                out.positions.push_back(t[4 * row] * p[0] + t[4 * row + 1] * p[1] + t[4 * row + 2] * p[2] + t[4 * row + 3]);
            out.texcoords.push_back(g.texcoords[2 * size_t(v)]), out.texcoords.push_back(g.texcoords[2 * size_t(v) + 1]);
            out.leafIds.push_back(m * ranks + far.leafRank[k] + 1);
            out.maskLayers.push_back(g.maskLayers[v]);
        }
        for (const uint32_t i : far.indices) out.indices.push_back(base + i);
        out.transparency.insert(out.transparency.end(), far.transparency.begin(), far.transparency.end());
    }
    return out;
}

}  // namespace

FarCasterTiles::FarCasterTiles(Context* context, const scene::Scene& scene, const LodStage& lod, uint32_t farLightLeaves,
                               bool forceCountWeighting, bool opaqueLamina, FeatureReport* report, const std::string* messages) {
    const scene::CanopyGeometry g = scene::buildCanopyGeometry(scene, false, 256);
    // Where each packed primitive's indices start (FoliageAssets packs them in the same order).
    std::vector<uint32_t> firstIndex(scene.primitives.size(), 0);
    for (uint32_t p = 0, next = 0; p < scene.primitives.size(); ++p) {
        firstIndex[p] = next;
        if (g.primitiveFirstVertex[p] != kNoMask) next += uint32_t(scene.primitives[p].indices.size());
    }
    uint64_t bytes = 0;
    for (size_t a = 0; a < lod.scene().assets.size(); ++a) {
        const SceneLod::Asset& asset = lod.scene().assets[a];
        const scene::LodLevel level = farLightLevel(asset.lod, lod.settings(), farLightLeaves);
        farLevels_.push_back(level);
        firstMesh_.push_back(uint32_t(meshes_.size()));
        const FarLeaves far = farLeavesOf(g, firstIndex[asset.primitive], level.indexCount, opaqueLamina);
        for (const std::vector<uint32_t>& members : lod.farCasterTiles(a)) {
            const TileArrays arr = tileArrays(g, far, lod.rows(a), members);
            FoliageMeshDesc desc;
            desc.arrays = foliageArrays(arr.positions, arr.texcoords, arr.leafIds, arr.maskLayers, arr.indices,
                                        uint32_t(arr.transparency.size()), arr.transparency.data());
            if (far.masked) desc.masks = g.masks();  // the 1x1 opaque layer otherwise, not a copy of the scene's masks
            desc.forceCountWeighting = forceCountWeighting;
            desc.leafGrowth = true;
            MemoryReport memory;
            if (queryFoliageMeshMemory(context, desc, &memory) == Result::Success)
                for (uint32_t i = 0; i < memory.count; ++i)
                    if (std::string(memory.entries[i].name).find("staging") == std::string::npos) bytes += memory.entries[i].bytes;
            FoliageMesh* mesh = nullptr;
            if (createFoliageMesh(context, desc, &mesh) != Result::Success)
                throw std::runtime_error("canopy::createFoliageMesh refused the far casters' tile " +
                                         std::to_string(meshes_.size() - firstMesh_.back()) + " of " +
                                         scene.instanceSets[asset.set].name + ": " + *messages);
            meshes_.push_back(mesh);
        }
    }
    report->resources.push_back({"renderer.far_caster_tiles", bytes});
}

FarCasterTiles::~FarCasterTiles() {
    for (FoliageMesh* mesh : meshes_) destroyFoliageMesh(mesh);
}

FoliageDraw FarCasterTiles::draw(size_t asset, uint32_t tile) const {
    // The tile's leaves are in world space already.
    static constexpr float kIdentityRows[12] = {1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f};
    FoliageDraw d;
    d.mesh = meshes_[firstMesh_[asset] + tile];
    d.instanceCount = 1;
    d.transforms = kIdentityRows;
    // Every index of the mesh is the far level's; its growth and weight in every layer.
    d.countWeightScale = farLevels_[asset].countWeightScale;
    d.leafGrowth = farLevels_[asset].leafGrowth;
    return d;
}

}  // namespace canopy::render
