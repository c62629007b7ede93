#version 460
#extension GL_GOOGLE_include_directive : require
// Hashed shadow map: the alpha test of the depth shadow map, then the fragment survives with
// probability opacity (1 - transparency) by peers.glsl's hash; a depth-only pass (LESS, write).
// The peers' passes have no wind: pc.windVector carries x = the hash grid's cell (world units,
// one light texel), y = the frame's seed.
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
layout(location = 3) in vec3 vWorld;
layout(location = 4) flat in uint vLeafId;

void main() {
    if (kUseAlphaMask && vMaskLayer != kMaskNone) {
        if (texture(alphaMasks, vec3(vTexcoord, float(vMaskLayer))).r < pc.maskCutoff.x) discard;
    }
    if (!peerHashedSurvives(vWorld, pc.windVector.x, vLeafId, uint(pc.windVector.y), vOpacity)) discard;
}
