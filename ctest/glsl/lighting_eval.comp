#version 460
#extension GL_GOOGLE_include_directive : require
// Test-only: evaluates the functions of glsl/canopy_lighting.glsl on arrays of inputs, on the GPU,
// so test_lighting_math.cpp can compare them with analytic values computed on the CPU.
#include "canopy_lighting.glsl"

layout(local_size_x = 64) in;

struct EvalCase {
    vec4 a;
    vec4 b;
    vec4 c;
    uvec4 op;  // x = which function, y = flag (inside / frontFacing), z = variant
};

layout(std430, set = 0, binding = 0) readonly buffer Cases { EvalCase cases[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Results { vec4 results[]; };  // 2 per case
layout(set = 0, binding = 2) uniform sampler2D testLightMap;
// The same texels in the other encodings (ctest/gpu_helpers.cpp): RGBA16F, R16G16B16A16_UNORM,
// RG32F + the count in an S8_UINT stencil image.
layout(set = 0, binding = 3) uniform sampler2D testLightMapHalf;
layout(set = 0, binding = 4) uniform sampler2D testLightMapUnorm;
layout(set = 0, binding = 5) uniform sampler2D testLightMapRg;
layout(set = 0, binding = 6) uniform usampler2D testLightMapStencil;
layout(set = 0, binding = 7) uniform sampler2D testLightMapRg16;

layout(push_constant) uniform Push {
    mat4 worldToLight;
    uvec4 count;
} pc;

CanopyLightSample sampleFrom(EvalCase e) {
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
    const EvalCase e = cases[i];
    vec4 r0 = vec4(0.0), r1 = vec4(0.0);
    switch (e.op.x) {
        case 0u: r0.x = canopyDepthFraction(e.a.x, e.a.y, e.a.z); break;
        case 1u: r0.x = canopyReceiverFraction(e.a.x, e.a.y, e.a.z); break;
        case 2u: r0.x = canopyEq4(sampleFrom(e), e.b.x); break;
        case 3u: r0.x = canopyTransmittance(e.a.x, e.a.y, e.a.z); break;
        case 4u: r0.x = canopyLeafTransmittance(sampleFrom(e), e.b.x); break;
        case 5u: r0.x = canopyReceiverVisibility(sampleFrom(e), e.b.x); break;
        case 6u: r0.x = canopyEq6(e.a.x, e.b.xyz, e.c.xyz, e.a.y, e.a.z); break;
        case 7u: r0.xyz = canopyEq2(e.a.xyz, e.b.xyz, e.op.y != 0u, e.c.xyz, e.a.w); break;
        case 8u: {
            const CanopyLightSample s = canopyFetchLightMap(testLightMap, pc.worldToLight, e.a.xyz);
            r0 = vec4(s.zNear, s.zFar, s.count, s.zFragment);
            r1.x = s.inside ? 1.0 : 0.0;
            r1.y = canopyIsEmpty(s) ? 1.0 : 0.0;
            break;
        }
        case 9u: r0.x = canopyIsEmpty(sampleFrom(e)) ? 1.0 : 0.0; break;
        case 10u: r0.xy = canopyLeafDepthAtTexelCentre(testLightMap, pc.worldToLight, e.a.xyz, e.b.xyz); break;
        case 11u: r0.x = e.op.z != 0u ? canopySteppedLeafFront(sampleFrom(e), e.b.xy, e.b.z, e.b.w)
                                      : canopySteppedLeafFront(sampleFrom(e), e.b.xy, e.b.z); break;
        case 12u: r0.x = canopyLeafTransmittanceStepped(sampleFrom(e), e.b.xy, e.b.z); break;
        case 13u: r0.x = canopySteppedReceiverFront(sampleFrom(e), e.a.w, e.b.x); break;
        case 14u: r0.x = canopyReceiverVisibilityStepped(sampleFrom(e), e.b.x); break;
        case 15u: r0.x = canopySmoothWholeLeaves(e.a.x); break;
        case 16u:
        case 17u: {
            const uint map = uint(e.a.w);
            const CanopyLightSample s =
                e.op.x == 17u && map == 1u
                    ? canopyFetchLightMapStencil(testLightMapRg16, testLightMapStencil, pc.worldToLight, e.a.xyz, e.b.x)
                : e.op.x == 17u ? canopyFetchLightMapStencil(testLightMapRg, testLightMapStencil, pc.worldToLight, e.a.xyz, e.b.x)
                : map == 1u   ? canopyFetchLightMapScaled(testLightMapHalf, pc.worldToLight, e.a.xyz, e.b.x)
                : map == 2u   ? canopyFetchLightMapScaled(testLightMapUnorm, pc.worldToLight, e.a.xyz, e.b.x)
                              : canopyFetchLightMapScaled(testLightMap, pc.worldToLight, e.a.xyz, e.b.x);
            r0 = vec4(s.zNear, s.zFar, s.count, s.zFragment);
            r1.x = s.inside ? 1.0 : 0.0;
            r1.y = canopyIsEmpty(s) ? 1.0 : 0.0;
            break;
        }
        default: r0 = vec4(-12345.0); break;
    }
    results[2u * i] = r0;
    results[2u * i + 1u] = r1;
}
