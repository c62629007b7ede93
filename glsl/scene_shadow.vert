#version 460
#extension GL_GOOGLE_include_directive : require
// Baseline shadow map: depth from the light over every caster.
#include "scene_common.glsl"

layout(location = 0) in vec3 inPosition;
layout(location = 2) in vec2 inTexcoord;
layout(location = 0) out vec2 outTexcoord;

void main() {
    outTexcoord = inTexcoord;
    gl_Position = draw.lightViewProj * vec4(inPosition, 1.0);
}
