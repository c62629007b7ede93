#include "scene_renderer.h"

#include <canopy/lighting.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <functional>

#include "scene_main_frag.h"
#include "scene_main_vert.h"
#include "scene_shadow_frag.h"
#include "scene_shadow_vert.h"

namespace canopy::render {

namespace {

// Mirrors DrawPush in glsl/scene_common.glsl.
struct DrawPush {
    glm::mat4 lightViewProj;
    glm::vec4 baseColor;
    glm::vec4 params;
    glm::vec4 leaf;  // x = transparency, y = thickness
};
static_assert(sizeof(DrawPush) == 112);

// Mirrors FrameUniforms in glsl/scene_frame.glsl (std140: mat4 and vec4 only, no padding).
struct FrameUniforms {
    glm::mat4 viewProj;
    glm::mat4 lightViewProj;
    glm::vec4 cameraPosition;
    glm::vec4 toLight;
    glm::vec4 lightColor;
    glm::vec4 ambientColor;
    glm::vec4 options;
    glm::mat4 worldToLight;
    glm::vec4 canopy;
};

// Interleaved vertex of the renderer: position, normal, texcoord, baked ambient front/back.
struct Vertex {
    glm::vec3 position, normal;
    glm::vec2 texcoord;
    glm::vec3 ambientFront, ambientBack;
};
static_assert(sizeof(Vertex) == 56);

struct Draw {
    uint32_t firstIndex = 0, indexCount = 0;
    int32_t vertexOffset = 0;
    int texture = -1;    // scene texture index, -1 = none
    DrawPush push{};
    bool caster = false;
};

constexpr VkFormat kColorFormat = VK_FORMAT_R32G32B32A32_SFLOAT;
constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;

// Vulkan clip conventions: y down in NDC (so +Y world is up in the image), depth in [0, 1].
glm::mat4 perspectiveVk(float fovY, float aspect, float zNear, float zFar) {
    const float f = 1.f / std::tan(fovY * 0.5f);
    glm::mat4 m(0.f);
    m[0][0] = f / aspect;
    m[1][1] = -f;
    m[2][2] = zFar / (zNear - zFar);
    m[2][3] = -1.f;
    m[3][2] = zNear * zFar / (zNear - zFar);
    return m;
}

// View-space box -> x,y in [-1,1] (map uv = ndc * 0.5 + 0.5, no flip), depth in [0,1] over -z in [n,f].
glm::mat4 orthoVk(float l, float r, float b, float t, float n, float f) {
    glm::mat4 m(1.f);
    m[0][0] = 2.f / (r - l);
    m[1][1] = 2.f / (t - b);
    m[2][2] = -1.f / (f - n);
    m[3][0] = -(r + l) / (r - l);
    m[3][1] = -(t + b) / (t - b);
    m[3][2] = -n / (f - n);
    return m;
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

float srgbOetf(float linear) {
    const float c = std::clamp(std::isfinite(linear) ? linear : 0.f, 0.f, 1.f);
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
}

// Vulkan objects of one render, destroyed in reverse creation order whatever happens.
class Cleanup {
public:
    ~Cleanup() {
        for (auto it = actions_.rbegin(); it != actions_.rend(); ++it) (*it)();
    }
    void add(std::function<void()> action) { actions_.push_back(std::move(action)); }

private:
    std::vector<std::function<void()>> actions_;
};

void check(VkResult result, const char* what) {
    if (result != VK_SUCCESS) throw std::runtime_error(std::string(what) + " failed (VkResult " + std::to_string(result) + ")");
}


// The CPU side of a render: packed geometry and one draw per primitive.
struct PackedScene {
    std::vector<Vertex> vertices;
    std::vector<uint32_t> indices;
    std::vector<Draw> draws;
    glm::vec3 casterLo{INFINITY}, casterHi{-INFINITY};
    glm::vec3 allLo{INFINITY}, allHi{-INFINITY};
};

bool packScene(const scene::Scene& scene, bool canopyLighting, PackedScene* packed, RenderStats* stats,
               std::string* error) {
    for (size_t p = 0; p < scene.primitives.size(); ++p) {
        const scene::Primitive& prim = scene.primitives[p];
        const std::string label = "primitive " + std::to_string(p) + " ('" + prim.name + "')";
        if (prim.positions.empty() || prim.indices.empty()) continue;
        if (prim.indices.size() % 3 != 0) {
            *error = label + ": index count " + std::to_string(prim.indices.size()) + " is not a multiple of 3";
            return false;
        }
        for (uint32_t i : prim.indices)
            if (i >= prim.positions.size()) {
                *error = label + ": index " + std::to_string(i) + " out of range (" +
                         std::to_string(prim.positions.size()) + " vertices)";
                return false;
            }
        for (const glm::vec3& v : prim.positions)
            if (!finite(v)) {
                *error = label + ": non-finite vertex position";
                return false;
            }
        const size_t n = prim.positions.size();
        const bool hasNormals = prim.normals.size() == n;
        std::vector<glm::vec3> normals(n, glm::vec3(0.f));
        if (hasNormals) {
            normals = prim.normals;
        } else {
            // Area-weighted vertex normals from the triangles.
            for (size_t t = 0; t + 2 < prim.indices.size(); t += 3) {
                const uint32_t a = prim.indices[t], b = prim.indices[t + 1], c = prim.indices[t + 2];
                const glm::vec3 fn = glm::cross(prim.positions[b] - prim.positions[a], prim.positions[c] - prim.positions[a]);
                normals[a] += fn;
                normals[b] += fn;
                normals[c] += fn;
            }
        }
        const scene::Material* material =
            prim.material >= 0 && size_t(prim.material) < scene.materials.size() ? &scene.materials[prim.material] : nullptr;
        Draw draw;
        draw.firstIndex = uint32_t(packed->indices.size());
        draw.indexCount = uint32_t(prim.indices.size());
        draw.vertexOffset = int32_t(packed->vertices.size());
        draw.push.baseColor = material ? material->baseColor : glm::vec4(0.8f, 0.8f, 0.8f, 1.f);
        const bool foliage = prim.surface == scene::SurfaceClass::Foliage;
        const bool masked = material && material->alphaMode != scene::AlphaMode::Opaque;
        draw.push.params.x = masked ? material->alphaCutoff : -1.f;
        draw.push.params.y = foliage ? 0.f : prim.surface == scene::SurfaceClass::Occluder ? 1.f : 2.f;
        if (material && material->baseColorTexture >= 0 && size_t(material->baseColorTexture) < scene.textures.size()) {
            const scene::Texture& tex = scene.textures[material->baseColorTexture];
            if (tex.width > 0 && tex.height > 0 && tex.rgba.size() == size_t(tex.width) * tex.height * 4)
                draw.texture = material->baseColorTexture;
        }
        draw.push.params.z = draw.texture >= 0 ? 1.f : 0.f;
        draw.push.params.w = (foliage || (material && material->doubleSided)) ? 1.f : 0.f;
        {
            const float alpha = material ? material->transparency : 0.3f;
            const float thickness = material ? material->thickness : 0.5f;
            // z, w: the per-draw constants of the transmittance and of Eq. 6 (see scene_common.glsl).
            draw.push.leaf = glm::vec4(alpha, thickness, canopy::leafLogOverOpacity(alpha),
                                       canopy::leafTransmittedFraction(thickness, thickness));
        }
        // Canopy mode: foliage shadows come from the light map, the depth map holds occluders only.
        draw.caster = canopyLighting ? prim.surface == scene::SurfaceClass::Occluder
                                     : prim.surface != scene::SurfaceClass::Receiver;
        packed->draws.push_back(draw);

        for (size_t v = 0; v < n; ++v) {
            Vertex vertex{};
            vertex.position = prim.positions[v];
            const float len = glm::length(normals[v]);
            vertex.normal = std::isfinite(len) && len > 0.f ? normals[v] / len : glm::vec3(0.f, 1.f, 0.f);
            if (prim.texcoords.size() == n) vertex.texcoord = prim.texcoords[v];
            if (prim.ambientFront.size() == n) vertex.ambientFront = prim.ambientFront[v];
            if (prim.ambientBack.size() == n) vertex.ambientBack = prim.ambientBack[v];
            packed->vertices.push_back(vertex);
            packed->allLo = glm::min(packed->allLo, vertex.position);
            packed->allHi = glm::max(packed->allHi, vertex.position);
            if (draw.caster) {
                packed->casterLo = glm::min(packed->casterLo, vertex.position);
                packed->casterHi = glm::max(packed->casterHi, vertex.position);
            }
        }
        packed->indices.insert(packed->indices.end(), prim.indices.begin(), prim.indices.end());
        stats->primitives++;
        stats->triangles += prim.indices.size() / 3;
        if (foliage) stats->foliageTriangles += prim.indices.size() / 3;
    }
    if (packed->draws.empty()) {
        *error = "the scene has no triangles to render";
        return false;
    }
    stats->leaves = scene.leaves.size();
    return true;
}

class Renderer {
public:
    Renderer(host::VulkanHost& host) : host_(host), device_(host.device()) {}

    void render(const scene::Scene& scene, const RenderSettings& s, const PackedScene& packed, const Camera& camera,
                RenderedImage* out, RenderStats* stats);

private:
    VkShaderModule shader(const uint32_t* code, size_t bytes) {
        VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
        info.codeSize = bytes;
        info.pCode = code;
        VkShaderModule module = VK_NULL_HANDLE;
        check(vkCreateShaderModule(device_, &info, nullptr, &module), "vkCreateShaderModule");
        cleanup_.add([this, module] { vkDestroyShaderModule(device_, module, nullptr); });
        return module;
    }
    host::HostBuffer buffer(VkDeviceSize size, VkBufferUsageFlags usage) {
        host::HostBuffer b = host_.createBuffer(std::max<VkDeviceSize>(size, 16), usage, true);
        cleanup_.add([this, b]() mutable { host_.destroy(b); });
        return b;
    }
    host::HostImage image(VkFormat format, VkExtent2D extent, VkImageUsageFlags usage, VkImageAspectFlags aspect) {
        host::HostImage img = host_.createImage(format, extent, usage, aspect);
        cleanup_.add([this, img]() mutable { host_.destroy(img); });
        return img;
    }
    VkPipeline pipeline(VkPipelineLayout layout, VkShaderModule vert, VkShaderModule frag, bool shadowPass,
                        uint32_t vertexStride, const VkSpecializationInfo* specialization = nullptr);

    static void collectMessage(MessageSeverity, const char* message, void* user) {
        auto* text = static_cast<std::string*>(user);
        if (!text->empty()) *text += "; ";
        *text += message;
    }

    host::VulkanHost& host_;
    VkDevice device_;
    std::string canopyMessages_;  // before cleanup_: Canopy may report while being destroyed
    Cleanup cleanup_;
};

VkPipeline Renderer::pipeline(VkPipelineLayout layout, VkShaderModule vert, VkShaderModule frag, bool shadowPass,
                              uint32_t vertexStride, const VkSpecializationInfo* specialization) {
    VkPipelineShaderStageCreateInfo stages[2]{};
    stages[0] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_VERTEX_BIT, vert, "main",
                 specialization};
    stages[1] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_FRAGMENT_BIT, frag, "main",
                 specialization};

    // Without baked ambient the vertex is the 32-byte prefix (position, normal, texcoord) and the two
    // ambient inputs, unused after specialisation (kBakedAmbient = 0), alias the position: the shader
    // still declares them, so validation wants them described.
    const bool bakedLayout = vertexStride == sizeof(Vertex);
    const VkVertexInputBindingDescription binding{0, vertexStride, VK_VERTEX_INPUT_RATE_VERTEX};
    const VkVertexInputAttributeDescription allAttributes[5] = {
        {0, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(Vertex, position))},
        {1, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(Vertex, normal))},
        {2, 0, VK_FORMAT_R32G32_SFLOAT, uint32_t(offsetof(Vertex, texcoord))},
        {3, 0, VK_FORMAT_R32G32B32_SFLOAT, bakedLayout ? uint32_t(offsetof(Vertex, ambientFront)) : 0u},
        {4, 0, VK_FORMAT_R32G32B32_SFLOAT, bakedLayout ? uint32_t(offsetof(Vertex, ambientBack)) : 0u},
    };
    const VkVertexInputAttributeDescription shadowAttributes[2] = {allAttributes[0], allAttributes[2]};
    VkPipelineVertexInputStateCreateInfo vertexInput{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vertexInput.vertexBindingDescriptionCount = 1;
    vertexInput.pVertexBindingDescriptions = &binding;
    vertexInput.vertexAttributeDescriptionCount = shadowPass ? 2 : 5;
    vertexInput.pVertexAttributeDescriptions = shadowPass ? shadowAttributes : allAttributes;

    VkPipelineInputAssemblyStateCreateInfo assembly{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    viewport.viewportCount = 1;
    viewport.scissorCount = 1;
    VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    raster.polygonMode = VK_POLYGON_MODE_FILL;
    raster.cullMode = VK_CULL_MODE_NONE;  // leaves are two-sided; glTF winding is not trusted
    raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
    raster.lineWidth = 1.f;
    if (shadowPass) {
        // Slope-scaled bias against acne on surfaces grazing the light; the shader adds a normal offset.
        raster.depthBiasEnable = VK_TRUE;
        raster.depthBiasSlopeFactor = 1.5f;
        raster.depthBiasConstantFactor = 0.f;
    }
    VkPipelineMultisampleStateCreateInfo multisample{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
    VkPipelineDepthStencilStateCreateInfo depth{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    depth.depthTestEnable = VK_TRUE;
    depth.depthWriteEnable = VK_TRUE;
    depth.depthCompareOp = VK_COMPARE_OP_LESS;
    VkPipelineColorBlendAttachmentState blendAttachment{};
    blendAttachment.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT |
                                     VK_COLOR_COMPONENT_A_BIT;
    VkPipelineColorBlendStateCreateInfo blend{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    blend.attachmentCount = shadowPass ? 0 : 1;
    blend.pAttachments = &blendAttachment;
    const VkDynamicState dynamicStates[2] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dynamic.dynamicStateCount = 2;
    dynamic.pDynamicStates = dynamicStates;

    VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
    rendering.colorAttachmentCount = shadowPass ? 0 : 1;
    rendering.pColorAttachmentFormats = &kColorFormat;
    rendering.depthAttachmentFormat = kDepthFormat;

    VkGraphicsPipelineCreateInfo info{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO, &rendering};
    info.stageCount = 2;
    info.pStages = stages;
    info.pVertexInputState = &vertexInput;
    info.pInputAssemblyState = &assembly;
    info.pViewportState = &viewport;
    info.pRasterizationState = &raster;
    info.pMultisampleState = &multisample;
    info.pDepthStencilState = &depth;
    info.pColorBlendState = &blend;
    info.pDynamicState = &dynamic;
    info.layout = layout;
    VkPipeline pipe = VK_NULL_HANDLE;
    check(vkCreateGraphicsPipelines(device_, VK_NULL_HANDLE, 1, &info, nullptr, &pipe), "vkCreateGraphicsPipelines");
    cleanup_.add([this, pipe] { vkDestroyPipeline(device_, pipe, nullptr); });
    return pipe;
}

void Renderer::render(const scene::Scene& scene, const RenderSettings& s, const PackedScene& packed,
                      const Camera& camera, RenderedImage* out, RenderStats* stats) {
    FeatureReport& report = stats->features;
    report = {};
    auto addBuffer = [&](const char* name, const host::HostBuffer& b) {
        VkMemoryRequirements req{};
        vkGetBufferMemoryRequirements(device_, b.buffer, &req);
        report.resources.push_back({name, uint64_t(req.size)});
    };
    auto addImage = [&](const std::string& name, const host::HostImage& img) {
        VkMemoryRequirements req{};
        vkGetImageMemoryRequirements(device_, img.image, &req);
        report.resources.push_back({name, uint64_t(req.size)});
    };

    // ---- the feature plan: what this scene and these settings need (docs/features.md) ----
    const bool canopyMode = s.lighting == Lighting::Canopy;
    const bool wantDirectTerm = s.terms == Terms::Direct || s.terms == Terms::Complete;
    bool hasLeafDraws = false, hasSurfaceDraws = false;
    for (const Draw& d : packed.draws) (d.push.params.y < 0.5f ? hasLeafDraws : hasSurfaceDraws) = true;
    bool translucentLeaves = false;
    for (const scene::Leaf& leaf : scene.leaves) translucentLeaves |= !(leaf.transparency <= 0.f);
    // The light pass exists only for foliage whose shadows some pixel reads (direct term).
    const bool lightPassNeeded = canopyMode && hasLeafDraws && scene.hasFoliage() && wantDirectTerm;
    const bool bakedAmbient = canopyMode && scene.hasBakedAmbient() && hasLeafDraws;
    const bool onePipeline = !canopyMode || s.forceAllPaths;
    const uint32_t vertexStride = bakedAmbient ? uint32_t(sizeof(Vertex)) : 32u;

    // ---- geometry (host-visible buffers: written once, read by one frame) ----
    host::HostBuffer vertexBuffer = buffer(packed.vertices.size() * vertexStride, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    for (size_t v = 0; v < packed.vertices.size(); ++v)
        std::memcpy(static_cast<uint8_t*>(vertexBuffer.mapped) + v * vertexStride, &packed.vertices[v], vertexStride);
    host::HostBuffer indexBuffer = buffer(packed.indices.size() * sizeof(uint32_t), VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
    std::memcpy(indexBuffer.mapped, packed.indices.data(), packed.indices.size() * sizeof(uint32_t));
    addBuffer(bakedAmbient ? "renderer.vertices (56 B: + baked ambient)" : "renderer.vertices (32 B)", vertexBuffer);
    addBuffer("renderer.indices", indexBuffer);

    // ---- cameras ----
    const glm::vec3 toLight = -glm::normalize(s.lightDirection);
    const float aspect = float(s.width) / float(s.height);
    const glm::vec3 center = 0.5f * (packed.allLo + packed.allHi);
    const float radius = std::max(0.5f * glm::length(packed.allHi - packed.allLo), 1e-3f);
    const float distance = glm::length(camera.position - center);
    const float zNear = std::max(distance - radius * 1.05f, radius * 1e-3f);
    const float zFar = distance + radius * 1.05f;
    const glm::mat4 view = glm::lookAt(camera.position, camera.target, camera.up);
    const glm::mat4 viewProj = perspectiveVk(glm::radians(camera.fovYDegrees), aspect, zNear, zFar) * view;

    // Light: orthographic, x/y fitted to the casters, depth to the whole scene (receivers included).
    const bool hasCasters = packed.casterLo.x <= packed.casterHi.x;
    const glm::vec3 fitLo = hasCasters ? packed.casterLo : packed.allLo, fitHi = hasCasters ? packed.casterHi : packed.allHi;
    const glm::vec3 lightUp = std::abs(toLight.y) > 0.99f ? glm::vec3(0.f, 0.f, 1.f) : glm::vec3(0.f, 1.f, 0.f);
    const glm::mat4 lightView = glm::lookAt(center + toLight * radius * 2.f, center, lightUp);
    glm::vec3 lo(INFINITY), hi(-INFINITY), zlo(INFINITY), zhi(-INFINITY);
    for (int corner = 0; corner < 8; ++corner) {
        const glm::vec3 p((corner & 1) ? fitHi.x : fitLo.x, (corner & 2) ? fitHi.y : fitLo.y, (corner & 4) ? fitHi.z : fitLo.z);
        const glm::vec3 v = glm::vec3(lightView * glm::vec4(p, 1.f));
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
        const glm::vec3 q((corner & 1) ? packed.allHi.x : packed.allLo.x, (corner & 2) ? packed.allHi.y : packed.allLo.y,
                          (corner & 4) ? packed.allHi.z : packed.allLo.z);
        const glm::vec3 w = glm::vec3(lightView * glm::vec4(q, 1.f));
        zlo = glm::min(zlo, w);
        zhi = glm::max(zhi, w);
    }
    const float pad = 0.02f * std::max(hi.x - lo.x, hi.y - lo.y) + 1e-3f;
    lo -= glm::vec3(pad);
    hi += glm::vec3(pad);
    const float depthNear = -zhi.z - pad, depthFar = -zlo.z + pad;
    const glm::mat4 lightViewProj = orthoVk(lo.x, hi.x, lo.y, hi.y, depthNear, depthFar) * lightView;
    const float shadowTexelWorld = std::max(hi.x - lo.x, hi.y - lo.y) / float(s.shadowMapSize);

    FrameUniforms frame{};
    frame.viewProj = viewProj;
    frame.lightViewProj = lightViewProj;
    frame.cameraPosition = glm::vec4(camera.position, 1.f);
    frame.toLight = glm::vec4(toLight, 1.5f * shadowTexelWorld);
    frame.lightColor = glm::vec4(s.lightColor, 2.f * shadowTexelWorld / (depthFar - depthNear));
    frame.ambientColor = glm::vec4(s.ambientColor, 0.f);
    // The depth pass runs in baseline always, in Canopy only for the occluders' sharp shadows.
    const bool depthPass = !canopyMode || (s.occluderShadows && hasCasters);
    frame.options = glm::vec4(s.pcf ? 1.f : 0.f, float(int(s.terms)), 1.f / float(s.shadowMapSize), depthPass ? 1.f : 0.f);

    // ---- Canopy light pass (Canopy mode) or an empty 1x1 stand-in map (baseline) ----
    LightMapInfo lightInfo{};
    LightPass* lightPass = nullptr;
    host::HostImage emptyLightMap{};
    if (lightPassNeeded) {
        report.canopyContext = true;
        Context* context = nullptr;
        if (createContext(host_.contextDesc(&Renderer::collectMessage, &canopyMessages_), &context) != Result::Success)
            throw std::runtime_error("canopy::createContext refused the device: " + canopyMessages_);
        cleanup_.add([context] { destroyContext(context); });
        const scene::CanopyGeometry geometry = scene::buildCanopyGeometry(scene, false, 256);
        LightPassDesc desc;
        desc.geometry = geometry.geometry();
        desc.masks = geometry.masks();
        desc.width = desc.height = s.lightMapSize;
        desc.forceCountWeighting = s.forceAllPaths;
        desc.reuseUnchangedMap = s.reuseLightMap;
        MemoryReport memory;
        if (queryLightPassMemory(context, desc, &memory) == Result::Success)
            for (uint32_t i = 0; i < memory.count; ++i)
                report.resources.push_back({std::string("canopy.") + memory.entries[i].name, uint64_t(memory.entries[i].bytes)});
        if (createLightPass(context, desc, &lightPass) != Result::Success)
            throw std::runtime_error("canopy::createLightPass failed: " + canopyMessages_);
        cleanup_.add([lightPass] { destroyLightPass(lightPass); });
        DirectionalLight light;
        light.direction[0] = s.lightDirection.x;
        light.direction[1] = s.lightDirection.y;
        light.direction[2] = s.lightDirection.z;
        if (setLight(lightPass, light) != Result::Success) throw std::runtime_error("canopy::setLight failed: " + canopyMessages_);
        lightInfo = lightMapInfo(lightPass);
        std::memcpy(&frame.worldToLight[0][0], lightInfo.worldToLight, sizeof lightInfo.worldToLight);
        // The receivers' representative leaf transparency: the mean over the leaves.
        double alphaSum = 0.0;
        for (const scene::Leaf& leaf : scene.leaves) alphaSum += leaf.transparency;
        const float sceneAlpha = scene.leaves.empty() ? 0.3f : float(alphaSum / double(scene.leaves.size()));
        frame.ambientColor.w = canopy::leafLogOverOpacity(sceneAlpha);  // the receivers' transmittance constant
        frame.canopy = glm::vec4(1.f, float(int(s.model)), sceneAlpha,
                                 scene.hasBakedAmbient() ? 1.f : 0.f);
        const LightPassFeatures chosen = lightPassFeatures(lightPass);
        PipelineUse use{"canopy.light_pass", {{"use_alpha_mask", chosen.alphaMasks ? 1 : 0},
                                              {"count_weighting", chosen.countWeighting ? 1 : 0}}};
        report.pipelines.push_back(use);
        // The map-initialising draw exists only where Canopy chose it (CPU devices, LightMapInit).
        if (chosen.initByDraw) report.pipelines.push_back({"canopy.light_map_init", {{"init_by_draw", 1}}});
    } else {
        // Baseline, or Canopy with nothing to shadow (no foliage / no direct term): the empty 1x1
        // stand-in (Zn = 1 > Zf = 0, count 0) reads as "no foliage here" (visibility 1).
        emptyLightMap = image(VK_FORMAT_R32G32B32A32_SFLOAT, {1, 1}, VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                              VK_IMAGE_ASPECT_COLOR_BIT);
        addImage("renderer.empty_light_map", emptyLightMap);
        frame.worldToLight = glm::mat4(1.f);
        frame.canopy = canopyMode ? glm::vec4(1.f, float(int(s.model)), 0.3f, 0.f) : glm::vec4(0.f);
        if (canopyMode) frame.ambientColor.w = canopy::leafLogOverOpacity(0.3f);
    }
    host::HostBuffer frameBuffer = buffer(sizeof(FrameUniforms), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    std::memcpy(frameBuffer.mapped, &frame, sizeof frame);

    // ---- images ----
    const VkExtent2D extent{s.width, s.height};
    host::HostImage color = image(kColorFormat, extent, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                                  VK_IMAGE_ASPECT_COLOR_BIT);
    host::HostImage depth = image(kDepthFormat, extent, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, VK_IMAGE_ASPECT_DEPTH_BIT);
    addImage("renderer.color", color);
    addImage("renderer.depth", depth);
    // Without a depth pass the shadow map is never rendered nor sampled (kDepthMap = 0): a 1x1
    // stand-in keeps the descriptor set complete instead of shadowMapSize^2 texels.
    const VkExtent2D shadowExtent = depthPass ? VkExtent2D{s.shadowMapSize, s.shadowMapSize} : VkExtent2D{1, 1};
    host::HostImage shadow = image(kDepthFormat, shadowExtent,
                                   VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT,
                                   VK_IMAGE_ASPECT_DEPTH_BIT);
    addImage(depthPass ? "renderer.shadow_map" : "renderer.shadow_map (1x1 stand-in)", shadow);

    // Textures used by some draw, uploaded as sRGB (glTF base colour) + the 1x1 white stand-in.
    std::vector<int> usedTextures;
    for (const Draw& d : packed.draws)
        if (d.texture >= 0 && std::find(usedTextures.begin(), usedTextures.end(), d.texture) == usedTextures.end())
            usedTextures.push_back(d.texture);
    stats->textures = usedTextures.size();
    struct Upload {
        host::HostImage image;
        VkDeviceSize offset;
        uint32_t width, height;
    };
    std::vector<Upload> uploads;
    VkDeviceSize stagingBytes = 4;
    for (int t : usedTextures) stagingBytes += scene.textures[t].rgba.size();
    host::HostBuffer staging = buffer(stagingBytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
    addBuffer("renderer.texture_staging", staging);
    const uint8_t white[4] = {255, 255, 255, 255};
    std::memcpy(staging.mapped, white, 4);
    uploads.push_back({image(VK_FORMAT_R8G8B8A8_SRGB, {1, 1}, VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                             VK_IMAGE_ASPECT_COLOR_BIT), 0, 1, 1});
    VkDeviceSize offset = 4;
    for (int t : usedTextures) {
        const scene::Texture& tex = scene.textures[t];
        std::memcpy(static_cast<uint8_t*>(staging.mapped) + offset, tex.rgba.data(), tex.rgba.size());
        uploads.push_back({image(VK_FORMAT_R8G8B8A8_SRGB, {tex.width, tex.height},
                                 VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT, VK_IMAGE_ASPECT_COLOR_BIT),
                           offset, tex.width, tex.height});
        offset += tex.rgba.size();
    }

    // ---- samplers, descriptors ----
    VkSamplerCreateInfo samplerInfo{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    samplerInfo.magFilter = samplerInfo.minFilter = VK_FILTER_LINEAR;
    samplerInfo.addressModeU = samplerInfo.addressModeV = samplerInfo.addressModeW = VK_SAMPLER_ADDRESS_MODE_REPEAT;
    samplerInfo.maxLod = 0.f;
    VkSampler textureSampler = VK_NULL_HANDLE;
    check(vkCreateSampler(device_, &samplerInfo, nullptr, &textureSampler), "vkCreateSampler");
    cleanup_.add([this, textureSampler] { vkDestroySampler(device_, textureSampler, nullptr); });
    // Shadow compare sampler: linear filtering gives the hardware 2x2 PCF; outside = lit (shader checks too).
    samplerInfo.addressModeU = samplerInfo.addressModeV = samplerInfo.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    samplerInfo.compareEnable = VK_TRUE;
    samplerInfo.compareOp = VK_COMPARE_OP_LESS_OR_EQUAL;
    // Without PCF the shadow test is ONE nearest tap (the fair counterpart of the light map's one
    // texelFetch); with PCF each of the 3x3 taps is a hardware-filtered 2x2 compare.
    if (!s.pcf) samplerInfo.magFilter = samplerInfo.minFilter = VK_FILTER_NEAREST;
    VkSampler shadowSampler = VK_NULL_HANDLE;
    check(vkCreateSampler(device_, &samplerInfo, nullptr, &shadowSampler), "vkCreateSampler");
    cleanup_.add([this, shadowSampler] { vkDestroySampler(device_, shadowSampler, nullptr); });
    samplerInfo.compareEnable = VK_FALSE;
    samplerInfo.magFilter = samplerInfo.minFilter = VK_FILTER_NEAREST;
    VkSampler nearestSampler = VK_NULL_HANDLE;
    check(vkCreateSampler(device_, &samplerInfo, nullptr, &nearestSampler), "vkCreateSampler");
    cleanup_.add([this, nearestSampler] { vkDestroySampler(device_, nearestSampler, nullptr); });

    VkDescriptorSetLayoutBinding textureBinding{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
    VkDescriptorSetLayoutCreateInfo layoutInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    layoutInfo.bindingCount = 1;
    layoutInfo.pBindings = &textureBinding;
    VkDescriptorSetLayout textureLayout = VK_NULL_HANDLE;
    check(vkCreateDescriptorSetLayout(device_, &layoutInfo, nullptr, &textureLayout), "vkCreateDescriptorSetLayout");
    cleanup_.add([this, textureLayout] { vkDestroyDescriptorSetLayout(device_, textureLayout, nullptr); });
    VkDescriptorSetLayoutBinding frameBindings[3] = {
        {0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {1, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr}};
    layoutInfo.bindingCount = 3;
    layoutInfo.pBindings = frameBindings;
    VkDescriptorSetLayout frameLayout = VK_NULL_HANDLE;
    check(vkCreateDescriptorSetLayout(device_, &layoutInfo, nullptr, &frameLayout), "vkCreateDescriptorSetLayout");
    cleanup_.add([this, frameLayout] { vkDestroyDescriptorSetLayout(device_, frameLayout, nullptr); });

    const VkPushConstantRange pushRange{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(DrawPush)};
    VkDescriptorSetLayout setLayouts[2] = {textureLayout, frameLayout};
    VkPipelineLayoutCreateInfo pipelineLayoutInfo{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    pipelineLayoutInfo.pushConstantRangeCount = 1;
    pipelineLayoutInfo.pPushConstantRanges = &pushRange;
    pipelineLayoutInfo.setLayoutCount = 1;  // the shadow pass reads textures only
    pipelineLayoutInfo.pSetLayouts = setLayouts;
    VkPipelineLayout shadowLayout = VK_NULL_HANDLE, mainLayout = VK_NULL_HANDLE;
    check(vkCreatePipelineLayout(device_, &pipelineLayoutInfo, nullptr, &shadowLayout), "vkCreatePipelineLayout");
    cleanup_.add([this, shadowLayout] { vkDestroyPipelineLayout(device_, shadowLayout, nullptr); });
    pipelineLayoutInfo.setLayoutCount = 2;
    check(vkCreatePipelineLayout(device_, &pipelineLayoutInfo, nullptr, &mainLayout), "vkCreatePipelineLayout");
    cleanup_.add([this, mainLayout] { vkDestroyPipelineLayout(device_, mainLayout, nullptr); });

    const uint32_t textureSets = uint32_t(uploads.size());
    VkDescriptorPoolSize poolSizes[2] = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, textureSets + 2},
                                         {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1}};
    VkDescriptorPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    poolInfo.maxSets = textureSets + 1;
    poolInfo.poolSizeCount = 2;
    poolInfo.pPoolSizes = poolSizes;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    check(vkCreateDescriptorPool(device_, &poolInfo, nullptr, &pool), "vkCreateDescriptorPool");
    cleanup_.add([this, pool] { vkDestroyDescriptorPool(device_, pool, nullptr); });

    std::vector<VkDescriptorSetLayout> allocLayouts(textureSets, textureLayout);
    allocLayouts.push_back(frameLayout);
    std::vector<VkDescriptorSet> sets(allocLayouts.size());
    VkDescriptorSetAllocateInfo allocInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    allocInfo.descriptorPool = pool;
    allocInfo.descriptorSetCount = uint32_t(allocLayouts.size());
    allocInfo.pSetLayouts = allocLayouts.data();
    check(vkAllocateDescriptorSets(device_, &allocInfo, sets.data()), "vkAllocateDescriptorSets");
    std::vector<VkDescriptorImageInfo> imageInfos(textureSets + 2);
    std::vector<VkWriteDescriptorSet> writes;
    for (uint32_t i = 0; i < textureSets; ++i) {
        imageInfos[i] = {textureSampler, uploads[i].image.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
        VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        w.dstSet = sets[i];
        w.descriptorCount = 1;
        w.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
        w.pImageInfo = &imageInfos[i];
        writes.push_back(w);
    }
    const VkDescriptorSet frameSet = sets.back();
    imageInfos[textureSets] = {shadowSampler, shadow.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    const VkDescriptorBufferInfo frameInfo{frameBuffer.buffer, 0, sizeof(FrameUniforms)};
    VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstSet = frameSet;
    w.dstBinding = 0;
    w.descriptorCount = 1;
    w.descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    w.pBufferInfo = &frameInfo;
    writes.push_back(w);
    w.dstBinding = 1;
    w.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
    w.pBufferInfo = nullptr;
    w.pImageInfo = &imageInfos[textureSets];
    writes.push_back(w);
    imageInfos[textureSets + 1] = lightPass
        ? VkDescriptorImageInfo{lightInfo.sampler, lightInfo.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL}
        : VkDescriptorImageInfo{nearestSampler, emptyLightMap.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    w.dstBinding = 2;
    w.pImageInfo = &imageInfos[textureSets + 1];
    writes.push_back(w);
    vkUpdateDescriptorSets(device_, uint32_t(writes.size()), writes.data(), 0, nullptr);
    auto textureSetOf = [&](int texture) {
        if (texture < 0) return sets[0];
        const size_t slot = size_t(std::find(usedTextures.begin(), usedTextures.end(), texture) - usedTextures.begin());
        return sets[slot + 1];
    };

    for (size_t i = 0; i < uploads.size(); ++i)
        addImage(i == 0 ? std::string("renderer.white_texture") : "renderer.texture " + std::to_string(usedTextures[i - 1]),
                 uploads[i].image);
    addBuffer("renderer.frame_uniforms", frameBuffer);

    // ---- pipelines, created for the surfaces present only ----
    VkPipeline shadowPipeline = VK_NULL_HANDLE;
    if (depthPass) {
        // Position + texcoord sit at the same offsets in either vertex layout; only the stride differs.
        shadowPipeline = pipeline(shadowLayout, shader(scene_shadow_vert, sizeof scene_shadow_vert),
                                  shader(scene_shadow_frag, sizeof scene_shadow_frag), true, vertexStride);
        report.pipelines.push_back({"renderer.shadow_depth", {}});
    }
    static const char* const kVariantNames[7] = {"lighting", "terms", "model", "depth_map", "pcf", "baked_ambient", "surface"};
    const VkShaderModule mainVert = shader(scene_main_vert, sizeof scene_main_vert);
    const VkShaderModule mainFrag = shader(scene_main_frag, sizeof scene_main_frag);
    // The frame's variant as specialization constants (glsl/scene_main.frag constant_id 0..6).
    auto mainPipelineFor = [&](int surface, const char* name) {
        const int32_t variant[7] = {canopyMode ? 1 : 0, int32_t(s.terms), int32_t(s.model),
                                    depthPass ? 1 : 0, s.pcf ? 1 : 0, bakedAmbient ? 1 : 0, surface};
        VkSpecializationMapEntry variantEntries[7];
        for (uint32_t i = 0; i < 7; ++i) variantEntries[i] = {i, uint32_t(i * sizeof(int32_t)), sizeof(int32_t)};
        const VkSpecializationInfo variantInfo{7, variantEntries, sizeof variant, variant};
        PipelineUse use{name, {}};
        for (int i = 0; i < 7; ++i) use.specConstants.push_back({kVariantNames[i], variant[i]});
        report.pipelines.push_back(use);
        return pipeline(mainLayout, mainVert, mainFrag, false, vertexStride, &variantInfo);
    };
    VkPipeline allPipeline = VK_NULL_HANDLE, leafPipeline = VK_NULL_HANDLE, surfacePipeline = VK_NULL_HANDLE;
    if (onePipeline) {
        allPipeline = mainPipelineFor(0, "renderer.main");
    } else {
        if (hasLeafDraws) leafPipeline = mainPipelineFor(1, "renderer.main.leaves");
        if (hasSurfaceDraws) surfacePipeline = mainPipelineFor(2, "renderer.main.receivers");
    }
    auto pipelineOf = [&](const Draw& d) {
        if (allPipeline) return allPipeline;
        return d.push.params.y < 0.5f ? leafPipeline : surfacePipeline;
    };

    // ---- record + submit ----
    Result lightPassResult = Result::Success;
    // Timestamps of the timed frames: before the light pass, after it, after the depth pass, after the main pass.
    VkQueryPool queryPool = VK_NULL_HANDLE;
    if (s.timedFrames > 0) {
        VkQueryPoolCreateInfo queryInfo{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        queryInfo.queryType = VK_QUERY_TYPE_TIMESTAMP;
        queryInfo.queryCount = 4;
        check(vkCreateQueryPool(device_, &queryInfo, nullptr, &queryPool), "vkCreateQueryPool");
        cleanup_.add([this, queryPool] { vkDestroyQueryPool(device_, queryPool, nullptr); });
    }
    auto timestamp = [&](VkCommandBuffer cmd, uint32_t query) {
        if (queryPool != VK_NULL_HANDLE) vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, queryPool, query);
    };
    auto recordShadowPass = [&](VkCommandBuffer cmd) {
        // Shadow map.
        host::imageBarrier(cmd, shadow.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);
        VkRenderingAttachmentInfo shadowDepth{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        shadowDepth.imageView = shadow.view;
        shadowDepth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
        shadowDepth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        shadowDepth.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        shadowDepth.clearValue.depthStencil = {1.f, 0};
        VkRenderingInfo shadowRendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
        shadowRendering.renderArea = {{0, 0}, shadowExtent};
        shadowRendering.layerCount = 1;
        shadowRendering.pDepthAttachment = &shadowDepth;
        vkCmdBeginRendering(cmd, &shadowRendering);
        VkViewport vp{0.f, 0.f, float(shadowExtent.width), float(shadowExtent.height), 0.f, 1.f};
        VkRect2D scissor{{0, 0}, shadowExtent};
        vkCmdSetViewport(cmd, 0, 1, &vp);
        vkCmdSetScissor(cmd, 0, 1, &scissor);
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, shadowPipeline);
        for (const Draw& d : packed.draws) {
            if (!d.caster) continue;
            DrawPush push = d.push;
            push.lightViewProj = lightViewProj;
            const VkDescriptorSet set = textureSetOf(d.texture);
            vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, shadowLayout, 0, 1, &set, 0, nullptr);
            vkCmdPushConstants(cmd, shadowLayout, pushRange.stageFlags, 0, sizeof push, &push);
            vkCmdDrawIndexed(cmd, d.indexCount, 1, d.firstIndex, d.vertexOffset, 0);
        }
        vkCmdEndRendering(cmd);
        host::imageBarrier(cmd, shadow.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);

    };
    auto recordMainPass = [&](VkCommandBuffer cmd) {
        // Main view.
        host::imageBarrier(cmd, color.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
        host::imageBarrier(cmd, depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);
        VkRenderingAttachmentInfo colorAttachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        colorAttachment.imageView = color.view;
        colorAttachment.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        colorAttachment.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        colorAttachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        colorAttachment.clearValue.color = {{s.background.r, s.background.g, s.background.b, 0.f}};
        VkRenderingAttachmentInfo depthAttachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        depthAttachment.imageView = depth.view;
        depthAttachment.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
        depthAttachment.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        depthAttachment.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
        depthAttachment.clearValue.depthStencil = {1.f, 0};
        VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
        rendering.renderArea = {{0, 0}, extent};
        rendering.layerCount = 1;
        rendering.colorAttachmentCount = 1;
        rendering.pColorAttachments = &colorAttachment;
        rendering.pDepthAttachment = &depthAttachment;
        vkCmdBeginRendering(cmd, &rendering);
        VkViewport vp = {0.f, 0.f, float(extent.width), float(extent.height), 0.f, 1.f};
        VkRect2D scissor = {{0, 0}, extent};
        vkCmdSetViewport(cmd, 0, 1, &vp);
        vkCmdSetScissor(cmd, 0, 1, &scissor);
        vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, mainLayout, 1, 1, &frameSet, 0, nullptr);
        VkPipeline bound = VK_NULL_HANDLE;
        for (const Draw& d : packed.draws) {
            const VkPipeline wanted = pipelineOf(d);
            if (wanted != bound) vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, bound = wanted);
            const VkDescriptorSet set = textureSetOf(d.texture);
            vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, mainLayout, 0, 1, &set, 0, nullptr);
            vkCmdPushConstants(cmd, mainLayout, pushRange.stageFlags, 0, sizeof d.push, &d.push);
            vkCmdDrawIndexed(cmd, d.indexCount, 1, d.firstIndex, d.vertexOffset, 0);
        }
        vkCmdEndRendering(cmd);
    };
    auto recordFrame = [&](VkCommandBuffer cmd) {
        if (queryPool != VK_NULL_HANDLE) vkCmdResetQueryPool(cmd, queryPool, 0, 4);
        timestamp(cmd, 0);
        // The light map first: Canopy leaves the command buffer's bindings undefined.
        if (lightPass) {
            // Rasterised every frame unless reuseLightMap (LightPassDesc::reuseUnchangedMap): then once.
            ImageState consumer;
            consumer.layout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
            consumer.stage = VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT;
            consumer.access = VK_ACCESS_2_SHADER_SAMPLED_READ_BIT;
            const Result r = recordLightPass(lightPass, cmd, consumer);
            if (r != Result::Success) lightPassResult = r;
        }
        timestamp(cmd, 1);
        const VkDeviceSize zero = 0;
        vkCmdBindVertexBuffers(cmd, 0, 1, &vertexBuffer.buffer, &zero);
        vkCmdBindIndexBuffer(cmd, indexBuffer.buffer, 0, VK_INDEX_TYPE_UINT32);
        if (depthPass) recordShadowPass(cmd);
        timestamp(cmd, 2);
        recordMainPass(cmd);
        timestamp(cmd, 3);
    };
    check(host_.submitAndWait([&](VkCommandBuffer cmd) {
        // Texture uploads.
        for (const Upload& u : uploads) {
            host::imageBarrier(cmd, u.image.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                    VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                    VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
            VkBufferImageCopy region{};
            region.bufferOffset = u.offset;
            region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
            region.imageExtent = {u.width, u.height, 1};
            vkCmdCopyBufferToImage(cmd, staging.buffer, u.image.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
            host::imageBarrier(cmd, u.image.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                    VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                    VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
        }
        if (!lightPass) {
            // Empty map: Zn = 1 > Zf = 0, count 0 (never read in baseline, but must be valid).
            host::imageBarrier(cmd, emptyLightMap.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                    VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                    VK_PIPELINE_STAGE_2_CLEAR_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
            const VkClearColorValue empty{{1.f, 1.f, 1.f, 0.f}};
            const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
            vkCmdClearColorImage(cmd, emptyLightMap.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &empty, 1, &range);
            host::imageBarrier(cmd, emptyLightMap.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                    VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_CLEAR_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                    VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
        }
        if (!depthPass) {
            // Never rendered but statically used by the main shader: give it a valid layout once.
            host::imageBarrier(cmd, shadow.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                    VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                    VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
        }
        recordFrame(cmd);
    }), "render submission");
    if (lightPassResult != Result::Success)
        throw std::runtime_error(std::string("canopy::recordLightPass failed (") + resultString(lightPassResult) + "): " +
                                 canopyMessages_);

    if (lightPass && s.captureLightMap) {
        const std::vector<uint8_t> raw =
            host_.readImage(lightInfo.image, VK_FORMAT_R32G32B32A32_SFLOAT, lightInfo.extent,
                            VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);  // the consumer layout asked for
        LightMapDump& dump = out->lightMap;
        dump.width = lightInfo.extent.width;
        dump.height = lightInfo.extent.height;
        dump.rgba.resize(size_t(dump.width) * dump.height * 4);
        const float* texels = reinterpret_cast<const float*>(raw.data());
        for (size_t i = 0; i < dump.rgba.size(); i += 4) {
            // Decode (canopy_layouts.h): Zn = R, Zf = 1 - G, count = A.
            dump.rgba[i + 0] = texels[i + 0];
            dump.rgba[i + 1] = 1.f - texels[i + 1];
            dump.rgba[i + 2] = texels[i + 3];
            dump.rgba[i + 3] = 1.f;
        }
        std::memcpy(dump.worldToLight, lightInfo.worldToLight, sizeof dump.worldToLight);
        std::memcpy(dump.lightDirection, lightInfo.lightDirection, sizeof dump.lightDirection);
    }

    const std::vector<uint8_t> bytes = host_.readImage(color.image, kColorFormat, extent, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
    out->width = s.width;
    out->height = s.height;
    out->rgba.resize(size_t(s.width) * s.height * 4);
    std::memcpy(out->rgba.data(), bytes.data(), out->rgba.size() * sizeof(float));
    // Never hand NaN/Inf on: a broken pixel becomes black.
    for (float& v : out->rgba)
        if (!std::isfinite(v)) v = 0.f;
    out->rgba8 = tonemapToSrgb8(out->rgba);
    stats->camera = camera;
    for (uint32_t f = 0; f < s.timedFrames; ++f) {
        check(host_.submitAndWait(recordFrame), "timed frame submission");
        uint64_t ticks[4] = {};
        check(vkGetQueryPoolResults(device_, queryPool, 0, 4, sizeof ticks, ticks, sizeof(uint64_t),
                                    VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
              "vkGetQueryPoolResults");
        const double period = double(host_.properties().limits.timestampPeriod);
        FrameTiming t;
        t.lightPassNs = double(ticks[1] - ticks[0]) * period;
        t.depthPassNs = double(ticks[2] - ticks[1]) * period;
        t.mainPassNs = double(ticks[3] - ticks[2]) * period;
        stats->frameTimings.push_back(t);
    }

    // ---- what was decided, and why ----
    report.lightPassRasters = lightPass ? lightPassRasterCount(lightPass) : 0;
    auto decide = [&](const char* name, bool enabled, std::string reason) {
        report.features.push_back({name, enabled, std::move(reason)});
    };
    const bool hasCanopyFoliage = canopyMode && hasLeafDraws && scene.hasFoliage();
    decide("self_shadowing", lightPassNeeded,
           !canopyMode          ? "baseline lighting: foliage shadows come from the depth shadow map"
           : !hasCanopyFoliage  ? "the scene has no foliage: no Canopy pass, no Canopy allocation, no Context"
           : !wantDirectTerm    ? "no direct term is shown (terms = " + std::string(termsName(s.terms)) + "): no light pass"
                                : "foliage lit by a directional light: the light pass builds the light map");
    decide("receiver_shadows", lightPassNeeded && hasSurfaceDraws,
           !lightPassNeeded   ? "no light map this frame: receivers are lit without foliage shadows"
           : !hasSurfaceDraws ? "the scene has no receivers or occluders: no receiver pipeline, receiver path not compiled"
                              : "receivers/occluders present: their own pipeline reads the light map's visibility");
    const bool countWeighting = lightPass && lightPassFeatures(lightPass).countWeighting;
    decide("back_side_term", countWeighting,
           !lightPass          ? "no light pass"
           : translucentLeaves ? "some leaf has transparency > 0: the light map's count is opacity-weighted"
           : countWeighting    ? "forced on (forceAllPaths) although every leaf is opaque"
                               : "every leaf is opaque (alpha = 0): Eq. 3's back term and the count weight are constant; "
                                 "the opacity fetch is compiled out");
    decide("environment_map", false,
           "constant ambient colour: canopy render takes no --env, so no environment cubemap is made (canopy bake --env only)");
    decide("baked_ambient", bakedAmbient,
           bakedAmbient            ? "every foliage primitive carries baked ambient (Eq. 3): two vertex attributes fetched"
           : !canopyMode           ? "baseline lighting: constant ambient"
           : !hasCanopyFoliage     ? "no foliage"
                                   : "no baked ambient on the leaves: constant ambient, 32-byte vertices, no ambient fetch");
    decide("light_map_reuse", lightPass && s.reuseLightMap,
           !lightPass        ? "no light pass"
           : s.reuseLightMap ? "static light and foliage: the light map is rasterised once and reused (" +
                                   std::to_string(report.lightPassRasters) + " raster(s) for " +
                                   std::to_string(1 + s.timedFrames) + " frame(s))"
                             : "re-rasterised every frame (RenderSettings::reuseLightMap off: a moving light)");
    decide("occluder_depth_map", canopyMode && depthPass,
           !canopyMode ? "baseline: the depth shadow map is the baseline's shadow"
           : depthPass ? "occluderShadows: the occluders' depth map is rendered"
                       : "occluderShadows off (or no occluder): a 1x1 stand-in instead of the shadow map");
}

}  // namespace

std::string featuresJson(const FeatureReport& report) {
    auto quote = [](const std::string& text) {
        std::string out = "\"";
        for (char c : text) {
            if (c == '"' || c == '\\') out += '\\';
            if (static_cast<unsigned char>(c) < 0x20) continue;
            out += c;
        }
        return out + "\"";
    };
    std::string json = "{\n  \"features\": {";
    for (size_t i = 0; i < report.features.size(); ++i) {
        const FeatureDecision& f = report.features[i];
        json += std::string(i ? "," : "") + "\n    " + quote(f.name) + ": {\"enabled\": " + (f.enabled ? "true" : "false") +
                ", \"reason\": " + quote(f.reason) + "}";
    }
    json += "\n  },\n  \"canopy_context\": " + std::string(report.canopyContext ? "true" : "false") + ",";
    json += "\n  \"light_pass_rasters\": " + std::to_string(report.lightPassRasters) + ",";
    json += "\n  \"resources\": [";
    for (size_t i = 0; i < report.resources.size(); ++i)
        json += std::string(i ? "," : "") + "\n    {\"name\": " + quote(report.resources[i].name) +
                ", \"bytes\": " + std::to_string(report.resources[i].bytes) + "}";
    json += "\n  ],\n  \"total_bytes\": " + std::to_string(report.totalBytes()) + ",\n  \"pipelines\": [";
    for (size_t i = 0; i < report.pipelines.size(); ++i) {
        const PipelineUse& p = report.pipelines[i];
        json += std::string(i ? "," : "") + "\n    {\"name\": " + quote(p.name) + ", \"spec_constants\": {";
        for (size_t k = 0; k < p.specConstants.size(); ++k)
            json += std::string(k ? ", " : "") + quote(p.specConstants[k].first) + ": " + std::to_string(p.specConstants[k].second);
        json += "}}";
    }
    return json + "\n  ]\n}\n";
}

const char* lightingName(Lighting l) { return l == Lighting::Baseline ? "baseline" : "canopy"; }
const char* termsName(Terms t) {
    switch (t) {
        case Terms::None: return "none";
        case Terms::Ambient: return "ambient";
        case Terms::Direct: return "direct";
        default: return "complete";
    }
}
const char* modelName(Model m) { return m == Model::Paper ? "paper" : m == Model::Stepped ? "stepped" : "transmittance"; }

bool sceneBounds(const scene::Scene& scene, glm::vec3* lo, glm::vec3* hi) {
    *lo = glm::vec3(INFINITY);
    *hi = glm::vec3(-INFINITY);
    for (const scene::Primitive& p : scene.primitives)
        for (const glm::vec3& v : p.positions)
            if (finite(v)) {
                *lo = glm::min(*lo, v);
                *hi = glm::max(*hi, v);
            }
    return lo->x <= hi->x;
}

Camera defaultCamera(const scene::Scene& scene, float aspect, float fovYDegrees) {
    // Frame the tree (foliage + occluders) when there is one: a ground plane would otherwise
    // dominate the bounds and leave the tree a speck in the middle.
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (const scene::Primitive& p : scene.primitives)
        if (p.surface != scene::SurfaceClass::Receiver)
            for (const glm::vec3& v : p.positions)
                if (finite(v)) lo = glm::min(lo, v), hi = glm::max(hi, v);
    if (!(lo.x <= hi.x) && !sceneBounds(scene, &lo, &hi)) lo = hi = glm::vec3(0.f);
    const glm::vec3 center = 0.5f * (lo + hi);
    const float radius = std::max(0.5f * glm::length(hi - lo), 1e-3f);
    // 3/4 view: from the front-right, somewhat above; distance so the bounding sphere fits both fovs.
    const float fovY = glm::radians(fovYDegrees);
    const float fovX = 2.f * std::atan(std::tan(fovY * 0.5f) * aspect);
    const float distance = radius / std::sin(0.5f * std::min(fovX, fovY));
    Camera camera;
    camera.target = center;
    camera.position = center + glm::normalize(glm::vec3(0.75f, 0.35f, 1.0f)) * distance;
    camera.fovYDegrees = fovYDegrees;
    return camera;
}

std::vector<uint8_t> tonemapToSrgb8(const std::vector<float>& rgba) {
    std::vector<uint8_t> out(rgba.size());
    for (size_t i = 0; i < rgba.size(); i += 4) {
        for (int c = 0; c < 3; ++c) out[i + c] = uint8_t(std::lround(srgbOetf(rgba[i + c]) * 255.f));
        out[i + 3] = 255;
    }
    return out;
}

bool renderScene(host::VulkanHost& host, const scene::Scene& scene, const RenderSettings& settings,
                 RenderedImage* out, RenderStats* stats, std::string* error) {
    std::string localError;
    if (!error) error = &localError;
    RenderStats localStats;
    if (!stats) stats = &localStats;
    *stats = {};
    if (settings.width < 1 || settings.height < 1 || settings.width > 16384 || settings.height > 16384) {
        *error = "image size " + std::to_string(settings.width) + "x" + std::to_string(settings.height) +
                 " is out of range (1..16384)";
        return false;
    }
    if (settings.shadowMapSize < 16 || settings.shadowMapSize > 8192) {
        *error = "shadow map size " + std::to_string(settings.shadowMapSize) + " is out of range (16..8192)";
        return false;
    }
    if (!finite(settings.lightDirection) || glm::length(settings.lightDirection) < 1e-6f) {
        *error = "the light direction must be a finite, non-zero vector";
        return false;
    }
    PackedScene packed;
    if (!packScene(scene, settings.lighting == Lighting::Canopy, &packed, stats, error)) return false;
    Camera camera = defaultCamera(scene, float(settings.width) / float(settings.height), settings.fovYDegrees);
    if (settings.cameraTarget) camera.target = *settings.cameraTarget;
    if (settings.cameraPosition) camera.position = *settings.cameraPosition;
    if (!finite(camera.position) || !finite(camera.target) || glm::length(camera.position - camera.target) < 1e-6f) {
        *error = "the camera position and target must be finite and distinct";
        return false;
    }
    const glm::vec3 forward = glm::normalize(camera.target - camera.position);
    if (std::abs(forward.y) > 0.9999f) camera.up = glm::vec3(0.f, 0.f, -1.f);  // looking straight down/up
    try {
        Renderer renderer(host);
        renderer.render(scene, settings, packed, camera, out, stats);
    } catch (const std::exception& e) {
        vkDeviceWaitIdle(host.device());
        *error = std::string("rendering failed: ") + e.what();
        return false;
    }
    return true;
}

// ---- the hand-made test tree ----
namespace {
struct Random {
    uint32_t state;
    float next() {  // xorshift32 -> [0,1): the same sequence on every platform
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        return float(state >> 8) / 16777216.f;
    }
};

void addQuad(scene::Primitive& p, glm::vec3 origin, glm::vec3 u, glm::vec3 v, glm::vec3 normal) {
    const uint32_t base = uint32_t(p.positions.size());
    const glm::vec3 corners[4] = {origin, origin + u, origin + u + v, origin + v};
    const glm::vec2 uvs[4] = {{0.f, 1.f}, {1.f, 1.f}, {1.f, 0.f}, {0.f, 0.f}};
    for (int i = 0; i < 4; ++i) {
        p.positions.push_back(corners[i]);
        p.normals.push_back(normal);
        p.texcoords.push_back(uvs[i]);
    }
    for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) p.indices.push_back(base + i);
}
}  // namespace

scene::Scene makeTestTree(uint32_t leafCount, uint32_t seed, bool ground) {
    scene::Scene s;
    s.source = "test-tree(leaves=" + std::to_string(leafCount) + ", seed=" + std::to_string(seed) + ")";
    // Materials: 0 bark, 1 leaf (alpha-masked texture 0), 2 ground.
    scene::Material bark;
    bark.name = "bark";
    bark.baseColor = glm::vec4(0.30f, 0.20f, 0.12f, 1.f);
    scene::Material leaf;
    leaf.name = "leaf";
    leaf.baseColor = glm::vec4(1.f);
    leaf.baseColorTexture = 0;
    leaf.alphaMode = scene::AlphaMode::Mask;
    leaf.doubleSided = true;
    scene::Material soil;
    soil.name = "ground";
    soil.baseColor = glm::vec4(0.35f, 0.33f, 0.25f, 1.f);
    s.materials = {bark, leaf, soil};
    // 16x16 leaf texture: a green ellipse, transparent outside.
    scene::Texture tex;
    tex.name = "test-leaf";
    tex.width = tex.height = 16;
    for (uint32_t y = 0; y < 16; ++y)
        for (uint32_t x = 0; x < 16; ++x) {
            const float dx = (x + 0.5f) / 8.f - 1.f, dy = (y + 0.5f) / 8.f - 1.f;
            const bool inside = dx * dx / 0.55f + dy * dy < 1.f;
            tex.rgba.insert(tex.rgba.end(), {uint8_t(70 + 4 * x), uint8_t(140 + 3 * y), 40, uint8_t(inside ? 255 : 0)});
        }
    s.textures.push_back(tex);

    scene::Primitive trunk;
    trunk.name = "trunk";
    trunk.surface = scene::SurfaceClass::Occluder;
    trunk.material = 0;
    const float r = 0.15f, h = 3.2f;
    addQuad(trunk, {-r, 0, r}, {2 * r, 0, 0}, {0, h, 0}, {0, 0, 1});
    addQuad(trunk, {r, 0, -r}, {-2 * r, 0, 0}, {0, h, 0}, {0, 0, -1});
    addQuad(trunk, {r, 0, r}, {0, 0, -2 * r}, {0, h, 0}, {1, 0, 0});
    addQuad(trunk, {-r, 0, -r}, {0, 0, 2 * r}, {0, h, 0}, {-1, 0, 0});
    s.primitives.push_back(trunk);

    scene::Primitive leaves;
    leaves.name = "leaves";
    leaves.surface = scene::SurfaceClass::Foliage;
    leaves.material = 1;
    Random rng{seed * 2654435761u + 12345u};
    const glm::vec3 crown(0.f, 3.8f, 0.f);
    for (uint32_t i = 0; i < leafCount; ++i) {
        glm::vec3 p;
        do p = glm::vec3(rng.next(), rng.next(), rng.next()) * 2.f - 1.f;
        while (glm::dot(p, p) > 1.f);
        const glm::vec3 center = crown + p * glm::vec3(1.7f, 1.2f, 1.7f);
        glm::vec3 n;
        do n = glm::vec3(rng.next(), rng.next(), rng.next()) * 2.f - 1.f;
        while (glm::dot(n, n) > 1.f || glm::dot(n, n) < 0.01f);
        n = glm::normalize(n);
        const glm::vec3 helper = std::abs(n.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        const glm::vec3 u = glm::normalize(glm::cross(helper, n)) * 0.4f;
        const glm::vec3 v = glm::cross(n, u);
        const uint32_t firstTriangle = uint32_t(leaves.indices.size() / 3);
        addQuad(leaves, center - 0.5f * (u + v), u, v, n);
        for (int k = 0; k < 4; ++k) leaves.leafIds.push_back(i + 1);
        scene::Leaf l;
        l.primitive = 1;
        l.firstTriangle = firstTriangle;
        l.triangleCount = 2;
        l.transparency = leaf.transparency;
        s.leaves.push_back(l);
    }
    s.primitives.push_back(leaves);

    if (ground) {
        scene::Primitive g;
        g.name = "ground";
        g.surface = scene::SurfaceClass::Receiver;
        g.material = 2;
        addQuad(g, {-5, 0, 5}, {10, 0, 0}, {0, 0, -10}, {0, 1, 0});
        s.primitives.push_back(g);
    }
    return s;
}

}  // namespace canopy::render
