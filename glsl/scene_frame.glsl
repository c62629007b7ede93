// Per-frame data of the scene renderer (set 1), mirrored by FrameUniforms in samples/renderer/shader_interface.h.
#ifndef SCENE_FRAME_GLSL
#define SCENE_FRAME_GLSL

layout(set = 1, binding = 0, std140) uniform FrameUniforms {
    mat4 viewProj;        // world -> camera clip
    mat4 lightViewProj;   // world -> shadow map clip (x,y in [-1,1] span the map, z in [0,1])
    vec4 cameraPosition;  // xyz
    vec4 toLight;         // xyz: unit vector towards the light; w: normal offset (world units)
    vec4 lightColor;      // rgb; w: depth bias (shadow map depth units)
    vec4 ambientColor;    // rgb; w: Canopy receivers' transmittance constant log(a)/(1 - a), a = canopy.z
    vec4 options;         // x: PCF on, y: terms (0 none, 1 ambient, 2 direct, 3 complete), z: shadow texel (uv),
                          // w: 1 = the depth shadow map was rendered this frame (Canopy: occluders)
    mat4 worldToLight;    // Canopy: light 0's LightMapInfo::worldToLight (each light's own: scene_lights.glsl)
    vec4 canopy;          // x: 1 = Canopy lighting, y: model (0 paper Eq. 4, 1 transmittance, 2 stepped),
                          // z: scene-wide representative leaf transparency, w: 1 = baked ambient per vertex
    vec4 windDirection;   // canopy_layouts.h WindFrame: xyz the way the wind blows (world), w strength
    vec4 windPhases;      // WindFrame::phases
} frame;

layout(set = 1, binding = 1) uniform sampler2DShadow shadowMap;  // baseline: all casters; Canopy: occluders only
// Binding 2: the lights' Canopy maps, binding 4: the lights (scene_lights.glsl).
// The wind weights per packed vertex (RenderSettings::wind; one zero record without).
layout(set = 1, binding = 3, std430) readonly buffer WindVertices {
    vec4 windVertices[];  // 2 per vertex: canopy_layouts.h WindVertex pivot, weights
};

#endif
