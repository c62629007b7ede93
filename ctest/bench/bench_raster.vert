#version 460
#extension GL_GOOGLE_include_directive : require
// Benchmark-only vertex stage for the host-side pipelines of canopy_bench_light: the same
// transform and the same per-vertex reads as glsl/light_pass.vert (Canopy's pass), so a host
// replica of that pass and the alpha-tested depth pass read the stream Canopy reads.
#include "canopy/canopy_layouts.h"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;

layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec2 inTexcoord;
layout(location = 3) in uint inMaskLayer;
layout(location = 4) in float inOpacity;

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat out float vOpacity;
layout(location = 1) out vec2 vTexcoord;
layout(location = 2) flat out uint vMaskLayer;

void main() {
    gl_Position = pc.worldToLight * vec4(inPosition, 1.0);
    vOpacity = inOpacity;
    vTexcoord = kUseAlphaMask ? inTexcoord : vec2(0.0);
    vMaskLayer = kUseAlphaMask ? inMaskLayer : kMaskNone;
}
