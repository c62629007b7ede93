// Leaf samples the tests of Eq. 3 (test_ambient, test_stiff_eq) build their cases from.
#pragma once

#include <canopy/ambient.h>

#include <cstdint>

namespace canopy::test {

// A flat leaf of area 1 facing +z with `front` / `back` visible texels: at texel area 0.01 its
// PerLeaf V0 = 100 exactly.
inline LeafSample flatLeaf(uint32_t front, uint32_t back, double transparency = 0.0) {
    LeafSample s;
    s.visibleFront = front;
    s.visibleBack = back;
    s.normal = {0, 0, 1};
    s.area = 1.0;
    s.transparency = transparency;
    return s;
}

}  // namespace canopy::test
