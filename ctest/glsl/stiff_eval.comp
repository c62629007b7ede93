#version 460
#extension GL_GOOGLE_include_directive : require
// Test-only (label `stability`): evaluates the functions of glsl/canopy_lighting.glsl on arrays of
// extreme inputs, on the GPU, so ctest/test_stiff_light.cpp can check finiteness, bounds,
// monotonicity and limits against double-precision values. No bindings beyond the two buffers.
#include "canopy_lighting.glsl"

layout(local_size_x = 64) in;

struct StiffCase {
    vec4 a;     // function arguments (see main)
    vec4 b;
    vec4 c;
    uvec4 op;   // x = function, y = `inside` flag of a light sample
};

layout(std430, set = 0, binding = 0) readonly buffer Cases { StiffCase cases[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Results { vec4 results[]; };

layout(push_constant) uniform Push { uvec4 count; } pc;

CanopyLightSample sampleOf(StiffCase e) {
    CanopyLightSample s;
    s.zNear = e.a.x;
    s.zFar = e.a.y;
    s.count = e.a.z;
    s.zFragment = e.a.w;
    s.inside = e.op.y != 0u;
    return s;
}

void main() {
    const uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count.x) return;
    const StiffCase e = cases[i];
    vec4 r = vec4(0.0);
    switch (e.op.x) {
        case 0u: r.x = canopyDepthFraction(e.a.x, e.a.y, e.a.z); break;          // (Zx, Zn, Zf)
        case 1u: r.x = canopyReceiverFraction(e.a.x, e.a.y, e.a.z); break;       // (Zx, Zn, Zf)
        case 2u: r.x = canopyEq4(sampleOf(e), e.b.x); break;                     // sample, alpha
        case 3u: r.x = canopyTransmittance(e.a.x, e.a.y, e.a.z); break;          // (W, alpha, f)
        case 4u: r.x = canopyLeafTransmittance(sampleOf(e), e.b.x); break;       // sample, alpha
        case 5u: r.x = canopyReceiverVisibility(sampleOf(e), e.b.x); break;      // sample, sceneAlpha
        case 6u: r.x = canopyEq6(e.a.x, e.b.xyz, e.c.xyz, e.a.y, e.a.z); break;  // L, N, w', s_i, s_o
        case 7u: r.x = canopyIsEmpty(sampleOf(e)) ? 1.0 : 0.0; break;
        default: r = vec4(-12345.0); break;
    }
    results[i] = r;
}
