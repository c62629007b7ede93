#version 460
#extension GL_GOOGLE_include_directive : require
// glsl/canopy_cascades.glsl on the GPU for the RGBA encodings (ctest/glsl/cascade_eval.glsl).
#include "cascade_eval.glsl"
