// A fixed 32-bit integer hash (xorshift-multiply, the "lowbias32" constants), shared by the scene tools
// that need reproducible choices uncorrelated with the input's order: leaf_order.cpp (which leaf of a
// pair survives), leaf_neighbours.cpp (each side's ray sequence, which rays pass a mask's holes).
#pragma once

#include <cstdint>

namespace canopy::scene {

inline uint32_t fixedHash(uint32_t v) {
    v ^= v >> 16;
    v *= 0x7feb352du;
    v ^= v >> 15;
    v *= 0x846ca68bu;
    return v ^ (v >> 16);
}

}  // namespace canopy::scene
