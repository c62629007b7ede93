#version 460
// A probe for host::specializeSpirv (ctest/test_spirv_specialize.cpp): as the renderer's main pass
// does per light, each branch a specialisation constant decides calls a function of its own.
layout(constant_id = 0) const int kCount = 4;
layout(constant_id = 1) const int kScale = 1;
layout(location = 0) in vec2 inValue;
layout(location = 0) out vec4 outColor;

vec4 zeroth(vec2 v) { return vec4(sin(v.x), cos(v.y), 0.0, 1.0); }
vec4 first(vec2 v) { return vec4(exp(v.x), 0.0, log(abs(v.y) + 1.0), 1.0); }
vec4 second(vec2 v) { return vec4(sqrt(abs(v.x)), tan(v.y), 1.0, 1.0); }
vec4 third(vec2 v) { return vec4(v, v) * 0.5; }

void main() {
    vec4 c = vec4(0.0);
    if (0 < kCount) c += zeroth(inValue);
    if (1 < kCount) c += first(inValue);
    if (2 < kCount) c += second(inValue);
    if (3 < kCount) c += third(inValue);
    outColor = c * float(kScale);
}
