#version 460
// Writes zero optical depth into every layer of a peer's map (see peers_init.vert). A pipeline with
// fewer colour attachments than outputs drops the extra ones.
layout(location = 0) out vec4 out0;
layout(location = 1) out vec4 out1;
layout(location = 2) out vec4 out2;
layout(location = 3) out vec4 out3;

void main() {
    out0 = vec4(0.0);
    out1 = vec4(0.0);
    out2 = vec4(0.0);
    out3 = vec4(0.0);
}
