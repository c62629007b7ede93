#version 460
#extension GL_GOOGLE_include_directive : require
// Benchmark-only: position is the only vertex attribute (the plain depth-only shadow pass without
// masks, and the "position only" light-pass variant, whose opacity comes from maskCutoff.y).
#include "canopy/canopy_layouts.h"

layout(location = 0) in vec3 inPosition;

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat out float vOpacity;
layout(location = 1) out vec2 vTexcoord;
layout(location = 2) flat out uint vMaskLayer;

void main() {
    gl_Position = pc.worldToLight * vec4(inPosition, 1.0);
    vOpacity = pc.maskCutoff.y;
    vTexcoord = vec2(0.0);
    vMaskLayer = kMaskNone;
}
