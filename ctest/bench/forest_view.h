// The default forest view of the measurement tools (canopy_bench_forest, canopy_bench_lod): one tree
// asset planted on a square grid about the origin and a camera standing in the middle of it.
#pragma once

#include <canopy/canopy.h>

#include <cstdint>
#include <vector>

#include "instanced_scene.h"

namespace canopy::bench {

// `count` trees on a square grid `spacing` apart about the origin, nearest cells first (so every count
// holds the same trees near the camera and the forest grows outwards), random yaw and scale 0.8..1.2.
std::vector<reference::Transform34> plantForest(uint32_t count, float spacing, uint32_t seed);

// The fixed camera: in the middle of the forest (between four trees), eye height 1.7 m, looking
// diagonally, vertical fov 2 atan(0.5), 16:9; the cascades reach `shadowDistance`.
CascadeCamera forestCamera(float shadowDistance);

}  // namespace canopy::bench
