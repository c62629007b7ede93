#include "pipelines.h"

#include "pipeline_builder.h"
#include "spirv_specialize.h"
#include "scene_main_frag.h"
#include "scene_main_vert.h"
#include "scene_shadow_frag.h"
#include "scene_shadow_vert.h"

namespace canopy::render {

SceneLayouts::SceneLayouts(host::VulkanHost& host) : objects_(host) {
    const VkShaderStageFlags vertexAndFragment = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
    textureSet = objects_.setLayout({{kBindingBaseColor, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
                                     {kBindingNormalMap, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr}});
    frameSet = objects_.setLayout(
        {{kBindingFrameUniforms, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, vertexAndFragment, nullptr},
         {kBindingShadowMap, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
         {kBindingLightMaps, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, kShaderMaxLights, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
         {kBindingLights, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
         {kBindingWindVertices, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr},
         {kBindingLightCounts, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, kShaderMaxLights, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
         {kBindingTemporalHistory, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, kTemporalHistoryImages, VK_SHADER_STAGE_FRAGMENT_BIT,
          nullptr},
         {kBindingSelfShadowMaps, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
         {kBindingSelfShadowCounts, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
         {kBindingNeighbourSun, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr}});
    shadowPass = objects_.pipelineLayout({textureSet}, kPush);  // the shadow pass reads textures only
    mainPass = objects_.pipelineLayout({textureSet, frameSet}, kPush);
}

ScenePipelines::ScenePipelines(host::VulkanHost& host, const SceneLayouts& layouts, const FramePlan& plan,
                               const RenderSettings& settings, FeatureReport* report)
    : objects_(host),
      mainVert_(objects_.shader(scene_main_vert, sizeof scene_main_vert)),
      mainFrag_(objects_.shader(scene_main_frag, sizeof scene_main_frag)) {
    if (plan.depthPass) {
        shadow_ = createShadowPipeline(layouts.shadowPass, plan.vertexStride);
        report->pipelines.push_back({"renderer.shadow_depth", {}});
    }
    if (plan.onePipeline) {
        all_ = createMainPipeline(layouts.mainPass, plan, settings, SurfacePath::Any, "renderer.main", report);
        return;
    }
    if (plan.leafDraws)
        leaves_ = createMainPipeline(layouts.mainPass, plan, settings, SurfacePath::Leaves, "renderer.main.leaves", report);
    if (plan.surfaceDraws)
        receivers_ =
            createMainPipeline(layouts.mainPass, plan, settings, SurfacePath::Receivers, "renderer.main.receivers", report);
}

VkPipeline ScenePipelines::mainPassFor(const Draw& draw) const {
    if (all_) return all_;
    return draw.isLeaf() ? leaves_ : receivers_;
}

VkShaderModule ScenePipelines::specializedShader(const uint32_t* code, size_t bytes, const VkSpecializationInfo& specialization,
                                                 VkShaderModule unspecialized) {
    const std::vector<uint32_t> words = host::specializeSpirv(code, bytes, specialization);
    return words.empty() ? unspecialized : objects_.shader(words.data(), words.size() * sizeof(uint32_t));
}

VkPipeline ScenePipelines::createShadowPipeline(VkPipelineLayout layout, uint32_t stride) {
    // Position + texcoord sit at the same offsets in either vertex layout; only the stride differs.
    host::GraphicsPipelineDesc desc;
    desc.layout = layout;
    desc.vertexShader = objects_.shader(scene_shadow_vert, sizeof scene_shadow_vert);
    desc.fragmentShader = objects_.shader(scene_shadow_frag, sizeof scene_shadow_frag);
    desc.vertexStride = stride;
    desc.extraBindings = {{kBindingInstance, uint32_t(sizeof(InstanceRecord)), VK_VERTEX_INPUT_RATE_INSTANCE}};
    desc.attributes = {{kAttrPosition, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(Vertex, position))},
                       {kAttrTexcoord, 0, VK_FORMAT_R32G32_SFLOAT, uint32_t(offsetof(Vertex, texcoord))}};
    for (uint32_t r = 0; r < 3; ++r)
        desc.attributes.push_back({kAttrInstanceRow0 + r, kBindingInstance, VK_FORMAT_R32G32B32A32_SFLOAT, uint32_t(16 * r)});
    desc.depthFormat = kDepthFormat;
    // Slope-scaled bias against acne on surfaces grazing the light; the shader adds a normal offset.
    desc.depthBiasSlope = 1.5f;
    VkPipeline pipeline = VK_NULL_HANDLE;
    check(host::createGraphicsPipeline(objects_.device(), desc, &pipeline), "vkCreateGraphicsPipelines (shadow)");
    return objects_.adopt(pipeline);
}

VkPipeline ScenePipelines::createMainPipeline(VkPipelineLayout layout, const FramePlan& plan, const RenderSettings& s,
                                              SurfacePath surface, const char* name, FeatureReport* report) {
    const int32_t variant[kMainVariantCount] = {plan.canopyLighting ? 1 : 0, int32_t(s.terms),
                                                int32_t(s.model), plan.depthPass ? 1 : 0,
                                                s.pcf ? 1 : 0, plan.bakedAmbient ? 1 : 0, int32_t(surface), s.aovs ? 1 : 0,
                                                int32_t(plan.cascades), plan.wind ? 1 : 0, plan.normalMaps ? 1 : 0,
                                                int32_t(plan.lightCount), plan.spotLights ? 1 : 0, plan.pointLights ? 1 : 0,
                                                plan.canopyLighting ? int32_t(s.lightLookup) : 0, plan.stencilCounts ? 1 : 0,
                                                plan.temporalV ? 1 : 0, int32_t(plan.physicalLeaf ? 1 : 0),
                                                plan.leafTransmission ? 1 : 0, plan.crownScatter ? 1 : 0,
                                                plan.crownTransmission ? 1 : 0, plan.skyOcclusion ? 1 : 0,
                                                plan.neighbourSunLists ? 2 : plan.crownNeighbours ? 1 : 0, plan.selfMaps ? (s.selfShadowBlend ? 2 : 1) : 0, plan.vertexColors ? 1 : 0};
    VkSpecializationMapEntry entries[kMainVariantCount];
    for (uint32_t i = 0; i < kMainVariantCount; ++i) entries[i] = {i, uint32_t(i * sizeof(int32_t)), sizeof(int32_t)};
    const VkSpecializationInfo specialization{kMainVariantCount, entries, sizeof variant, variant};
    PipelineUse use{name, {}};
    for (uint32_t i = 0; i < kMainVariantCount; ++i) use.specConstants.push_back({kMainVariantNames[i], variant[i]});
    report->pipelines.push_back(use);

    // Without baked ambient the vertex is the 32-byte prefix and the two ambient inputs, unused after
    // specialisation (kBakedAmbient = 0), alias the position: the shader still declares them, so
    // validation wants them described. The same for the tangent inputs without normal maps, and the
    // colour without vertex colours.
    const bool baked = plan.vertexStride >= kBakedVertexStride;
    const bool normalMapped = plan.vertexStride >= kNormalMappedVertexStride;
    const bool colored = plan.vertexStride >= kColoredVertexStride;
    host::GraphicsPipelineDesc desc;
    desc.layout = layout;
    // The variant's constants frozen into the SPIR-V before the driver sees it: lavapipe then compiles
    // the main pass in about a fifth of the time (host::specializeSpirv says why).
    desc.vertexShader = specializedShader(scene_main_vert, sizeof scene_main_vert, specialization, mainVert_);
    desc.fragmentShader = specializedShader(scene_main_frag, sizeof scene_main_frag, specialization, mainFrag_);
    desc.specialization = &specialization;
    desc.vertexStride = plan.vertexStride;
    desc.attributes = {
        {kAttrPosition, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(Vertex, position))},
        {kAttrNormal, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(Vertex, normal))},
        {kAttrTexcoord, 0, VK_FORMAT_R32G32_SFLOAT, uint32_t(offsetof(Vertex, texcoord))},
        {kAttrAmbientFront, 0, VK_FORMAT_R32G32B32_SFLOAT, baked ? uint32_t(offsetof(Vertex, ambientFront)) : 0u},
        {kAttrAmbientBack, 0, VK_FORMAT_R32G32B32_SFLOAT, baked ? uint32_t(offsetof(Vertex, ambientBack)) : 0u},
        {kAttrTangent, 0, normalMapped ? VK_FORMAT_R32G32B32A32_SFLOAT : VK_FORMAT_R32G32B32_SFLOAT,
         normalMapped ? uint32_t(offsetof(Vertex, tangent)) : 0u},
        {kAttrNormalTexcoord, 0, VK_FORMAT_R32G32_SFLOAT, normalMapped ? uint32_t(offsetof(Vertex, normalTexcoord)) : 0u},
        {kAttrColor, 0, colored ? VK_FORMAT_R16G16B16A16_UNORM : VK_FORMAT_R32G32B32_SFLOAT, colored ? uint32_t(offsetof(Vertex, color)) : 0u}};
    desc.extraBindings = {{kBindingInstance, uint32_t(sizeof(InstanceRecord)), VK_VERTEX_INPUT_RATE_INSTANCE}};
    // Level of detail: the leaf centres, a stream of their own; without, the input aliases the position.
    if (plan.lod) desc.extraBindings.push_back({kBindingLeafCentre, uint32_t(sizeof(glm::vec3)), VK_VERTEX_INPUT_RATE_VERTEX});
    desc.attributes.push_back(plan.lod ? VkVertexInputAttributeDescription{kAttrLeafCentre, kBindingLeafCentre, VK_FORMAT_R32G32B32_SFLOAT, 0}
                                       : VkVertexInputAttributeDescription{kAttrLeafCentre, 0, VK_FORMAT_R32G32B32_SFLOAT,
                                                                           uint32_t(offsetof(Vertex, position))});
    for (uint32_t r = 0; r < 3; ++r)
        desc.attributes.push_back({kAttrInstanceRow0 + r, kBindingInstance, VK_FORMAT_R32G32B32A32_SFLOAT,
                                   uint32_t(offsetof(InstanceRecord, rows) + 16 * r)});
    // The level of detail's growth and fade per record; without LOD stride 0 over one zero record
    // (MainPass binds it), so the one shader reads (0, 0) for every instance.
    desc.extraBindings.push_back({kBindingLodInstance, plan.lod ? uint32_t(sizeof(LodInstance)) : 0u, VK_VERTEX_INPUT_RATE_INSTANCE});
    desc.attributes.push_back({kAttrLodInstance, kBindingLodInstance, VK_FORMAT_R32G32_SFLOAT, 0});
    desc.colorFormats = {kColorFormat};
    // kAovLocation*: position, normal, then the visibility attachments of the lights.
    if (s.aovs) desc.colorFormats.insert(desc.colorFormats.end(), 2 + aovVisibilityAttachments(plan.lightCount), kColorFormat);
    // The V history at its fixed locations, stand-ins in the locations between (their contents
    // are dropped: DONT_CARE; a write mask would need the independentBlend feature).
    if (plan.temporalV) {
        desc.colorFormats.resize(kTemporalColorAttachments, kTemporalGapFormat);
        desc.colorFormats[kTemporalLocationVisibility] = kTemporalVisibilityFormat;
        if (plan.lightCount > kAovLightsPerAttachment) desc.colorFormats[kTemporalLocationVisibility4] = kTemporalVisibilityFormat;
        desc.colorFormats[kTemporalLocationPosition] = kTemporalPositionFormat;
    }
    desc.depthFormat = kDepthFormat;
    VkPipeline pipeline = VK_NULL_HANDLE;
    check(host::createGraphicsPipeline(objects_.device(), desc, &pipeline), "vkCreateGraphicsPipelines (main)");
    return objects_.adopt(pipeline);
}

}  // namespace canopy::render
