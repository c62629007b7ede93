// Canopy diagnostics: calls for tools, tests and benchmarks, not for an engine's frame.
//
// They inspect what the passes of canopy.h made (the bake's ID cube, what createBake allocated) and
// time a plain copy of the ID cube, the bandwidth floor the bake's count pass is measured against
// (docs/bake.md). They allocate their own readback memory on first use, outside queryBakeMemory.
// The same rules as canopy.h hold: record-only, no exceptions, Result codes, one thread at a time.
#pragma once

#include <canopy/bake.h>
#include <canopy/canopy.h>

namespace canopy {

// Both record calls must come after a recordBake (same or earlier submission).
// Copies face `face` (0..5) of the ID cube into a host-readable buffer (faceSize^2 uints, allocated
// on first use and not part of queryBakeMemory); readBakeIds returns it row by row after the
// submission completed. Values are the ID encoding of canopy_layouts.h: (leafId << 1) | back.
Result recordBakeIdReadback(Bake* bake, VkCommandBuffer commandBuffer, uint32_t face) noexcept;
Result readBakeIds(const Bake* bake, uint32_t* outIds, size_t count) noexcept;
// A plain vkCmdCopyImageToBuffer of all six ID layers into a device-local buffer (allocated on
// first use, not part of queryBakeMemory), between two timestamps: the bandwidth floor the count
// pass is compared with. readBakeIdCopyTiming returns its GPU time in ns.
Result recordBakeIdCopy(Bake* bake, VkCommandBuffer commandBuffer) noexcept;
Result readBakeIdCopyTiming(const Bake* bake, double* outCopyNs) noexcept;
// What createBake actually allocated, entry by entry under the same names as queryBakeMemory.
Result bakeAllocatedMemory(const Bake* bake, MemoryReport* outReport) noexcept;

}  // namespace canopy
