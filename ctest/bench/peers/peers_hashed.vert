#version 460
#extension GL_GOOGLE_include_directive : require
// The hashed shadow map's vertex stage: bench_raster.vert's transform and reads, plus what the hash
// keys on (peers.glsl): the world position and the leaf id.
#include "canopy/canopy_layouts.h"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;

layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec2 inTexcoord;
layout(location = 2) in uint inLeafId;
layout(location = 3) in uint inMaskLayer;
layout(location = 4) in float inOpacity;

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat out float vOpacity;
layout(location = 1) out vec2 vTexcoord;
layout(location = 2) flat out uint vMaskLayer;
layout(location = 3) out vec3 vWorld;
layout(location = 4) flat out uint vLeafId;

void main() {
    gl_Position = pc.worldToLight * vec4(inPosition, 1.0);
    vOpacity = inOpacity;
    vTexcoord = kUseAlphaMask ? inTexcoord : vec2(0.0);
    vMaskLayer = kUseAlphaMask ? inMaskLayer : kMaskNone;
    vWorld = inPosition;
    vLeafId = inLeafId;
}
