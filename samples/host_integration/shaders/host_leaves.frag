#version 450
#extension GL_GOOGLE_include_directive : require
// The example host's own material: a leaf lit by the sun and a spot, each read from its Canopy light
// map through the module's shading include. canopy_lights.glsl reads any light type's map (it
// includes canopy_cascades.glsl and canopy_lighting.glsl); a directional pass of one layer is read
// with the cascade functions, a spot with canopyFetchSpot.
// [walkthrough:shade-leaves]
#include "canopy_lights.glsl"

layout(set = 0, binding = 0) uniform sampler2DArray sunMap;
layout(set = 0, binding = 1, std140) uniform SunBlock { CascadeShading sun; };
layout(set = 0, binding = 2) uniform sampler2DArray spotMap;
layout(set = 0, binding = 3, std140) uniform SpotBlock { CascadeShading spot; };

layout(push_constant) uniform HostPush {
    mat4 viewProj;
    vec4 spotAxis;
} host;

layout(constant_id = 0) const float kLeafTransparency = 0.3;

layout(location = 0) in vec3 worldPos;
// R: the sun's V, G: the spot's V times its cone, B: 1 where a leaf was drawn. A host would go on to
// its BRDF (canopy_lighting.glsl's Eq. 6) with these; the example writes them out to check them.
layout(location = 0) out vec4 lightTerms;

void main() {
    const float sunV = canopyCascadeLeafTransmittance(sunMap, sun, worldPos, kLeafTransparency);
    const vec3 toPoint = normalize(worldPos - spot.local.xyz);
    const float cone = canopySpotCone(spot, host.spotAxis.xyz, toPoint);
    const float spotV = canopyLeafTransmittance(canopyFetchSpot(spotMap, spot, worldPos), kLeafTransparency);
    lightTerms = vec4(sunV, spotV * cone, 1.0, 1.0);
}
// [/walkthrough]
