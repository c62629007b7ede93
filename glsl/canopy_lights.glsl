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
//
// The stencil encodings (InstancedLightPassDesc::encoding Rg32fStencil, Rg16UnormStencil) also bind
// LightCascadesInfo::countArrayView as a usampler2DArray and call the *Stencil forms
// (canopyFetchSpotStencil, canopyFetchPointStencil, canopyFootprintSampleStencil,
// canopyFetchAnyLightStencil): the same texel, its depths from the map, N from the counts.
#ifndef CANOPY_LIGHTS_GLSL
#define CANOPY_LIGHTS_GLSL

#include "canopy/canopy_layouts.h"
#include "canopy_cascades.glsl"

// The fragment's depth in a local light's map: its distance from the light, normalised.
float canopyLocalDepth(CascadeShading light, vec3 worldPos) {
    return (length(worldPos - light.local.xyz) - light.local.w) * light.localRange.x;
}

// A sample from layer `layer` at texel position texelPos (in texels), `inFront` false when the point
// cannot be in the layer (behind a spot light): the texel read (clamped into the layer) and whether
// the point lies in it.
ivec2 canopyLocalTexel(ivec2 size, vec2 texelPos, bool inFront, out bool inside) {
    const ivec2 texel = ivec2(floor(texelPos));
    inside = inFront && all(greaterThanEqual(texel, ivec2(0))) && all(lessThan(texel, size));
    return clamp(texel, ivec2(0), size - 1);
}

// The sample of a texel's stored depths (Zn, 1 - Zf) and count, decoded by the block
// (CascadeShading::decode: count scale, encoding), as canopyFetchCascadeEncoded does for the sun's
// layers. Every local and footprint fetch below, RGBA or stencil, ends here.
CanopyLightSample canopyDecodedSample(CascadeShading light, vec2 nearAndOneMinusFar, float storedCount, bool inside,
                                      float zFragment) {
    const CanopyLightSample s = canopyLightSampleOf(nearAndOneMinusFar, storedCount * light.decode.x, inside, zFragment);
    return canopyOneLayerWithinSteps(s, canopyCascadeEncoding(light));
}

// The RGBA encodings: depths and count from one texel.
CanopyLightSample canopyLocalSample(sampler2DArray map, CascadeShading light, int layer, vec2 texelPos, bool inFront,
                                    float zFragment) {
    bool inside;
    const ivec2 texel = canopyLocalTexel(textureSize(map, 0).xy, texelPos, inFront, inside);
    const vec4 m = texelFetch(map, ivec3(texel, layer), 0);
    return canopyDecodedSample(light, m.rg, m.a, inside, zFragment);
}

// The stencil encodings: the depths from `depths`, the count N from the same texel of `counts`.
CanopyLightSample canopyLocalSampleStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading light, int layer,
                                           vec2 texelPos, bool inFront, float zFragment) {
    bool inside;
    const ivec2 texel = canopyLocalTexel(textureSize(depths, 0).xy, texelPos, inFront, inside);
    const vec2 m = texelFetch(depths, ivec3(texel, layer), 0).rg;
    const uint n = texelFetch(counts, ivec3(texel, layer), 0).r;
    return canopyDecodedSample(light, m, float(n), inside, zFragment);
}

// Spot light: where the perspective layer 0 (worldToLight[0], w = the distance along the axis) holds
// the point, in texels; inFront false behind the light.
vec2 canopySpotTexelPos(ivec2 size, CascadeShading light, vec3 worldPos, out bool inFront) {
    const vec4 clip = light.worldToLight[0] * vec4(worldPos, 1.0);
    inFront = clip.w > 0.0;
    const vec2 ndc = inFront ? clip.xy / clip.w : vec2(2.0);
    return (ndc * 0.5 + 0.5) * vec2(size);
}

CanopyLightSample canopyFetchSpot(sampler2DArray map, CascadeShading light, vec3 worldPos) {
    bool inFront;
    const vec2 texelPos = canopySpotTexelPos(textureSize(map, 0).xy, light, worldPos, inFront);
    return canopyLocalSample(map, light, 0, texelPos, inFront, canopyLocalDepth(light, worldPos));
}

CanopyLightSample canopyFetchSpotStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading light, vec3 worldPos) {
    bool inFront;
    const vec2 texelPos = canopySpotTexelPos(textureSize(depths, 0).xy, light, worldPos, inFront);
    return canopyLocalSampleStencil(depths, counts, light, 0, texelPos, inFront, canopyLocalDepth(light, worldPos));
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

// Point light: the face the direction from the light falls in (the result) and the point's position
// on it, in texels.
int canopyPointTexelPos(ivec2 size, CascadeShading light, vec3 worldPos, out vec2 texelPos) {
    vec2 st;
    const int face = canopyCubeFace(worldPos - light.local.xyz, st);
    texelPos = min(st * vec2(size), vec2(size) - 0.5);
    return face;
}

CanopyLightSample canopyFetchPoint(sampler2DArray map, CascadeShading light, vec3 worldPos) {
    vec2 texelPos;
    const int face = canopyPointTexelPos(textureSize(map, 0).xy, light, worldPos, texelPos);
    return canopyLocalSample(map, light, face, texelPos, true, canopyLocalDepth(light, worldPos));
}

CanopyLightSample canopyFetchPointStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading light, vec3 worldPos) {
    vec2 texelPos;
    const int face = canopyPointTexelPos(textureSize(depths, 0).xy, light, worldPos, texelPos);
    return canopyLocalSampleStencil(depths, counts, light, face, texelPos, true, canopyLocalDepth(light, worldPos));
}

// ---- the stepped model's leaf depth on the texel's own ray (canopyLeafDepthAtTexelCentre for local lights) ----
// A point of a leaf lies up to ~0.7 texel off the centre of the texel it reads; the map holds what the
// leaf's plane has on the ray through that centre. For a local light the ray starts at the light:
// its depth is the distance at which the ray meets the plane (through worldPos, normal worldNormal),
// normalised as the map's. x = depth, y = the tolerance of comparing it with the map's depths (the
// rasteriser's 1/256-texel vertex snap on the depth's change per texel, float rounding, and the
// encoding's step). A plane
// the ray meets at a grazing angle, or behind the light, keeps the point's own depth, with a
// tolerance of the change to the centre.
float canopyRayPlaneDistance(vec3 origin, vec3 direction, vec3 pointOnPlane, vec3 normal, float fallback) {
    const float denominator = dot(direction, normal);
    const float t = dot(pointOnPlane - origin, normal) / (abs(denominator) > 1.0e-6 ? denominator : 1.0e-6);
    return abs(denominator) > 1.0e-6 && t > 0.0 ? t * length(direction) : fallback;
}

vec2 canopyLocalLeafDepthOfRays(CascadeShading light, vec3 centre, vec3 nextX, vec3 nextY, vec3 worldPos, vec3 worldNormal) {
    const vec3 origin = light.local.xyz;
    const float own = length(worldPos - origin);
    const float dc = canopyRayPlaneDistance(origin, centre, worldPos, worldNormal, own);
    const float dx = canopyRayPlaneDistance(origin, nextX, worldPos, worldNormal, own);
    const float dy = canopyRayPlaneDistance(origin, nextY, worldPos, worldNormal, own);
    const float scale = light.localRange.x;
    // At most half the depth range per texel (an edge-on leaf), as the directional form bounds it.
    const float slope = min(abs(dx - dc) * scale, 0.5) + min(abs(dy - dc) * scale, 0.5);
    const float depth = clamp((dc - own) * scale, -0.5, 0.5) + (own - light.local.w) * scale;
    // Plus the encoding's depth step, as the directional forms add it (canopyCascadeLeafDepth): a 16-bit
    // map rounds Zn and Zf by up to one step.
    return vec2(depth, 2.0e-6 + 1.0e-6 * own * scale + slope * (1.0 / 128.0) + canopyLightMapDepthTolerance(canopyCascadeEncoding(light)));
}

// The ray direction of a spot layer's clip-space (x, y) (after the divide): the light sits at the
// layer's centre of projection, so clip x, y, w are linear in (p - light) and the ray is the line
// where x - cx w = 0 and y - cy w = 0.
vec3 canopySpotRay(mat4 worldToLight, vec2 ndc) {
    const vec3 rowX = vec3(worldToLight[0][0], worldToLight[1][0], worldToLight[2][0]);
    const vec3 rowY = vec3(worldToLight[0][1], worldToLight[1][1], worldToLight[2][1]);
    const vec3 rowW = vec3(worldToLight[0][3], worldToLight[1][3], worldToLight[2][3]);
    const vec3 d = cross(rowX - ndc.x * rowW, rowY - ndc.y * rowW);
    return dot(d, rowW) >= 0.0 ? d : -d;
}

vec2 canopySpotLeafDepth(sampler2DArray map, CascadeShading light, vec3 worldPos, vec3 worldNormal) {
    const vec4 clip = light.worldToLight[0] * vec4(worldPos, 1.0);
    const vec2 size = vec2(textureSize(map, 0).xy);
    const vec2 texelPos = (clip.xy / max(clip.w, 1.0e-30) * 0.5 + 0.5) * size;
    const vec2 centre = (floor(texelPos) + 0.5) / size * 2.0 - 1.0;
    const vec2 step = 2.0 / size;
    const mat4 m = light.worldToLight[0];
    return canopyLocalLeafDepthOfRays(light, canopySpotRay(m, centre), canopySpotRay(m, centre + vec2(step.x, 0.0)),
                                      canopySpotRay(m, centre + vec2(0.0, step.y)), worldPos, worldNormal);
}

// The direction of cube face `face`'s (sc, tc) in [-1, 1]^2 (the inverse of canopyCubeFace).
vec3 canopyCubeDirection(int face, vec2 sctc) {
    const float sc = sctc.x, tc = sctc.y;
    if (face == 0) return vec3(1.0, -tc, -sc);
    if (face == 1) return vec3(-1.0, -tc, sc);
    if (face == 2) return vec3(sc, 1.0, tc);
    if (face == 3) return vec3(sc, -1.0, -tc);
    if (face == 4) return vec3(sc, -tc, 1.0);
    return vec3(-sc, -tc, -1.0);
}

vec2 canopyPointLeafDepth(sampler2DArray map, CascadeShading light, vec3 worldPos, vec3 worldNormal) {
    vec2 st;
    const int face = canopyCubeFace(worldPos - light.local.xyz, st);
    const vec2 size = vec2(textureSize(map, 0).xy);
    const vec2 texelPos = min(st * size, size - 0.5);
    const vec2 centre = (floor(texelPos) + 0.5) / size * 2.0 - 1.0;
    const vec2 step = 2.0 / size;
    return canopyLocalLeafDepthOfRays(light, canopyCubeDirection(face, centre), canopyCubeDirection(face, centre + vec2(step.x, 0.0)),
                                      canopyCubeDirection(face, centre + vec2(0.0, step.y)), worldPos, worldNormal);
}

// ---- a filtered lookup for the sun (the shimmer of issue 15 item 3) ----
// One nearest texel per fragment makes V jump wherever the texel grid crosses a leaf, and the grid
// moves across the crown whenever the sun turns (the basis turns with the light: that motion is real,
// snapping cannot hold it). The filtered lookup evaluates the model on each of the 2x2 texels around
// the point (each texel's own Zn, Zf, count, and for the stepped model the leaf's plane met at that
// texel's centre) and blends the four transmittances bilinearly: the min/max/count of different
// texels are never mixed (they describe different rays), only the results are, as PCF blends depth
// tests. V then changes continuously as the grid moves.
//
// Texel k (0..3) of the footprint of layer `layer` around worldPos: its decoded sample, its bilinear
// weight and the offset in texels from the point to its centre.
// The cubic B-spline weight of a texel `d` texels from the point (|d| < 2): smooth (C2) as the grid
// moves, a 4x4 footprint.
float canopyBSpline(float d) {
    const float x = abs(d);
    if (x >= 2.0) return 0.0;
    if (x >= 1.0) return (2.0 - x) * (2.0 - x) * (2.0 - x) / 6.0;
    return (4.0 - 6.0 * x * x + 3.0 * x * x * x) / 6.0;
}

// `side` 2: texel k of 4, bilinear weights; side 4: texel k of 16, B-spline weights. The texel
// (clamped into the layer), whether it lies in the layer, and the point's depth in the layer.
ivec2 canopyFootprintTexel(ivec2 size, CascadeShading light, int layer, vec3 worldPos, int k, int side, out float weight,
                           out vec2 toCentre, out bool inside, out float zFragment) {
    const vec4 clip = light.worldToLight[layer] * vec4(worldPos, 1.0);
    const vec2 texelPos = (clip.xy * 0.5 + 0.5) * vec2(size);
    const vec2 base = floor(texelPos - 0.5) - float(side / 2 - 1);
    const ivec2 corner = ivec2(k % side, k / side);
    const ivec2 texel = ivec2(base) + corner;
    toCentre = vec2(texel) + 0.5 - texelPos;
    if (side == 2) {
        const vec2 f = texelPos - 0.5 - base;
        weight = (corner.x == 1 ? f.x : 1.0 - f.x) * (corner.y == 1 ? f.y : 1.0 - f.y);
    } else {
        weight = canopyBSpline(toCentre.x) * canopyBSpline(toCentre.y);
    }
    inside = all(greaterThanEqual(texel, ivec2(0))) && all(lessThan(texel, size));
    zFragment = clip.z;
    return clamp(texel, ivec2(0), size - 1);
}

CanopyLightSample canopyFootprintSample(sampler2DArray map, CascadeShading light, int layer, vec3 worldPos, int k, int side,
                                        out float weight, out vec2 toCentre) {
    bool inside;
    float z;
    const ivec2 texel = canopyFootprintTexel(textureSize(map, 0).xy, light, layer, worldPos, k, side, weight, toCentre, inside, z);
    const vec4 m = texelFetch(map, ivec3(texel, layer), 0);
    return canopyDecodedSample(light, m.rg, m.a, inside, z);
}

CanopyLightSample canopyFootprintSampleStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading light, int layer,
                                               vec3 worldPos, int k, int side, out float weight, out vec2 toCentre) {
    bool inside;
    float z;
    const ivec2 texel = canopyFootprintTexel(textureSize(depths, 0).xy, light, layer, worldPos, k, side, weight, toCentre, inside, z);
    const vec2 m = texelFetch(depths, ivec3(texel, layer), 0).rg;
    const uint n = texelFetch(counts, ivec3(texel, layer), 0).r;
    return canopyDecodedSample(light, m, float(n), inside, z);
}

// The stepped model's leaf depth at a texel centre `toCentre` texels from the point (up to 1.5 for
// the footprint's far texels): canopyLeafDepthAtTexelCentreOfSize with the offset given, plus the
// encoding's tolerance.
vec2 canopyLeafDepthAtOffset(CascadeShading light, int layer, vec2 size, vec3 worldPos, vec3 worldNormal, vec2 toCentre) {
    const mat4 m = light.worldToLight[layer];
    const vec3 row0 = vec3(m[0][0], m[1][0], m[2][0]), row1 = vec3(m[0][1], m[1][1], m[2][1]), row2 = vec3(m[0][2], m[1][2], m[2][2]);
    const vec3 n = vec3(dot(row0, worldNormal) / dot(row0, row0), dot(row1, worldNormal) / dot(row1, row1),
                        dot(row2, worldNormal) / dot(row2, row2));
    const float nz = abs(n.z) > 1.0e-20 ? n.z : 1.0e-20;
    const vec2 slope = clamp(-(n.xy / nz) * (2.0 / size), vec2(-0.5), vec2(0.5));
    const float depth = (m * vec4(worldPos, 1.0)).z + dot(slope, toCentre);
    const float tolerance = 2.0e-6 + (abs(slope.x) + abs(slope.y)) * (1.0 / 128.0);
    return vec2(depth, tolerance + canopyLightMapDepthTolerance(canopyCascadeEncoding(light)));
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

CanopyLightSample canopyFetchAnyLightStencil(sampler2DArray depths, usampler2DArray counts, CascadeShading light, vec3 worldPos) {
    const uint type = uint(light.selection.w);
    if (type == kLightSpot) return canopyFetchSpotStencil(depths, counts, light, worldPos);
    if (type == kLightPoint) return canopyFetchPointStencil(depths, counts, light, worldPos);
    CanopyLightSample first, next;
    float blend;
    canopyCascadeSamplesStencil(depths, counts, light, worldPos, first, next, blend);
    return first;
}

// A spot light's cone: 1 inside the inner cone, 0 outside the outer, smooth between. `toPoint`: the
// unit vector from the light to the shaded point, `axis`: the way the spot shines (unit).
float canopySpotCone(CascadeShading light, vec3 axis, vec3 toPoint) {
    return smoothstep(light.localRange.z, light.localRange.w, dot(axis, toPoint));
}

#endif  // CANOPY_LIGHTS_GLSL
