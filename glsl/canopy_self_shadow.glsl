// canopy_self_shadow.glsl — a tree's own shadow from its asset's self-shadow maps
// (InstancedLightPassDesc::selfShadowBuckets; docs/forest.md "Self-shadow maps"), for the host's
// material shaders. Bindings-free: the caller passes the maps and the block.
//
// Bind LightCascadesInfo::selfShadowArrayView with LightCascadesInfo::sampler as a sampler2DArray
// (the stencil encodings also selfShadowCountArrayView as a usampler2DArray), and copy
// LightCascadesInfo::selfShadow (canopy::SelfShadowShadingBlock) into a uniform or storage buffer
// holding one SelfShadowShading (canopy_layouts.h). Per instance the shader needs its slot
// (FoliageDraw::selfShadowSlot) and the light's direction in its object frame (the way the light
// travels, the inverse of the instance's linear part applied to the world direction:
// canopySelfShadowObjectLight); per fragment the object-space position.
//
// The split (V = V_self x V_others): the maps hold the tree's own leaves only, sharp at every distance
// from the camera; the other trees' leaves come from the cascades read at the point moved towards
// the light to the front of the tree's bounding sphere (canopySelfShadowFront): what lies in front
// of that point is the other crowns only.
#ifndef CANOPY_SELF_SHADOW_GLSL
#define CANOPY_SELF_SHADOW_GLSL

#include "canopy/canopy_layouts.h"
#include "canopy_cascades.glsl"

const float kCanopySelfShadowPi = 3.14159265358979;
// How far an instance's light y may lie from the one the maps were drawn for (a tree tilted off its
// up axis sees another elevation; the caller falls back to the cascades there).
const float kCanopySelfShadowYTolerance = 0.02;

// The light direction (the way it travels) in an instance's object frame, unit length: A^-1 d for
// the instance's linear part A, given as the rows of the matrix normals go through (the cofactor,
// signed so det > 0: transpose(cofactor) d is A^-1 d times |det|).
vec3 canopySelfShadowObjectLight(vec3 normalRow0, vec3 normalRow1, vec3 normalRow2, vec3 worldDirection) {
    const vec3 v = normalRow0 * worldDirection.x + normalRow1 * worldDirection.y + normalRow2 * worldDirection.z;
    const float len = length(v);
    return len > 0.0 ? v / len : vec3(0.0, -1.0, 0.0);
}

// The nearest azimuth bucket of an object-space light direction, 0..K-1.
int canopySelfShadowBucket(SelfShadowShading block, vec3 objectLight) {
    const int buckets = int(block.params.x + 0.5);
    const float turns = atan(objectLight.z, objectLight.x) / (2.0 * kCanopySelfShadowPi);
    const int k = int(floor(turns * float(buckets) + 0.5));
    return ((k % buckets) + buckets) % buckets;
}

// Bucket k's object -> light clip matrix: the slot's crown cylinder (centre, radius, half height)
// seen along the direction of y `lightY`, azimuth 2 pi k / K; the same as the module's
// selfShadowMatrix (module/core/self_shadow.cpp), which drew the layer.
mat4 canopySelfShadowMatrix(vec4 cylinder, float halfHeight, float lightY, int k, int buckets, float size) {
    const float phi = 2.0 * kCanopySelfShadowPi * float(k) / float(buckets);
    const float y = clamp(lightY, -1.0, 1.0), horizontal = sqrt(max(0.0, 1.0 - y * y));
    const vec3 along = vec3(horizontal * cos(phi), y, horizontal * sin(phi));
    const vec3 across = vec3(-sin(phi), 0.0, cos(phi));
    const vec3 up = cross(along, across);
    const float pad = 1.0 + 4.0 / size;
    const float ex = cylinder.w * pad, ey = (halfHeight * horizontal + cylinder.w * abs(y)) * pad;
    const float ez = (halfHeight * abs(y) + cylinder.w * horizontal) * pad;
    const vec3 r0 = across / ex, r1 = up / ey, r2 = along / (2.0 * ez);
    const vec3 c = cylinder.xyz;
    return mat4(vec4(r0.x, r1.x, r2.x, 0.0), vec4(r0.y, r1.y, r2.y, 0.0), vec4(r0.z, r1.z, r2.z, 0.0),
                vec4(-dot(r0, c), -dot(r1, c), 0.5 - dot(r2, c), 1.0));
}

// Whether the slot's maps shade this point: the pass has maps, the slot was drawn for the light's y,
// the instance sees that y (within the tolerance) and the point lies inside the crown's bounding
// sphere (outside it the tree's own leaves are not in front of it from every side).
bool canopySelfShadowApplies(SelfShadowShading block, int slot, vec3 objectPos, vec3 objectLight) {
    if (!(block.params.x > 0.5) || slot < 0 || slot >= int(block.params.z + 0.5)) return false;
    const vec4 cylinder = block.asset[2 * slot];
    const vec4 extra = block.asset[2 * slot + 1];
    if (!(extra.w > 0.5) || abs(objectLight.y - block.params.y) > kCanopySelfShadowYTolerance) return false;
    const vec3 offset = objectPos - cylinder.xyz;
    return dot(offset, offset) <= cylinder.w * cylinder.w + extra.x * extra.x;
}

// The single-layer cascade block of slot `slot`'s bucket for the light: its matrix and decode, so the
// cascade functions (fetches, the stepped leaf's depth) read the bucket's layer as one cascade.
CascadeShading canopySelfShadowLayer(SelfShadowShading block, int slot, vec3 objectLight, float size, out int layer) {
    const int buckets = int(block.params.x + 0.5);
    const int k = canopySelfShadowBucket(block, objectLight);
    layer = slot * buckets + k;
    const vec4 extra = block.asset[2 * slot + 1];
    CascadeShading one;
    one.worldToLight[0] = canopySelfShadowMatrix(block.asset[2 * slot], extra.x, block.params.y, k, buckets, size);
    one.worldToLight[1] = one.worldToLight[0];
    one.worldToLight[2] = one.worldToLight[0];
    one.worldToLight[3] = one.worldToLight[0];
    one.selection = vec4(1.0, 0.0, 0.0, float(kLightDirectional));
    one.decode = vec4(extra.y, extra.z, 0.0, 0.0);
    one.local = vec4(0.0);
    one.localRange = vec4(0.0);
    return one;
}

// The sample of the tree's own leaves at an object-space point, RGBA encodings.
CanopyLightSample canopySelfShadowSample(sampler2DArray maps, CascadeShading layerBlock, int layer, vec3 objectPos) {
    const vec3 clip = (layerBlock.worldToLight[0] * vec4(objectPos, 1.0)).xyz;
    return canopyFetchCascadeEncodedClip(maps, layerBlock, layer, clip);
}

// The same for the stencil encodings.
CanopyLightSample canopySelfShadowSampleStencil(sampler2DArray maps, usampler2DArray counts, CascadeShading layerBlock, int layer,
                                                vec3 objectPos) {
    const vec3 clip = (layerBlock.worldToLight[0] * vec4(objectPos, 1.0)).xyz;
    return canopyFetchCascadeStencilClip(maps, counts, layerBlock, layer, clip);
}

// The world size of a texel of the slot's maps for an instance of `scale` world units per object unit
// (across the light: the cylinder's diameter over the map's width).
float canopySelfShadowTexel(SelfShadowShading block, int slot, float scale, float size) {
    return 2.0 * block.asset[2 * slot].w * (1.0 + 4.0 / size) * scale / size;
}

// The world size of a texel of cascade c (its matrix's first row is the light basis's x over half the
// window's width).
float canopyCascadeTexel(CascadeShading cascades, int c, float width) {
    const mat4 m = canopyCascadeMatrix(cascades, c);
    return 2.0 / (length(vec3(m[0][0], m[1][0], m[2][0])) * width);
}

// How far (object units) a point inside the slot's bounding sphere is from its front along the way
// towards the light (-objectLight): the point moved by it sees the other crowns only.
float canopySelfShadowFront(SelfShadowShading block, int slot, vec3 objectPos, vec3 objectLight) {
    const vec4 cylinder = block.asset[2 * slot];
    const float halfHeight = block.asset[2 * slot + 1].x;
    const float radius2 = cylinder.w * cylinder.w + halfHeight * halfHeight;
    const vec3 offset = objectPos - cylinder.xyz;
    const float b = dot(offset, -objectLight);
    return max(0.0, -b + sqrt(max(0.0, b * b - (dot(offset, offset) - radius2))));
}

#endif
