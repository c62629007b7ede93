#version 460
#extension GL_GOOGLE_include_directive : require
// Alpha-tested casters (masked leaves) leave holes in the shadow map; depth is written by the raster.
#include "scene_common.glsl"

layout(location = 0) in vec2 inTexcoord;

void main() {
    if (alphaRejected(materialColor(inTexcoord).a)) discard;
}
