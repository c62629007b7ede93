#version 460
#extension GL_GOOGLE_include_directive : require
// Bake count (paper sect. 3.1): counts the pixels of every leaf side over the six ID layers.
// counts[id] += 1 for every texel with id != 0 (index = id = 2 * leafId + back).
// Each invocation walks a vertical segment of kRunLength (<= 32) texels of one column and adds one
// atomic per run of equal ids in it (a leaf covers neighbouring texels): exact, and far fewer
// atomics than one per texel. Neighbouring invocations of a workgroup row take neighbouring
// columns, so the ids that the lanes of one SIMD vector (llvmpipe) or one warp (a GPU) load
// together are neighbours in memory: on lavapipe an image load of 8 lanes then touches one cache
// line, not 8 (docs/bake.md, "Count pass speed": 3-4x faster on an AMD EPYC).
#include "canopy/canopy_layouts.h"

// Workgroup kWorkgroup x kWorkgroup (specialised; LocalSizeId needs maintenance4, which the
// context requires). bake_pass.cpp sizes the dispatch from the same two constants.
layout(local_size_x_id = kSpecCountWorkgroup, local_size_y_id = kSpecCountWorkgroup, local_size_z = 1) in;
layout(constant_id = kSpecCountRunLength) const uint kRunLength = 32u;  // <= 32: one bit per texel below

layout(set = 0, binding = kBindingIdCube, r32ui) uniform readonly uimage2DArray idCube;
layout(set = 0, binding = kBindingCounts, std430) buffer Counts { uint counts[]; };
layout(push_constant) uniform Push { BakeCountPush push; };

// One segment's runs: bit i of `starts` set where texel (x, y0 + i) starts a run of equal ids
// (bit 0 always), for i < count, and the ids of its first and last texels.
struct SegmentRuns { uint starts; uint firstId; uint lastId; };

// Branch-free; called with the constant kRunLength for every whole segment, so that the compiler
// can unroll the loop (on lavapipe a fifth of the pass), and with the remainder at the edge.
SegmentRuns segmentRuns(uint x, uint y0, uint face, uint count) {
    SegmentRuns runs = SegmentRuns(0u, 0u, 0xFFFFFFFFu);  // lastId: no id, so texel 0 starts a run
    for (uint i = 0u; i < count; ++i) {
        const uint id = imageLoad(idCube, ivec3(int(x), int(y0 + i), int(face))).r;
        runs.starts |= uint(id != runs.lastId) << i;
        runs.lastId = id;
        if (i == 0u) runs.firstId = id;
    }
    return runs;
}

void addRun(uint id, uint length, uint maxId) {
    if (id != kIdNoLeaf && id < maxId) atomicAdd(counts[id], length);
}

void main() {
    const uint x = gl_GlobalInvocationID.x;
    const uint y0 = gl_GlobalInvocationID.y * kRunLength;
    const uint face = gl_GlobalInvocationID.z;
    if (x >= push.extent.x || face >= push.extent.z || y0 >= push.extent.y) return;
    // Ids beyond the buffer cannot occur (leaf ids are validated); the guard keeps the atomics in bounds.
    const uint kMaxId = 2u * push.extent.w + 2u;
    const uint n = min(kRunLength, push.extent.y - y0);  // <= 32: one bit per texel of the segment
    // Pass 1: the run starts as a bitmask.
    SegmentRuns runs = n == kRunLength ? segmentRuns(x, y0, face, kRunLength) : segmentRuns(x, y0, face, n);
    // Pass 2: one atomic per run, outside the per-texel loop (atomics -- which a CPU driver
    // serialises lane by lane -- run as often as the invocation has runs, not once per texel).
    // The first and the last run take the ids pass 1 kept; only a run in between reloads its id.
    uint begin = 0u, id = runs.firstId;
    uint starts = runs.starts & (runs.starts - 1u);  // bit 0 is the first run
    while (starts != 0u) {
        const uint end = uint(findLSB(starts));
        starts &= starts - 1u;
        addRun(id, end - begin, kMaxId);
        begin = end;
        id = starts != 0u ? imageLoad(idCube, ivec3(int(x), int(y0 + begin), int(face))).r : runs.lastId;
    }
    addRun(id, n - begin, kMaxId);
}
