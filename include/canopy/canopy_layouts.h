// Layouts shared by C++ and GLSL: vertex attribute locations, descriptor bindings, push-constant
// blocks, specialization-constant ids and the encodings of the ID cube and the light map.
// This one file is included by module/core/*.cpp and by glsl/*.{vert,frag,comp,glsl}; change it here only.
// Push-constant blocks use only vec4/mat4/uvec4 members so std430 and C++ agree without padding.
#ifndef CANOPY_LAYOUTS_H
#define CANOPY_LAYOUTS_H

#ifdef __cplusplus
#include <cstddef>
#include <cstdint>
#include <glm/glm.hpp>
namespace canopy::layout {
using uint = uint32_t;
using vec4 = glm::vec4;
using uvec4 = glm::uvec4;
using mat4 = glm::mat4;
#define CANOPY_CONST(type, name, value) inline constexpr type name = value;
#define CANOPY_STRUCT(name) struct name
#else
#define CANOPY_CONST(type, name, value) const type name = value;
#define CANOPY_STRUCT(name) struct name
#endif

// ---- vertex input (one interleaved stream, binding 0): Canopy's packed vertex, 32 bytes ----
// The one definition of the layout: attribute locations and byte offsets here, the C++ struct
// PackedVertex below (static_asserts tie the two), the shaders' `layout(location = kAttr*)`.
//   location         offset  format                    meaning
CANOPY_CONST(uint, kAttrPosition, 0u)     // 0   R32G32B32_SFLOAT  position
CANOPY_CONST(uint, kAttrTexcoord, 1u)     // 12  R32G32_SFLOAT     TEXCOORD_0 (alpha masks)
CANOPY_CONST(uint, kAttrLeafId, 2u)       // 20  R32_UINT          1-based leaf id, 0 = occluder
CANOPY_CONST(uint, kAttrMaskLayer, 3u)    // 24  R32_UINT          alpha-mask array layer, kMaskNone = no mask
CANOPY_CONST(uint, kAttrOpacity, 4u)      // 28  R32_SFLOAT        1 - leaf transparency: the light map's count weight
CANOPY_CONST(uint, kOffsetPosition, 0u)
CANOPY_CONST(uint, kOffsetTexcoord, 12u)
CANOPY_CONST(uint, kOffsetLeafId, 20u)
CANOPY_CONST(uint, kOffsetMaskLayer, 24u)
CANOPY_CONST(uint, kOffsetOpacity, 28u)
CANOPY_CONST(uint, kVertexStride, 32u)
CANOPY_CONST(uint, kMaskNone, 0xFFFFFFFFu)

// ---- light pass vertex input: one binding per attribute, so a stream can be Canopy's packed
// vertex (every binding on the same buffer at the offsets above, stride kVertexStride) or a host
// buffer of its own stride and format (FoliageMeshDesc, HostBuffers). Strides are dynamic state. ----
CANOPY_CONST(uint, kVertexBindingPosition, 0u)
CANOPY_CONST(uint, kVertexBindingTexcoord, 1u)
CANOPY_CONST(uint, kVertexBindingMaskLayer, 2u)
CANOPY_CONST(uint, kVertexBindingOpacity, 3u)
CANOPY_CONST(uint, kVertexBindingInstance, 4u)   // instance rate: the object -> world rows below
CANOPY_CONST(uint, kVertexBindingWindPivot, 5u)  // per vertex: WindVertex::pivot (glsl/canopy_wind.glsl)
CANOPY_CONST(uint, kVertexBindingWindWeights, 6u)  // per vertex: WindVertex::weights
CANOPY_CONST(uint, kVertexBindingLeafCentre, 7u) // level of detail: each vertex's leaf centre (leaves grow about it)
CANOPY_CONST(uint, kLightPassVertexBindings, 8u)
// Per instance, three vec4 rows of the 3x4 object -> world affine (R32G32B32A32_SFLOAT at 0, 16, 32).
CANOPY_CONST(uint, kAttrInstanceRow0, 5u)
CANOPY_CONST(uint, kAttrInstanceRow1, 6u)
CANOPY_CONST(uint, kAttrInstanceRow2, 7u)
CANOPY_CONST(uint, kInstanceStride, 48u)
// Per vertex, the wind data of glsl/canopy_wind.glsl (WindVertex below), read only when kSpecWind is on.
CANOPY_CONST(uint, kAttrWindPivot, 8u)
CANOPY_CONST(uint, kAttrWindWeights, 9u)
// Per vertex, the centre of its leaf in object space (R32G32B32_SFLOAT or as the host gives it):
// read only by meshes made with FoliageMeshDesc::leafGrowth (kSpecLeafGrowth).
CANOPY_CONST(uint, kAttrLeafCentre, 10u)
// The pass's constant stream (stride 0) for absent host attributes and the single-tree identity instance:
//   offset 0: identity rows (48 bytes), 48: texcoord (0, 0), 56: mask layer kMaskNone, 60: opacity 1,
//   64: a WindVertex of zeros (no wind: 32 bytes). A mesh without leaf centres reads offset 0 as its
//   (unused) leaf centre.
CANOPY_CONST(uint, kDefaultsOffsetTexcoord, 48u)
CANOPY_CONST(uint, kDefaultsOffsetMaskLayer, 56u)
CANOPY_CONST(uint, kDefaultsOffsetOpacity, 60u)
CANOPY_CONST(uint, kDefaultsOffsetWind, 64u)
CANOPY_CONST(uint, kDefaultsBytes, 96u)

// ---- ID cube encoding (R32_UINT) ----
// id = (leafId << 1) | backFacing; 0 = no leaf (background or occluder).
CANOPY_CONST(uint, kIdNoLeaf, 0u)
CANOPY_CONST(uint, kCubeFaces, 6u)

// ---- light map encodings (LightMapEncoding; one raster pass with blend ops) ----
// Rgba32f / Rgba16f / Rgba16Unorm: colour blend op MIN on RG: R = z, G = 1 - z; B is not written
// (write mask R|G|A, stays at its clear value 1: one channel less to blend, see docs/lighting.md);
// alpha blend op ADD on A: the opacity-weighted leaf count, divided by kLightMapUnormCountRange for
// Rgba16Unorm (UNORM clamps at 1). Clear = (1, 1, 1, 0): an empty texel decodes to Zn = 1 > Zf = 0.
// Rg32fStencil, Rg16UnormStencil: RG as above (clear (1, 1)); the stencil image counts the leaf
// fragments (INCREMENT_AND_CLAMP from 0, at most 255).
// Decoded: Zn = R, Zf = 1 - G, count = A x countScale (or stencil x countScale); LightMapInfo::countScale.
CANOPY_CONST(uint, kLightMapRgba32f, 0u)
CANOPY_CONST(uint, kLightMapRgba16f, 1u)
CANOPY_CONST(uint, kLightMapRgba16Unorm, 2u)
CANOPY_CONST(uint, kLightMapRg32fStencil, 3u)
CANOPY_CONST(uint, kLightMapRg16UnormStencil, 4u)
CANOPY_CONST(float, kLightMapUnormCountRange, 255.0)  // Rgba16Unorm: A = W / 255 (255 x 257 = 65535: whole weights exact)

// ---- descriptor bindings (set 0) ----
CANOPY_CONST(uint, kBindingAlphaMasks, 0u)     // sampler2DArray, bake + light pass fragment shaders
CANOPY_CONST(uint, kBindingIdCube, 1u)         // usampler2DArray / uimage2DArray, count pass
CANOPY_CONST(uint, kBindingCounts, 2u)         // buffer of uint counts [2 * leafCount + 2]

// ---- specialization constants ----
CANOPY_CONST(uint, kSpecUseAlphaMask, 0u)      // bool: alpha-masked leaves present
CANOPY_CONST(uint, kSpecCountWorkgroup, 1u)    // uint: count pass local size x (and y)
CANOPY_CONST(uint, kSpecCountRunLength, 2u)    // uint: count pass texels per invocation down a column
CANOPY_CONST(uint, kSpecCountWeighting, 3u)    // bool: light pass weighs leaves by opacity (false: all opaque)
CANOPY_CONST(uint, kSpecLightMapInitDraw, 4u)  // bool: light pass pipeline that writes the empty texel over the whole map
CANOPY_CONST(uint, kSpecWind, 5u)              // bool: light pass poses the vertices with glsl/canopy_wind.glsl
CANOPY_CONST(uint, kSpecLightMapEncoding, 6u)  // uint: light pass encoding (kLightMapRgba32f ...)
CANOPY_CONST(uint, kSpecLeafGrowth, 7u)        // bool: light pass reads the leaf-centre stream (leaves may grow, docs/lod.md)
CANOPY_CONST(uint, kSpecLightType, 8u)         // uint: light pass light type (kLightDirectional, kLightSpot, kLightPoint)

// ---- push constants ----
CANOPY_STRUCT(BakeRasterPush) {
    mat4 viewProj;        // world -> clip for this cube face
    vec4 maskCutoff;      // x = alpha cutoff
};

CANOPY_STRUCT(BakeCountPush) {
    uvec4 extent;         // x = width, y = height, z = faces, w = leaf count
};

CANOPY_STRUCT(LightPassPush) {
    mat4 worldToLight;    // world -> light clip: x,y in [-1,1], z in [0,1]
    // x = alpha cutoff; y, z = the draw's level of detail (docs/lod.md): y the count weight scale
    // (multiplies each leaf's opacity in A), z the leaf growth (each leaf scaled about its centre);
    // (1, 1) = the leaves as given; w = the spot or point light's near distance (kSpecLightType)
    vec4 maskCutoff;
    // Wind (kSpecWind): xyz = the wind direction in the space the instance rows map to (world for
    // host transforms; L^-T w for rows folded with the cascade's linear part L), w = strength.
    vec4 windVector;
    vec4 windPhases;      // WindFrame::phases
    // Spot, point (kSpecLightType): xyz = the light's position in the space the instance rows map to
    // (world for host transforms; 0 for CPU rows, folded light-relative), w = 1 / (range - near);
    // maskCutoff.w = near. The fragment's depth is (|row position - xyz| - near) * w.
    vec4 localLight;
};

// ---- wind (glsl/canopy_wind.glsl; the CPU twin is canopy/wind.h) ----
// Per vertex, object space, computed from the tree by canopy::scene::computeWindWeights:
//   pivot.xyz  where the vertex's leaf is attached (its pivot of flutter); the vertex itself off leaves
//   pivot.w    leaf flutter weight (1 on leaves, 0 elsewhere)
//   weights.x  trunk bend reach, object units: h^2 / H (h the height above the root, H the tree's height)
//   weights.y  branch sway reach, object units: the distance from the trunk axis
//   weights.z  branch phase, weights.w leaf phase (cycles, [0, 1))
CANOPY_STRUCT(WindVertex) {
    vec4 pivot;
    vec4 weights;
};
// Per frame (canopy::wind::frameBlock from a canopy::WindDesc, computed in double on the CPU):
//   direction.xyz  the way the wind blows (world, unit, horizontal); direction.w the strength with
//                  the gust of this instant applied, clamped to [0, kWindMaxStrength]
//   phases         x trunk, y branch, z leaf flutter, w gust: fract(frequency * time), each in [0, 1)
CANOPY_STRUCT(WindFrame) {
    vec4 direction;
    vec4 phases;
};
// ---- the physical leaf's crown as a stack of diffuse layers (glsl/canopy_lighting.glsl, canopyStack) ----
// Per frame (canopy::leafStackLayer from the scene's representative leaf, computed in double on the
// CPU): the layer's reflectance R and transmittance T as canopyLayerOf clamps them, and the Stokes
// closed form's constants A = (1 + R^2 - T^2) / 2, B = sqrt(A^2 - R^2), q = T / (1 - A + B) and log q,
// per channel in rgb (w 0). The same for every fragment: a shader that derived them would evaluate
// a sqrt, a log and three divisions per fragment (every fragment on a CPU rasteriser).
CANOPY_STRUCT(LeafStackLayer) {
    vec4 reflectance;
    vec4 transmittance;
    vec4 a;
    vec4 b;
    vec4 logQ;
    vec4 q;
};
// The model's constants (what strength 1 means): at strength s the trunk leans s * (lean +- sway) *
// weights.x, a branch sways s * branchSway * weights.y along (along * wind + up * Y), a leaf turns by
// s * leafAngle radians about the horizontal axis across the wind. s is clamped to kWindMaxStrength, so
// every displacement is bounded whatever the strength given.
CANOPY_CONST(float, kWindTrunkLean, 0.03f)
CANOPY_CONST(float, kWindTrunkSway, 0.02f)
CANOPY_CONST(float, kWindBranchSway, 0.04f)
CANOPY_CONST(float, kWindBranchAlong, 0.6f)
CANOPY_CONST(float, kWindBranchUp, 0.8f)
CANOPY_CONST(float, kWindLeafAngle, 0.3f)
CANOPY_CONST(float, kWindMaxStrength, 4.0f)

// ---- cascaded light maps, for shading (glsl/canopy_cascades.glsl; canopy::CascadeShadingBlock) ----
CANOPY_CONST(uint, kMaxLightCascades, 4u)
CANOPY_STRUCT(CascadeShading) {
    mat4 worldToLight[4];  // kMaxLightCascades; world -> light clip of each layer (spot: [0], the perspective layer)
    vec4 selection;        // x = cascade count (layers), y = blend band, z = window margin (clip units), w = light type (kLight*)
    vec4 decode;           // x = countScale, y = the encoding (kLightMapRgba32f ...), z = w = 0
    vec4 local;            // spot, point: xyz = light position (world), w = nearDistance
    vec4 localRange;       // spot, point: x = 1 / (range - near), y = range, z = cos(outer cone), w = cos(inner cone) (spot)
};
// CascadeShading::selection.w (canopy::LightType)
CANOPY_CONST(uint, kLightDirectional, 0u)
CANOPY_CONST(uint, kLightSpot, 1u)
CANOPY_CONST(uint, kLightPoint, 2u)

// ---- per-asset self-shadow maps (glsl/canopy_self_shadow.glsl; canopy::SelfShadowShadingBlock) ----
// InstancedLightPassDesc::selfShadowBuckets: per asset slot, K layers of one 2D-array map, layer
// slot * K + k drawn along the object-space direction of azimuth bucket k (canopySelfShadowMatrix).
CANOPY_CONST(uint, kMaxSelfShadowAssets, 16u)
CANOPY_STRUCT(SelfShadowShading) {
    vec4 params;     // x = buckets K (0: no self-shadow maps), y = the unit light direction's y in the assets' frames, z = slots, w = 0
    vec4 asset[32];  // 2 x kMaxSelfShadowAssets: [2s] xyz the crown cylinder's centre (object space), w its radius;
                     // [2s + 1] x its half height, y countScale, z the encoding, w 1 = the slot's layers are rendered
};

#ifdef __cplusplus
struct PackedVertex {
    float position[3];
    float texcoord[2];
    uint leafId;
    uint maskLayer;
    float opacity;
};
static_assert(sizeof(PackedVertex) == kVertexStride);
static_assert(offsetof(PackedVertex, position) == kOffsetPosition);
static_assert(offsetof(PackedVertex, texcoord) == kOffsetTexcoord);
static_assert(offsetof(PackedVertex, leafId) == kOffsetLeafId);
static_assert(offsetof(PackedVertex, maskLayer) == kOffsetMaskLayer);
static_assert(offsetof(PackedVertex, opacity) == kOffsetOpacity);
static_assert(sizeof(BakeRasterPush) == 80);
static_assert(sizeof(LightPassPush) == 128);  // the guaranteed maxPushConstantsSize
static_assert(sizeof(WindVertex) == 32);
static_assert(sizeof(WindFrame) == 32);
static_assert(sizeof(LeafStackLayer) == 6 * 16);
static_assert(sizeof(CascadeShading) == 4 * 64 + 4 * 16);
static_assert(sizeof(SelfShadowShading) == 16 * (1 + 2 * kMaxSelfShadowAssets));
}  // namespace canopy::layout
#endif
#undef CANOPY_CONST
#undef CANOPY_STRUCT
#endif
