#version 460
// One triangle over the whole map (no vertex input): the peers' maps start at zero by a draw on CPU
// devices, as Canopy's own map does (LightMapInit::Draw; lavapipe clears wide texels slowly).
void main() {
    const vec2 corner = vec2(float((gl_VertexIndex << 1) & 2), float(gl_VertexIndex & 2));
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
