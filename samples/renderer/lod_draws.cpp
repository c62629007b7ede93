// Per-frame grouping of instances by level of detail (lod_draws.h).
#include "lod_draws.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace canopy::render {

namespace {

// The levels seen so far, by index (a level's table entry is computed once per build).
// kFarLevel: the far tier's light level (LodView::farLightLeaves), not a level of the settings' ladder.
class LevelCache {
public:
    static constexpr uint32_t kFarLevel = 255;
    LevelCache(const scene::FoliageLod& lod, const scene::LodSettings& settings, uint32_t farLeaves)
        : lod_(lod), settings_(settings), farLeaves_(farLeaves) {}
    const scene::LodLevel& operator()(uint32_t index) {
        if (index >= levels_.size()) levels_.resize(size_t(index) + 1), known_.resize(size_t(index) + 1, false);
        if (!known_[index]) {
            levels_[index] = index == kFarLevel ? farLightLevel(lod_, settings_, farLeaves_)
                                                : scene::lodLevel(lod_, scene::lodLevelLeaves(lod_, settings_, index));
            known_[index] = true;
        }
        return levels_[index];
    }

private:
    const scene::FoliageLod& lod_;
    const scene::LodSettings& settings_;
    uint32_t farLeaves_;
    std::vector<scene::LodLevel> levels_;
    std::vector<bool> known_;
};

// The light key of an instance left out of the light draws (every 8-bit level kFarLevel or below fits under it).
constexpr uint64_t kNoLightDraw = ~uint64_t(0);

FoliageDetail detailOf(const scene::LodLevel& level) { return {level.indexCount, level.countWeightScale, level.leafGrowth}; }

// Whether shading never reads layer c for instance `t`: its crown sphere lies inside layer c - 1's
// window less the blend band and margin (canopy_cascades.glsl picks the first layer holding a point).
bool coveredByFinerLayer(const scene::FoliageLod& lod, const float* t, const LightCascadesInfo& info, uint32_t c) {
    if (c == 0) return false;
    glm::dvec3 centre;
    for (int row = 0; row < 3; ++row)
        centre[row] = double(t[4 * row]) * lod.crownCentre.x + double(t[4 * row + 1]) * lod.crownCentre.y +
                      double(t[4 * row + 2]) * lod.crownCentre.z + double(t[4 * row + 3]);
    // Grown leaves reach further than the crown: allow the coarsest growth the settings give.
    const double radius = (double(lod.crownRadius) + 8.0 * double(lod.leafRadius)) * double(scene::lodInstanceScale(t));
    const double* m = info.cascades[c - 1].worldToLightPrecise;
    const double x = m[0] * centre.x + m[4] * centre.y + m[8] * centre.z + m[12];
    const double y = m[1] * centre.x + m[5] * centre.y + m[9] * centre.z + m[13];
    const double rx = radius * std::sqrt(m[0] * m[0] + m[4] * m[4] + m[8] * m[8]), ry = radius * std::sqrt(m[1] * m[1] + m[5] * m[5] + m[9] * m[9]);
    const double inner = (1.0 - double(info.shading.selection[2])) * (1.0 - double(info.shading.selection[1]));
    return std::abs(x) + rx < inner && std::abs(y) + ry < inner;
}

// Instance order grouped by `key` (stable), and the [begin, end) runs of equal keys.
std::vector<uint32_t> groupBy(const std::vector<uint64_t>& key, std::vector<std::pair<uint32_t, uint32_t>>* runs) {
    std::vector<uint32_t> order(key.size());
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key[a] < key[b]; });
    for (uint32_t i = 0; i < order.size();) {
        uint32_t j = i;
        while (j < order.size() && key[order[j]] == key[order[i]]) ++j;
        runs->push_back({i, j});
        i = j;
    }
    return order;
}

}  // namespace

scene::LodLevel farLightLevel(const scene::FoliageLod& lod, const scene::LodSettings& settings, uint32_t farLightLeaves) {
    // The far level never draws more leaves than the settings' coarsest level.
    const uint32_t coarsest = scene::lodLevelLeaves(lod, settings, scene::lodLevelIndex(lod, settings, 0.f));
    return scene::lodLevel(lod, std::min(farLightLeaves, coarsest));
}

void LodDraws::build(const scene::FoliageLod& lod, const scene::LodSettings& settings, const FoliageMesh* mesh, const float* transforms,
                     uint32_t count, const LodView& view, const LightCascadesInfo* info, bool enabled) {
    lightDraws_.clear(), lightDetails_.clear(), lightTransforms_.clear();
    shadingGroups_.clear(), shadingTransforms_.clear();
    const uint32_t cascades = info ? std::min(info->cascadeCount, kMaxCascades) : 0u;
    const uint32_t coarsest = scene::lodLevelIndex(lod, settings, 0.f);
    lightLeaves_.assign(std::max(cascades, 1u), 0);
    shadingLeaves_ = 0;
    farLightCulled_ = 0;
    instanceLeaves_.assign(count, lod.leafCount);
    LevelCache level(lod, settings, view.farLightLeaves);
    const bool farTier = view.farTierFades && view.farLightLeaves > 0;
    // Per instance: the shading level, and the light level of each cascade packed 8 bits apiece.
    std::vector<uint64_t> shadingKey(count, 0), lightKey(count, 0);
    for (uint32_t i = 0; i < count && enabled; ++i) {
        const float* t = transforms + 12 * size_t(i);
        const float scale = scene::lodInstanceScale(t);
        const float pixels = scene::lodLeafPixels(lod, scale, scene::lodDistance(lod, t, view.eye), view.tanHalfFovY, view.viewportHeight);
        const uint32_t shading = std::min(scene::lodLevelIndex(lod, settings, pixels), LevelCache::kFarLevel - 1);
        shadingKey[i] = shading;
        instanceLeaves_[i] = level(shading).leaves;
        if (farTier && view.farTierFades[i] >= 1.f) {
            if (view.farLightCulled && view.farLightCulled[i]) {
                lightKey[i] = kNoLightDraw;
                farLightCulled_ += view.farLightCulled[i] == kFarCasterCulled ? 1u : 0u;
                continue;
            }
            for (uint32_t c = 0; c < std::max(cascades, 1u); ++c) lightKey[i] |= uint64_t(LevelCache::kFarLevel) << (8 * c);
            continue;
        }
        for (uint32_t c = 0; c < std::max(cascades, 1u); ++c) {
            const float texel = c < cascades ? info->cascades[c].texelSize : 0.f;
            uint32_t light = scene::lodLightLevelIndex(lod, settings, shading, scale, texel);
            if (c < cascades && coveredByFinerLayer(lod, t, *info, c)) light = coarsest;
            lightKey[i] |= uint64_t(std::min(light, LevelCache::kFarLevel - 1)) << (8 * c);
        }
    }
    std::vector<std::pair<uint32_t, uint32_t>> runs;
    const std::vector<uint32_t> byLight = groupBy(lightKey, &runs);
    for (const auto& [begin, end] : runs) {
        if (lightKey[byLight[begin]] == kNoLightDraw) continue;
        std::vector<FoliageDetail> details;
        for (uint32_t c = 0; c < std::max(cascades, 1u); ++c) {
            const scene::LodLevel& l = level(uint32_t(lightKey[byLight[begin]] >> (8 * c)) & 0xFFu);
            details.push_back(detailOf(l));
            lightLeaves_[c] += uint64_t(l.leaves) * (end - begin);
        }
        FoliageDraw draw;
        draw.mesh = mesh;
        draw.instanceCount = end - begin;
        const FoliageDetail& first = details.front();
        draw.indexCount = first.indexCount, draw.countWeightScale = first.countWeightScale, draw.leafGrowth = first.leafGrowth;
        lightDraws_.push_back(draw);
        lightDetails_.push_back(std::move(details));
        for (uint32_t k = begin; k < end; ++k)
            lightTransforms_.insert(lightTransforms_.end(), transforms + 12 * size_t(byLight[k]), transforms + 12 * size_t(byLight[k] + 1));
    }
    uint32_t next = 0;
    for (size_t g = 0; g < lightDraws_.size(); ++g) {
        lightDraws_[g].transforms = lightTransforms_.data() + 12 * size_t(next);
        lightDraws_[g].cascadeDetail = cascades > 0 ? lightDetails_[g].data() : nullptr;
        next += lightDraws_[g].instanceCount;
    }
    runs.clear();
    const std::vector<uint32_t> byShading = groupBy(shadingKey, &runs);
    shadingOrder_ = byShading;
    for (const auto& [begin, end] : runs) {
        const scene::LodLevel& l = level(uint32_t(shadingKey[byShading[begin]]));
        shadingGroups_.push_back({l, begin, end - begin});
        shadingLeaves_ += uint64_t(l.leaves) * (end - begin);
        for (uint32_t k = begin; k < end; ++k)
            shadingTransforms_.insert(shadingTransforms_.end(), transforms + 12 * size_t(byShading[k]),
                                      transforms + 12 * size_t(byShading[k] + 1));
    }
}

}  // namespace canopy::render
