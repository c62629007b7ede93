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

// Slot `slot`'s two vec4s of the block (cylinder: centre xyz, radius; extra: half height, countScale,
// encoding, 1 = drawn), picked with constant indices: an array indexed by a per-fragment value makes a
// CPU rasteriser (lavapipe) copy the whole array for every access (canopy_cascades.glsl says the same).
void canopySelfShadowSlot(SelfShadowShading block, int slot, out vec4 cylinder, out vec4 extra) {
    cylinder = vec4(0.0);
    extra = vec4(0.0);
    for (int s = 0; s < int(kMaxSelfShadowAssets); ++s)
        if (s == slot) {
            cylinder = block.asset[2 * s];
            extra = block.asset[2 * s + 1];
        }
}

// Whether the slot's maps shade this point: the pass has maps, the slot was drawn for the light's y,
// the instance sees that y (within the tolerance) and the point lies inside the crown's bounding
// sphere (outside it the tree's own leaves are not in front of it from every side).
bool canopySelfShadowApplies(SelfShadowShading block, int slot, vec4 cylinder, vec4 extra, vec3 objectPos, vec3 objectLight) {
    if (!(block.params.x > 0.5) || slot < 0 || slot >= int(block.params.z + 0.5)) return false;
    if (!(extra.w > 0.5) || abs(objectLight.y - block.params.y) > kCanopySelfShadowYTolerance) return false;
    const vec3 offset = objectPos - cylinder.xyz;
    return dot(offset, offset) <= cylinder.w * cylinder.w + extra.x * extra.x;
}

// The two buckets whose azimuths bracket an object-space light direction, k0 below and k1 = k0 + 1
// (mod K) above, and how far the light lies from k0 towards k1 (0..1): a lookup that blends the two
// layers' terms by it turns continuously with the light, where the nearest bucket jumps by 2 pi / K.
void canopySelfShadowBucketPair(SelfShadowShading block, vec3 objectLight, out int k0, out int k1, out float towardK1) {
    const int buckets = int(block.params.x + 0.5);
    const float at = atan(objectLight.z, objectLight.x) / (2.0 * kCanopySelfShadowPi) * float(buckets);
    const float lower = floor(at);
    towardK1 = clamp(at - lower, 0.0, 1.0);
    k0 = ((int(lower) % buckets) + buckets) % buckets;
    k1 = (k0 + 1) % buckets;
}

// Bucket k's layer of the slot and its object -> light clip matrix.
int canopySelfShadowBucketLayer(SelfShadowShading block, int slot, vec4 cylinder, vec4 extra, int k, float size, out mat4 objectToLight) {
    const int buckets = int(block.params.x + 0.5);
    objectToLight = canopySelfShadowMatrix(cylinder, extra.x, block.params.y, k, buckets, size);
    return slot * buckets + k;
}

// The slot's layer for the light (the nearest bucket's) and its object -> light clip matrix.
int canopySelfShadowLayer(SelfShadowShading block, int slot, vec4 cylinder, vec4 extra, vec3 objectLight, float size,
                          out mat4 objectToLight) {
    return canopySelfShadowBucketLayer(block, slot, cylinder, extra, canopySelfShadowBucket(block, objectLight), size, objectToLight);
}

// The sample of the tree's own leaves at an object-space point of layer `layer`, RGBA encodings
// (decoded as canopyFetchCascadeEncodedClip does, by the slot's count scale and the encoding).
CanopyLightSample canopySelfShadowSample(sampler2DArray maps, vec4 extra, int layer, mat4 objectToLight, vec3 objectPos) {
    const vec3 clip = (objectToLight * vec4(objectPos, 1.0)).xyz;
    const ivec3 texel = canopyLightMapTexel(textureSize(maps, 0).xy, vec4(clip, 1.0));
    const vec4 m = texelFetch(maps, ivec3(texel.xy, layer), 0);
    return canopyOneLayerWithinSteps(canopyLightSampleOf(m.rg, m.a * extra.y, texel.z != 0, clip.z), uint(extra.z + 0.5));
}

// The same for the stencil encodings (the count from `counts`).
CanopyLightSample canopySelfShadowSampleStencil(sampler2DArray maps, usampler2DArray counts, vec4 extra, int layer, mat4 objectToLight,
                                                vec3 objectPos) {
    const vec3 clip = (objectToLight * vec4(objectPos, 1.0)).xyz;
    const ivec3 texel = canopyLightMapTexel(textureSize(maps, 0).xy, vec4(clip, 1.0));
    const vec2 m = texelFetch(maps, ivec3(texel.xy, layer), 0).rg;
    const uint n = texelFetch(counts, ivec3(texel.xy, layer), 0).r;
    return canopyOneLayerWithinSteps(canopyLightSampleOf(m, float(n) * extra.y, texel.z != 0, clip.z), uint(extra.z + 0.5));
}

// The stepped model's leaf depth on the layer's texel ray (canopyCascadeLeafDepth for the maps):
// objectNormal the leaf's face normal in object space (either side).
vec2 canopySelfShadowLeafDepth(vec4 extra, mat4 objectToLight, vec2 size, vec3 objectPos, vec3 objectNormal) {
    return canopyLeafDepthAtTexelCentreOfSize(size, objectToLight, objectPos, objectNormal) +
           vec2(0.0, canopyLightMapDepthTolerance(uint(extra.z + 0.5)));
}

// The world size of a texel of the slot's maps for an instance of `scale` world units per object unit
// (across the light: the cylinder's diameter over the map's width).
float canopySelfShadowTexel(vec4 cylinder, float scale, float size) { return 2.0 * cylinder.w * (1.0 + 4.0 / size) * scale / size; }

// The world size of a texel of cascade c (its matrix's first row is the light basis's x over half the
// window's width).
float canopyCascadeTexel(CascadeShading cascades, int c, float width) {
    const mat4 m = canopyCascadeMatrix(cascades, c);
    return 2.0 / (length(vec3(m[0][0], m[1][0], m[2][0])) * width);
}

// How far (object units) a point inside the slot's bounding sphere is from its front along the way
// towards the light (-objectLight): the point moved by it sees the other crowns only.
float canopySelfShadowFront(vec4 cylinder, vec4 extra, vec3 objectPos, vec3 objectLight) {
    const float radius2 = cylinder.w * cylinder.w + extra.x * extra.x;
    const vec3 offset = objectPos - cylinder.xyz;
    const float b = dot(offset, -objectLight);
    return max(0.0, -b + sqrt(max(0.0, b * b - (dot(offset, offset) - radius2))));
}

#endif
