// canopy_bench_light: Canopy's light pass (min/max/count into one RGBA32F target, blend MIN/ADD,
// no depth buffer) against a plain depth-only shadow pass written here on the host side: D32
// attachment only, depth test LESS + write, the same 32-byte vertex stream, the same alpha test
// (discard) when the foliage has masks, the same map size, foliage and light matrix
// (lightMapInfo().worldToLight). Both are timed with GPU timestamps around their raster pass,
// interleaved (order alternating every repetition), median of --reps repetitions, in one process;
// the ratio is the median of the per-repetition ratios (bench::medianOfPairedRatios).
//
// --variants adds host-side variants of the light pass that isolate what it costs (another target
// format, no blending, position-only input, a depth pass without early-z rejection) and the
// fragment counts of both passes from occlusion queries.
//
// Output lines (the smoke test checks their form):
//   device: <name>
//   tree leaves=<n> triangles=<n> map=<n> light_pass_ms=<x> depth_pass_ms=<x> light_pass_vs_depth_pass: <r>
//   light_pass_memory leaves=<n> map=<n> bytes=<n>      (queryLightPassMemory total, for `canopy report`)
//   variant leaves=<n> map=<n> name=<name> ms=<x> vs_depth_pass=<r>
//   fragments leaves=<n> map=<n> rasterised=<n> depth_pass_passed=<n> ratio=<r>
// With --growth instead:
//   growth_time leaves=<n> map=<n> light_pass_ms=<x>           (median over the repetitions)
//   growth leaves=<n> to=<m> map=<n> ratio=<r>                 (median of per-repetition time(m)/time(n))
#include <canopy/canopy.h>
#include <canopy/canopy_layouts.h>

#include <glm/gtc/type_ptr.hpp>

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench_colour_frag.h"
#include "bench_common.h"
#include "gpu_helpers.h"
#include "pipeline_builder.h"
#include "bench_depth_frag.h"
#include "bench_position_vert.h"
#include "bench_raster_vert.h"

using namespace canopy;

namespace {

constexpr const char* kUsage =
    "usage: canopy_bench_light [--leaves 0,40000] [--sizes 1024,2048] [--reps 7] [--warmup 2]\n"
    "                          [--light x,y,z] [--masks] [--variants] [--init auto|clear|draw] [--growth]\n"
    "                          [--encodings rgba32f,rgba16f,unorm16,stencil,stencil16] [--fit bounds|foliage]\n"
    "  --leaves   leaf counts of the procedural default tree (0 = its default count)\n"
    "  --sizes    light map sizes (square), 8..4096\n"
    "  --reps     timed repetitions per pass (>= 1; the median is printed)\n"
    "  --masks    give every leaf a synthetic elliptic alpha mask (both passes alpha-test)\n"
    "  --variants also time host-side variants of the light pass and count fragments\n"
    "  --init     auto|clear|draw: how Canopy's pass starts the map empty (LightPassDesc::init)\n"
    "  --encodings  Canopy's pass in each light-map encoding (LightPassDesc::encoding), interleaved;\n"
    "             prints an encoding line per encoding with its ratio to the depth pass and to the first\n"
    "  --fit      LightPassDesc::fit of Canopy's pass (the depth pass uses the same matrix)\n"
    "  --growth   time only Canopy's pass for every --leaves count at the first --sizes, all counts\n"
    "             interleaved in each repetition (order rotating), and print the paired ratio of\n"
    "             consecutive counts\n";

struct Options {
    std::vector<uint32_t> leaves{0, 40000};  // 0 = the default tree's count
    std::vector<uint32_t> sizes{1024, 2048};
    uint32_t reps = 7;
    uint32_t warmup = 2;
    bool variants = false;
    bool masks = false;
    bool growth = false;
    LightMapInit init = LightMapInit::Auto;  // how Canopy's pass starts the map empty (--init)
    // Canopy's pass in each of these encodings (--encodings), timed side by side; the first one
    // gives the light_pass_vs_depth_pass line.
    std::vector<LightMapEncoding> encodings{LightMapEncoding::Rgba32f};
    LightMapFit fit = LightPassDesc{}.fit;  // the library's default
    float light[3] = {bench::kDefaultLight[0], bench::kDefaultLight[1], bench::kDefaultLight[2]};
};

bool parseArgs(int argc, char** argv, Options* o) {
    bench::ArgCursor args(argc, argv, kUsage);
    std::string v;
    while (args.next()) {
        const std::string& a = args.arg();
        if (a == "--leaves") {
            if (!args.value(&v) || !bench::parseList(v, "--leaves", &o->leaves)) return false;
        } else if (a == "--sizes") {
            if (!args.value(&v) || !bench::parseList(v, "--sizes", &o->sizes)) return false;
            for (uint32_t s : o->sizes)
                if (s < 8 || s > 4096) {
                    std::fprintf(stderr, "error: --sizes: %u is outside 8..4096\n", s);
                    return false;
                }
        } else if (a == "--reps") {
            if (!args.value(&v) || !bench::parseUint(v, "--reps", &o->reps)) return false;
            if (o->reps < 1 || o->reps > 1000) {
                std::fprintf(stderr, "error: --reps: %u is outside 1..1000\n", o->reps);
                return false;
            }
        } else if (a == "--warmup") {
            if (!args.value(&v) || !bench::parseUint(v, "--warmup", &o->warmup)) return false;
        } else if (a == "--light") {
            if (!args.value(&v) || !bench::parseVec3(v, "--light", o->light)) return false;
        } else if (a == "--masks") {
            o->masks = true;
        } else if (a == "--variants") {
            o->variants = true;
        } else if (a == "--growth") {
            o->growth = true;
        } else if (a == "--encodings") {
            if (!args.value(&v)) return false;
            o->encodings.clear();
            std::string list = v;
            size_t begin = 0;
            while (begin <= list.size()) {
                const size_t end = std::min(list.find(',', begin), list.size());
                LightMapEncoding encoding = LightMapEncoding::Rgba32f;
                if (!bench::parseEncoding(list.substr(begin, end - begin), "--encodings", &encoding)) return false;
                o->encodings.push_back(encoding);
                begin = end + 1;
            }
        } else if (a == "--fit") {
            if (!args.value(&v) || !bench::parseFit(v, "--fit", &o->fit)) return false;
        } else if (a == "--init") {
            if (!args.value(&v)) return false;
            const std::string mode = v;
            if (mode == "auto") o->init = LightMapInit::Auto;
            else if (mode == "clear") o->init = LightMapInit::LoadOpClear;
            else if (mode == "draw") o->init = LightMapInit::Draw;
            else {
                std::fprintf(stderr, "error: --init: '%s' is not auto, clear or draw\n", v.c_str());
                return false;
            }
        } else {
            std::fprintf(stderr, "error: unknown argument '%s' (see --help)\n", a.c_str());
            return false;
        }
    }
    return true;
}

// One host-side raster configuration.
struct RasterConfig {
    const char* name;
    VkFormat colour = VK_FORMAT_UNDEFINED;   // none when UNDEFINED
    bool blend = true;                       // MIN on colour, ADD on alpha (Canopy's ops)
    VkFormat depth = VK_FORMAT_UNDEFINED;    // none when UNDEFINED
    VkCompareOp depthCompare = VK_COMPARE_OP_LESS;
    bool positionOnly = false;               // vertex input: position alone
    bool colourShader = true;                // false: depth-only (no fragment stage without masks)
    VkColorComponentFlags writeMask = 0;     // 0 = every channel of the format
    VkFormat countFormat = VK_FORMAT_UNDEFINED;  // a second target, blend ADD (the count split off)
};

const RasterConfig kDepthPass{"depth_pass", VK_FORMAT_UNDEFINED, false, VK_FORMAT_D32_SFLOAT, VK_COMPARE_OP_LESS,
                              /*positionOnly*/ true, /*colourShader*/ false};
const RasterConfig kVariants[] = {
    {"replica_rgba32f_min_add", VK_FORMAT_R32G32B32A32_SFLOAT, true},
    {"rgba32f_no_blend", VK_FORMAT_R32G32B32A32_SFLOAT, false},
    {"rgba16f_min_add", VK_FORMAT_R16G16B16A16_SFLOAT, true},
    {"r32f_min", VK_FORMAT_R32_SFLOAT, true},
    {"rgba32f_min_add_position_only", VK_FORMAT_R32G32B32A32_SFLOAT, true, VK_FORMAT_UNDEFINED, VK_COMPARE_OP_LESS, true},
    {"depth_always_no_early_z", VK_FORMAT_UNDEFINED, false, VK_FORMAT_D32_SFLOAT, VK_COMPARE_OP_ALWAYS, true, false},
    {"rgba32f_min_add_write_rga", VK_FORMAT_R32G32B32A32_SFLOAT, true, VK_FORMAT_UNDEFINED, VK_COMPARE_OP_LESS, false, true,
     VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_A_BIT},
    {"rg32f_min", VK_FORMAT_R32G32_SFLOAT, true},
    // A split count target (RG32F MIN + R32F ADD) needs independentBlend, which the host does not
    // enable: set countFormat on a variant only where it does.
};

// Everything the host-side passes need: vertex/index buffers, mask array, pipelines, targets.
class HostPasses {
public:
    HostPasses(host::VulkanHost& h, const bench::Foliage& foliage, bool masks) : host_(h), masks_(masks) {
        const std::vector<bench::PackedVertex> vertices = bench::packVertices(foliage.geometry);
        vertexBuffer_ = h.createBuffer(vertices.size() * sizeof vertices[0], VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, true);
        std::memcpy(vertexBuffer_.mapped, vertices.data(), vertices.size() * sizeof vertices[0]);
        const auto& indices = foliage.geometry.indices;
        indexBuffer_ = h.createBuffer(indices.size() * 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT, true);
        std::memcpy(indexBuffer_.mapped, indices.data(), indices.size() * 4);
        indexCount_ = uint32_t(indices.size());
        createMaskArray(foliage.geometry);
        createLayout();
        VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
        qi.queryCount = 2;
        vkCreateQueryPool(h.device(), &qi, nullptr, &timestamps_);
        qi.queryType = VK_QUERY_TYPE_OCCLUSION;
        qi.queryCount = 1;
        vkCreateQueryPool(h.device(), &qi, nullptr, &occlusion_);
    }
    ~HostPasses() {
        VkDevice d = host_.device();
        for (auto& [config, pipeline] : pipelines_) vkDestroyPipeline(d, pipeline, nullptr);
        destroyTargets();
        vkDestroyQueryPool(d, timestamps_, nullptr);
        vkDestroyQueryPool(d, occlusion_, nullptr);
        test::destroy(d, set_);
        vkDestroySampler(d, maskSampler_, nullptr);
        vkDestroyImageView(d, maskArrayView_, nullptr);
        host_.destroy(maskImage_);
        host_.destroy(vertexBuffer_);
        host_.destroy(indexBuffer_);
    }

    // New map size: targets are recreated on demand.
    void setMapSize(uint32_t size) {
        destroyTargets();
        size_ = size;
    }

    // Records and submits one raster pass of `config` with the light matrix; returns its GPU time
    // in ns (timestamps around the rendering scope, as Canopy's pass has them), or -1 on failure.
    // With `fragments` non-null, an occlusion query around the draw counts the samples that pass.
    double run(const RasterConfig& config, const float worldToLight[16], float opacity, uint64_t* fragments = nullptr) {
        const VkPipeline pipeline = pipelineFor(config);
        if (!pipeline) return -1.0;
        host::HostImage* colour = config.colour ? target(config.colour, VK_IMAGE_ASPECT_COLOR_BIT) : nullptr;
        host::HostImage* depth = config.depth ? target(config.depth, VK_IMAGE_ASPECT_DEPTH_BIT) : nullptr;
        host::HostImage* count = config.countFormat ? target(config.countFormat, VK_IMAGE_ASPECT_COLOR_BIT) : nullptr;
        const VkExtent2D extent{size_, size_};
        const VkResult vr = host_.submitAndWait([&](VkCommandBuffer cmd) {
            vkCmdResetQueryPool(cmd, timestamps_, 0, 2);
            if (fragments) vkCmdResetQueryPool(cmd, occlusion_, 0, 1);
            // The contents are cleared: only the previous pass's attachment writes must be done.
            VkImageMemoryBarrier2 barriers[3]{};
            uint32_t barrierCount = 0;
            for (host::HostImage* c : {colour, count}) {
                if (!c) continue;
                VkImageMemoryBarrier2& b = barriers[barrierCount++];
                b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2;
                b.srcStageMask = b.dstStageMask = VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT;
                b.srcAccessMask = VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT;
                b.dstAccessMask = VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT;
                b.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
                b.newLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
                b.image = c->image;
                b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
            }
            if (depth) {
                VkImageMemoryBarrier2& b = barriers[barrierCount++];
                b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2;
                b.srcStageMask = b.dstStageMask =
                    VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
                b.srcAccessMask = VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
                b.dstAccessMask =
                    VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
                b.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
                b.newLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
                b.image = depth->image;
                b.subresourceRange = {VK_IMAGE_ASPECT_DEPTH_BIT, 0, 1, 0, 1};
            }
            VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
            dep.imageMemoryBarrierCount = barrierCount;
            dep.pImageMemoryBarriers = barriers;
            vkCmdPipelineBarrier2(cmd, &dep);
            vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timestamps_, 0);

            VkRenderingAttachmentInfo colourAttachments[2]{{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO},
                                                           {VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO}};
            VkRenderingAttachmentInfo depthAttachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
            VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
            rendering.renderArea = {{0, 0}, extent};
            rendering.layerCount = 1;
            if (colour) {
                for (uint32_t a = 0; a < (count ? 2u : 1u); ++a) {
                    colourAttachments[a].imageView = a == 0 ? colour->view : count->view;
                    colourAttachments[a].imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
                    colourAttachments[a].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
                    colourAttachments[a].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
                    colourAttachments[a].clearValue.color =
                        a == 0 ? VkClearColorValue{{1.f, 1.f, 1.f, 0.f}} : VkClearColorValue{{0.f, 0.f, 0.f, 0.f}};
                }
                rendering.colorAttachmentCount = count ? 2u : 1u;
                rendering.pColorAttachments = colourAttachments;
            }
            if (depth) {
                depthAttachment.imageView = depth->view;
                depthAttachment.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
                depthAttachment.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
                depthAttachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
                depthAttachment.clearValue.depthStencil = {1.f, 0};
                rendering.pDepthAttachment = &depthAttachment;
            }
            if (fragments) vkCmdBeginQuery(cmd, occlusion_, 0, 0);
            vkCmdBeginRendering(cmd, &rendering);
            const VkViewport viewport{0.f, 0.f, float(size_), float(size_), 0.f, 1.f};
            const VkRect2D scissor{{0, 0}, extent};
            vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline);
            vkCmdSetViewport(cmd, 0, 1, &viewport);
            vkCmdSetScissor(cmd, 0, 1, &scissor);
            vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, set_.layout, 0, 1, &set_.set, 0,
                                    nullptr);
            layout::LightPassPush push{};
            push.worldToLight = glm::make_mat4(worldToLight);
            push.maskCutoff = glm::vec4(0.5f, opacity, 0.f, 0.f);
            vkCmdPushConstants(cmd, set_.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                               sizeof push, &push);
            const VkDeviceSize offset = 0;
            vkCmdBindVertexBuffers(cmd, 0, 1, &vertexBuffer_.buffer, &offset);
            vkCmdBindIndexBuffer(cmd, indexBuffer_.buffer, 0, VK_INDEX_TYPE_UINT32);
            vkCmdDrawIndexed(cmd, indexCount_, 1, 0, 0, 0);
            vkCmdEndRendering(cmd);
            if (fragments) vkCmdEndQuery(cmd, occlusion_, 0);
            vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timestamps_, 1);
        });
        if (vr != VK_SUCCESS) return -1.0;
        uint64_t stamps[2] = {};
        if (vkGetQueryPoolResults(host_.device(), timestamps_, 0, 2, sizeof stamps, stamps, 8, VK_QUERY_RESULT_64_BIT) !=
            VK_SUCCESS)
            return -1.0;
        if (fragments &&
            vkGetQueryPoolResults(host_.device(), occlusion_, 0, 1, 8, fragments, 8, VK_QUERY_RESULT_64_BIT) != VK_SUCCESS)
            return -1.0;
        return double(stamps[1] - stamps[0]) * double(host_.properties().limits.timestampPeriod);
    }

private:
    void createMaskArray(const scene::CanopyGeometry& g) {
        // The mask array (the foliage's masks, or a 1x1 opaque layer) behind a 2D-array view.
        const uint32_t w = masks_ ? g.maskWidth : 1, hgt = masks_ ? g.maskHeight : 1;
        maskImage_ = host_.createImage(VK_FORMAT_R8_UNORM, {w, hgt},
                                       VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                                       VK_IMAGE_ASPECT_COLOR_BIT);
        std::vector<uint8_t> texels = masks_ ? std::vector<uint8_t>(g.maskAlpha.begin(), g.maskAlpha.begin() + size_t(w) * hgt)
                                             : std::vector<uint8_t>{255};
        test::uploadImage(host_, maskImage_.image, {w, hgt}, texels.data(), texels.size(),
                          VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT);
        VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
        vi.image = maskImage_.image;
        vi.viewType = VK_IMAGE_VIEW_TYPE_2D_ARRAY;
        vi.format = VK_FORMAT_R8_UNORM;
        vi.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        vkCreateImageView(host_.device(), &vi, nullptr, &maskArrayView_);
        VkSamplerCreateInfo si{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
        si.magFilter = si.minFilter = VK_FILTER_LINEAR;
        si.addressModeU = si.addressModeV = si.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
        vkCreateSampler(host_.device(), &si, nullptr, &maskSampler_);
    }

    void createLayout() {
        VkDevice d = host_.device();
        const std::vector<VkDescriptorSetLayoutBinding> bindings{
            {layout::kBindingAlphaMasks, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr}};
        test::createSetAndLayout(d, bindings, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT,
                                 sizeof(layout::LightPassPush), &set_);
        const VkDescriptorImageInfo image{maskSampler_, maskArrayView_, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
        const VkWriteDescriptorSet write{.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = set_.set,
                                         .dstBinding = layout::kBindingAlphaMasks, .descriptorCount = 1,
                                         .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, .pImageInfo = &image};
        vkUpdateDescriptorSets(d, 1, &write, 0, nullptr);
    }

    VkShaderModule module(const uint32_t* code, size_t words) {
        VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
        mi.codeSize = words * 4;
        mi.pCode = code;
        VkShaderModule m = VK_NULL_HANDLE;
        vkCreateShaderModule(host_.device(), &mi, nullptr, &m);
        return m;
    }

    VkPipeline pipelineFor(const RasterConfig& config) {
        for (auto& [c, p] : pipelines_)
            if (c == &config) return p;
        VkDevice d = host_.device();
        // With masks every pass reads texcoord and mask layer and alpha-tests; without, the depth
        // pass reads the position alone and has no fragment stage (the usual depth-only pass).
        const bool positionOnly = config.positionOnly && !masks_;
        const bool fragmentStage = config.colourShader || masks_;
        VkShaderModule vs = positionOnly ? module(bench_position_vert, std::size(bench_position_vert))
                                         : module(bench_raster_vert, std::size(bench_raster_vert));
        VkShaderModule fs = VK_NULL_HANDLE;
        if (fragmentStage)
            fs = config.colourShader ? module(bench_colour_frag, std::size(bench_colour_frag))
                                     : module(bench_depth_frag, std::size(bench_depth_frag));
        const VkBool32 useMask = masks_ ? VK_TRUE : VK_FALSE;
        const VkSpecializationMapEntry entry{layout::kSpecUseAlphaMask, 0, sizeof(VkBool32)};
        const VkSpecializationInfo spec{1, &entry, sizeof useMask, &useMask};
        host::GraphicsPipelineDesc desc;
        desc.layout = set_.layout;
        desc.vertexShader = vs;
        desc.fragmentShader = fs;
        desc.specialization = &spec;
        desc.vertexStride = layout::kVertexStride;
        desc.attributes = {{layout::kAttrPosition, 0, VK_FORMAT_R32G32B32_SFLOAT, layout::kOffsetPosition}};
        if (!positionOnly)
            desc.attributes.insert(desc.attributes.end(),
                                   {{layout::kAttrTexcoord, 0, VK_FORMAT_R32G32_SFLOAT, layout::kOffsetTexcoord},
                                    {layout::kAttrMaskLayer, 0, VK_FORMAT_R32_UINT, layout::kOffsetMaskLayer},
                                    {layout::kAttrOpacity, 0, VK_FORMAT_R32_SFLOAT, layout::kOffsetOpacity}});
        VkPipelineColorBlendAttachmentState blend{};
        blend.blendEnable = config.blend ? VK_TRUE : VK_FALSE;
        blend.srcColorBlendFactor = blend.dstColorBlendFactor = VK_BLEND_FACTOR_ONE;
        blend.colorBlendOp = VK_BLEND_OP_MIN;
        blend.srcAlphaBlendFactor = blend.dstAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
        blend.alphaBlendOp = VK_BLEND_OP_ADD;
        blend.colorWriteMask = config.writeMask ? config.writeMask
                               : config.colour == VK_FORMAT_R32_SFLOAT ? VkColorComponentFlags(VK_COLOR_COMPONENT_R_BIT)
                               : config.colour == VK_FORMAT_R32G32_SFLOAT
                                   ? VkColorComponentFlags(VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT)
                                   : VkColorComponentFlags(VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT |
                                                           VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT);
        if (config.colour) {
            desc.colorFormats.push_back(config.colour);
            desc.blends.push_back(blend);
        }
        if (config.colour && config.countFormat) {
            // The split-off count: R32F, blend ADD on R.
            VkPipelineColorBlendAttachmentState count = blend;
            count.colorBlendOp = VK_BLEND_OP_ADD;
            count.colorWriteMask = VK_COLOR_COMPONENT_R_BIT;
            desc.colorFormats.push_back(config.countFormat);
            desc.blends.push_back(count);
        }
        desc.depthFormat = config.depth;
        desc.depthCompare = config.depthCompare;
        VkPipeline pipeline = VK_NULL_HANDLE;
        const VkResult vr = host::createGraphicsPipeline(d, desc, &pipeline);
        vkDestroyShaderModule(d, vs, nullptr);
        if (fs) vkDestroyShaderModule(d, fs, nullptr);
        if (vr != VK_SUCCESS) {
            std::fprintf(stderr, "error: pipeline %s: VkResult %d\n", config.name, int(vr));
            return VK_NULL_HANDLE;
        }
        pipelines_.push_back({&config, pipeline});
        return pipeline;
    }

    host::HostImage* target(VkFormat format, VkImageAspectFlags aspect) {
        for (auto& [f, image] : targets_)
            if (f == format) return &image;
        const VkImageUsageFlags usage = aspect == VK_IMAGE_ASPECT_DEPTH_BIT ? VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT
                                                                            : VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT;
        targets_.push_back({format, host_.createImage(format, {size_, size_}, usage, aspect)});
        return &targets_.back().second;
    }
    void destroyTargets() {
        for (auto& [f, image] : targets_) host_.destroy(image);
        targets_.clear();
    }

    host::VulkanHost& host_;
    bool masks_;
    uint32_t size_ = 0;
    host::HostBuffer vertexBuffer_, indexBuffer_;
    uint32_t indexCount_ = 0;
    host::HostImage maskImage_;
    VkImageView maskArrayView_ = VK_NULL_HANDLE;
    VkSampler maskSampler_ = VK_NULL_HANDLE;
    test::SetAndLayout set_;
    VkQueryPool timestamps_ = VK_NULL_HANDLE, occlusion_ = VK_NULL_HANDLE;
    std::vector<std::pair<const RasterConfig*, VkPipeline>> pipelines_;
    std::vector<std::pair<VkFormat, host::HostImage>> targets_;
};

// A synthetic leaf-shaped mask (an ellipse touching the quad's edges), one layer, on every leaf.
void addSyntheticMask(scene::CanopyGeometry* g) {
    constexpr uint32_t kSize = 64;
    g->maskWidth = g->maskHeight = kSize;
    g->maskLayersCount = 1;
    g->maskCutoff = 0.5f;
    g->maskAlpha.assign(kSize * kSize, 0);
    for (uint32_t y = 0; y < kSize; ++y)
        for (uint32_t x = 0; x < kSize; ++x) {
            const double u = (x + 0.5) / kSize * 2 - 1, v = (y + 0.5) / kSize * 2 - 1;
            g->maskAlpha[y * kSize + x] = u * u + v * v * 1.6 <= 1.0 ? 255 : 0;
        }
    g->maskLayers.assign(g->leafIds.size(), 0u);
}

// Mean opacity of the foliage (for the position-only variant's constant opacity).
float meanOpacity(const scene::CanopyGeometry& g) {
    double sum = 0;
    for (float t : g.leafTransparency) sum += 1.0 - t;
    return g.leafTransparency.empty() ? 1.f : float(sum / double(g.leafTransparency.size()));
}

// One recorded, submitted and timed light pass (GPU timestamps); -1 when anything failed.
double timeLightPass(host::VulkanHost& host, LightPass* pass, const ImageState& consumer) {
    Result r = Result::Success;
    if (host.submitAndWait([&](VkCommandBuffer cmd) { r = recordLightPass(pass, cmd, consumer); }) != VK_SUCCESS ||
        r != Result::Success)
        return -1.0;
    double ns = -1.0;
    return readLightPassTiming(pass, &ns) == Result::Success ? ns : -1.0;
}

// --growth: the cost of the pass as the leaves grow, measured side by side. Every leaf count has its
// own pass; each repetition times all of them back to back (the starting count rotates), so a slow
// stretch of the machine falls on neighbouring counts alike and the ratio time(10N)/time(N) of one
// repetition is a paired comparison (bench::medianOfPairedRatios), as the other headline ratios are.
// The pass uses the first of --encodings and --fit (so an instruction-count profile can isolate it).
int runGrowth(host::VulkanHost& host, Context* context, const Options& options, const ImageState& consumer) {
    struct Entry {
        bench::Foliage foliage;
        bench::LightPassPtr pass;
        std::vector<double> ns;
    };
    const uint32_t size = options.sizes.front();
    std::vector<Entry> entries;
    for (uint32_t leafCount : options.leaves) {
        Entry e{bench::makeTree(leafCount), nullptr, {}};
        if (options.masks) addSyntheticMask(&e.foliage.geometry);
        LightPassDesc desc;
        desc.geometry = e.foliage.geometry.geometry();
        desc.masks = e.foliage.geometry.masks();
        desc.width = desc.height = size;
        desc.init = options.init;
        desc.fit = options.fit;
        desc.encoding = options.encodings.front();
        LightPass* rawPass = nullptr;
        if (createLightPass(context, desc, &rawPass) != Result::Success) {
            std::fprintf(stderr, "error: createLightPass failed for %u leaves\n", e.foliage.leafCount);
            return 1;
        }
        e.pass.reset(rawPass);
        DirectionalLight light;
        std::memcpy(light.direction, options.light, sizeof light.direction);
        if (setLight(e.pass.get(), light) != Result::Success) return 1;
        for (uint32_t w = 0; w < std::max(options.warmup, 1u); ++w) timeLightPass(host, e.pass.get(), consumer);
        entries.push_back(std::move(e));
    }
    const size_t n = entries.size();
    for (uint32_t rep = 0; rep < options.reps; ++rep)
        for (size_t k = 0; k < n; ++k) {
            Entry& e = entries[(k + rep) % n];
            e.ns.push_back(timeLightPass(host, e.pass.get(), consumer));
        }
    for (const Entry& e : entries) {
        for (double t : e.ns)
            if (!(t > 0)) {
                std::fprintf(stderr, "error: a timed pass failed (leaves %u)\n", e.foliage.leafCount);
                return 1;
            }
        std::printf("growth_time leaves=%u map=%u light_pass_ms=%.3f\n", e.foliage.leafCount, size,
                    bench::median(e.ns) * 1e-6);
    }
    for (size_t k = 1; k < n; ++k)
        std::printf("growth leaves=%u to=%u map=%u ratio=%.3f\n", entries[k - 1].foliage.leafCount,
                    entries[k].foliage.leafCount, size, bench::medianOfPairedRatios(entries[k].ns, entries[k - 1].ns));
    std::fflush(stdout);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Options options;
    if (!parseArgs(argc, argv, &options)) return 2;

    const char* threads = std::getenv("LP_NUM_THREADS");
    std::unique_ptr<host::VulkanHost> host =
        bench::makeHostOrSkip(std::string(" (LP_NUM_THREADS=") + (threads ? threads : "unset") + ")");
    if (!host) return 0;
    bench::ContextPtr context = bench::makeContext(*host);
    if (!context) return 1;
    std::printf("light direction: (%g, %g, %g), reps %u (median), warmup %u, masks %s\n", double(options.light[0]),
                double(options.light[1]), double(options.light[2]), options.reps, options.warmup,
                options.masks ? "synthetic ellipse" : "none (the default tree is opaque)");
    std::fflush(stdout);

    const ImageState consumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                              VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
    if (options.growth) {
        int status = runGrowth(*host, context.get(), options, consumer);
        context.reset();
        host.reset();
        const int errors = bench::validationErrors();
        if (errors > 0) std::fprintf(stderr, "error: %d validation error(s)\n", errors);
        return status != 0 || errors > 0 ? 1 : 0;
    }
    int failures = 0;
    for (uint32_t leafCount : options.leaves) {
        bench::Foliage foliage = bench::makeTree(leafCount);
        if (options.masks) addSyntheticMask(&foliage.geometry);
        const float opacity = meanOpacity(foliage.geometry);

        LightPassDesc desc;
        desc.geometry = foliage.geometry.geometry();
        desc.masks = foliage.geometry.masks();
        desc.width = desc.height = options.sizes.front();
        desc.init = options.init;
        desc.fit = options.fit;
        // One pass per encoding; they share the fit, so the depth pass's matrix is every pass's.
        std::vector<bench::LightPassPtr> passes;
        for (LightMapEncoding encoding : options.encodings) {
            desc.encoding = encoding;
            LightPass* rawPass = nullptr;
            if (createLightPass(context.get(), desc, &rawPass) != Result::Success) {
                std::fprintf(stderr, "error: createLightPass failed for %u leaves (encoding %u)\n", foliage.leafCount,
                             uint32_t(encoding));
                return 1;
            }
            passes.emplace_back(rawPass);
            DirectionalLight light;
            std::memcpy(light.direction, options.light, sizeof light.direction);
            if (setLight(rawPass, light) != Result::Success) return 1;
        }
        desc.encoding = options.encodings.front();
        bench::LightPassPtr& pass = passes.front();
        HostPasses hostPasses(*host, foliage, options.masks);

        for (uint32_t size : options.sizes) {
            for (bench::LightPassPtr& p : passes)
                if (resizeLightMap(p.get(), size, size) != Result::Success) return 1;
            hostPasses.setMapSize(size);
            const LightMapInfo info = lightMapInfo(pass.get());
            std::vector<std::vector<double>> encodingNs(passes.size());
            // Canopy's passes in every encoding, the order rotating with the repetition.
            auto runEncodings = [&](uint32_t rep) {
                for (size_t k = 0; k < passes.size(); ++k) {
                    const size_t e = (k + rep) % passes.size();
                    encodingNs[e].push_back(timeLightPass(*host, passes[e].get(), consumer));
                }
            };
            std::vector<const RasterConfig*> configs{&kDepthPass};
            if (options.variants)
                for (const RasterConfig& v : kVariants) configs.push_back(&v);

            // Warm-up: the JIT happens at the first draw of each pipeline (and the upload).
            for (uint32_t w = 0; w < options.warmup; ++w) {
                runEncodings(w);
                for (const RasterConfig* c : configs) hostPasses.run(*c, info.worldToLight, opacity);
            }
            for (auto& ns : encodingNs) ns.clear();
            std::vector<std::vector<double>> hostNs(configs.size());
            for (uint32_t rep = 0; rep < options.reps; ++rep) {
                // Interleaved, order alternating, so drift (thermal, other load) hits both alike.
                const bool canopyFirst = rep % 2 == 0;
                if (canopyFirst) runEncodings(rep);
                for (size_t c = 0; c < configs.size(); ++c)
                    hostNs[c].push_back(hostPasses.run(*configs[c], info.worldToLight, opacity));
                if (!canopyFirst) runEncodings(rep);
            }
            const std::vector<double>& canopyNs = encodingNs.front();
            bool ok = true;
            for (const auto& ns : encodingNs)
                for (double t : ns) ok = ok && t > 0;
            for (auto& v : hostNs)
                for (double t : v) ok = ok && t > 0;
            if (!ok) {
                std::fprintf(stderr, "error: a timed pass failed (leaves %u, map %u)\n", foliage.leafCount, size);
                ++failures;
                continue;
            }
            const double lightMs = bench::median(canopyNs) * 1e-6;
            const double depthMs = bench::median(hostNs[0]) * 1e-6;
            std::printf("tree leaves=%u triangles=%u map=%u light_pass_ms=%.3f depth_pass_ms=%.3f "
                        "light_pass_vs_depth_pass: %.3f\n",
                        foliage.leafCount, foliage.triangleCount, size, lightMs, depthMs,
                        bench::medianOfPairedRatios(canopyNs, hostNs[0]));
            {
                // Canopy's own account of its memory at this map size (MemoryReport), for `canopy report`.
                LightPassDesc sized = desc;
                sized.width = sized.height = size;
                MemoryReport memory{};
                if (queryLightPassMemory(context.get(), sized, &memory) == Result::Success)
                    std::printf("light_pass_memory leaves=%u map=%u bytes=%llu\n", foliage.leafCount, size,
                                (unsigned long long)memory.totalBytes);
            }
            for (size_t e = 0; e < passes.size() && options.encodings.size() > 1; ++e)
                std::printf("encoding leaves=%u map=%u name=%s light_pass_ms=%.3f vs_depth_pass=%.3f vs_first=%.3f\n",
                            foliage.leafCount, size, bench::encodingName(options.encodings[e]),
                            bench::median(encodingNs[e]) * 1e-6, bench::medianOfPairedRatios(encodingNs[e], hostNs[0]),
                            bench::medianOfPairedRatios(encodingNs[e], encodingNs[0]));
            for (size_t c = 1; c < configs.size(); ++c) {
                const double ms = bench::median(hostNs[c]) * 1e-6;
                std::printf("variant leaves=%u map=%u name=%s ms=%.3f vs_depth_pass=%.3f\n", foliage.leafCount, size,
                            configs[c]->name, ms, ms / depthMs);
            }
            if (options.variants) {
                // Fragments: every rasterised fragment reaches the blend of the light pass (no
                // depth test); the depth pass shades / writes only those passing LESS.
                uint64_t rasterised = 0, passed = 0;
                hostPasses.run(kVariants[0], info.worldToLight, opacity, &rasterised);
                hostPasses.run(kDepthPass, info.worldToLight, opacity, &passed);
                std::printf("fragments leaves=%u map=%u rasterised=%llu depth_pass_passed=%llu ratio=%.3f\n",
                            foliage.leafCount, size, (unsigned long long)rasterised, (unsigned long long)passed,
                            passed ? double(rasterised) / double(passed) : 0.0);
            }
            std::fflush(stdout);
        }
    }
    context.reset();
    host.reset();  // the validation layer reports leaks at device destruction: count those too
    return bench::exitStatus("canopy_bench_light", failures == 0);
}
