#version 460
#extension GL_GOOGLE_include_directive : require
// Bake raster: writes the unique ID of the visible leaf side, (leafId << 1) | backFacing.
// Occluders (leafId 0) write 0 and still write depth, so they hide what is behind them.
#include "canopy/canopy_layouts.h"

layout(constant_id = kSpecUseAlphaMask) const bool kUseAlphaMask = false;

layout(set = 0, binding = kBindingAlphaMasks) uniform sampler2DArray alphaMasks;
layout(push_constant) uniform Push { BakeRasterPush push; };

layout(location = 0) in vec2 inTexcoord;
layout(location = 1) flat in uint inLeafId;
layout(location = 2) flat in uint inMaskLayer;

layout(location = 0) out uint outId;

void main() {
    if (kUseAlphaMask && inMaskLayer != kMaskNone) {
        // Compiled out when the bake set has no masks (specialization constant).
        if (texture(alphaMasks, vec3(inTexcoord, float(inMaskLayer))).r < push.maskCutoff.x) discard;
    }
    outId = inLeafId == 0u ? kIdNoLeaf : ((inLeafId << 1) | (gl_FrontFacing ? 0u : 1u));
}
