// Foliage level of detail (docs/lod.md): a leaf order computed once per tree asset, and the level a
// draw uses, chosen per instance and per frame. Library canopy::scene (CPU only, GLM).
//
// The order ranks the leaves so that every prefix is a well-spread subset that follows the leaf
// density: the mesh's triangles are reordered once so that a prefix of the index buffer is a prefix
// of that order, and a level of k leaves is drawn as an index-range prefix (FoliageDraw::indexCount,
// no re-upload). The kept leaves stand in for the dropped ones:
//   * growth: each kept leaf is scaled about its centre by g = sqrt(A_all / A_kept) (the summed leaf
//     areas), so the crown keeps its total leaf area and hence, leaves being spread, its silhouette
//     coverage (FoliageDraw::leafGrowth in the light pass; the host's vertex shader for shading);
//   * count weight: in the light map's count channel each kept leaf's opacity is multiplied by
//     w = O_all / (g^2 O_kept), O = summed leaf area x opacity, so the opacity-weighted count
//     integrated over the map stays the full tree's (FoliageDraw::countWeightScale).
// At k = all leaves both are exactly 1 and the draw is the full mesh, bit for bit.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace canopy::scene {

// ---- the leaf order (module/scene/leaf_order.cpp) ----
// A permutation of 0..centres.size()-1: rank r holds the leaf kept r-th. Leaf dropping: leaves are
// paired with near neighbours (closest pairs first), one of each pair is dropped and the other
// stands for both, round after round down to one leaf; the order is the last survivor, then each
// round's dropped leaves (latest round first), each after the other in the rank order of its
// partner. Every prefix keeps about the same share of the leaves in every region (the density) and
// has no clumps (closest neighbours go first). Deterministic; O(N log N).
std::vector<uint32_t> spreadLeafOrder(const std::vector<glm::vec3>& leafCentres);

// What a tree asset's levels need, after its triangles were reordered (orderFoliageForLod).
struct FoliageLod {
    uint32_t leafCount = 0;
    std::vector<uint32_t> order;             // order[r]: 1-based leaf id kept r-th
    std::vector<uint32_t> prefixIndices;     // [k], k = 0..leafCount: indices of the first k leaves
    std::vector<double> prefixArea;          // [k]: their summed area (object units^2)
    std::vector<double> prefixOpacityArea;   // [k]: their summed area x opacity (1 - transparency)
    float leafSize = 0.f;                    // edge of a square of the mean leaf area (object units)
    float leafRadius = 0.f;                  // largest vertex distance from its leaf centre
    glm::vec3 crownCentre{0.f};              // bounding sphere of the leaves' vertices (object space)
    float crownRadius = 0.f;
};

// Reorders the triangles of `geometry` (foliage: triangles of leaf ids > 0; others move to the end,
// in their order) so that the leaves come in spreadLeafOrder of their centres (the mean of the
// vertices carrying the leaf id, as Canopy's leaf-centre stream), each leaf's triangles together in
// their original order, and returns the table. Vertices are not touched.
FoliageLod orderFoliageForLod(CanopyGeometry& geometry);

// The same reordering applied to another triangle list of the same leaves (e.g. the renderer's copy
// of the foliage, with its own vertex numbering): `vertexLeafIds` per vertex of that list, `order`
// from FoliageLod. Triangles of leaves not in `order` (id 0, unknown ids) go to the end.
void reorderTrianglesByLeafOrder(std::vector<uint32_t>& indices, const std::vector<uint32_t>& vertexLeafIds,
                                 const std::vector<uint32_t>& order);

// ---- levels (module/scene/lod_level.cpp) ----
// One level of a draw: the index prefix and the two factors above (both 1 at full detail).
struct LodLevel {
    uint32_t leaves = 0;          // k, 1..leafCount
    uint32_t indexCount = 0;      // FoliageDraw::indexCount (the mesh's whole count at full detail)
    float leafGrowth = 1.f;       // g = sqrt(A_all / A_kept), at most kMaxLodGrowth
    float countWeightScale = 1.f; // w = O_all / (g^2 O_kept) (1 when the kept leaves have no opacity)
};
inline constexpr float kMaxLodGrowth = 64.f;
LodLevel lodLevel(const FoliageLod& lod, uint32_t leaves);

// When leaves are dropped. A full-detail leaf projecting to fullDetailPixels or more (its edge, in
// pixels) keeps every leaf; below, the level keeps k = N (p / fullDetailPixels)^2 leaves, so a kept,
// grown leaf projects to about fullDetailPixels again (the crown keeps its look, made of fewer,
// larger leaves); at or below lowestDetailPixels the level stops falling (k = N (lowest / full)^2,
// at least 1: growth at most full / lowest). Leaf counts are quantised to N 2^(-j / levelsPerOctave)
// so that instances share levels (one draw per level).
// The light pass may use a level of its own per cascade, from the cascade's texel size: a full-detail
// leaf below lightTexels texels across loses leaves as a leaf below fullDetailPixels does in shading
// (0: the shading level in every cascade). lightFollowsShading: never finer than the shading level
// (the light pass is then always the cheaper of the two rules); false: the texel rule alone (the
// light map may keep leaves shading drops -- dropping them from the map is what costs light error,
// docs/lod.md).
struct LodSettings {
    float fullDetailPixels = 4.f;
    float lowestDetailPixels = 0.5f;
    float lightTexels = 0.f;
    bool lightFollowsShading = true;
    uint32_t levelsPerOctave = 4;
};
// "" when the settings are usable, else a sentence naming the bad field (NaN, infinite, negative,
// inverted thresholds: lowestDetailPixels above fullDetailPixels, levelsPerOctave outside 1..64).
std::string lodSettingsError(const LodSettings& settings);

// The projected edge of one full-detail leaf of an instance, in pixels: leafSize x scale x
// viewportHeight / (2 distance tanHalfFovY). distance <= 0 (the camera in the crown): +infinity.
float lodLeafPixels(const FoliageLod& lod, float instanceScale, float distance, float tanHalfFovY, float viewportHeight);
// The distance that matters for an instance: from the eye to its crown's bounding sphere (0 inside).
float lodDistance(const FoliageLod& lod, const float transform[12], const glm::vec3& eye);
// The largest column length of a 3x4 row-major transform (the instance's scale for lodLeafPixels).
float lodInstanceScale(const float transform[12]);

// Quantised levels: level j keeps lodLevelLeaves(j) leaves (j = 0 is every leaf).
uint32_t lodLevelIndex(const FoliageLod& lod, const LodSettings& settings, float leafPixels);
uint32_t lodLevelLeaves(const FoliageLod& lod, const LodSettings& settings, uint32_t level);
// The light pass's level in a cascade of `texelSize` (world units) for an instance of `instanceScale`
// drawn at shading level `shadingLevel` (LodSettings::lightTexels, lightFollowsShading).
uint32_t lodLightLevelIndex(const FoliageLod& lod, const LodSettings& settings, uint32_t shadingLevel, float instanceScale,
                            float texelSize);

}  // namespace canopy::scene
