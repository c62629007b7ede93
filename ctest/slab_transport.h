// The exact one-dimensional diffuse transport through a uniform slab of n facing layers, the answer
// the leaf-to-leaf light's tests (test_leaf_bounce, test_leaf_neighbours) compare the bake with.
#pragma once

#include <cstddef>
#include <vector>

namespace canopy::test {

// n layers (reflectance r, transmittance t each) lit by `sky` from above and below: the irradiance on
// every side, side 2k the upper side of layer k (0 the top layer), 2k + 1 its lower side. down[k] is
// the flux between layers k-1 and k going down, up[k] going up; Gauss-Seidel over the layers to
// convergence (r + t < 1).
inline std::vector<double> slabSideIrradiance(int n, double r, double t, double sky) {
    std::vector<double> down(size_t(n + 1), 0.0), up(size_t(n + 1), 0.0);
    down[0] = up[size_t(n)] = sky;
    for (int sweep = 0; sweep < 5000; ++sweep)
        for (int k = 1; k < n; ++k) {
            // Layer k-1 sends down what it transmits from above and reflects from below; layer k up alike.
            down[size_t(k)] = t * down[size_t(k - 1)] + r * up[size_t(k)];
            up[size_t(k)] = t * up[size_t(k + 1)] + r * down[size_t(k)];
        }
    std::vector<double> e(size_t(2 * n));
    for (int k = 0; k < n; ++k) e[size_t(2 * k)] = down[size_t(k)], e[size_t(2 * k + 1)] = up[size_t(k + 1)];
    return e;
}

}  // namespace canopy::test
