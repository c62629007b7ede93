// canopy_cascades.glsl — shading with the cascaded light map of an instanced light pass
// (canopy::createInstancedLightPass / recordLightPassFrame), for the host's material shaders.
//
// Include it with glsl/ and include/ on the include path. Bind lightCascadesInfo().arrayView with its
// sampler as a sampler2DArray, and copy LightCascadesInfo::shading (canopy::CascadeShadingBlock) into
// a uniform or storage buffer holding one CascadeShading (canopy_layouts.h). Optional helper:
//     CANOPY_DECLARE_CASCADES(0, 5, 6)   // sampler2DArray canopyCascadeMap at binding 5,
//                                        // uniform block with `CascadeShading canopyCascades` at 6
// The stencil encodings (InstancedLightPassDesc::encoding Rg32fStencil, Rg16UnormStencil) also bind
// LightCascadesInfo::countArrayView as a usampler2DArray and call the *Stencil forms.
//
// Cascade choice, per fragment: the first cascade whose window holds the point (a margin of two
// texels inside its edge). Cascades are nested (cascade c + 1 holds all of cascade c), so near the
// outer part of cascade c's window -- the last `blend band` fraction of its half-width -- the result
// blends linearly into cascade c + 1, and the switch between resolutions leaves no seam. A point
// outside every cascade is unshadowed (1). Each layer is read with one texelFetch (two for the
// stencil encodings), decoded as CascadeShading::decode says (the count scale and the encoding, as
// canopyFetchLightMapEncoded / canopyFetchLightMapStencil do for one map), and its sample goes
// through the single-map functions of canopy_lighting.glsl: the transmittance variant, and the
// stepped model with the leaf's plane extrapolated to the texel centre of each layer it reads.
#ifndef CANOPY_CASCADES_GLSL
#define CANOPY_CASCADES_GLSL

#include "canopy/canopy_layouts.h"
#include "canopy_lighting.glsl"

#define CANOPY_DECLARE_CASCADES(setIndex, mapBinding, blockBinding)                         \
    layout(set = setIndex, binding = mapBinding) uniform sampler2DArray canopyCascadeMap; \
    layout(set = setIndex, binding = blockBinding, std140) uniform CanopyCascadeBlock {   \
        CascadeShading canopyCascades;                                                    \
    };

// The encoding of the cascades (LightMapEncoding: kLightMapRgba32f ...).
uint canopyCascadeEncoding(CascadeShading cascades) { return uint(cascades.decode.y + 0.5); }

// Layer `layer`'s matrix, picked with constant indices. An array indexed by a value known only per
// fragment makes a CPU rasteriser (lavapipe) copy the whole block to memory for every fragment and a
// GPU read the buffer with an indexed load; kMaxLightCascades selects cost less than either (the
// forest frame's main pass: docs/forest.md).
mat4 canopyCascadeMatrix(CascadeShading cascades, int layer) {
    mat4 m = cascades.worldToLight[0];
    for (int c = 1; c < int(kMaxLightCascades); ++c)
        if (c == layer) m = cascades.worldToLight[c];
    return m;
}

// The sample of layer `layer` at a point already in that layer's light clip space, as stored
// (count scale 1, no decode).
CanopyLightSample canopyFetchCascadeClip(sampler2DArray map, vec3 clip, int layer) {
    const ivec3 texel = canopyLightMapTexel(textureSize(map, 0).xy, vec4(clip, 1.0));
    const vec4 m = texelFetch(map, ivec3(texel.xy, layer), 0);
    return canopyLightSampleOf(m.rg, m.a, texel.z != 0, clip.z);
}

// canopyFetchLightMap for one layer of an RGBA32F array, as stored (count scale 1, no decode).
CanopyLightSample canopyFetchCascade(sampler2DArray map, mat4 worldToLight, int layer, vec3 worldPos) {
    return canopyFetchCascadeClip(map, (worldToLight * vec4(worldPos, 1.0)).xyz, layer);
}

// Layer `layer` of an RGBA-encoded array (Rgba32f, Rgba16f, Rgba16Unorm) at a point in its clip
// space, decoded by the block.
CanopyLightSample canopyFetchCascadeEncodedClip(sampler2DArray map, CascadeShading cascades, int layer, vec3 clip) {
    CanopyLightSample s = canopyFetchCascadeClip(map, clip, layer);
    s.count *= cascades.decode.x;
    return canopyOneLayerWithinSteps(s, canopyCascadeEncoding(cascades));
}

CanopyLightSample canopyFetchCascadeEncoded(sampler2DArray map, CascadeShading cascades, int layer, vec3 worldPos) {
    return canopyFetchCascadeEncodedClip(map, cascades, layer, (canopyCascadeMatrix(cascades, layer) * vec4(worldPos, 1.0)).xyz);
}

// Layer `layer` of the stencil encodings: the depths from `depths`, W = N x the block's count scale.
CanopyLightSample canopyFetchCascadeStencilClip(sampler2DArray depths, usampler2DArray counts, CascadeShading cascades, int layer,
                                                vec3 clip) {
    const ivec3 texel = canopyLightMapTexel(textureSize(depths, 0).xy, vec4(clip, 1.0));
    const vec2 m = texelFetch(depths, ivec3(texel.xy, layer), 0).rg;
    const uint n = texelFetch(counts, ivec3(texel.xy, layer), 0).r;
    const CanopyLightSample s = canopyLightSampleOf(m, float(n) * cascades.decode.x, texel.z != 0, clip.z);
    return canopyOneLayerWithinSteps(s, canopyCascadeEncoding(cascades));
}

CanopyLightSample canopyFetchCascadeStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading cascades, int layer,
                                            vec3 worldPos) {
    return canopyFetchCascadeStencilClip(depths, counts, cascades, layer, (canopyCascadeMatrix(cascades, layer) * vec4(worldPos, 1.0)).xyz);
}

// The point in every layer's clip space at once, and the choice below: the loop runs over all
// kMaxLightCascades layers with constant indices and no early exit, so a SIMD shader core (or a CPU
// rasteriser running lanes under masks) evaluates it without divergence or indexed buffer reads.
// The cascade for a point (-1: outside all), the weight of the next cascade in the blend band, and
// the point in the chosen layer's and the next layer's clip space.
int canopySelectCascadeClips(CascadeShading cascades, vec3 worldPos, out float blendToNext, out vec3 clip, out vec3 nextClip) {
    const int count = int(cascades.selection.x);
    const float limit = 1.0 - cascades.selection.z;
    const float band = cascades.selection.y;
    int chosen = -1;
    float chosenEdge = 0.0;
    clip = vec3(0.0);
    nextClip = vec3(0.0);
    vec3 later = vec3(0.0);  // the clip of layer c + 1 while looking at c (the loop runs downwards)
    for (int c = int(kMaxLightCascades) - 1; c >= 0; --c) {
        const vec3 p = (cascades.worldToLight[c] * vec4(worldPos, 1.0)).xyz;
        const float edge = max(abs(p.x), abs(p.y));
        if (c < count && edge < limit) {  // the last one met going down is the first inside
            chosen = c;
            chosenEdge = edge;
            clip = p;
            nextClip = later;
        }
        later = p;
    }
    blendToNext = 0.0;
    if (chosen >= 0 && chosen + 1 < count && band > 0.0)
        blendToNext = clamp((chosenEdge - limit * (1.0 - band)) / (limit * band), 0.0, 1.0);
    return chosen;
}

// The cascade for a point (-1: outside all) and the weight of the next cascade in the blend band.
int canopySelectCascade(CascadeShading cascades, vec3 worldPos, out float blendToNext) {
    vec3 clip, nextClip;
    return canopySelectCascadeClips(cascades, worldPos, blendToNext, clip, nextClip);
}

// The sample outside every cascade: unshadowed.
CanopyLightSample canopyCascadeOutside() {
    return canopyLightSampleOf(vec2(1.0), 0.0, false, 0.0);
}

// The samples of the chosen cascade and of the next one (equal to the first when not blending), for
// the RGBA encodings; the result is the cascade (-1: outside all).
int canopyCascadeSamples(sampler2DArray map, CascadeShading cascades, vec3 worldPos, out CanopyLightSample first,
                         out CanopyLightSample next, out float blendToNext) {
    vec3 clip, nextClip;
    const int c = canopySelectCascadeClips(cascades, worldPos, blendToNext, clip, nextClip);
    first = c < 0 ? canopyCascadeOutside() : canopyFetchCascadeEncodedClip(map, cascades, c, clip);
    next = blendToNext > 0.0 ? canopyFetchCascadeEncodedClip(map, cascades, c + 1, nextClip) : first;
    return c;
}

// The same for the stencil encodings.
int canopyCascadeSamplesStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading cascades, vec3 worldPos,
                                out CanopyLightSample first, out CanopyLightSample next, out float blendToNext) {
    vec3 clip, nextClip;
    const int c = canopySelectCascadeClips(cascades, worldPos, blendToNext, clip, nextClip);
    first = c < 0 ? canopyCascadeOutside() : canopyFetchCascadeStencilClip(depths, counts, cascades, c, clip);
    next = blendToNext > 0.0 ? canopyFetchCascadeStencilClip(depths, counts, cascades, c + 1, nextClip) : first;
    return c;
}

// ---- the transmittance variant through the cascades (canopyLeafTransmittance, canopyReceiverVisibility) ----

float canopyCascadeLeafTransmittance(sampler2DArray map, CascadeShading cascades, vec3 worldPos, float alpha) {
    CanopyLightSample first, next;
    float blend;
    if (canopyCascadeSamples(map, cascades, worldPos, first, next, blend) < 0) return 1.0;
    return mix(canopyLeafTransmittance(first, alpha), canopyLeafTransmittance(next, alpha), blend);
}

float canopyCascadeReceiverVisibility(sampler2DArray map, CascadeShading cascades, vec3 worldPos, float sceneAlpha) {
    CanopyLightSample first, next;
    float blend;
    if (canopyCascadeSamples(map, cascades, worldPos, first, next, blend) < 0) return 1.0;
    return mix(canopyReceiverVisibility(first, sceneAlpha), canopyReceiverVisibility(next, sceneAlpha), blend);
}

float canopyCascadeLeafTransmittanceStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading cascades, vec3 worldPos,
                                            float alpha) {
    CanopyLightSample first, next;
    float blend;
    if (canopyCascadeSamplesStencil(depths, counts, cascades, worldPos, first, next, blend) < 0) return 1.0;
    return mix(canopyLeafTransmittance(first, alpha), canopyLeafTransmittance(next, alpha), blend);
}

float canopyCascadeReceiverVisibilityStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading cascades,
                                             vec3 worldPos, float sceneAlpha) {
    CanopyLightSample first, next;
    float blend;
    if (canopyCascadeSamplesStencil(depths, counts, cascades, worldPos, first, next, blend) < 0) return 1.0;
    return mix(canopyReceiverVisibility(first, sceneAlpha), canopyReceiverVisibility(next, sceneAlpha), blend);
}

// ---- the stepped model through the cascades (canopyLeafTransmittanceSteppedK, canopyReceiverVisibilitySteppedK) ----
// The leaf's own weight `opacity` (1 - its transparency); the others are represented by the scene's
// othersOpacity = 1 - sceneAlpha and othersLogOverOpacity = canopyLogOverOpacity(sceneAlpha), as in
// the single-map mixed form. worldNormal: the leaf's face normal (either side).

// The leaf's depth on layer c's texel ray with the encoding's tolerance (canopyLeafDepthAtTexelCentre).
vec2 canopyCascadeLeafDepth(CascadeShading cascades, vec2 layerSize, int c, vec3 worldPos, vec3 worldNormal) {
    return canopyLeafDepthAtTexelCentreOfSize(layerSize, canopyCascadeMatrix(cascades, c), worldPos, worldNormal) +
           vec2(0.0, canopyLightMapDepthTolerance(canopyCascadeEncoding(cascades)));
}

// From the samples of canopyCascadeSamples / canopyCascadeSamplesStencil (c their result).
float canopyCascadeSteppedLeafOf(CascadeShading cascades, vec2 layerSize, int c, CanopyLightSample first, CanopyLightSample next,
                                 float blend, vec3 worldPos, vec3 worldNormal, float opacity, float othersOpacity,
                                 float othersLogOverOpacity) {
    if (c < 0) return 1.0;
    const float t = canopyLeafTransmittanceSteppedK(first, canopyCascadeLeafDepth(cascades, layerSize, c, worldPos, worldNormal),
                                                    opacity, othersOpacity, othersLogOverOpacity);
    if (!(blend > 0.0)) return t;
    const float u = canopyLeafTransmittanceSteppedK(next, canopyCascadeLeafDepth(cascades, layerSize, c + 1, worldPos, worldNormal),
                                                    opacity, othersOpacity, othersLogOverOpacity);
    return mix(t, u, blend);
}

float canopyCascadeSteppedReceiverOf(int c, CanopyLightSample first, CanopyLightSample next, float blend, float sceneOpacity,
                                     float logOverOpacity) {
    if (c < 0) return 1.0;
    return mix(canopyReceiverVisibilitySteppedK(first, sceneOpacity, logOverOpacity),
               canopyReceiverVisibilitySteppedK(next, sceneOpacity, logOverOpacity), blend);
}

float canopyCascadeLeafTransmittanceStepped(sampler2DArray map, CascadeShading cascades, vec3 worldPos, vec3 worldNormal,
                                            float opacity, float othersOpacity, float othersLogOverOpacity) {
    CanopyLightSample first, next;
    float blend;
    const int c = canopyCascadeSamples(map, cascades, worldPos, first, next, blend);
    return canopyCascadeSteppedLeafOf(cascades, vec2(textureSize(map, 0).xy), c, first, next, blend, worldPos, worldNormal, opacity,
                                      othersOpacity, othersLogOverOpacity);
}

// Every leaf weighing like this one (transparency alpha).
float canopyCascadeLeafTransmittanceStepped(sampler2DArray map, CascadeShading cascades, vec3 worldPos, vec3 worldNormal,
                                            float alpha) {
    const float a = alpha > 1.0e-6 ? min(alpha, 1.0) : 1.0e-6;
    return canopyCascadeLeafTransmittanceStepped(map, cascades, worldPos, worldNormal, 1.0 - a, 1.0 - a, canopyLogOverOpacity(a));
}

float canopyCascadeReceiverVisibilityStepped(sampler2DArray map, CascadeShading cascades, vec3 worldPos, float sceneAlpha) {
    CanopyLightSample first, next;
    float blend;
    const int c = canopyCascadeSamples(map, cascades, worldPos, first, next, blend);
    const float a = sceneAlpha > 1.0e-6 ? min(sceneAlpha, 1.0) : 1.0e-6;
    return canopyCascadeSteppedReceiverOf(c, first, next, blend, 1.0 - a, canopyLogOverOpacity(a));
}

float canopyCascadeLeafTransmittanceSteppedStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading cascades,
                                                   vec3 worldPos, vec3 worldNormal, float opacity, float othersOpacity,
                                                   float othersLogOverOpacity) {
    CanopyLightSample first, next;
    float blend;
    const int c = canopyCascadeSamplesStencil(depths, counts, cascades, worldPos, first, next, blend);
    return canopyCascadeSteppedLeafOf(cascades, vec2(textureSize(depths, 0).xy), c, first, next, blend, worldPos, worldNormal,
                                      opacity, othersOpacity, othersLogOverOpacity);
}

float canopyCascadeReceiverVisibilitySteppedStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading cascades,
                                                    vec3 worldPos, float sceneAlpha) {
    CanopyLightSample first, next;
    float blend;
    const int c = canopyCascadeSamplesStencil(depths, counts, cascades, worldPos, first, next, blend);
    const float a = sceneAlpha > 1.0e-6 ? min(sceneAlpha, 1.0) : 1.0e-6;
    return canopyCascadeSteppedReceiverOf(c, first, next, blend, 1.0 - a, canopyLogOverOpacity(a));
}

#endif  // CANOPY_CASCADES_GLSL
