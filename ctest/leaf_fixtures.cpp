#include "leaf_fixtures.h"

#include <cmath>
#include <random>

namespace canopy::test {

GeometryDesc LeafMesh::desc() const {
    GeometryDesc g;
    g.positions = positions.data();
    g.texcoords = texcoords.data();
    g.leafIds = leafIds.data();
    g.maskLayers = maskLayers.empty() ? nullptr : maskLayers.data();
    g.vertexCount = uint32_t(leafIds.size());
    g.indices = indices.data();
    g.indexCount = uint32_t(indices.size());
    g.leafCount = leafCount;
    g.leafTransparency = transparency.empty() ? nullptr : transparency.data();
    return g;
}

uint32_t LeafMesh::vertex(const glm::dvec3& p, uint32_t leafId) {
    positions.insert(positions.end(), {float(p.x), float(p.y), float(p.z)});
    texcoords.insert(texcoords.end(), {0.f, 0.f});
    leafIds.push_back(leafId);
    return uint32_t(leafIds.size() - 1);
}

LeafMesh crownLeaves(uint32_t count, uint32_t seed, float radius, float halfMin, float halfMax, bool mixedTransparency) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(-1.0, 1.0), size(halfMin, halfMax), alpha(0.0, 0.9);
    LeafMesh mesh;
    mesh.leafCount = count;
    for (uint32_t leaf = 0; leaf < count; ++leaf) {
        glm::dvec3 centre, n;
        do centre = glm::dvec3(unit(rng), unit(rng), unit(rng));
        while (glm::length(centre) > 1.0);
        do n = glm::dvec3(unit(rng), unit(rng), unit(rng));
        while (glm::length(n) < 0.1 || glm::length(n) > 1.0);
        n = glm::normalize(n);
        const glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        const glm::dvec3 u = glm::normalize(glm::cross(n, helper)), v = glm::cross(n, u);
        const double s = size(rng);
        const uint32_t base = uint32_t(mesh.leafIds.size());
        const double corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        for (const auto& c : corners) mesh.vertex(double(radius) * centre + s * (c[0] * u + c[1] * v), leaf + 1);
        mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
        if (mixedTransparency) mesh.transparency.push_back(leaf % 5 == 0 ? 0.f : float(alpha(rng)));
    }
    return mesh;
}

glm::dmat4 matrixOf(const LightMapInfo& info) {
    glm::dmat4 m;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) m[c][r] = double(info.worldToLight[4 * c + r]);
    return m;
}

}  // namespace canopy::test
