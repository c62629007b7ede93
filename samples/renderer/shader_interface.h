// The C++ side of the sample renderer's shader interface (glsl/scene_common.glsl,
// glsl/scene_frame.glsl, glsl/scene_main.{vert,frag}): push constants, the frame's uniform block,
// the vertex, descriptor bindings and specialization constants. Change both sides together.
#pragma once

#include <canopy/canopy_layouts.h>

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>

namespace canopy::render {

// DrawPush in scene_common.glsl (std430 == C++ layout: mat4 + 3 vec4).
struct DrawPush {
    glm::mat4 lightViewProj;  // shadow pass: world -> light clip
    glm::vec4 baseColor;      // linear RGBA factor of the material
    glm::vec4 params;         // x alpha cutoff (< 0: none), y surface class, z textured, w two-sided
    glm::vec4 leaf;           // x transparency, y thickness, z log(a)/(1-a), w e^{-s_i} e^{-s_o}
};
static_assert(sizeof(DrawPush) == 112);

// FrameUniforms in scene_frame.glsl (std140: mat4 and vec4 only, no padding).
struct FrameUniforms {
    glm::mat4 viewProj;
    glm::mat4 lightViewProj;
    glm::vec4 cameraPosition;
    glm::vec4 toLight;       // w: normal offset of the shadow lookup (world units)
    glm::vec4 lightColor;    // w: depth bias (shadow map depth units)
    glm::vec4 ambientColor;  // w: the receivers' transmittance constant
    glm::vec4 options;       // x PCF, y terms, z shadow texel (uv), w depth map rendered
    glm::mat4 worldToLight;  // Canopy: light 0's LightMapInfo::worldToLight (the lights' own are in SceneLightsBlock)
    glm::vec4 canopy;        // x Canopy lighting, y model, z scene leaf transparency, w baked ambient
    glm::vec4 windDirection; // canopy_layouts.h WindFrame::direction (xyz world, w strength), zero without wind
    glm::vec4 windPhases;    // WindFrame::phases
};

// One light of the frame as glsl/scene_lights.glsl reads it (std140: Canopy's block, then vec4s).
inline constexpr uint32_t kShaderMaxLights = 8;  // kMaxSceneLights (scene_lights.h)
struct ShaderLight {
    layout::CascadeShading canopy;  // this light's Canopy shading block (LightCascadesInfo::shading); zero in baseline
    glm::vec4 toLight;   // xyz: directional: the unit vector towards the light; spot, point: its position. w: LightKind
    glm::vec4 color;     // rgb: directional: radiance; spot, point: intensity (irradiance at distance 1). w: range
    glm::vec4 spot;      // xyz: the spot's axis (the way it shines), w: cos(outer half angle)
    glm::vec4 falloff;   // x: cos(inner half angle), y: the distance below which the inverse square stops growing
};
static_assert(sizeof(ShaderLight) % 16 == 0);
// SceneLights in scene_lights.glsl (set 1, kBindingLights).
struct SceneLightsBlock {
    glm::vec4 count;     // x: lights in use
    ShaderLight lights[kShaderMaxLights];
};

// The surface class as scene_common.glsl reads it from DrawPush::params.y.
inline constexpr float kClassFoliage = 0.f, kClassOccluder = 1.f, kClassReceiver = 2.f;

// The interleaved vertex: position, normal, texcoord (the 32-byte prefix every pipeline reads),
// then the baked ambient front/back (read only when the scene has it: kBakedAmbient).
struct Vertex {
    glm::vec3 position, normal;
    glm::vec2 texcoord;
    glm::vec3 ambientFront, ambientBack;
};
static_assert(sizeof(Vertex) == 56);
inline constexpr uint32_t kUnbakedVertexStride = 32;  // position + normal + texcoord
static_assert(offsetof(Vertex, ambientFront) == kUnbakedVertexStride);

// Vertex input locations (scene_main.vert, scene_shadow.vert).
inline constexpr uint32_t kAttrPosition = 0, kAttrNormal = 1, kAttrTexcoord = 2, kAttrAmbientFront = 3,
                          kAttrAmbientBack = 4;

// Descriptor sets: set 0 = the draw's base colour texture; set 1 = the frame (scene_frame.glsl).
inline constexpr uint32_t kSetTexture = 0, kSetFrame = 1;
// kBindingLightMaps: an array of kShaderMaxLights sampler2DArray, one per light (slots past the lights
// hold an empty 1x1 map); kBindingLights: SceneLightsBlock.
inline constexpr uint32_t kBindingFrameUniforms = 0, kBindingShadowMap = 1, kBindingLightMaps = 2;
// Set 1, binding 3: the wind weights, one canopy_layouts.h WindVertex per packed vertex (read by
// gl_VertexIndex in scene_main.vert; one zero record without wind).
inline constexpr uint32_t kBindingWindVertices = 3, kBindingLights = 4;

// Specialization constants of scene_main.{vert,frag}, constant_id 0..12, in this order. light_count: the
// lights shaded (1..kShaderMaxLights); spot_lights / point_lights: 1 when some light is of that kind (0
// leaves that kind's code out of the pipeline).
// light_filter: 1 = the filtered lookup of directional light maps (RenderSettings::lightLookup).
inline constexpr uint32_t kMainVariantCount = 13;
inline constexpr const char* kMainVariantNames[kMainVariantCount] = {
    "lighting", "terms", "model", "depth_map", "pcf", "baked_ambient", "surface", "aovs", "wind", "light_count", "spot_lights",
    "point_lights", "light_filter"};

// Per-pixel AOVs (scene_main.frag, constant `aovs` = 1): colour attachments after the colour at
// location 0, all RGBA32F. Position: xyz world position of the visible surface, w its AOV class
// (kAovClass*; the clear value 0 = nothing). Normal: xyz the world shading normal. Visibility: the
// transmittance applied to the direct light of light k in component k % 4 of attachment
// kAovLocationVisibility + k / 4 (the clear value 1 = unshadowed): up to 4 lights one attachment, up
// to 8 two.
inline constexpr uint32_t kAovLocationPosition = 1, kAovLocationNormal = 2, kAovLocationVisibility = 3;
inline constexpr uint32_t kAovLightsPerAttachment = 4;
inline constexpr uint32_t kAovMaxLights = kShaderMaxLights;  // the shader's declared visibility outputs (two attachments)
inline constexpr uint32_t aovVisibilityAttachments(uint32_t lights) {
    return (lights + kAovLightsPerAttachment - 1) / kAovLightsPerAttachment;
}
inline constexpr float kAovClassNothing = 0.f, kAovClassFoliage = 1.f, kAovClassOccluder = 2.f, kAovClassReceiver = 3.f;
// The `surface` constant: which draws a main pipeline serves.
enum class SurfacePath : int32_t { Any = 0, Leaves = 1, Receivers = 2 };

}  // namespace canopy::render
