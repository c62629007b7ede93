#version 460
#extension GL_GOOGLE_include_directive : require
#include "scene_common.glsl"
#include "scene_frame.glsl"
#include "canopy_wind.glsl"

// Shared with scene_main.frag: without baked ambient the two ambient inputs are never read (the
// renderer packs a 32-byte vertex and aliases them onto the position; the driver drops the fetch).
layout(constant_id = 5) const int kBakedAmbient = 0;
// RenderSettings::wind: the vertex is posed by glsl/canopy_wind.glsl exactly as Canopy's light pass
// poses it (the scene is in world space: identity rows), so the leaves drawn are the leaves shadowed.
layout(constant_id = 8) const int kWind = 0;

layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec2 inTexcoord;
layout(location = 3) in vec3 inAmbientFront;
layout(location = 4) in vec3 inAmbientBack;

layout(location = 0) out vec3 outWorldPosition;
layout(location = 1) out vec3 outNormal;
layout(location = 2) out vec2 outTexcoord;
layout(location = 3) out vec3 outAmbientFront;
layout(location = 4) out vec3 outAmbientBack;

vec3 posedPosition() {
    if (kWind == 0) return inPosition;
    const vec3 direction =
        canopyWindObjectDirection(vec4(1.0, 0.0, 0.0, 0.0), vec4(0.0, 1.0, 0.0, 0.0), vec4(0.0, 0.0, 1.0, 0.0), frame.windDirection.xyz);
    return canopyWindPose(inPosition, windVertices[2 * gl_VertexIndex], windVertices[2 * gl_VertexIndex + 1], direction,
                          frame.windDirection.w, frame.windPhases);
}

void main() {
    const vec3 position = posedPosition();
    outWorldPosition = position;
    outNormal = inNormal;
    outTexcoord = inTexcoord;
    outAmbientFront = kBakedAmbient != 0 ? inAmbientFront : vec3(0.0);
    outAmbientBack = kBakedAmbient != 0 ? inAmbientBack : vec3(0.0);
    gl_Position = frame.viewProj * vec4(position, 1.0);
}
