#version 460
#extension GL_GOOGLE_include_directive : require
// canopy_lighting_error: evaluates glsl/canopy_lighting.glsl (the shipped shading functions, not a
// copy) at sample points on the leaves (the self-shadow models) and on receivers (ground, trunk,
// branches: the receiver terms), reading the light map Canopy's pass just rendered.
#include "canopy_lighting.glsl"

layout(local_size_x = 64) in;

// 2 per point: xyz + leaf transparency, normal.
layout(std430, set = 0, binding = 0) readonly buffer Points { vec4 points[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Results { vec4 results[]; };  // 4 per point
layout(set = 0, binding = 2) uniform sampler2D lightMap;
layout(set = 0, binding = 3) uniform usampler2D countMap;  // the stencil encodings' count (a 1x1 stand-in otherwise)

layout(push_constant) uniform Push {
    mat4 worldToLight;
    uvec4 count;       // x = points, y = 1: a stencil encoding (the count from countMap), z = LightMapEncoding
    vec4 receivers;    // x = the scene-wide leaf transparency the receiver terms use, y = LightMapInfo::countScale
} pc;

void main() {
    const uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count.x) return;
    const vec4 p = points[2u * i];
    const vec3 normal = points[2u * i + 1u].xyz;
    const CanopyLightSample s = pc.count.y != 0u
                                    ? canopyFetchLightMapStencil(lightMap, countMap, pc.worldToLight, p.xyz, pc.receivers.y, pc.count.z)
                                    : canopyFetchLightMapEncoded(lightMap, pc.worldToLight, p.xyz, pc.receivers.y, pc.count.z);
    const float f = canopyIsEmpty(s) ? 0.0 : canopyDepthFraction(s.zFragment, s.zNear, s.zFar);
    const vec2 leafDepth = canopyLeafDepthAtTexelCentre(lightMap, pc.worldToLight, p.xyz, normal, pc.count.z);
    const float opacity = 1.0 - clamp(p.w, 1.0e-6, 1.0);
    results[4u * i] = vec4(canopyEq4(s, p.w), canopyLeafTransmittance(s, p.w), s.count, f);
    results[4u * i + 1u] = vec4(s.zNear, s.zFar, s.zFragment, canopyIsEmpty(s) ? 1.0 : 0.0);
    results[4u * i + 2u] = vec4(canopyReceiverVisibility(s, pc.receivers.x), canopyReceiverVisibilityStepped(s, pc.receivers.x),
                                0.0, 0.0);
    // The stepped model with the others represented by the scene's mean transparency, as the
    // receiver term (identical to the leaf's own when every leaf shares one transparency).
    const float sceneAlpha = clamp(pc.receivers.x, 1.0e-6, 1.0);
    const float othersOpacity = 1.0 - sceneAlpha;
    results[4u * i + 3u] = vec4(canopyLeafTransmittanceSteppedK(s, leafDepth, opacity, othersOpacity, canopyLogOverOpacity(sceneAlpha)),
                                canopySteppedLeafFront(s, leafDepth, opacity, othersOpacity), leafDepth);
}
