#version 460
#extension GL_GOOGLE_include_directive : require
// canopy_peers: the light transmittance each method gives at sample points (foliage and receivers),
// one per invocation, from the maps its light pass just wrote. Canopy's rows call the shipped
// functions of glsl/canopy_lighting.glsl (not a copy), the peers' the lookups of peers.glsl. The
// wood's opaque shadow (one shared occluder depth map, 3x3 PCF) multiplies every method's value
// alike when kApplyWood; the shading-time runs leave it out so they time the method's lookup alone.
#include "canopy_lighting.glsl"
#include "peers.glsl"

layout(constant_id = 0) const uint kTechnique = kPeerCanopy;
// Canopy: the model (0 = transmittance, 1 = Eq. 4 as the paper writes it, 2 = stepped); opacity slices: K.
layout(constant_id = 1) const uint kParameter = 0u;
layout(constant_id = 2) const bool kApplyWood = true;

layout(local_size_x = 64) in;

struct PeerPoint {
    vec4 positionAlpha;  // xyz world position, w = the transparency its lookup uses
    vec4 kind;           // x = 0 leaf, 1 ground, 2 wood (receivers); yzw = a leaf point's face normal
};
layout(std430, set = 0, binding = 0) readonly buffer Points { PeerPoint points[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Results { float results[]; };
layout(set = 0, binding = 2) uniform sampler2DArray layeredMap;  // slices / layers / coefficients
layout(set = 0, binding = 3) uniform sampler2D depthMap;         // depth shadow map / deep opacity z0 / zeroth moment
layout(set = 0, binding = 4) uniform sampler2D canopyMap;        // Canopy's light map
layout(set = 0, binding = 5) uniform sampler2D woodMap;          // the shared occluder depth map

layout(push_constant) uniform Push {
    vec4 lightRows[3];  // rows of LightMapInfo::worldToLight (orthographic: the last row is 0 0 0 1)
    vec4 woodRows[3];   // rows of the occluder map's world -> clip
    vec4 params;        // x = depth bias (light z), y = wood bias (wood z), z = deep-opacity layer size or
                        // the moment maps' overestimation weight (0: their lower bound),
                        // w = the scene's mean leaf transparency (the stepped model's leaves in front)
    uvec4 counts;       // x = points, y = invocations (i reads point i % points)
} pc;

vec3 clipOf(vec4 rows[3], vec3 p) {
    const vec4 h = vec4(p, 1.0);
    return vec3(dot(rows[0], h), dot(rows[1], h), dot(rows[2], h));
}

ivec2 texelOf(vec3 clip, ivec2 size) {
    return ivec2(floor((clip.xy * 0.5 + 0.5) * vec2(size)));
}

// 3x3 percentage-closer filtering of a depth map: the fraction of the nine texels around the point's
// whose depth is not in front of it (minus the bias). Texels outside the map, or never written
// (cleared depth 1), do not shadow.
float pcf3x3(sampler2D map, vec3 clip, float bias) {
    const ivec2 size = textureSize(map, 0);
    const ivec2 centre = texelOf(clip, size);
    float lit = 0.0;
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
            const ivec2 t = centre + ivec2(dx, dy);
            const bool inside = all(greaterThanEqual(t, ivec2(0))) && all(lessThan(t, size));
            const float d = inside ? texelFetch(map, t, 0).r : 1.0;
            lit += d >= 1.0 || clip.z - bias <= d ? 1.0 : 0.0;
        }
    return lit / 9.0;
}

float canopyValue(vec3 p, float alpha, bool receiver, vec3 normal) {
    const mat4 worldToLight = transpose(mat4(pc.lightRows[0], pc.lightRows[1], pc.lightRows[2], vec4(0, 0, 0, 1)));
    const CanopyLightSample s = canopyFetchLightMap(canopyMap, worldToLight, p);
    if (kParameter == 2u) {
        // As the renderer shades with it: the leaf's plane at the texel centre, its own weight, the
        // others represented by the scene's mean transparency (receivers: that mean alone).
        const float sceneAlpha = clamp(pc.params.w, 1.0e-6, 1.0);
        if (receiver) return canopyReceiverVisibilityStepped(s, sceneAlpha);
        const vec2 leafDepth = canopyLeafDepthAtTexelCentre(canopyMap, worldToLight, p, normal);
        return canopyLeafTransmittanceSteppedK(s, leafDepth, 1.0 - clamp(alpha, 1.0e-6, 1.0), 1.0 - sceneAlpha,
                                               canopyLogOverOpacity(sceneAlpha));
    }
    if (kParameter == 1u) {
        if (!receiver) return canopyEq4(s, alpha);
        // Eq. 4 has no receiver form in the paper: the same formula with the receiver's depth fraction.
        if (canopyIsEmpty(s)) return 1.0;
        return alpha * max(s.count, 0.0) * (1.0 - canopyReceiverFraction(s.zFragment, s.zNear, s.zFar));
    }
    return receiver ? canopyReceiverVisibility(s, alpha) : canopyLeafTransmittance(s, alpha);
}

float opacitySlicesValue(vec3 clip) {
    const ivec2 size = textureSize(layeredMap, 0).xy;
    const ivec2 t = texelOf(clip, size);
    if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, size))) return 1.0;
    const uint k = peerSliceIndex(clip.z, kParameter);
    const float above = texelFetch(layeredMap, ivec3(t, int(k / 4u)), 0)[k % 4u];
    const float below = k == 0u ? 0.0 : texelFetch(layeredMap, ivec3(t, int((k - 1u) / 4u)), 0)[(k - 1u) % 4u];
    return peerTransmittance(peerSliceOpticalDepth(clip.z, kParameter, below, above));
}

float deepOpacityValue(vec3 clip) {
    const ivec2 size = textureSize(depthMap, 0);
    const ivec2 t = texelOf(clip, size);
    if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, size))) return 1.0;
    const float z0 = texelFetch(depthMap, t, 0).r;
    const vec3 layers = texelFetch(layeredMap, ivec3(t, 0), 0).rgb;
    return peerTransmittance(peerDeepOpacityDepth(clip.z, z0, pc.params.z, layers));
}

float fourierValue(vec3 clip) {
    const ivec2 size = textureSize(layeredMap, 0).xy;
    const ivec2 t = texelOf(clip, size);
    if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, size))) return 1.0;
    const vec4 first = texelFetch(layeredMap, ivec3(t, 0), 0), second = texelFetch(layeredMap, ivec3(t, 1), 0);
    return peerTransmittance(peerFourierDepth(clip.z, first, second));
}

float momentsValue(vec3 clip) {
    const ivec2 size = textureSize(depthMap, 0);
    const ivec2 t = texelOf(clip, size);
    if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, size))) return 1.0;
    return peerMomentTransmittance(clip.z, texelFetch(depthMap, t, 0).r, texelFetch(layeredMap, ivec3(t, 0), 0),
                                   pc.params.z);
}

void main() {
    const uint i = gl_GlobalInvocationID.x;
    if (i >= pc.counts.y) return;
    const PeerPoint point = points[i % pc.counts.x];
    const vec3 p = point.positionAlpha.xyz;
    const bool receiver = point.kind.x > 0.5;
    const vec3 clip = clipOf(pc.lightRows, p);
    float v = 1.0;
    if (kTechnique == kPeerCanopy) v = canopyValue(p, point.positionAlpha.w, receiver, point.kind.yzw);
    else if (kTechnique == kPeerDepthPcf) v = pcf3x3(depthMap, clip, pc.params.x);
    else if (kTechnique == kPeerOpacitySlices) v = opacitySlicesValue(clip);
    else if (kTechnique == kPeerDeepOpacity) v = deepOpacityValue(clip);
    else if (kTechnique == kPeerFourier) v = fourierValue(clip);
    else if (kTechnique == kPeerMoments) v = momentsValue(clip);
    else if (kTechnique == kPeerHashed || kTechnique == kPeerHashedTemporal) v = pcf3x3(depthMap, clip, pc.params.x);
    if (kApplyWood) v *= pcf3x3(woodMap, clipOf(pc.woodRows, p), pc.params.y);
    results[i] = v;
}
