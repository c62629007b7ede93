// The sample renderer's lights (samples/renderer/shader_interface.h: SceneLightsBlock, ShaderLight),
// set 1: binding 2 one Canopy light map per light (a sampler2DArray each: a sun's one layer, a spot's
// one perspective layer, a point light's six faces; slots past the lights hold an empty map),
// binding 3 the lights, binding 5 each light's count image (a usampler2DArray: the stencil count of the
// stencil encodings, LightCascadesInfo::countArrayView; an empty 1x1 one for the RGBA encodings and
// past the lights). What a light brings to a point: the direction towards it, its radiance there
// (a spot's cone, the inverse square of spot and point lights, cut smoothly to 0 at their range) and
// Canopy's sample of its map (glsl/canopy_lights.glsl).
#ifndef SCENE_LIGHTS_GLSL
#define SCENE_LIGHTS_GLSL

#include "canopy_lights.glsl"

const int kSceneMaxLights = 8;  // kShaderMaxLights

struct SceneLight {
    CascadeShading canopy;  // Canopy's shading block of this light's map
    vec4 toLight;           // xyz: directional: unit vector towards the light; spot, point: position. w: kind
    vec4 color;             // rgb: radiance (directional) or intensity at distance 1 (spot, point); w: range
    vec4 spot;              // xyz: the spot's axis (the way it shines); w unused (the cone is the module's)
    vec4 falloff;           // x unused, y: the distance below which the inverse square stops growing
};

layout(set = 1, binding = 2) uniform sampler2DArray lightMaps[kSceneMaxLights];
layout(set = 1, binding = 5) uniform usampler2DArray lightCounts[kSceneMaxLights];
layout(set = 1, binding = 3, std140) uniform SceneLights {
    vec4 count;
    SceneLight lights[kSceneMaxLights];
} sceneLights;

// The light's type in the module's vocabulary (canopy_layouts.h: kLightDirectional, kLightSpot, kLightPoint).
uint sceneLightKind(int k) { return uint(sceneLights.lights[k].toLight.w + 0.5); }

// Unit vector from `p` towards light k, and the light's radiance arriving at p (no shadowing).
vec3 sceneLightToward(int k, vec3 p, bool spotCode, bool pointCode, out vec3 radiance) {
    const SceneLight light = sceneLights.lights[k];
    const uint kind = sceneLightKind(k);
    if (!(spotCode && kind == kLightSpot) && !(pointCode && kind == kLightPoint)) {
        radiance = light.color.rgb;
        return light.toLight.xyz;
    }
    const vec3 offset = light.toLight.xyz - p;
    const float d = max(length(offset), 1.0e-20);
    const float range = light.color.w;
    const float x = d / range;
    const float window = clamp(1.0 - x * x * x * x, 0.0, 1.0);
    const float nearest = max(light.falloff.y, 1.0e-6);
    radiance = light.color.rgb * (window * window / max(d * d, nearest * nearest));
    const vec3 l = offset / d;
    if (spotCode && kind == kLightSpot) radiance *= canopySpotCone(light.canopy, light.spot.xyz, -l);
    return l;
}

// Canopy's sample of light k's map at p (map = lightMaps[k], counts = lightCounts[k]; stencilCode: the
// stencil encodings, the count read from `counts`).
CanopyLightSample sceneLightSample(int k, sampler2DArray map, usampler2DArray counts, vec3 p, bool spotCode, bool pointCode,
                                   bool stencilCode) {
    const uint kind = sceneLightKind(k);
    const CascadeShading block = sceneLights.lights[k].canopy;
    if (spotCode && kind == kLightSpot)
        return stencilCode ? canopyFetchSpotStencil(map, counts, block, p) : canopyFetchSpot(map, block, p);
    if (pointCode && kind == kLightPoint)
        return stencilCode ? canopyFetchPointStencil(map, counts, block, p) : canopyFetchPoint(map, block, p);
    return stencilCode ? canopyFetchCascadeStencil(map, counts, block, 0, p) : canopyFetchCascadeEncoded(map, block, 0, p);
}

// The stepped model's leaf depth on light k's texel ray (canopy_lights.glsl, canopy_cascades.glsl).
vec2 sceneLightLeafDepth(int k, sampler2DArray map, vec3 p, vec3 faceNormal, bool spotCode, bool pointCode) {
    const uint kind = sceneLightKind(k);
    const CascadeShading block = sceneLights.lights[k].canopy;
    if (spotCode && kind == kLightSpot) return canopySpotLeafDepth(map, block, p, faceNormal);
    if (pointCode && kind == kLightPoint) return canopyPointLeafDepth(map, block, p, faceNormal);
    return canopyCascadeLeafDepth(block, vec2(textureSize(map, 0).xy), 0, p, faceNormal);
}

#endif
