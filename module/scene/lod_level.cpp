// The level of detail an instance draws (canopy/lod.h, docs/lod.md): from its projected leaf size,
// quantised so that instances share levels, and the growth and count weight that make the kept
// leaves stand in for the dropped ones.
#include <canopy/lod.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace canopy::scene {

namespace {

bool finiteNonNegative(float v) { return std::isfinite(v) && v >= 0.f; }

// The fraction of leaves level j keeps: 2^(-j / levelsPerOctave).
double levelFraction(const LodSettings& s, uint32_t level) { return std::exp2(-double(level) / double(s.levelsPerOctave)); }

// The coarsest level index allowed (the fraction (lowest / full)^2, or one leaf when lowest is 0).
uint32_t lowestLevel(const FoliageLod& lod, const LodSettings& s, double fullUnits, double lowestUnits) {
    if (lod.leafCount <= 1) return 0;
    const double floorFraction = lowestUnits > 0.0 ? std::max((lowestUnits / fullUnits) * (lowestUnits / fullUnits), 1.0 / lod.leafCount)
                                                   : 1.0 / lod.leafCount;
    return uint32_t(std::floor(-std::log2(floorFraction) * s.levelsPerOctave + 1e-9));
}

// The level for a leaf of `size` units against thresholds `full` / `lowest` in the same units:
// keep N (size / full)^2 leaves, rounded to the level above (more leaves), never below the lowest.
uint32_t levelFor(const FoliageLod& lod, const LodSettings& s, double size, double full, double lowest) {
    if (!(size < full) || lod.leafCount <= 1) return 0;  // NaN size: full detail
    const double fraction = std::max(size, 0.0) / full;
    const double wanted = fraction * fraction;
    const uint32_t coarsest = lowestLevel(lod, s, full, lowest);
    if (!(wanted > 0.0)) return coarsest;
    const double j = std::floor(-std::log2(wanted) * s.levelsPerOctave + 1e-9);
    return uint32_t(std::min(double(coarsest), std::max(0.0, j)));
}

}  // namespace

LodLevel lodLevel(const FoliageLod& lod, uint32_t leaves) {
    LodLevel level;
    const uint32_t n = lod.leafCount;
    if (n == 0 || lod.prefixIndices.size() != size_t(n) + 1) return level;
    const uint32_t k = std::clamp(leaves, 1u, n);
    level.leaves = k;
    level.indexCount = lod.prefixIndices[k];
    const double keptArea = lod.prefixArea[k], keptOpacity = lod.prefixOpacityArea[k];
    // x / x is exactly 1: full detail draws the leaves as given.
    double growth = keptArea > 0.0 ? std::sqrt(lod.prefixArea[n] / keptArea) : 1.0;
    growth = std::min(growth, double(kMaxLodGrowth));
    level.leafGrowth = float(growth);
    level.countWeightScale = keptOpacity > 0.0 ? float(lod.prefixOpacityArea[n] / (growth * growth * keptOpacity)) : 1.f;
    return level;
}

std::string lodSettingsError(const LodSettings& s) {
    char text[200];
    if (!(std::isfinite(s.fullDetailPixels) && s.fullDetailPixels > 0.f)) {
        std::snprintf(text, sizeof text, "LOD fullDetailPixels must be a finite number > 0");
    } else if (!finiteNonNegative(s.lowestDetailPixels)) {
        std::snprintf(text, sizeof text, "LOD lowestDetailPixels must be a finite number >= 0");
    } else if (s.lowestDetailPixels > s.fullDetailPixels) {
        std::snprintf(text, sizeof text,
                      "LOD thresholds are inverted: lowestDetailPixels %g is above fullDetailPixels %g (leaves are dropped "
                      "between full and lowest)",
                      double(s.lowestDetailPixels), double(s.fullDetailPixels));
    } else if (!finiteNonNegative(s.lightTexels)) {
        std::snprintf(text, sizeof text, "LOD lightTexels must be a finite number >= 0 (0: the light pass uses the shading level)");
    } else if (s.levelsPerOctave < 1 || s.levelsPerOctave > 64) {
        std::snprintf(text, sizeof text, "LOD levelsPerOctave %u is outside 1..64", s.levelsPerOctave);
    } else {
        return {};
    }
    return text;
}

float lodLeafPixels(const FoliageLod& lod, float instanceScale, float distance, float tanHalfFovY, float viewportHeight) {
    if (!(distance > 0.f)) return INFINITY;
    const double pixels = double(lod.leafSize) * double(instanceScale) * double(viewportHeight) /
                          (2.0 * double(distance) * double(tanHalfFovY));
    return std::isfinite(pixels) ? float(pixels) : INFINITY;
}

float lodInstanceScale(const float t[12]) {
    float largest = 0.f;
    for (int col = 0; col < 3; ++col)
        largest = std::max(largest, std::sqrt(t[col] * t[col] + t[4 + col] * t[4 + col] + t[8 + col] * t[8 + col]));
    return largest;
}

float lodDistance(const FoliageLod& lod, const float t[12], const glm::vec3& eye) {
    glm::dvec3 centre;
    for (int row = 0; row < 3; ++row)
        centre[row] = double(t[4 * row]) * lod.crownCentre.x + double(t[4 * row + 1]) * lod.crownCentre.y +
                      double(t[4 * row + 2]) * lod.crownCentre.z + double(t[4 * row + 3]);
    const double d = glm::length(centre - glm::dvec3(eye)) - double(lod.crownRadius) * double(lodInstanceScale(t));
    return d > 0.0 && std::isfinite(d) ? float(d) : (d > 0.0 ? INFINITY : 0.f);
}

uint32_t lodLevelIndex(const FoliageLod& lod, const LodSettings& s, float leafPixels) {
    return levelFor(lod, s, double(leafPixels), double(s.fullDetailPixels), double(s.lowestDetailPixels));
}

uint32_t lodLevelLeaves(const FoliageLod& lod, const LodSettings& s, uint32_t level) {
    if (level == 0 || lod.leafCount == 0) return lod.leafCount;
    const double k = std::ceil(double(lod.leafCount) * levelFraction(s, level) - 1e-9);
    return uint32_t(std::clamp(k, 1.0, double(lod.leafCount)));
}

uint32_t lodLightLevelIndex(const FoliageLod& lod, const LodSettings& s, uint32_t shadingLevel, float instanceScale,
                            float texelSize) {
    if (!(s.lightTexels > 0.f) || !(texelSize > 0.f)) return shadingLevel;
    // A full-detail leaf's edge in texels, against lightTexels; the same floor as shading's.
    const double texels = double(lod.leafSize) * double(instanceScale) / double(texelSize);
    const double lowest = double(s.lightTexels) * double(s.lowestDetailPixels) / double(s.fullDetailPixels);
    const uint32_t texelLevel = levelFor(lod, s, texels, double(s.lightTexels), lowest);
    return s.lightFollowsShading ? std::max(shadingLevel, texelLevel) : texelLevel;
}

}  // namespace canopy::scene
