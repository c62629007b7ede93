#version 460
#extension GL_GOOGLE_include_directive : require
// Depth shadow map: depth from the light over every caster, one cascade layer per draw loop
// (draw.lightViewProj holds that layer's world -> clip).
#include "scene_common.glsl"

layout(location = 0) in vec3 inPosition;
layout(location = 2) in vec2 inTexcoord;
layout(location = 7) in vec4 inRow0;
layout(location = 8) in vec4 inRow1;
layout(location = 9) in vec4 inRow2;
layout(location = 0) out vec2 outTexcoord;

void main() {
    outTexcoord = inTexcoord;
    const vec4 p = vec4(inPosition, 1.0);
    gl_Position = draw.lightViewProj * vec4(dot(inRow0, p), dot(inRow1, p), dot(inRow2, p), 1.0);
}
