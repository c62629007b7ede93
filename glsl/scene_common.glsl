// Shared by the scene renderer's shaders (samples/renderer/shader_interface.h mirrors these blocks).
#ifndef SCENE_COMMON_GLSL
#define SCENE_COMMON_GLSL

// Per draw: 128 bytes (std430 == C++ layout: mat4 + 4 vec4).
layout(push_constant) uniform DrawPush {
    mat4 lightViewProj;   // shadow pass: world -> light clip
    vec4 baseColor;       // linear RGBA factor of the material
    vec4 params;          // x = alpha cutoff (< 0: no alpha test), y = surface class (0 foliage, 1 occluder,
                          // 2 receiver), z = 1 when a base colour texture is bound, w = 1 when two-sided
    vec4 leaf;            // x = leaf transparency alpha, y = thickness s_i (Eq. 6), z = log(alpha)/(1 - alpha)
                          // (transmittance constant), w = e^{-s_i} e^{-s_o} with s_o = s_i (Eq. 6)
    vec4 surface;         // x = normal map scale, y = 1 when a normal map is bound, z = the instance set's
                          // self-shadow slot + 1 (0: none)
} draw;

layout(set = 0, binding = 0) uniform sampler2D baseColorTexture;  // sRGB
layout(set = 0, binding = 1) uniform sampler2D normalMap;         // UNORM, tangent space (glTF normalTexture)

const float kClassFoliage = 0.0;
const float kClassOccluder = 1.0;
const float kClassReceiver = 2.0;

vec4 materialColor(vec2 uv) {
    vec4 c = draw.baseColor;
    if (draw.params.z > 0.5) c *= texture(baseColorTexture, uv);
    return c;
}

bool alphaRejected(float alpha) { return draw.params.x >= 0.0 && alpha < draw.params.x; }

#endif
