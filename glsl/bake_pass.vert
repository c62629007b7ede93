#version 460
#extension GL_GOOGLE_include_directive : require
#include "canopy/canopy_layouts.h"
void main() { gl_Position = vec4(0.0); }
