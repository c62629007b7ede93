#version 460
#extension GL_GOOGLE_include_directive : require
// glsl/canopy_cascades.glsl on the GPU for the stencil encodings (ctest/glsl/cascade_eval.glsl).
#define CANOPY_EVAL_STENCIL
#include "cascade_eval.glsl"
