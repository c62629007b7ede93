// glsl/canopy_lighting.glsl evaluated ON THE GPU (ctest/glsl/lighting_eval.comp) against analytic
// values computed here in double: Eq. 4, the transmittance model, Eq. 6, the receiver term, Eq. 2,
// the light-map fetch, every guarded case, monotonicity and finiteness.
#include <cstdint>

#include "lighting_eval_comp.h"

#include <glm/glm.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "test_host.h"

using namespace canopy;

namespace {

struct EvalCase {
    glm::vec4 a{0.f}, b{0.f}, c{0.f};
    glm::uvec4 op{0u};
};
static_assert(sizeof(EvalCase) == 64);

enum Op : uint32_t {
    kDepthFraction = 0,
    kReceiverFraction,
    kEq4,
    kTransmittance,
    kLeafTransmittance,
    kReceiverVisibility,
    kEq6,
    kEq2,
    kFetch,
    kIsEmpty
};

constexpr float kInf = std::numeric_limits<float>::infinity();
const float kNaN = std::numeric_limits<float>::quiet_NaN();

// A sample case: (Zn, Zf, count, Zx), inside flag, alpha.
EvalCase sampleCase(Op op, float zn, float zf, float count, float zx, float alpha, bool inside = true) {
    EvalCase e;
    e.a = {zn, zf, count, zx};
    e.b.x = alpha;
    e.op = {op, inside ? 1u : 0u, 0u, 0u};
    return e;
}
EvalCase argsCase(Op op, float x, float y, float z) {
    EvalCase e;
    e.a = {x, y, z, 0.f};
    e.op.x = op;
    return e;
}

// A 4x4 RGBA32F light map with known texels, its worldToLight and a compute pipeline that runs the
// cases. Raw Vulkan through the host's volk.
class GpuEvaluator {
public:
    static constexpr uint32_t kMapSize = 4;
    std::vector<float> mapTexels;  // RGBA per texel, row-major (y then x)
    glm::mat4 worldToLight{1.f};

    explicit GpuEvaluator(host::VulkanHost* h) : host_(h) {
        VkDevice device = h->device();
        // Texel (x, y): Zn = 0.1 + 0.01 x, Zf = 0.6 + 0.02 y, count = x + 4 y; texel (3, 3) empty.
        mapTexels.resize(kMapSize * kMapSize * 4);
        for (uint32_t y = 0; y < kMapSize; ++y)
            for (uint32_t x = 0; x < kMapSize; ++x) {
                float* t = &mapTexels[4 * (y * kMapSize + x)];
                if (x == 3 && y == 3) {
                    t[0] = 1.f, t[1] = 1.f, t[2] = 1.f, t[3] = 0.f;
                } else {
                    const float zn = 0.1f + 0.01f * float(x), zf = 0.6f + 0.02f * float(y);
                    t[0] = zn, t[1] = 1.f - zf, t[2] = zn, t[3] = float(x + 4 * y);
                }
            }
        // World x in [0, 8) spans the 4 texels (2 units each), world y in [0, 4) (1 unit each),
        // light depth z = 0.25 * world z + 0.5.
        worldToLight = glm::mat4(1.f);
        worldToLight[0][0] = 2.f / 8.f;
        worldToLight[1][1] = 2.f / 4.f;
        worldToLight[2][2] = 0.25f;
        worldToLight[3] = glm::vec4(-1.f, -1.f, 0.5f, 1.f);

        image_ = h->createImage(VK_FORMAT_R32G32B32A32_SFLOAT, {kMapSize, kMapSize},
                                VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
        host::HostBuffer staging = h->createBuffer(mapTexels.size() * 4, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
        std::memcpy(staging.mapped, mapTexels.data(), mapTexels.size() * 4);
        h->submitAndWait([&](VkCommandBuffer cmd) {
            barrier(cmd, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE,
                    VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
            VkBufferImageCopy region{};
            region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
            region.imageExtent = {kMapSize, kMapSize, 1};
            vkCmdCopyBufferToImage(cmd, staging.buffer, image_.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
            barrier(cmd, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                    VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                    VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
        });
        h->destroy(staging);

        VkSamplerCreateInfo si{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
        si.magFilter = si.minFilter = VK_FILTER_NEAREST;
        si.addressModeU = si.addressModeV = si.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
        vkCreateSampler(device, &si, nullptr, &sampler_);

        const VkDescriptorSetLayoutBinding bindings[] = {
            {0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr},
            {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr},
            {2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr},
        };
        VkDescriptorSetLayoutCreateInfo sli{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
        sli.bindingCount = 3;
        sli.pBindings = bindings;
        vkCreateDescriptorSetLayout(device, &sli, nullptr, &setLayout_);
        const VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2},
                                              {VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1}};
        VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
        pi.maxSets = 1;
        pi.poolSizeCount = 2;
        pi.pPoolSizes = sizes;
        vkCreateDescriptorPool(device, &pi, nullptr, &pool_);
        VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
        ai.descriptorPool = pool_;
        ai.descriptorSetCount = 1;
        ai.pSetLayouts = &setLayout_;
        vkAllocateDescriptorSets(device, &ai, &set_);

        const VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, 80};
        VkPipelineLayoutCreateInfo li{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
        li.setLayoutCount = 1;
        li.pSetLayouts = &setLayout_;
        li.pushConstantRangeCount = 1;
        li.pPushConstantRanges = &push;
        vkCreatePipelineLayout(device, &li, nullptr, &layout_);
        const std::vector<uint32_t> spirv(std::begin(lighting_eval_comp), std::end(lighting_eval_comp));
        VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
        mi.codeSize = spirv.size() * 4;
        mi.pCode = spirv.data();
        VkShaderModule module = VK_NULL_HANDLE;
        vkCreateShaderModule(device, &mi, nullptr, &module);
        VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
        ci.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
        ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
        ci.stage.module = module;
        ci.stage.pName = "main";
        ci.layout = layout_;
        vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &ci, nullptr, &pipeline_);
        vkDestroyShaderModule(device, module, nullptr);
    }

    ~GpuEvaluator() {
        VkDevice device = host_->device();
        vkDestroyPipeline(device, pipeline_, nullptr);
        vkDestroyPipelineLayout(device, layout_, nullptr);
        vkDestroyDescriptorPool(device, pool_, nullptr);
        vkDestroyDescriptorSetLayout(device, setLayout_, nullptr);
        vkDestroySampler(device, sampler_, nullptr);
        host_->destroy(image_);
    }

    // Runs the cases; returns 2 vec4 per case.
    std::vector<glm::vec4> run(const std::vector<EvalCase>& cases) {
        const VkDeviceSize inBytes = cases.size() * sizeof(EvalCase);
        const VkDeviceSize outBytes = cases.size() * 2 * sizeof(glm::vec4);
        host::HostBuffer in = host_->createBuffer(inBytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
        host::HostBuffer out = host_->createBuffer(outBytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
        std::memcpy(in.mapped, cases.data(), inBytes);
        const VkDescriptorBufferInfo inInfo{in.buffer, 0, VK_WHOLE_SIZE}, outInfo{out.buffer, 0, VK_WHOLE_SIZE};
        const VkDescriptorImageInfo mapInfo{sampler_, image_.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
        VkWriteDescriptorSet writes[3]{};
        for (uint32_t k = 0; k < 3; ++k) {
            writes[k].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
            writes[k].dstSet = set_;
            writes[k].dstBinding = k;
            writes[k].descriptorCount = 1;
            writes[k].descriptorType = k < 2 ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER : VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
        }
        writes[0].pBufferInfo = &inInfo;
        writes[1].pBufferInfo = &outInfo;
        writes[2].pImageInfo = &mapInfo;
        vkUpdateDescriptorSets(host_->device(), 3, writes, 0, nullptr);
        struct {
            glm::mat4 worldToLight;
            glm::uvec4 count;
        } push{worldToLight, glm::uvec4(uint32_t(cases.size()), 0, 0, 0)};
        host_->submitAndWait([&](VkCommandBuffer cmd) {
            vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
            vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set_, 0, nullptr);
            vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof push, &push);
            vkCmdDispatch(cmd, uint32_t((cases.size() + 63) / 64), 1, 1);
            VkMemoryBarrier2 mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
            mb.srcStageMask = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT;
            mb.srcAccessMask = VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT;
            mb.dstStageMask = VK_PIPELINE_STAGE_2_HOST_BIT;
            mb.dstAccessMask = VK_ACCESS_2_HOST_READ_BIT;
            VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
            dep.memoryBarrierCount = 1;
            dep.pMemoryBarriers = &mb;
            vkCmdPipelineBarrier2(cmd, &dep);
        });
        std::vector<glm::vec4> results(cases.size() * 2);
        std::memcpy(results.data(), out.mapped, outBytes);
        host_->destroy(in);
        host_->destroy(out);
        return results;
    }

private:
    void barrier(VkCommandBuffer cmd, VkImageLayout from, VkImageLayout to, VkPipelineStageFlags2 srcStage,
                 VkAccessFlags2 srcAccess, VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) {
        VkImageMemoryBarrier2 b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2};
        b.srcStageMask = srcStage;
        b.srcAccessMask = srcAccess;
        b.dstStageMask = dstStage;
        b.dstAccessMask = dstAccess;
        b.oldLayout = from;
        b.newLayout = to;
        b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
        b.image = image_.image;
        b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
        dep.imageMemoryBarrierCount = 1;
        dep.pImageMemoryBarriers = &b;
        vkCmdPipelineBarrier2(cmd, &dep);
    }

    host::VulkanHost* host_;
    host::HostImage image_{};
    VkSampler sampler_ = VK_NULL_HANDLE;
    VkDescriptorSetLayout setLayout_ = VK_NULL_HANDLE;
    VkDescriptorPool pool_ = VK_NULL_HANDLE;
    VkDescriptorSet set_ = VK_NULL_HANDLE;
    VkPipelineLayout layout_ = VK_NULL_HANDLE;
    VkPipeline pipeline_ = VK_NULL_HANDLE;
};

// One evaluator per test (the fixture below): Vulkan objects must be gone before the host's device.
GpuEvaluator* gEvaluator = nullptr;
GpuEvaluator& evaluator() { return *gEvaluator; }

class LightingMath : public ::testing::Test {
protected:
    void SetUp() override {
        if (test::testHost()) gEvaluator = new GpuEvaluator(test::testHost());
    }
    void TearDown() override {
        delete gEvaluator;
        gEvaluator = nullptr;
    }
};

// Analytic cases: the GPU's x result against an expected value computed in double.
struct Expect {
    EvalCase c;
    double expected;
    const char* what;
};

void checkAll(const std::vector<Expect>& expects, double relTol = 2e-6, double absTol = 2e-7) {
    std::vector<EvalCase> cases;
    for (const Expect& e : expects) cases.push_back(e.c);
    const std::vector<glm::vec4> r = evaluator().run(cases);
    for (size_t i = 0; i < expects.size(); ++i) {
        const double got = r[2 * i].x;
        EXPECT_TRUE(std::isfinite(got)) << expects[i].what << ": not finite";
        EXPECT_NEAR(got, expects[i].expected, absTol + relTol * std::abs(expects[i].expected)) << expects[i].what;
    }
}

// Transmittance written the direct way, in double, for the cases where it is well defined.
double transmittanceRef(double weighted, double alpha, double f) { return std::pow(alpha, weighted / (1.0 - alpha) * f); }

}  // namespace

TEST_F(LightingMath, DepthFractionAndGuards) {
    CANOPY_REQUIRE_DEVICE();
    checkAll({
        {argsCase(kDepthFraction, 0.5f, 0.2f, 0.8f), 0.5, "middle"},
        {argsCase(kDepthFraction, 0.35f, 0.2f, 0.8f), 0.25, "quarter"},
        {argsCase(kDepthFraction, 0.1f, 0.2f, 0.8f), 0.0, "in front of Zn clamps to 0"},
        {argsCase(kDepthFraction, 0.9f, 0.2f, 0.8f), 1.0, "behind Zf clamps to 1"},
        {argsCase(kDepthFraction, 0.4f, 0.4f, 0.4f), 0.0, "Zf == Zn (one layer) gives 0"},
        {argsCase(kDepthFraction, 0.5f, 1.0f, 0.0f), 0.0, "empty texel (Zn > Zf) gives 0"},
        {argsCase(kDepthFraction, kNaN, 0.2f, 0.8f), 0.0, "NaN depth gives 0"},
        {argsCase(kDepthFraction, 0.5f, 0.5f, 0.5f + 1e-7f), 0.0, "Zx == Zn with a hair-thin range"},
        {argsCase(kReceiverFraction, 0.9f, 0.2f, 0.8f), 1.0, "receiver behind the foliage"},
        {argsCase(kReceiverFraction, 0.8f, 0.2f, 0.8f), 1.0, "receiver at Zf"},
        {argsCase(kReceiverFraction, 0.1f, 0.2f, 0.8f), 0.0, "receiver in front"},
        {argsCase(kReceiverFraction, 0.65f, 0.2f, 0.8f), 0.75, "receiver inside the crown"},
        {argsCase(kReceiverFraction, 0.5f, 0.4f, 0.4f), 1.0, "receiver behind a single layer"},
        {argsCase(kReceiverFraction, 0.3f, 0.4f, 0.4f), 0.0, "receiver in front of a single layer"},
    });
}

TEST_F(LightingMath, Eq4AsThePaperWritesIt) {
    CANOPY_REQUIRE_DEVICE();
    checkAll({
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.3f, 0.5f), 0.5 * 4 * (1 - 0.25), "alpha Nc (1 - f)"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.2f, 0.5f), 0.5 * 4, "front leaf: f = 0"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.6f, 0.5f), 0.0, "back leaf: f = 1"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.9f, 0.5f), 0.0, "beyond Zf clamps"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.0f, 0.5f), 2.0, "before Zn clamps"},
        {sampleCase(kEq4, 0.4f, 0.4f, 1.f, 0.4f, 0.25f), 0.25, "Zf == Zn: fraction 0"},
        {sampleCase(kEq4, 1.f, 0.f, 0.f, 0.5f, 0.5f), 1.0, "empty texel: unshadowed"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.3f, 0.5f, false), 1.0, "outside the map: unshadowed"},
        {sampleCase(kEq4, 0.2f, 0.6f, 4.f, 0.3f, 0.0f), 0.0, "alpha 0"},
        {sampleCase(kEq4, 0.2f, 0.6f, 3.f, 0.5f, 1.0f), 3.0 * 0.25, "alpha 1"},
    });
}

TEST_F(LightingMath, TransmittanceModel) {
    CANOPY_REQUIRE_DEVICE();
    const double logE6 = std::log(1e-6) / (1.0 - 1e-6);
    checkAll({
        {argsCase(kTransmittance, 1.5f, 0.5f, 0.5f), transmittanceRef(1.5, 0.5, 0.5), "3 leaves of 0.5, half in front"},
        {argsCase(kTransmittance, 1.5f, 0.5f, 1.0f), 0.125, "3 leaves of 0.5 all in front"},
        {argsCase(kTransmittance, 0.8f, 0.2f, 0.25f), transmittanceRef(0.8, 0.2, 0.25), "1 leaf of 0.2, quarter"},
        {argsCase(kTransmittance, 2.7f, 0.1f, 0.6f), transmittanceRef(2.7, 0.1, 0.6), "3 leaves of 0.1"},
        {argsCase(kTransmittance, 0.05f, 0.995f, 0.7f), transmittanceRef(0.05, 0.995, 0.7), "series branch alpha 0.995"},
        {argsCase(kTransmittance, 0.5f, 0.9f, 1.0f), transmittanceRef(0.5, 0.9, 1.0), "log branch alpha 0.9"},
        {argsCase(kTransmittance, 0.f, 0.5f, 1.0f), 1.0, "no leaves"},
        {argsCase(kTransmittance, 5.f, 0.5f, 0.0f), 1.0, "front leaf (f = 0)"},
        {argsCase(kTransmittance, 2.f, 0.0f, 0.5f), std::exp(1.0 * logE6), "opaque, one leaf in front: ~1e-6"},
        {argsCase(kTransmittance, 100.f, 0.0f, 1.0f), 0.0, "opaque, 100 in front: 0"},
        {argsCase(kTransmittance, 0.f, 1.0f, 1.0f), 1.0, "alpha 1, W 0 (0/0): T = 1"},
        {argsCase(kTransmittance, 2.f, 1.0f, 0.5f), std::exp(-1.0), "alpha 1 limit: exp(-W f)"},
        {argsCase(kTransmittance, 1e30f, 0.5f, 0.5f), 0.0, "huge count: underflows to 0"},
        {argsCase(kTransmittance, kInf, 0.5f, 0.5f), 0.0, "infinite count"},
        {argsCase(kTransmittance, kInf, 0.5f, 0.0f), 1.0, "infinite count, f 0"},
        {argsCase(kTransmittance, kNaN, 0.5f, 0.5f), 1.0, "NaN count"},
        {argsCase(kTransmittance, -1.f, 0.5f, 0.5f), 1.0, "negative count"},
        {argsCase(kTransmittance, 1.5f, 0.5f, 7.0f), 0.125, "fraction above 1 clamps"},
        {argsCase(kTransmittance, 1.5f, -0.5f, 0.5f), std::exp(1.5 * 0.5 * logE6), "alpha below 0 clamps to 1e-6"},
        // Through the sample: f from the map.
        {sampleCase(kLeafTransmittance, 0.2f, 0.6f, 1.5f, 0.4f, 0.5f), transmittanceRef(1.5, 0.5, 0.5), "leaf mid crown"},
        {sampleCase(kLeafTransmittance, 0.2f, 0.6f, 1.5f, 0.2f, 0.5f), 1.0, "front leaf lit"},
        {sampleCase(kLeafTransmittance, 0.4f, 0.4f, 1.0f, 0.4f, 0.0f), 1.0, "single leaf on the texel: lit"},
        {sampleCase(kLeafTransmittance, 1.f, 0.f, 0.f, 0.4f, 0.5f), 1.0, "empty texel"},
        {sampleCase(kLeafTransmittance, 0.2f, 0.6f, 1.5f, 0.4f, 0.5f, false), 1.0, "outside the map"},
    });
}

TEST_F(LightingMath, ReceiverTerm) {
    CANOPY_REQUIRE_DEVICE();
    checkAll({
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 1.5f, 0.9f, 0.5f), 0.125, "ground behind: all W counts"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 1.5f, 0.4f, 0.5f), transmittanceRef(1.5, 0.5, 0.5), "trunk inside"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 1.5f, 0.1f, 0.5f), 1.0, "in front of the crown"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 1.5f, 0.2f, 0.5f), 1.0, "at Zn"},
        {sampleCase(kReceiverVisibility, 0.4f, 0.4f, 0.7f, 0.8f, 0.3f), 0.3, "behind one leaf of alpha 0.3"},
        {sampleCase(kReceiverVisibility, 1.f, 0.f, 0.f, 0.9f, 0.5f), 1.0, "empty texel"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 1.5f, 0.9f, 0.5f, false), 1.0, "outside the map"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 50.f, 0.9f, 0.0f), 0.0, "opaque crown: black"},
        {sampleCase(kReceiverVisibility, 0.2f, 0.6f, 0.f, 0.9f, 1.0f), 1.0, "fully transparent crown"},
        {sampleCase(kIsEmpty, 1.f, 0.f, 0.f, 0.5f, 0.f), 1.0, "isEmpty: cleared texel"},
        {sampleCase(kIsEmpty, 0.3f, 0.3f, 1.f, 0.5f, 0.f), 0.0, "isEmpty: one leaf"},
        {sampleCase(kIsEmpty, 0.3f, 0.3f, 0.f, 0.5f, 0.f), 0.0, "isEmpty: one fully transparent leaf still has depth"},
    });
}

TEST_F(LightingMath, Eq6AndEq2) {
    CANOPY_REQUIRE_DEVICE();
    auto eq6 = [](float L, glm::vec3 n, glm::vec3 w, float si, float so) {
        EvalCase e;
        e.a = {L, si, so, 0.f};
        e.b = glm::vec4(n, 0.f);
        e.c = glm::vec4(w, 0.f);
        e.op.x = kEq6;
        return e;
    };
    const glm::vec3 up(0, 0, 1), down(0, 0, -1), toLight(0.f, 0.6f, 0.8f);
    const double tr = std::exp(-0.5) * std::exp(-0.25);
    std::vector<Expect> expects = {
        {eq6(0.7f, up, toLight, 0.5f, 0.25f), (1 + tr) * 0.7 * 0.8, "lit side"},
        {eq6(0.7f, down, toLight, 0.5f, 0.25f), tr * 0.7 * 0.8, "side away: transmitted only"},
        {eq6(0.7f, glm::vec3(1, 0, 0), glm::vec3(0, 1, 0), 0.5f, 0.25f), 0.0, "grazing"},
        {eq6(1.0f, up, toLight, 1e30f, 0.f), 0.8, "huge thickness: lit side = L N.w'"},
        {eq6(1.0f, down, toLight, 1e30f, 0.f), 0.0, "huge thickness: nothing through"},
        {eq6(1.0f, up, toLight, -3.f, -3.f), 2 * 0.8, "negative distances clamp to 0"},
        {eq6(0.0f, up, toLight, 0.5f, 0.25f), 0.0, "no light"},
        {eq6(-1.0f, up, toLight, 0.5f, 0.25f), 0.0, "negative light clamps"},
    };
    checkAll(expects);

    EvalCase front, back;
    front.a = {0.1f, 0.2f, 0.3f, 0.5f};
    front.b = {0.4f, 0.5f, 0.6f, 0.f};
    front.c = {1.f, 0.5f, 0.25f, 0.f};
    front.op = {kEq2, 1u, 0u, 0u};
    back = front;
    back.op.y = 0u;
    const std::vector<glm::vec4> r = evaluator().run({front, back});
    EXPECT_NEAR(r[0].x, 0.1 + 0.5, 1e-6);
    EXPECT_NEAR(r[0].y, 0.2 + 0.25, 1e-6);
    EXPECT_NEAR(r[0].z, 0.3 + 0.125, 1e-6);
    EXPECT_NEAR(r[2].x, 0.4 + 0.5, 1e-6);
    EXPECT_NEAR(r[2].y, 0.5 + 0.25, 1e-6);
    EXPECT_NEAR(r[2].z, 0.6 + 0.125, 1e-6);
}

TEST_F(LightingMath, FetchReadsTheTexelUnderTheFragment) {
    CANOPY_REQUIRE_DEVICE();
    GpuEvaluator& ev = evaluator();
    std::vector<EvalCase> cases;
    struct Where {
        glm::vec3 world;
        int tx, ty;  // expected texel, -1 = outside
    };
    std::vector<Where> where;
    for (int ty = 0; ty < 4; ++ty)
        for (int tx = 0; tx < 4; ++tx)
            for (float du : {0.05f, 0.5f, 0.95f})  // anywhere inside the texel's area
                where.push_back({glm::vec3(2.f * (float(tx) + du), float(ty) + 1.f - du, 0.4f * float(tx) - 0.3f), tx, ty});
    where.push_back({glm::vec3(-0.1f, 1.5f, 0.f), -1, -1});
    where.push_back({glm::vec3(8.1f, 1.5f, 0.f), -1, -1});
    where.push_back({glm::vec3(3.f, -0.2f, 0.f), -1, -1});
    where.push_back({glm::vec3(3.f, 4.2f, 0.f), -1, -1});
    for (const Where& w : where) {
        EvalCase e;
        e.a = glm::vec4(w.world, 0.f);
        e.op.x = kFetch;
        cases.push_back(e);
    }
    const std::vector<glm::vec4> r = ev.run(cases);
    for (size_t i = 0; i < where.size(); ++i) {
        const Where& w = where[i];
        const glm::vec4 got = r[2 * i];
        const double zx = 0.25 * double(w.world.z) + 0.5;
        EXPECT_NEAR(got.w, zx, 1e-6) << "Zx " << i;
        if (w.tx < 0) {
            EXPECT_EQ(r[2 * i + 1].x, 0.f) << "outside flag " << i;
            EXPECT_EQ(r[2 * i + 1].y, 1.f) << "outside counts as empty " << i;
            continue;
        }
        const float* t = &ev.mapTexels[4 * (w.ty * 4 + w.tx)];
        EXPECT_EQ(r[2 * i + 1].x, 1.f) << "inside flag " << i;
        EXPECT_EQ(got.x, t[0]) << "Zn at texel " << w.tx << "," << w.ty;
        EXPECT_NEAR(got.y, 1.0 - double(t[1]), 1e-7) << "Zf at texel " << w.tx << "," << w.ty;
        EXPECT_EQ(got.z, t[3]) << "count at texel " << w.tx << "," << w.ty;
        EXPECT_EQ(r[2 * i + 1].y, (w.tx == 3 && w.ty == 3) ? 1.f : 0.f) << "empty flag " << i;
    }
}

// One more leaf in front never brightens; a deeper fragment is never brighter; everything finite.
TEST_F(LightingMath, MonotoneAndFinite) {
    CANOPY_REQUIRE_DEVICE();
    const float alphas[] = {0.f, 1e-7f, 0.1f, 0.5f, 0.9f, 0.99f, 0.999f, 0.99999f, 1.f};
    constexpr int kLeaves = 60, kDepths = 41;
    std::vector<EvalCase> byLeaves, byDepth, byDepthReceiver, byDepthEq4;
    for (float alpha : alphas) {
        // The map holds W = n (1 - alpha) for n identical leaves; the fragment sits at depth 0.7 of the crown.
        for (int n = 0; n <= kLeaves; ++n)
            byLeaves.push_back(sampleCase(kLeafTransmittance, 0.1f, 0.9f, float(n) * (1.f - alpha), 0.66f, alpha));
        for (int k = 0; k < kDepths; ++k) {
            const float zx = float(k) / float(kDepths - 1);
            byDepth.push_back(sampleCase(kLeafTransmittance, 0.1f, 0.9f, 12.f * (1.f - alpha) + 0.5f, zx, alpha));
            byDepthReceiver.push_back(sampleCase(kReceiverVisibility, 0.1f, 0.9f, 12.f * (1.f - alpha) + 0.5f, zx, alpha));
            byDepthEq4.push_back(sampleCase(kEq4, 0.1f, 0.9f, 12.f, zx, alpha));
        }
    }
    auto check = [&](const std::vector<EvalCase>& cases, int run, const char* what) {
        const std::vector<glm::vec4> r = evaluator().run(cases);
        for (size_t i = 0; i < cases.size(); ++i) {
            const float v = r[2 * i].x;
            ASSERT_TRUE(std::isfinite(v)) << what << " case " << i;
            EXPECT_GE(v, 0.f) << what << " case " << i;
            if (i % run != 0) EXPECT_LE(v, r[2 * (i - 1)].x) << what << ": brighter at step " << i % run << " of run " << i / run;
        }
    };
    check(byLeaves, kLeaves + 1, "one more leaf in front");
    check(byDepth, kDepths, "deeper leaf");
    check(byDepthReceiver, kDepths, "deeper receiver");
    check(byDepthEq4, kDepths, "deeper leaf, Eq. 4");

    // Transmittance stays in [0, 1] and finite over a grid that includes every edge value.
    std::vector<EvalCase> grid;
    for (float w : {0.f, 1e-30f, 1e-3f, 0.5f, 1.f, 7.f, 1e4f, 16777216.f, 1e30f, kInf, kNaN})
        for (float a : {-1.f, 0.f, 1e-6f, 0.3f, 0.999f, 1.f, 2.f, kNaN})
            for (float f : {0.f, 0.5f, 1.f, kNaN}) grid.push_back(argsCase(kTransmittance, w, a, f));
    const std::vector<glm::vec4> r = evaluator().run(grid);
    for (size_t i = 0; i < grid.size(); ++i) {
        EXPECT_TRUE(std::isfinite(r[2 * i].x)) << "transmittance W=" << grid[i].a.x << " alpha=" << grid[i].a.y
                                               << " f=" << grid[i].a.z;
        EXPECT_GE(r[2 * i].x, 0.f);
        EXPECT_LE(r[2 * i].x, 1.f);
    }
}
