#include "forest_view.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace canopy::bench {

std::vector<reference::Transform34> plantForest(uint32_t count, float spacing, uint32_t seed) {
    const int side = int(std::ceil(std::sqrt(double(count)))) + 1;
    std::vector<glm::ivec2> cells;
    for (int i = -side; i <= side; ++i)
        for (int j = -side; j <= side; ++j) cells.push_back({i, j});
    std::stable_sort(cells.begin(), cells.end(), [](glm::ivec2 a, glm::ivec2 b) { return a.x * a.x + a.y * a.y < b.x * b.x + b.y * b.y; });
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> yaw(0.0, 6.283185), scale(0.8, 1.2), jitter(-0.15, 0.15);
    std::vector<reference::Transform34> out;
    for (uint32_t i = 0; i < count; ++i) {
        const double x = (cells[i].x + 0.5 + jitter(rng)) * spacing, z = (cells[i].y + 0.5 + jitter(rng)) * spacing;
        const double s = scale(rng);
        out.push_back(reference::trsTransform(yaw(rng), glm::dvec3(s), glm::dvec3(x, 0.0, z)));
    }
    return out;
}

CascadeCamera forestCamera(float shadowDistance) {
    CascadeCamera c;
    c.position[0] = 0.f, c.position[1] = 1.7f, c.position[2] = 0.f;
    const glm::vec3 forward = glm::normalize(glm::vec3(1.f, -0.05f, 0.6f));
    for (int k = 0; k < 3; ++k) c.forward[k] = forward[k];
    c.tanHalfFovY = 0.5f;
    c.aspect = 16.f / 9.f;
    c.nearDistance = 0.1f;
    c.shadowDistance = shadowDistance;
    return c;
}

}  // namespace canopy::bench
