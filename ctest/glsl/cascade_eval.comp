#version 460
#extension GL_GOOGLE_include_directive : require
// Test and measurement only: evaluates glsl/canopy_cascades.glsl (the shipped functions) at world
// points against a real cascaded light map, so the tests check the cascade choice and blend and the
// forest tool measures the transmittance a material shader would compute.
#include "canopy_cascades.glsl"

layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Points { vec4 points[]; };  // xyz = world, w = alpha
layout(std430, set = 0, binding = 1) readonly buffer Block { CascadeShading cascades; };
layout(std430, set = 0, binding = 2) writeonly buffer Results { vec4 results[]; };
layout(set = 0, binding = 3) uniform sampler2DArray cascadeMap;

layout(push_constant) uniform Push {
    uvec4 count;  // x = number of points
} pc;

void main() {
    const uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count.x) return;
    const vec3 p = points[i].xyz;
    const float alpha = points[i].w;
    float blend;
    const int c = canopySelectCascade(cascades, p, blend);
    // x = cascade (-1 outside), y = blend weight of the next, z = leaf transmittance, w = receiver visibility
    results[i] = vec4(float(c), blend, canopyCascadeLeafTransmittance(cascadeMap, cascades, p, alpha),
                      canopyCascadeReceiverVisibility(cascadeMap, cascades, p, alpha));
}
