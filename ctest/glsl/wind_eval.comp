#version 460
#extension GL_GOOGLE_include_directive : require
// Test only: evaluates glsl/canopy_wind.glsl (the shipped functions) on the GPU for a list of
// cases, so test_wind compares them with the CPU twin (canopy/wind.h) bit by bit.
#include "canopy_wind.glsl"

layout(local_size_x = 64) in;

struct WindCase {
    vec4 position;   // xyz
    vec4 pivot;      // WindVertex::pivot
    vec4 weights;    // WindVertex::weights
    vec4 row0, row1, row2;  // the instance's rows
    vec4 wind;       // xyz = the wind vector in the rows' space, w = strength
    vec4 phases;     // WindFrame::phases
};

layout(std430, set = 0, binding = 0) readonly buffer Cases { WindCase cases[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Results { vec4 results[]; };  // 2 per case

layout(push_constant) uniform Push {
    uvec4 count;  // x = number of cases
} pc;

void main() {
    const uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count.x) return;
    const WindCase c = cases[i];
    const vec3 direction = canopyWindObjectDirection(c.row0, c.row1, c.row2, c.wind.xyz);
    const vec3 posed = canopyWindPose(c.position.xyz, c.pivot, c.weights, direction, c.wind.w, c.phases);
    results[2 * i] = vec4(posed, canopyWindWave(c.phases.x));
    results[2 * i + 1] = vec4(direction, 0.0);
}
