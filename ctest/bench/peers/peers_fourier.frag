#version 460
#extension GL_GOOGLE_include_directive : require
// Fourier opacity maps (Jansen & Bavoil 2010), 7 coefficients: each fragment adds its optical depth
// times the Fourier basis at its depth (peers.glsl) into two RGBA16F layers, additive blending.
#include "canopy/canopy_layouts.h"
#include "peers.glsl"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;

layout(set = 0, binding = kBindingAlphaMasks) uniform sampler2DArray alphaMasks;

layout(push_constant) uniform Push {
    LightPassPush pc;
};

layout(location = 0) flat in float vOpacity;
layout(location = 1) in vec2 vTexcoord;
layout(location = 2) flat in uint vMaskLayer;

layout(location = 0) out vec4 outFirst;
layout(location = 1) out vec4 outSecond;

void main() {
    if (kUseAlphaMask && vMaskLayer != kMaskNone) {
        if (texture(alphaMasks, vec3(vTexcoord, float(vMaskLayer))).r < pc.maskCutoff.x) discard;
    }
    peerFourierCoefficients(gl_FragCoord.z, peerOpticalDepth(vOpacity), outFirst, outSecond);
}
