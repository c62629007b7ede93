// Per-frame data of the scene renderer (set 1), mirrored by FrameUniforms in samples/renderer/shader_interface.h.
#ifndef SCENE_FRAME_GLSL
#define SCENE_FRAME_GLSL

#include "canopy/canopy_layouts.h"

const int kMaxShadowCascades = 4;

layout(set = 1, binding = 0, std140) uniform FrameUniforms {
    mat4 viewProj;        // world -> camera clip
    mat4 shadowViewProj[kMaxShadowCascades];  // world -> depth-map layer clip (x,y in [-1,1] span it, z in [0,1])
    vec4 shadowParams[kMaxShadowCascades];    // x: normal offset (world units), y: depth bias (depth units),
                                              // z: texel (uv), w: window margin (clip units; 0 with one layer)
    vec4 cameraPosition;  // xyz; w: depth-map cascade count
    vec4 toLight;         // xyz: unit vector towards the light
    vec4 lightColor;      // rgb
    vec4 ambientColor;    // rgb; w: Canopy receivers' transmittance constant log(a)/(1 - a), a = canopy.z
    vec4 options;         // x: PCF on, y: terms (0 none, 1 ambient, 2 direct, 3 complete), z: the mean leaves
                          // on a ray through the crown (sky_occlusion),
                          // w: 1 = the depth shadow map was rendered this frame (Canopy: occluders)
    vec4 canopy;          // x: 1 = Canopy lighting, y: model (0 paper Eq. 4, 1 transmittance, 2 stepped),
                          // z: scene-wide representative leaf transparency, w: 1 = baked ambient per vertex
    vec4 windDirection;   // canopy_layouts.h WindFrame: xyz the way the wind blows (world), w strength
    vec4 windPhases;      // WindFrame::phases
    // Temporal V (scene_main.frag, temporal_v = 1): last frame's world -> camera clip; x the weight of
    // this frame's V, y 1 = the history holds last frame, z the rejection tolerance per unit distance.
    mat4 prevViewProj;
    vec4 temporal;
    // The physical leaf (scene_main.frag, leaf_model = 1): the scene's representative leaf (its mean
    // base colour C and diffuse transmittance factor t) as a layer of the crown's stack, R = C, T = t C,
    // with the closed form's constants (canopy::leafStackLayer on the CPU, once per frame).
    LeafStackLayer crownLayer;
    // The crown as the receivers' sky sees it (sky_occlusion = 1): xyz the foliage's centre, w its radius.
    vec4 crownSphere;
    // sky_occlusion: rgb T_n of the crown's stack for its mean count n = options.z (the sky through the
    // crown seen from outside it; the CPU evaluates canopyStack once per frame instead of every pixel).
    vec4 crownSkyTransmittance;
    // crown_neighbours (canopy_crown_bounce.glsl): rgb the sun's scattered light per unit of blocked sky,
    // and the sky the bake lit with (samples/renderer/crown_bounce.h).
    vec4 crownNeighbours;
    vec4 crownBounceSky;
    // Light 0's self-shadow maps (self_maps = 1; LightCascadesInfo::selfShadow), zero without.
    SelfShadowShading selfShadow;
} frame;

// Baseline: all casters; Canopy: occluders only. One layer per cascade.
layout(set = 1, binding = 1) uniform sampler2DArrayShadow shadowMap;
// Binding 2: the lights' Canopy maps (one sampler2DArray each: a sun's cascades, a spot's layer, a
// point light's six faces); binding 3: the lights with each one's canopy::CascadeShadingBlock
// (scene_lights.glsl).
// The wind weights per packed vertex (RenderSettings::wind; one zero record without), in the
// vertex's own space (object space for an instanced asset).
layout(set = 1, binding = 4, std430) readonly buffer WindVertices {
    vec4 windVertices[];  // 2 per vertex: canopy_layouts.h WindVertex pivot, weights
};

#endif
