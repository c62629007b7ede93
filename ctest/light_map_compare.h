// Light maps against the reference ray caster, texel by texel (test_forest_light, test_lod_light):
// make an instanced pass, describe a frame, record it and read its layers back; compare one layer
// with the instanced reference scene.
#pragma once

#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <initializer_list>
#include <utility>
#include <vector>

#include "instanced_scene.h"
#include "leaf_fixtures.h"

namespace canopy::test {

// createInstancedLightPass with square layers (fails the current test on a refusal).
LightPassPtr makePass(Context* context, uint32_t size, uint32_t cascades, uint32_t maxInstances);

// A frame with the light travelling along `direction`, leaving the map ready for a copy (or `consumer`).
inline constexpr ImageState kTransferConsumer{VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT,
                                              VK_ACCESS_2_TRANSFER_READ_BIT};
LightPassFrame frameOf(glm::vec3 direction, const CascadeCamera* camera, const FoliageDraw* draws, uint32_t drawCount,
                       const ImageState& consumer = kTransferConsumer);

// Records the frame, submits, reads every layer back (RGBA floats per texel).
std::vector<std::vector<float>> renderFrame(LightPass* pass, const LightPassFrame& frame);
// Every layer of the pass's map as it is now (after a completed record).
std::vector<std::vector<float>> readLayers(const LightPass* pass);

// The host's side of host-buffer geometry: copies consecutive ranges of `staging` (from offset 0)
// into each (buffer, size), then the barrier canopy.h asks for before recordLightPassFrame reads them.
void copyToHostBuffers(VkCommandBuffer cmd, VkBuffer staging, std::initializer_list<std::pair<VkBuffer, VkDeviceSize>> targets);

// Distance from p to the segment ab.
double segmentDistance(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b);

struct CompareStats {
    uint32_t compared = 0, excluded = 0, nonEmpty = 0;
};

// One layer against the reference at every texel centre, through the cascade's matrix in double
// (LightCascade::worldToLightPrecise). `transparency` per leaf (empty: opaque; the expected count
// weight of a leaf is 1 - transparency). Excluded: centres within the rasteriser's vertex snap
// (2^-subPixelPrecisionBits texel) of a projected edge, widened by float rounding of light-clip
// coordinates of this magnitude. Fails the current test (gtest) on every mismatch.
CompareStats compareLayer(const reference::InstancedScene& scene, const std::vector<float>& transparency, const double matrix[16],
                          VkExtent2D extent, const std::vector<float>& texels);

}  // namespace canopy::test
