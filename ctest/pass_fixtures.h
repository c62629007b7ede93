// gtest-side helpers the bake and light-pass tests share (test_bake, test_stiff_bake, test_light_pass,
// test_stiff_light): a fixture holding a context on the test host, and creating, running and reading
// back a bake or a single-tree light pass, each failing the current test on any error.
// Header-only: canopy_test_support (leaf_fixtures.h) has no gtest.
#pragma once

#include <gtest/gtest.h>

#include <canopy/canopy.h>
#include <canopy/diagnostics.h>

#include <cstdint>
#include <vector>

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

inline LightPassPtr makeLightPass(Context* context, const LightPassDesc& desc) {
    return created<LightPassPtr>(context, desc, &createLightPass);
}

inline const ImageState kTransferConsumer{VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT,
                                          VK_ACCESS_2_TRANSFER_READ_BIT};

// Records the pass (consumer: transfer), submits, reads the map back as RGBA floats.
inline std::vector<float> renderMap(LightPass* pass) {
    host::VulkanHost* h = testHost();
    Result r = Result::VulkanError;
    EXPECT_EQ(h->submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPass(pass, cmd, kTransferConsumer); }), VK_SUCCESS);
    EXPECT_EQ(r, Result::Success) << resultString(r);
    const LightMapInfo info = lightMapInfo(pass);
    EXPECT_EQ(info.layout, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    return readLightMap(*h, info);
}

}  // namespace canopy::test
