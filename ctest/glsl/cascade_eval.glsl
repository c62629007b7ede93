// Test and measurement only: evaluates glsl/canopy_cascades.glsl (the shipped functions) at world
// points against a real cascaded light map, so the tests check the cascade choice, the blend, each
// encoding's decode and both models, and the forest tool measures the transmittance a material
// shader would compute. Included by cascade_eval.comp (RGBA encodings) and cascade_eval_stencil.comp
// (CANOPY_EVAL_STENCIL: the stencil encodings, the count array at binding 4).
#include "canopy_cascades.glsl"

layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Points { vec4 points[]; };  // xyz = world, w = alpha
layout(std430, set = 0, binding = 1) readonly buffer Block { CascadeShading cascades; };
layout(std430, set = 0, binding = 2) writeonly buffer Results { vec4 results[]; };
layout(set = 0, binding = 3) uniform sampler2DArray cascadeMap;
#ifdef CANOPY_EVAL_STENCIL
layout(set = 0, binding = 4) uniform usampler2DArray cascadeCounts;
#endif

layout(push_constant) uniform Push {
    uvec4 count;   // x = number of points, y = what to evaluate (below)
    vec4 normal;   // xyz: the leaf normal of every point (the stepped model's plane)
} pc;

void main() {
    const uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count.x) return;
    const vec3 p = points[i].xyz;
    const float alpha = points[i].w;
    CanopyLightSample first, next;
    float blend;
#ifdef CANOPY_EVAL_STENCIL
    const int c = canopyCascadeSamplesStencil(cascadeMap, cascadeCounts, cascades, p, first, next, blend);
#else
    const int c = canopyCascadeSamples(cascadeMap, cascades, p, first, next, blend);
#endif
    // y = 0: x = cascade (-1 outside), y = blend weight of the next, z = leaf transmittance, w = receiver visibility
    // y = 1: the same with the stepped model (every leaf weighing like this one: opacity 1 - alpha)
    // y = 2: the decoded sample of the chosen cascade: Zn, Zf, count, Zx; y = 3: the same of the next one
    // Everything from the one selection above: the canopyCascade* wrappers are these compositions,
    // and inlining one selection and two fetches per wrapper made lavapipe's compile of this shader
    // ~4x slower (tens of seconds without a shader cache).
    if (pc.count.y == 2u || pc.count.y == 3u) {
        const CanopyLightSample s = pc.count.y == 2u ? first : next;
        results[i] = vec4(s.zNear, s.zFar, s.count, s.zFragment);
        return;
    }
    float leaf = 1.0, receiver = 1.0;
    if (pc.count.y == 1u) {
        const float a = alpha > 1.0e-6 ? min(alpha, 1.0) : 1.0e-6;
        const vec2 size = vec2(textureSize(cascadeMap, 0).xy);
        leaf = canopyCascadeSteppedLeafOf(cascades, size, c, first, next, blend, p, pc.normal.xyz, 1.0 - a, 1.0 - a,
                                          canopyLogOverOpacity(a));
        receiver = canopyCascadeSteppedReceiverOf(c, first, next, blend, 1.0 - a, canopyLogOverOpacity(a));
    } else if (c >= 0) {
        leaf = mix(canopyLeafTransmittance(first, alpha), canopyLeafTransmittance(next, alpha), blend);
        receiver = mix(canopyReceiverVisibility(first, alpha), canopyReceiverVisibility(next, alpha), blend);
    }
    results[i] = vec4(float(c), blend, leaf, receiver);
}
