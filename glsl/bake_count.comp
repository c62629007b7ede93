#version 460
#extension GL_GOOGLE_include_directive : require
// Bake count (paper sect. 3.1): counts the pixels of every leaf side over the six ID layers.
// counts[id] += 1 for every texel with id != 0 (index = id = 2 * leafId + back).
// Each invocation walks a horizontal run of kRunLength texels and adds one atomic per run of
// equal ids (a leaf covers neighbouring texels): exact, and far fewer atomics than one per texel.
#include "canopy/canopy_layouts.h"

// Workgroup kWorkgroup x kWorkgroup (specialised; LocalSizeId needs maintenance4, which the
// context requires). bake_pass.cpp sizes the dispatch from the same two constants.
layout(local_size_x_id = kSpecCountWorkgroup, local_size_y_id = kSpecCountWorkgroup, local_size_z = 1) in;
layout(constant_id = kSpecCountRunLength) const uint kRunLength = 32u;

layout(set = 0, binding = kBindingIdCube, r32ui) uniform readonly uimage2DArray idCube;
layout(set = 0, binding = kBindingCounts, std430) buffer Counts { uint counts[]; };
layout(push_constant) uniform Push { BakeCountPush push; };

void main() {
    const uint y = gl_GlobalInvocationID.y;
    const uint face = gl_GlobalInvocationID.z;
    const uint x0 = gl_GlobalInvocationID.x * kRunLength;
    if (y >= push.extent.y || face >= push.extent.z || x0 >= push.extent.x) return;
    const uint x1 = min(x0 + kRunLength, push.extent.x);
    // Ids beyond the buffer cannot occur (leaf ids are validated); the guard keeps the atomics in bounds.
    const uint kMaxId = 2u * push.extent.w + 2u;
    uint runId = kIdNoLeaf;
    uint runLength = 0u;
    for (uint x = x0; x < x1; ++x) {
        const uint id = imageLoad(idCube, ivec3(int(x), int(y), int(face))).r;
        if (id != runId) {
            if (runId != kIdNoLeaf && runId < kMaxId) atomicAdd(counts[runId], runLength);
            runId = id;
            runLength = 0u;
        }
        ++runLength;
    }
    if (runId != kIdNoLeaf && runId < kMaxId) atomicAdd(counts[runId], runLength);
}
