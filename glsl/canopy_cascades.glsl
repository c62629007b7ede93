// canopy_cascades.glsl — shading with the cascaded light map of an instanced light pass
// (canopy::createInstancedLightPass / recordLightPassFrame), for the host's material shaders.
//
// Include it with glsl/ and include/ on the include path. Bind lightCascadesInfo().arrayView with its
// sampler as a sampler2DArray, and copy LightCascadesInfo::shading (canopy::CascadeShadingBlock) into
// a uniform or storage buffer holding one CascadeShading (canopy_layouts.h). Optional helper:
//     CANOPY_DECLARE_CASCADES(0, 5, 6)   // sampler2DArray canopyCascadeMap at binding 5,
//                                        // uniform block with `CascadeShading canopyCascades` at 6
//
// Cascade choice, per fragment: the first cascade whose window holds the point (a margin of two
// texels inside its edge). Cascades are nested (cascade c + 1 holds all of cascade c), so near the
// outer part of cascade c's window -- the last `blend band` fraction of its half-width -- the result
// blends linearly into cascade c + 1, and the switch between resolutions leaves no seam. A point
// outside every cascade is unshadowed (1). Each layer is read with one texelFetch, as the
// single-map functions of canopy_lighting.glsl do, and its sample goes through the same functions.
#ifndef CANOPY_CASCADES_GLSL
#define CANOPY_CASCADES_GLSL

#include "canopy/canopy_layouts.h"
#include "canopy_lighting.glsl"

#define CANOPY_DECLARE_CASCADES(setIndex, mapBinding, blockBinding)                         \
    layout(set = setIndex, binding = mapBinding) uniform sampler2DArray canopyCascadeMap; \
    layout(set = setIndex, binding = blockBinding, std140) uniform CanopyCascadeBlock {   \
        CascadeShading canopyCascades;                                                    \
    };

// canopyFetchLightMap for one layer of the array: the texel whose area contains the point.
CanopyLightSample canopyFetchCascade(sampler2DArray map, mat4 worldToLight, int layer, vec3 worldPos) {
    const vec4 clip = worldToLight * vec4(worldPos, 1.0);
    const ivec2 size = textureSize(map, 0).xy;
    const vec2 texelPos = (clip.xy * 0.5 + 0.5) * vec2(size);
    const ivec2 texel = ivec2(floor(texelPos));
    CanopyLightSample s;
    s.inside = all(greaterThanEqual(texel, ivec2(0))) && all(lessThan(texel, size));
    const vec4 m = texelFetch(map, ivec3(clamp(texel, ivec2(0), size - 1), layer), 0);
    s.zNear = s.inside ? m.r : 1.0;
    s.zFar = s.inside ? 1.0 - m.g : 0.0;
    s.count = s.inside ? m.a : 0.0;
    s.zFragment = clip.z;
    return s;
}

// The cascade for a point (-1: outside all) and the weight of the next cascade in the blend band.
int canopySelectCascade(CascadeShading cascades, vec3 worldPos, out float blendToNext) {
    blendToNext = 0.0;
    const int count = int(cascades.selection.x);
    const float limit = 1.0 - cascades.selection.z;
    const float band = cascades.selection.y;
    for (int c = 0; c < count && c < int(kMaxLightCascades); ++c) {
        const vec2 clip = (cascades.worldToLight[c] * vec4(worldPos, 1.0)).xy;
        const float edge = max(abs(clip.x), abs(clip.y));
        if (!(edge < limit)) continue;
        if (c + 1 < count && band > 0.0) blendToNext = clamp((edge - limit * (1.0 - band)) / (limit * band), 0.0, 1.0);
        return c;
    }
    return -1;
}

// The samples of the chosen cascade and of the next one (equal to the first when not blending).
int canopyCascadeSamples(sampler2DArray map, CascadeShading cascades, vec3 worldPos, out CanopyLightSample first,
                         out CanopyLightSample next, out float blendToNext) {
    const int c = canopySelectCascade(cascades, worldPos, blendToNext);
    if (c < 0) {
        first.zNear = 1.0;
        first.zFar = 0.0;
        first.count = 0.0;
        first.zFragment = 0.0;
        first.inside = false;
        next = first;
        return c;
    }
    first = canopyFetchCascade(map, cascades.worldToLight[c], c, worldPos);
    next = blendToNext > 0.0 ? canopyFetchCascade(map, cascades.worldToLight[c + 1], c + 1, worldPos) : first;
    return c;
}

// Light reaching a leaf fragment (canopyLeafTransmittance), through the cascades.
float canopyCascadeLeafTransmittance(sampler2DArray map, CascadeShading cascades, vec3 worldPos, float alpha) {
    CanopyLightSample first, next;
    float blend;
    if (canopyCascadeSamples(map, cascades, worldPos, first, next, blend) < 0) return 1.0;
    return mix(canopyLeafTransmittance(first, alpha), canopyLeafTransmittance(next, alpha), blend);
}

// Receiver visibility (canopyReceiverVisibility), through the cascades.
float canopyCascadeReceiverVisibility(sampler2DArray map, CascadeShading cascades, vec3 worldPos, float sceneAlpha) {
    CanopyLightSample first, next;
    float blend;
    if (canopyCascadeSamples(map, cascades, worldPos, first, next, blend) < 0) return 1.0;
    return mix(canopyReceiverVisibility(first, sceneAlpha), canopyReceiverVisibility(next, sceneAlpha), blend);
}

#endif  // CANOPY_CASCADES_GLSL
