#include "lod_stage.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "foliage_assets.h"

namespace canopy::render {

namespace {

// The asset's foliage as its own CanopyGeometry: leaf ids renumbered 1..n in first-use order (the
// scene's ids span every asset), their transparencies, the primitive's own indices.
scene::CanopyGeometry localFoliage(const scene::CanopyGeometry& g, const scene::Primitive& prim, uint32_t firstVertex) {
    scene::CanopyGeometry local;
    const size_t n = prim.positions.size();
    local.positions.assign(g.positions.begin() + 3 * long(firstVertex), g.positions.begin() + 3 * long(firstVertex + n));
    std::unordered_map<uint32_t, uint32_t> localId;
    local.leafIds.resize(n, 0);
    for (size_t v = 0; v < n; ++v) {
        const uint32_t id = g.leafIds[firstVertex + v];
        if (id == 0 || id > g.leafCount) continue;
        auto [it, added] = localId.emplace(id, uint32_t(localId.size()) + 1);
        if (added) local.leafTransparency.push_back(g.leafTransparency[id - 1]);
        local.leafIds[v] = it->second;
    }
    local.leafCount = uint32_t(localId.size());
    local.indices = prim.indices;
    return local;
}

// Per vertex: the mean of the vertices carrying its leaf id (Canopy's leaf-centre stream); the
// vertex itself for id 0.
std::vector<glm::vec3> leafCentres(const scene::CanopyGeometry& local) {
    std::vector<glm::dvec3> sum(size_t(local.leafCount) + 1, glm::dvec3(0.0));
    std::vector<uint32_t> count(size_t(local.leafCount) + 1, 0);
    const size_t n = local.leafIds.size();
    for (size_t v = 0; v < n; ++v) {
        sum[local.leafIds[v]] += glm::dvec3(local.positions[3 * v], local.positions[3 * v + 1], local.positions[3 * v + 2]);
        count[local.leafIds[v]]++;
    }
    std::vector<glm::vec3> out(n);
    for (size_t v = 0; v < n; ++v) {
        const uint32_t id = local.leafIds[v];
        out[v] = id == 0 ? glm::vec3(local.positions[3 * v], local.positions[3 * v + 1], local.positions[3 * v + 2])
                         : glm::vec3(sum[id] / double(count[id]));
    }
    return out;
}

// Whether the light column of the crown under `t` (12 floats) misses the camera's frustum (FarCasterView).
bool castsNothingInView(const scene::FoliageLod& lod, const float* t, const FarCasterView& v) {
    glm::vec3 c;
    for (int row = 0; row < 3; ++row)
        c[row] = t[4 * row] * lod.crownCentre.x + t[4 * row + 1] * lod.crownCentre.y + t[4 * row + 2] * lod.crownCentre.z + t[4 * row + 3];
    // Grown leaves reach past the crown: the coarsest growth allowed (as lod_draws.cpp's cascades).
    const float reach = (lod.crownRadius + 8.f * lod.leafRadius) * scene::lodInstanceScale(t) + v.margin;
    // The column's axis from the top of the scene to its lowest point, through the crown's centre
    // (light-space xy is constant along the light's direction), widened by the crown's height range.
    const float down = v.lightDirection.y;
    const glm::vec3 top = c + v.lightDirection * ((v.highestY + reach - c.y) / down);
    const glm::vec3 bottom = c + v.lightDirection * ((v.lowestY - reach - c.y) / down);
    return !v.frustum.holdsCapsule(top, bottom, reach);
}

// Instances (12 floats each) grouped by the cell of a square grid over x, z holding about
// `perTile` of them on average; cells without instances are no tile.
std::vector<std::vector<uint32_t>> groundTiles(const float* rows, size_t count, uint32_t perTile) {
    if (count == 0 || perTile == 0) return {};
    float lo[2] = {rows[3], rows[11]}, hi[2] = {rows[3], rows[11]};
    for (size_t i = 0; i < count; ++i)
        for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], rows[12 * i + 3 + 8 * k]), hi[k] = std::max(hi[k], rows[12 * i + 3 + 8 * k]);
    const double area = std::max(double(hi[0] - lo[0]), 1e-3) * std::max(double(hi[1] - lo[1]), 1e-3);
    const double cell = std::sqrt(area * double(perTile) / double(count));
    // At most 1024 cells a side (a million tiles: beyond it a tile holds more trees, nothing else).
    uint32_t cells[2];
    for (int k = 0; k < 2; ++k) cells[k] = uint32_t(std::clamp(std::ceil(double(hi[k] - lo[k]) / cell), 1.0, 1024.0));
    std::vector<int> tileOfCell(size_t(cells[0]) * cells[1], -1);
    std::vector<std::vector<uint32_t>> tiles;
    for (size_t i = 0; i < count; ++i) {
        uint32_t at[2];
        for (int k = 0; k < 2; ++k)
            at[k] = std::min(uint32_t(std::max(double(rows[12 * i + 3 + 8 * k] - lo[k]) / cell, 0.0)), cells[k] - 1);
        int& tile = tileOfCell[size_t(at[1]) * cells[0] + at[0]];
        if (tile < 0) tile = int(tiles.size()), tiles.emplace_back();
        tiles[size_t(tile)].push_back(uint32_t(i));
    }
    return tiles;
}

}  // namespace

SceneLod orderSceneForLod(scene::Scene& scene) {
    SceneLod out;
    const size_t sets = scene.instanceSets.size();
    out.assetOfSet.assign(sets, -1);
    if (sets == 0) return out;
    const scene::CanopyGeometry g = scene::buildCanopyGeometry(scene, false, 1);  // masks are not needed here
    std::vector<int> foliagePrimitive(sets, -1);
    std::vector<uint32_t> foliagePrimitives(sets, 0);
    for (size_t p = 0; p < scene.primitives.size(); ++p) {
        const scene::Primitive& prim = scene.primitives[p];
        if (prim.surface != scene::SurfaceClass::Foliage || prim.instanceSet < 0 || size_t(prim.instanceSet) >= sets ||
            g.primitiveFirstVertex[p] == kNoMask || prim.indices.empty())
            continue;
        foliagePrimitive[size_t(prim.instanceSet)] = int(p);
        foliagePrimitives[size_t(prim.instanceSet)]++;
    }
    for (size_t s = 0; s < sets; ++s) {
        if (foliagePrimitives[s] > 1) out.setsAtFullDetail++;
        if (foliagePrimitives[s] != 1 || scene.instanceSets[s].transforms.empty()) continue;
        scene::Primitive& prim = scene.primitives[size_t(foliagePrimitive[s])];
        scene::CanopyGeometry local = localFoliage(g, prim, g.primitiveFirstVertex[size_t(foliagePrimitive[s])]);
        if (local.leafCount == 0) continue;
        SceneLod::Asset asset;
        asset.set = uint32_t(s);
        asset.primitive = uint32_t(foliagePrimitive[s]);
        asset.lod = scene::orderFoliageForLod(local);
        asset.leafCentres = leafCentres(local);
        prim.indices = local.indices;
        out.assetOfSet[s] = int(out.assets.size());
        out.assets.push_back(std::move(asset));
    }
    return out;
}

LodStage::LodStage(SceneLod lod, const PackedScene& packed, const scene::LodSettings& settings)
    : lod_(std::move(lod)), settings_(settings) {
    static_assert(sizeof(InstanceRecord) == 12 * sizeof(float), "a record is the 12 floats of its rows");
    for (const SceneLod::Asset& a : lod_.assets) {
        const uint32_t count = setInstanceCount(packed, a.set);
        fullLeaves_ += uint64_t(a.lod.leafCount) * count;
        rows_.push_back(&packed.instances[packed.setFirstInstance[a.set]].rows[0].x);
        instanceCounts_.push_back(count);
    }
    draws_.resize(lod_.assets.size());
    farCulled_.resize(lod_.assets.size());
}

void LodStage::build(const Camera& camera, float viewportHeight, const std::vector<std::vector<float>>* farTierFades,
                     uint32_t farLightLeaves, const FarCasterView* farCasters, const LightCascadesInfo* layers) {
    LodView view;
    view.eye = camera.position;
    view.tanHalfFovY = std::tan(glm::radians(camera.fovYDegrees) * 0.5f);
    view.viewportHeight = viewportHeight;
    // Without `layers` no per-cascade light levels: the light pass draws each instance at its shading
    // level (the cascades' windows are known only after the light pass recorded a frame).
    view.farLightLeaves = farLightLeaves;
    // A light along the ground has unbounded columns: nothing is culled then.
    const bool cull = farCasters && farCasters->lightDirection.y < -1e-3f;
    for (size_t a = 0; a < lod_.assets.size(); ++a) {
        view.farTierFades = farTierFades && a < farTierFades->size() ? (*farTierFades)[a].data() : nullptr;
        const uint32_t count = instanceCounts_[a];
        farCulled_[a].assign(count, uint8_t(0));
        for (uint32_t i = 0; i < count && cull && view.farTierFades; ++i)
            farCulled_[a][i] = view.farTierFades[i] >= 1.f && castsNothingInView(lod_.assets[a].lod, rows_[a] + 12 * size_t(i), *farCasters);
        markDrawnFarTiles(a, farLightLeaves > 0 ? view.farTierFades : nullptr);
        view.farLightCulled = farCulled_[a].data();
        draws_[a].build(lod_.assets[a].lod, settings_, nullptr, rows_[a], count, view, layers, true);
    }
}

uint64_t LodStage::farLightCulled() const {
    uint64_t sum = 0;
    for (const LodDraws& d : draws_) sum += d.farLightCulled();
    return sum;
}

void LodStage::tileFarCasters(uint32_t treesPerTile) {
    tiles_.assign(lod_.assets.size(), {});
    drawnTiles_.assign(lod_.assets.size(), {});
    for (size_t a = 0; a < lod_.assets.size(); ++a) tiles_[a] = groundTiles(rows_[a], instanceCounts_[a], treesPerTile);
}

void LodStage::markDrawnFarTiles(size_t a, const float* fades) {
    if (tiles_.empty()) return;
    drawnTiles_[a].clear();
    for (uint32_t t = 0; t < tiles_[a].size() && fades; ++t) {
        bool allImpostors = true, anyCasts = false;
        for (const uint32_t i : tiles_[a][t]) allImpostors = allImpostors && fades[i] >= 1.f, anyCasts = anyCasts || farCulled_[a][i] == 0;
        if (!allImpostors || !anyCasts) continue;
        // Its culled trees are drawn too: they shade nothing in view, wherever they land in the map.
        for (const uint32_t i : tiles_[a][t]) farCulled_[a][i] = kFarCasterTiled;
        drawnTiles_[a].push_back(t);
    }
}

uint64_t LodStage::farLightTiled() const {
    uint64_t sum = 0;
    for (size_t a = 0; a < drawnTiles_.size(); ++a)
        for (const uint32_t t : drawnTiles_[a]) sum += tiles_[a][t].size();
    return sum;
}

uint64_t LodStage::shadingLeaves() const {
    uint64_t sum = 0;
    for (const LodDraws& d : draws_) sum += d.shadingLeaves();
    return sum;
}

}  // namespace canopy::render
