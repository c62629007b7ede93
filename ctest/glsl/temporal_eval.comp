#version 460
#extension GL_GOOGLE_include_directive : require
// Test only: evaluates glsl/canopy_temporal.glsl (the shipped functions) on the GPU for a list of
// cases, so test_temporal_include checks its reprojection, reject rule and blend against analytic
// answers and a CPU twin.
#include "canopy_temporal.glsl"

layout(local_size_x = 64) in;

struct TemporalCase {
    vec4 point;    // xyz the surface point this frame, w the history's size (square, pixels)
    vec4 stored;   // the history's position at the texel (xyz, w 1 = a surface)
    vec4 camera;   // xyz this frame's camera position, w the tolerance per unit of distance
    vec4 blend;    // x current V, y history V (< 0: none), z the weight of the current frame
};

layout(std430, set = 0, binding = 0) readonly buffer Cases { TemporalCase cases[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Results { vec4 results[]; };  // per case: pixel xy, same point, blended V

layout(push_constant) uniform Push {
    mat4 prevViewProj;  // last frame's world -> clip, the same for every case
    uvec4 count;        // x = number of cases
} pc;

void main() {
    const uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count.x) return;
    const TemporalCase c = cases[i];
    const vec2 pixel = canopyTemporalPixel(c.point.xyz, pc.prevViewProj, vec2(c.point.w));
    const bool same = canopyTemporalSamePoint(c.stored, c.point.xyz, c.camera.xyz, c.camera.w);
    results[i] = vec4(pixel, same ? 1.0 : 0.0, canopyTemporalBlend(c.blend.x, c.blend.y, c.blend.z));
}
