// Canopy -- the offline bake (paper sect. 3.1): the unique-ID cube raster and the compute count of
// visible pixels per leaf side, from which Eq. 3 (canopy/ambient.h) makes the ambient colours.
// Its own header because an engine that ships baked assets never calls it: the tools that bake
// (the runner's bake command, the scene bake, the tests) include it; canopy.h stays the runtime contract.
//
// Thread safety: a Bake is externally synchronized (one thread at a time, its Context's rules);
// readBakeCounts and readBakeTimings only read and may run beside each other on one Bake.
#pragma once

#include <canopy/canopy.h>

namespace canopy {

// True when N = `resolution` and `supersample` make a bake Canopy takes (before the device's limits).
constexpr bool bakeSizeSupported(uint32_t resolution, uint32_t supersample) noexcept {
    return resolution >= kMinBakeResolution && resolution <= kMaxBakeResolution && supersample >= 1 &&
           uint64_t(resolution) * supersample <= kMaxBakeFaceSize;
}

// ---------------------------------------------------------------------------------------------
// Bake (paper sect. 3.1): unique-ID cube raster + compute count of visible pixels per leaf side
// ---------------------------------------------------------------------------------------------
struct BakeDesc {
    // CpuArrays: `geometry` is copied at create time. HostBuffers: `buffers` (position, leafId and an
    // index buffer required, texcoord and maskLayer optional, buffers.leafCount the number of leaves;
    // opacity and the wind streams are not read) are read in place by every recordBake, never copied:
    // a host that poses its trees every frame re-bakes the pose it drew without re-creating the bake.
    // The host records the barrier stated above HostVertexAttribute before recordBake. The six views
    // frame buffers.boundsMin/Max, which must enclose every pose baked (the framing stays fixed).
    GeometrySource source = GeometrySource::CpuArrays;
    GeometryDesc geometry;           // leaves (leafIds > 0) and occluders (leafIds == 0)
    HostGeometryDesc buffers;        // HostBuffers
    AlphaMaskDesc masks;
    uint32_t resolution = 256;       // N per cube face, 16..4096
    uint32_t supersample = 1;        // s: faces are rasterised at N*s (counts are at N*s pixels)
};

// The six orthographic views frame the bounding cube of the bake set. Face f is the view from
// OUTSIDE the cube through its face on axis f, looking inwards: rays travel along -axis_f, so the
// "+X" view (face 0) sees the surfaces whose normal has a positive x component. Each view is a
// right-handed camera (right x up = axis_f, the direction towards the viewer):
//   face 0 +X: right = -Z, up = +Y        face 1 -X: right = +Z, up = +Y
//   face 2 +Y: right = +X, up = -Z        face 3 -Y: right = +X, up = +Z
//   face 4 +Z: right = +X, up = +Y        face 5 -Z: right = -X, up = +Y
// Pixel (x, y) of a face (row 0 at the top, i.e. towards +up) has its centre at
//   center + right * h * ((2x + 1) / S - 1) + up * h * (1 - (2y + 1) / S),    S = faceSize.
// Front faces are glTF's: counter-clockwise as seen by the viewer.
struct BakeFraming {
    float center[3];   // centre of the bounding cube of the bake set
    float halfExtent;  // half the cube edge (scene units); each face spans [-h, h]^2
    float texelArea;   // area of one counted pixel in scene units^2: (2h / (N*s))^2
    uint32_t faceSize; // pixels per face side, N*s
};

struct Bake;
Result queryBakeMemory(Context* context, const BakeDesc& desc, MemoryReport* outReport) noexcept;
Result createBake(Context* context, const BakeDesc& desc, Bake** outBake) noexcept;
// Records: geometry upload (first call only), six orthographic ID views (+X,-X,+Y,-Y,+Z,-Z), the
// count compute pass, and the copy of the counts into Canopy's readback buffer, with timestamps.
Result recordBake(Bake* bake, VkCommandBuffer commandBuffer) noexcept;
// After the host's submission of recordBake has completed: 2 counts per leaf, [front, back] for
// leaf id 1 first. Exact integers. NotReady when never recorded or the GPU has not finished.
Result readBakeCounts(const Bake* bake, uint32_t* outFrontBack, size_t count) noexcept;
// GPU time of the raster (six views) and count passes of the last completed recordBake, in ns.
Result readBakeTimings(const Bake* bake, double* outRasterNs, double* outCountNs) noexcept;
BakeFraming bakeFraming(const Bake* bake) noexcept;
void destroyBake(Bake* bake) noexcept;

// Diagnostics (ID readback, a copy-bandwidth probe, what was allocated) are in canopy/diagnostics.h:
// tools and tests use them; an engine does not need them.

// Eq. 3 (CPU, double precision) -- see canopy/ambient.h.

}  // namespace canopy
