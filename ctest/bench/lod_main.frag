#version 460
#extension GL_GOOGLE_include_directive : require
// canopy_bench_lod's main pass: the shipped cascade lookup (canopy_cascades.glsl: one or two
// texelFetch per fragment, the leaf transmittance) and Eq. 6 with a constant ambient.
#include "canopy_cascades.glsl"

layout(set = 0, binding = 0) uniform sampler2DArray cascadeMap;
layout(set = 0, binding = 1, std140) uniform Block {
    CascadeShading cascades;
    vec4 toLight;   // xyz: towards the light (unit)
};

layout(push_constant) uniform Push {
    mat4 viewProj;
    vec4 rows[3];
    vec4 params;
} pc;

layout(location = 0) in vec3 inWorld;
layout(location = 1) in vec3 inNormal;
layout(location = 0) out vec4 outColor;

void main() {
    vec3 n = normalize(inNormal);
    if (!gl_FrontFacing) n = -n;
    const float t = canopyCascadeLeafTransmittance(cascadeMap, cascades, inWorld, pc.params.y);
    const float direct = canopyEq6K(t, n, toLight.xyz, 0.3);
    outColor = vec4(vec3(0.25, 0.5, 0.15) * (0.35 + direct), 1.0);
}
