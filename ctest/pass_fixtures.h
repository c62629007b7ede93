// gtest-side helpers the bake and light-pass tests share (test_bake, test_stiff_bake, test_light_pass,
// test_stiff_light; the instanced ones test_forest_light, test_lod_light, test_local_lights, test_wind):
// a fixture holding a context on the test host, and creating, running and reading back a bake, a
// single-tree light pass or an instanced one with its meshes, draws and frames, each failing the
// current test on any error.
// Header-only: canopy_test_support (leaf_fixtures.h) has no gtest.
#pragma once

#include <gtest/gtest.h>

#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/diagnostics.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <initializer_list>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "gpu_helpers.h"
#include "leaf_fixtures.h"
#include "test_host.h"

namespace canopy::test {

// Skips without a Vulkan device; otherwise `context` is a live context on the test host.
class ContextTest : public ::testing::Test {
protected:
    void SetUp() override {
        CANOPY_REQUIRE_DEVICE();
        context = makeContext();
        ASSERT_NE(context, nullptr);
    }
    ContextPtr context;
};

// `create(context, desc, &raw)` expected to succeed; the object in its owning handle (null on failure).
template <typename Ptr, typename Desc, typename Object>
Ptr created(Context* context, const Desc& desc, Result (*create)(Context*, const Desc&, Object**)) {
    Object* raw = nullptr;
    const Result r = create(context, desc, &raw);
    EXPECT_EQ(r, Result::Success) << resultString(r);
    return Ptr(raw);
}

inline BakePtr makeBake(Context* context, const BakeDesc& desc) { return created<BakePtr>(context, desc, &createBake); }

// Records the bake into a command buffer of the test host and waits for it.
inline void runBake(Bake* bake) {
    Result recorded = Result::VulkanError;
    const VkResult vr = testHost()->submitAndWait([&](VkCommandBuffer cmd) { recorded = recordBake(bake, cmd); });
    ASSERT_EQ(vr, VK_SUCCESS);
    ASSERT_EQ(recorded, Result::Success);
}

// The counts of the last run, [front, back] per leaf.
inline std::vector<uint32_t> readCounts(Bake* bake, uint32_t leafCount) {
    std::vector<uint32_t> counts(2 * size_t(leafCount));
    EXPECT_EQ(readBakeCounts(bake, counts.data(), counts.size()), Result::Success);
    return counts;
}

// The encoded ids of one cube face (faceSize^2, row-major), through recordBakeIdReadback.
inline std::vector<uint32_t> faceIds(Bake* bake, uint32_t face) {
    const uint32_t s = bakeFraming(bake).faceSize;
    Result recorded = Result::VulkanError;
    EXPECT_EQ(testHost()->submitAndWait([&](VkCommandBuffer cmd) { recorded = recordBakeIdReadback(bake, cmd, face); }),
              VK_SUCCESS);
    EXPECT_EQ(recorded, Result::Success);
    std::vector<uint32_t> ids(size_t(s) * s);
    EXPECT_EQ(readBakeIds(bake, ids.data(), ids.size()), Result::Success);
    return ids;
}

inline SingleTreePassPtr makeLightPass(Context* context, const LightPassDesc& desc) {
    return created<SingleTreePassPtr>(context, desc, &createLightPass);
}

inline const ImageState kTransferConsumer{VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT,
                                          VK_ACCESS_2_TRANSFER_READ_BIT};

// Records the pass (consumer: transfer), submits, reads the map back as RGBA floats.
inline std::vector<float> renderMap(SingleTreeLightPass* pass) {
    host::VulkanHost* h = testHost();
    Result r = Result::VulkanError;
    EXPECT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPass(pass, cmd, kTransferConsumer); }), VK_SUCCESS);
    EXPECT_EQ(r, Result::Success) << resultString(r);
    const LightMapInfo info = lightMapInfo(pass);
    EXPECT_EQ(info.layout, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    return readLightMap(*h, info);
}

// ---- instanced light passes and their foliage meshes ----

inline const ImageState kComputeSampledConsumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                                VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};

inline FoliageMeshPtr makeFoliageMesh(Context* context, const FoliageMeshDesc& desc) {
    return created<FoliageMeshPtr>(context, desc, &createFoliageMesh);
}
// A mesh of the leaves' arrays alone.
inline FoliageMeshPtr makeFoliageMesh(Context* context, const LeafMesh& leaves) {
    FoliageMeshDesc desc;
    desc.arrays = leaves.desc();
    return makeFoliageMesh(context, desc);
}

// The smallest valid host-buffer mesh: positions (RGB32F, stride 12) and six indices, both in `buffer`,
// bounds [-1, 1]^3. The refusal tests break one field of it at a time.
inline FoliageMeshDesc hostBufferMeshDesc(VkBuffer buffer) {
    FoliageMeshDesc desc;
    desc.source = GeometrySource::HostBuffers;
    desc.buffers.position = {buffer, 0, 12, VK_FORMAT_R32G32B32_SFLOAT};
    desc.buffers.indexBuffer = buffer;
    desc.buffers.indexCount = 6;
    for (int k = 0; k < 3; ++k) desc.buffers.boundsMin[k] = -1.f, desc.buffers.boundsMax[k] = 1.f;
    return desc;
}
// createFoliageMesh refuses `desc` (InvalidArgument), nulls the handle it was given, and a message names `needle`.
inline void expectMeshRefused(Context* context, const FoliageMeshDesc& desc, const char* needle) {
    clearCanopyMessages();
    FoliageMesh* out = reinterpret_cast<FoliageMesh*>(uintptr_t(8));
    EXPECT_EQ(createFoliageMesh(context, desc, &out), Result::InvalidArgument) << needle;
    EXPECT_EQ(out, nullptr);
    EXPECT_TRUE(canopyMessageContains(needle)) << "no message names '" << needle << "'";
}

inline LightPassPtr makeInstancedPass(Context* context, const InstancedLightPassDesc& desc) {
    return created<LightPassPtr>(context, desc, &createInstancedLightPass);
}
// Square layers of `size`, `cascades` cascades, room for `maxInstances` instances a frame.
inline LightPassPtr makeInstancedPass(Context* context, uint32_t size, uint32_t cascades, uint32_t maxInstances,
                                      LightMapEncoding encoding = InstancedLightPassDesc{}.encoding,
                                      LightMapFit fit = InstancedLightPassDesc{}.fit) {
    InstancedLightPassDesc desc;
    desc.width = desc.height = size;
    desc.cascadeCount = cascades;
    desc.maxInstances = maxInstances;
    desc.encoding = encoding;
    desc.fit = fit;
    return makeInstancedPass(context, desc);
}

// One draw of `mesh`, its instances' row-major 3x4 transforms in host memory.
inline FoliageDraw cpuDraw(const FoliageMesh* mesh, const std::vector<std::array<float, 12>>& transforms) {
    FoliageDraw draw;
    draw.mesh = mesh;
    draw.instanceCount = uint32_t(transforms.size());
    draw.transforms = transforms.empty() ? nullptr : transforms.front().data();
    return draw;
}

// One draw of `mesh` whose instance transforms the host holds in `transformBuffer`, records `stride`
// bytes apart; its world bounds empty (min 1e30, max -1e30), for includeInWorldBounds to grow.
inline FoliageDraw bufferDraw(const FoliageMesh* mesh, uint32_t instanceCount, VkBuffer transformBuffer,
                              uint32_t stride = FoliageDraw{}.transformStride) {
    FoliageDraw draw;
    draw.mesh = mesh;
    draw.instanceCount = instanceCount;
    draw.transformBuffer = transformBuffer;
    draw.transformStride = stride;
    for (int k = 0; k < 3; ++k) draw.worldBoundsMin[k] = 1e30f, draw.worldBoundsMax[k] = -1e30f;
    return draw;
}
// Grows the draw's world bounds to hold `p` with `margin` to spare on every side.
inline void includeInWorldBounds(FoliageDraw* draw, const glm::vec3& p, float margin) {
    for (int k = 0; k < 3; ++k) {
        draw->worldBoundsMin[k] = std::min(draw->worldBoundsMin[k], p[k] - margin);
        draw->worldBoundsMax[k] = std::max(draw->worldBoundsMax[k], p[k] + margin);
    }
}

// The host's side of host-buffer geometry: copies consecutive ranges of `staging` (from offset 0)
// into each (buffer, size), then the barrier canopy.h asks for before recordLightPassFrame reads them.
inline void copyToHostBuffers(VkCommandBuffer cmd, VkBuffer staging,
                              std::initializer_list<std::pair<VkBuffer, VkDeviceSize>> targets) {
    VkDeviceSize offset = 0;
    for (auto [buffer, size] : targets) {
        const VkBufferCopy copy{offset, 0, size};
        vkCmdCopyBuffer(cmd, staging, buffer, 1, &copy);
        offset += size;
    }
    host::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                        VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT | VK_PIPELINE_STAGE_2_INDEX_INPUT_BIT,
                        VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_2_INDEX_READ_BIT);
}

// A frame with the directional light travelling along `direction`, leaving the map ready for a copy
// (or `consumer`).
inline LightPassFrame directionalFrame(glm::vec3 direction, const CascadeCamera* camera, const FoliageDraw* draws, uint32_t drawCount,
                                       const ImageState& consumer = kTransferConsumer) {
    LightPassFrame frame;
    for (int k = 0; k < 3; ++k) frame.light.direction[k] = direction[k];
    frame.camera = camera;
    frame.draws = draws;
    frame.drawCount = drawCount;
    frame.consumer = consumer;
    return frame;
}

}  // namespace canopy::test
