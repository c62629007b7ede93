// What the impostor shaders read (samples/renderer/impostor_stage.cpp writes it): the asset's atlas
// (binding 0), this frame's impostor instances (binding 1: object -> world rows, then x = the fade),
// and the push constants of one asset's draw.
#ifndef IMPOSTOR_INTERFACE_GLSL
#define IMPOSTOR_INTERFACE_GLSL

layout(constant_id = 0) const int kAzimuths = 8;
layout(constant_id = 1) const int kElevations = 3;
layout(constant_id = 2) const int kCell = 32;
layout(constant_id = 3) const int kBuckets = 8;
layout(constant_id = 4) const int kTerms = 3;  // RenderSettings::terms: 0 none, 1 ambient, 2 direct, 3 complete
layout(constant_id = 5) const int kAovs = 0;
layout(constant_id = 6) const int kAovVisibilityAttachments = 1;
layout(constant_id = 7) const int kLeafModel = 1;  // RenderSettings::leafModel: 0 the paper's leaf, 1 the physical one

// Per texel 6 words: half(pos.x, pos.y), half(pos.z, coverage), snorm16 octahedral normal,
// half(albedo.r, albedo.g), half(albedo.b, ambient.r), half(ambient.g, ambient.b); then V per light
// bucket and texel, two halves a word; then the scattered sun per light bucket and texel, one rgb9e5 word.
layout(std430, set = 0, binding = 0) readonly buffer ImpostorAtlas { uint words[]; } atlas;
layout(std430, set = 0, binding = 1) readonly buffer ImpostorInstances { vec4 records[]; } instances;

layout(push_constant) uniform ImpostorPush {
    mat4 viewProj;
    vec4 cameraPosition;  // xyz; w (kLeafModel 1) = half2(T.b, 0) in its bits
    vec4 toLight;         // xyz toward light 0; w = e^{-s_i} e^{-s_o} of the asset's leaves (Eq. 6, kLeafModel 0),
                          // or half2(T.r, T.g) in its bits, T the physical leaf's transmission / C (kLeafModel 1)
    vec4 lightColor;      // rgb; w = bucket 0's light azimuth in the asset's frame (radians)
    vec4 asset;           // xyz the crown's centre (object space), w its bounding radius
} push;

#endif  // IMPOSTOR_INTERFACE_GLSL
