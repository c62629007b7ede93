#version 450
// The example host's own vertex stage: its vertex buffer (position, opacity) and its transform
// buffer (three rows of the object -> world affine per instance), the same buffers Canopy's light
// pass reads in place.
layout(location = 0) in vec3 objectPosition;
layout(location = 1) in vec4 transformRow0;
layout(location = 2) in vec4 transformRow1;
layout(location = 3) in vec4 transformRow2;

layout(push_constant) uniform HostPush {
    mat4 viewProj;
    vec4 spotAxis;  // xyz: the way the spot shines (unit)
} host;

layout(location = 0) out vec3 worldPos;

void main() {
    const vec4 p = vec4(objectPosition, 1.0);
    worldPos = vec3(dot(transformRow0, p), dot(transformRow1, p), dot(transformRow2, p));
    gl_Position = host.viewProj * vec4(worldPos, 1.0);
}
