// canopy_lights.glsl — shading with the light map of ANY light type (directional, spot, point), for
// the host's material shaders.
//
// Include it with glsl/ and include/ on the include path. Bind lightCascadesInfo().arrayView with its
// sampler as a sampler2DArray (a directional light's cascades, a spot light's one perspective layer, a
// point light's six cube faces), and copy LightCascadesInfo::shading (canopy::CascadeShadingBlock)
// into a uniform or storage buffer holding one CascadeShading (canopy_layouts.h). Then
//     CanopyLightSample s = canopyFetchAnyLight(map, block, worldPos);
// gives the sample every function of canopy_lighting.glsl takes (canopyLeafTransmittance,
// canopyReceiverVisibility, the stepped model ...): for spot and point lights Zn, Zf and the
// fragment's depth are linear distances from the light normalised to [near, range] (canopy.h,
// "Lights"), so the depth fraction means what it means for the sun. Which type the block is comes
// from block.selection.w; a shader that knows its lights' types calls canopyFetchSpot /
// canopyFetchPoint / canopyFetchCascade directly, and a host that specialises on the types present
// (a specialisation constant guarding each call) compiles no spot or point code for a sun alone.
//
// Lookups read one texel (texelFetch), the one whose area holds the point, as the directional
// functions do: the texel the rasteriser wrote for that point's ray.
#ifndef CANOPY_LIGHTS_GLSL
#define CANOPY_LIGHTS_GLSL

#include "canopy/canopy_layouts.h"
#include "canopy_cascades.glsl"

// The fragment's depth in a local light's map: its distance from the light, normalised.
float canopyLocalDepth(CascadeShading light, vec3 worldPos) {
    return (length(worldPos - light.local.xyz) - light.local.w) * light.localRange.x;
}

// A sample from layer `layer` at texel position texelPos (in texels), `inFront` false when the point
// cannot be in the layer (behind a spot light).
CanopyLightSample canopyLocalSample(sampler2DArray map, int layer, vec2 texelPos, bool inFront, float zFragment) {
    const ivec2 size = textureSize(map, 0).xy;
    const ivec2 texel = ivec2(floor(texelPos));
    CanopyLightSample s;
    s.inside = inFront && all(greaterThanEqual(texel, ivec2(0))) && all(lessThan(texel, size));
    const vec4 m = texelFetch(map, ivec3(clamp(texel, ivec2(0), size - 1), layer), 0);
    s.zNear = s.inside ? m.r : 1.0;
    s.zFar = s.inside ? 1.0 - m.g : 0.0;
    s.count = s.inside ? m.a : 0.0;
    s.zFragment = zFragment;
    return s;
}

// Spot light: the perspective layer 0 (worldToLight[0], w = the distance along the axis).
CanopyLightSample canopyFetchSpot(sampler2DArray map, CascadeShading light, vec3 worldPos) {
    const vec4 clip = light.worldToLight[0] * vec4(worldPos, 1.0);
    const bool inFront = clip.w > 0.0;
    const vec2 ndc = inFront ? clip.xy / clip.w : vec2(2.0);
    const vec2 texelPos = (ndc * 0.5 + 0.5) * vec2(textureSize(map, 0).xy);
    return canopyLocalSample(map, 0, texelPos, inFront, canopyLocalDepth(light, worldPos));
}

// The cube face (layer 0..5: +X, -X, +Y, -Y, +Z, -Z) of a direction and its (s, t) in [0, 1]^2, as
// Vulkan's cube-map lookup selects them (spec "Cube Map Face Selection").
int canopyCubeFace(vec3 r, out vec2 st) {
    const vec3 a = abs(r);
    int face;
    float sc, tc, ma;
    if (a.x >= a.y && a.x >= a.z) {
        face = r.x >= 0.0 ? 0 : 1;
        ma = a.x;
        sc = r.x >= 0.0 ? -r.z : r.z;
        tc = -r.y;
    } else if (a.y >= a.z) {
        face = r.y >= 0.0 ? 2 : 3;
        ma = a.y;
        sc = r.x;
        tc = r.y >= 0.0 ? r.z : -r.z;
    } else {
        face = r.z >= 0.0 ? 4 : 5;
        ma = a.z;
        sc = r.z >= 0.0 ? r.x : -r.x;
        tc = -r.y;
    }
    ma = max(ma, 1.0e-30);  // the light's own position: any face, texel centre
    st = vec2(sc, tc) / ma * 0.5 + 0.5;
    return face;
}

// Point light: the face the direction from the light falls in.
CanopyLightSample canopyFetchPoint(sampler2DArray map, CascadeShading light, vec3 worldPos) {
    vec2 st;
    const int face = canopyCubeFace(worldPos - light.local.xyz, st);
    const vec2 texelPos = min(st * vec2(textureSize(map, 0).xy), vec2(textureSize(map, 0).xy) - 0.5);
    return canopyLocalSample(map, face, texelPos, true, canopyLocalDepth(light, worldPos));
}

// Any type, by block.selection.w. Directional: the cascade holding the point (no blend; use
// canopyCascadeLeafTransmittance / ...ReceiverVisibility for the blended cascades).
CanopyLightSample canopyFetchAnyLight(sampler2DArray map, CascadeShading light, vec3 worldPos) {
    const uint type = uint(light.selection.w);
    if (type == kLightSpot) return canopyFetchSpot(map, light, worldPos);
    if (type == kLightPoint) return canopyFetchPoint(map, light, worldPos);
    CanopyLightSample first, next;
    float blend;
    canopyCascadeSamples(map, light, worldPos, first, next, blend);
    return first;
}

// A spot light's cone: 1 inside the inner cone, 0 outside the outer, smooth between. `toPoint`: the
// unit vector from the light to the shaded point, `axis`: the way the spot shines (unit).
float canopySpotCone(CascadeShading light, vec3 axis, vec3 toPoint) {
    return smoothstep(light.localRange.z, light.localRange.w, dot(axis, toPoint));
}

#endif  // CANOPY_LIGHTS_GLSL
