#version 460
#extension GL_GOOGLE_include_directive : require
// Bake raster (paper sect. 3.1): one orthographic cube-face view; world -> clip from the push block.
#include "canopy/canopy_layouts.h"

layout(location = kAttrPosition) in vec3 inPosition;
layout(location = kAttrTexcoord) in vec2 inTexcoord;
layout(location = kAttrLeafId) in uint inLeafId;
layout(location = kAttrMaskLayer) in uint inMaskLayer;

layout(push_constant) uniform Push { BakeRasterPush push; };

layout(location = 0) out vec2 outTexcoord;
layout(location = 1) flat out uint outLeafId;
layout(location = 2) flat out uint outMaskLayer;

void main() {
    outTexcoord = inTexcoord;
    outLeafId = inLeafId;
    outMaskLayer = inMaskLayer;
    gl_Position = push.viewProj * vec4(inPosition, 1.0);
}
