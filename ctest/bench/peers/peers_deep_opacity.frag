#version 460
#extension GL_GOOGLE_include_directive : require
// Deep opacity maps (Yuksel & Keyser 2008), second pass: reads z0 (the first pass's depth map, same
// texel), and adds the fragment's optical depth to the three cumulative layers that start at z0
// (peers.glsl) in the RGB of an RGBA16F target, additive blending. Layer size in pc.maskCutoff.z.
#include "canopy/canopy_layouts.h"
#include "peers.glsl"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;

layout(set = 0, binding = kBindingAlphaMasks) uniform sampler2DArray alphaMasks;
layout(set = 0, binding = 1) uniform sampler2D firstDepth;

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat in float vOpacity;
layout(location = 1) in vec2 vTexcoord;
layout(location = 2) flat in uint vMaskLayer;

layout(location = 0) out vec4 outLayers;

void main() {
    if (kUseAlphaMask && vMaskLayer != kMaskNone) {
        if (texture(alphaMasks, vec3(vTexcoord, float(vMaskLayer))).r < pc.maskCutoff.x) discard;
    }
    const float z0 = texelFetch(firstDepth, ivec2(gl_FragCoord.xy), 0).r;
    outLayers = vec4(peerDeepOpacityLayers(gl_FragCoord.z, z0, pc.maskCutoff.z, peerOpticalDepth(vOpacity)), 0.0);
}
