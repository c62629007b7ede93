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
    glm::vec4 surface;        // x normal map scale (glTF normalTexture.scale), y 1 = a normal map is bound,
                              // z the instance set's self-shadow slot + 1 (0: none; scene_main.vert)
};
static_assert(sizeof(DrawPush) == 128);  // the push-constant size every Vulkan device must offer

// The depth shadow map's cascades (scene_frame.glsl): 1 fitted to the casters (a single tree), or
// the light stage's camera-following cascades (a forest), layers of one 2D-array depth map.
inline constexpr uint32_t kMaxShadowCascades = 4;

// FrameUniforms in scene_frame.glsl (std140: mat4 and vec4 only, no padding).
struct FrameUniforms {
    glm::mat4 viewProj;
    glm::mat4 shadowViewProj[kMaxShadowCascades];  // world -> depth-map layer clip
    glm::vec4 shadowParams[kMaxShadowCascades];    // x normal offset (world), y depth bias, z texel (uv), w window margin (clip)
    glm::vec4 cameraPosition;  // w: depth-map cascade count
    glm::vec4 toLight;
    glm::vec4 lightColor;
    glm::vec4 ambientColor;    // w: the receivers' transmittance constant
    glm::vec4 options;         // x PCF, y terms, z 0, w depth map rendered
    glm::vec4 canopy;          // x Canopy lighting, y model, z scene leaf transparency, w baked ambient
    glm::vec4 windDirection;   // canopy_layouts.h WindFrame::direction (xyz world, w strength), zero without wind
    glm::vec4 windPhases;      // WindFrame::phases
    // RenderSettings::temporalV (constant temporal_v = 1): last frame's world -> clip, and x the blend
    // weight of this frame's V, y 1 = the history images hold last frame (0: first frame, V alone),
    // z the rejection tolerance per unit of camera distance, w 0. Zero without the setting.
    glm::mat4 prevViewProj;
    glm::vec4 temporal;
    // The physical leaf (leaf_model = 1): the crown's layer, R = C and T = t C of the scene's mean leaf
    // base colour C and mean diffuse transmittance factor t, with the stack's constants
    // (canopy::leafStackLayer). Zero without foliage.
    layout::LeafStackLayer crownLayer;
    glm::vec4 crownSphere;  // sky_occlusion: xyz the foliage's centre, w its radius (0: no crown)
    glm::vec4 crownSkyTransmittance;  // sky_occlusion: rgb T_n of the crown's stack at its mean count
    // crown_neighbours (glsl/canopy_crown_bounce.glsl): rgb the sun's mean-field scattered light per
    // unit of a side's blocked sky (crownNeighboursFactor); crownBounceSky rgb the sky the bake lit with.
    glm::vec4 crownNeighbours;
    glm::vec4 crownBounceSky;
    layout::SelfShadowShading selfShadow;  // self_maps: light 0's LightCascadesInfo::selfShadow (zero without)
};
static_assert(sizeof(FrameUniforms) == 64 * 6 + 16 * 23 + sizeof(layout::SelfShadowShading));

// One light of the frame as glsl/scene_lights.glsl reads it (std140: Canopy's block, then vec4s).
inline constexpr uint32_t kShaderMaxLights = 8;  // kMaxSceneLights (scene_lights.h)
struct ShaderLight {
    layout::CascadeShading canopy;  // this light's Canopy shading block (LightCascadesInfo::shading); zero in baseline
    glm::vec4 toLight;   // xyz: directional: the unit vector towards the light; spot, point: its position. w: LightType
    glm::vec4 color;     // rgb: directional: radiance; spot, point: intensity (irradiance at distance 1). w: range
    glm::vec4 spot;      // xyz: the spot's axis (the way it shines); w unused (the cone is in `canopy`: canopySpotCone)
    glm::vec4 falloff;   // x unused, y: the distance below which the inverse square stops growing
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
// then the baked ambient front/back (read only when the scene has it: kBakedAmbient), then the
// tangent (xyz world, w handedness) and the normal map's uvs (read only when some draw has a normal
// map: kNormalMaps), then glTF's COLOR_0 as RGBA16 UNORM (read only when some draw has vertex
// colours: kVertexColors; white in the other draws). A scene uploads the shortest prefix its features
// need (FramePlan::vertexStride).
struct Vertex {
    glm::vec3 position, normal;
    glm::vec2 texcoord;  // the base colour's uvs: its TEXCOORD set, KHR_texture_transform applied
    glm::vec3 ambientFront, ambientBack;
    glm::vec4 tangent;
    glm::vec2 normalTexcoord;
    uint16_t color[4];  // COLOR_0 (scene::vertexColorsOf), 65535 = 1: a linear factor on the base colour
};
static_assert(sizeof(Vertex) == 88);
inline constexpr uint32_t kUnbakedVertexStride = 32;  // position + normal + texcoord
inline constexpr uint32_t kBakedVertexStride = 56;    // + baked ambient
inline constexpr uint32_t kNormalMappedVertexStride = 80;  // + tangent + normal-map uvs
inline constexpr uint32_t kColoredVertexStride = uint32_t(sizeof(Vertex));  // + COLOR_0
static_assert(offsetof(Vertex, ambientFront) == kUnbakedVertexStride);
static_assert(offsetof(Vertex, tangent) == kBakedVertexStride);
static_assert(offsetof(Vertex, color) == kNormalMappedVertexStride);

// Per instance (binding 1, instance rate): the object -> world affine as three rows, nothing else.
// Record 0 is the identity, drawn by every world-space primitive; an instance set's records follow one
// another (PackedScene::instances). The normals' matrix is not stored: scene_main.vert takes the
// cofactors of the rows' 3x3 (the inverse transpose up to a positive factor once signed by the
// determinant, so a mirror keeps normals outwards; finite for flattened instances), which halves the
// record (96 -> 48 bytes; docs/forest.md, "glTF forests", memory). The instance set's self-shadow slot
// is the draw's (DrawPush::surface.z); the level of detail's per-instance values are a stream of their
// own (LodInstance).
struct InstanceRecord {
    glm::vec4 rows[3];
};
static_assert(sizeof(InstanceRecord) == 48);

// Per instance (binding 3, instance rate), beside the main pass's level-of-detail records
// (MainPass::prepareLod): the leaf growth of the instance's level (docs/lod.md; 0 or 1 leave the
// position as given) and the far tier's fade (samples/renderer/impostor_stage.h). Without level of
// detail the binding has stride 0 over one zero record: every instance reads (0, 0).
struct LodInstance {
    float leafGrowth = 0.f, impostorFade = 0.f;
};
static_assert(sizeof(LodInstance) == 8);

// Vertex input locations (scene_main.vert, scene_shadow.vert): binding 0 the vertex, binding 1 the
// instance, binding 2 (level of detail only) each vertex's leaf centre, 12 bytes, binding 3 the
// LodInstance; without LOD the leaf-centre input aliases the position (scene_main.vert then never grows a leaf).
inline constexpr uint32_t kAttrPosition = 0, kAttrNormal = 1, kAttrTexcoord = 2, kAttrAmbientFront = 3,
                          kAttrAmbientBack = 4, kAttrTangent = 5, kAttrNormalTexcoord = 6, kAttrInstanceRow0 = 7,
                          kAttrLodInstance = 10, kAttrLeafCentre = 13, kAttrColor = 14;
inline constexpr uint32_t kBindingVertex = 0, kBindingInstance = 1, kBindingLeafCentre = 2, kBindingLodInstance = 3;

// Descriptor sets: set 0 = the draw's textures (binding 0 base colour, sRGB; binding 1 normal map,
// UNORM); set 1 = the frame (scene_frame.glsl).
inline constexpr uint32_t kSetTexture = 0, kSetFrame = 1;
inline constexpr uint32_t kBindingBaseColor = 0, kBindingNormalMap = 1;
// kBindingLightMaps: an array of kShaderMaxLights sampler2DArray, one per light (slots past the lights
// hold an empty 1x1 map); kBindingLights: SceneLightsBlock (each light's Canopy cascade block).
inline constexpr uint32_t kBindingFrameUniforms = 0, kBindingShadowMap = 1, kBindingLightMaps = 2, kBindingLights = 3;
// Set 1, binding 4: the wind weights, one canopy_layouts.h WindVertex per packed vertex (read by
// gl_VertexIndex in scene_main.vert, in object space for instanced assets; one zero record without wind).
inline constexpr uint32_t kBindingWindVertices = 4;
// Set 1, binding 5: an array of kShaderMaxLights usampler2DArray, light k's count image
// (LightCascadesInfo::countArrayView, the stencil aspect) for the stencil encodings; an empty 1x1
// R8_UINT one for the RGBA encodings and the slots past the lights (read only with stencil_counts = 1).
inline constexpr uint32_t kBindingLightCounts = 5;
// Set 1, binding 6: the temporal history of V (RenderSettings::temporalV), an array of
// kTemporalHistoryImages sampler2DArray (one layer each), last frame's kTemporalLocation* attachments:
// [0] V of lights 0..3, [1] V of lights 4..7, [2] world position (w 1 = a surface). Without the
// setting, and [1] with at most 4 lights, the light stage's 1x1 empty map stands in (never read).
inline constexpr uint32_t kBindingTemporalHistory = 6;
inline constexpr uint32_t kTemporalHistoryImages = 3;
// Set 1, bindings 7 and 8 (RenderSettings::selfShadowMaps, glsl/scene_self_shadow.glsl): light 0's
// self-shadow maps as a sampler2DArray and their counts as a usampler2DArray (the stencil encodings);
// the empty 1x1 maps without them.
inline constexpr uint32_t kBindingSelfShadowMaps = 7, kBindingSelfShadowCounts = 8;
// Set 1, binding 9 (crown_neighbours = 2): the sun its neighbours scatter onto each leaf side, two vec4
// per packed vertex (its leaf's front, back; rgb per unit of the sun's irradiance), read by gl_VertexIndex
// in scene_main.vert (samples/renderer/crown_bounce.h, NeighbourSunStream); one zero pair without it.
inline constexpr uint32_t kBindingNeighbourSun = 9;

// Specialization constants of scene_main.{vert,frag}, constant_id 0..kMainVariantCount - 1, in this order. light_count:
// the lights shaded (1..kShaderMaxLights); spot_lights / point_lights: 1 when some light is of that
// kind (0 leaves that kind's code out of the pipeline); light_filter: RenderSettings::lightLookup;
// stencil_counts: 1 when the light maps are a stencil encoding (the counts from kBindingLightCounts);
// temporal_v: 1 = RenderSettings::temporalV (the V history is read, blended and written; 0: no
// temporal code and no history attachments); vertex_colors: 1 when some draw has COLOR_0 (kAttrColor
// read and multiplied into the base colour; 0: the attribute aliases the position and is never read).
inline constexpr uint32_t kMainVariantCount = 25;
inline constexpr const char* kMainVariantNames[kMainVariantCount] = {
    "lighting", "terms", "model", "depth_map", "pcf", "baked_ambient", "surface", "aovs", "cascades", "wind", "normal_maps",
    "light_count", "spot_lights", "point_lights", "light_filter", "stencil_counts", "temporal_v",
    "leaf_model", "leaf_transmission", "crown_scatter", "crown_transmission", "sky_occlusion",
    "crown_neighbours", "self_maps", "vertex_colors"};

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
// The temporal history of V (constant temporal_v = 1): colour attachments at fixed locations after
// the AOVs' (the locations without an attachment are unused: VK_FORMAT_UNDEFINED in the pipeline, a
// null view in the pass). V of lights 0..3 and 4..7 (RGBA16F, as kAovLocationVisibility* hold it, the
// blended V), the world position (RGBA32F, w 1 = a surface; the clear value 0 = nothing). Location
// kTemporalLocationVisibility4 only with more than 4 lights.
inline constexpr uint32_t kTemporalLocationVisibility = 5, kTemporalLocationVisibility4 = 6, kTemporalLocationPosition = 7;
inline constexpr uint32_t kTemporalColorAttachments = kTemporalLocationPosition + 1;  // the pass's count with the history
// With the history, the locations before kTemporalLocationPosition that hold no attachment (no AOVs,
// or no second V image with at most 4 lights): each gets an R8 stand-in (its contents dropped), so that every
// output the shader declares there meets a colour format.
inline constexpr bool temporalGapLocation(uint32_t location, bool aovs, uint32_t lightCount) {
    const bool aovLocation = location >= kAovLocationPosition && location < kTemporalLocationVisibility;
    const bool secondV = lightCount > kAovLightsPerAttachment;
    if (aovLocation) return !aovs || location >= kAovLocationVisibility + (secondV ? 2u : 1u);
    return location == kTemporalLocationVisibility4 && !secondV;
}
inline constexpr float kAovClassNothing = 0.f, kAovClassFoliage = 1.f, kAovClassOccluder = 2.f, kAovClassReceiver = 3.f;
// The `surface` constant: which draws a main pipeline serves.
enum class SurfacePath : int32_t { Any = 0, Leaves = 1, Receivers = 2 };

}  // namespace canopy::render
