#version 460
// canopy_bench_lod's main pass (measurement only): a tree asset drawn per instance, each kept leaf
// grown about its centre by the draw's level (the rule of glsl/light_pass.vert: growth 1 keeps the
// position bit for bit), shaded by lod_main.frag.
layout(location = 0) in vec3 inPosition;   // object space
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec3 inLeafCentre;

layout(push_constant) uniform Push {
    mat4 viewProj;
    vec4 rows[3];   // object -> world, row-major 3x4
    vec4 params;    // x = leaf growth, y = leaf transparency
} pc;

layout(location = 0) out vec3 outWorld;
layout(location = 1) out vec3 outNormal;

void main() {
    const float growth = pc.params.x;
    const vec4 p = vec4(growth != 1.0 ? inLeafCentre + (inPosition - inLeafCentre) * growth : inPosition, 1.0);
    outWorld = vec3(dot(pc.rows[0], p), dot(pc.rows[1], p), dot(pc.rows[2], p));
    outNormal = vec3(dot(pc.rows[0].xyz, inNormal), dot(pc.rows[1].xyz, inNormal), dot(pc.rows[2].xyz, inNormal));
    gl_Position = pc.viewProj * vec4(outWorld, 1.0);
}
