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

void LeafMesh::quad(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d, uint32_t leafId) {
    const uint32_t ia = vertex(a, leafId), ib = vertex(b, leafId), ic = vertex(c, leafId), id = vertex(d, leafId);
    indices.insert(indices.end(), {ia, ib, ic, ia, ic, id});
}

LeafMesh crownLeaves(uint32_t count, uint32_t seed, float radius, float halfMin, float halfMax, bool mixedTransparency) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(-1.0, 1.0), size(halfMin, halfMax), alpha(0.0, 0.9);
    LeafMesh mesh;
    mesh.leafCount = count;
    for (uint32_t leaf = 0; leaf < count; ++leaf) {
        glm::dvec3 centre;
        do centre = glm::dvec3(unit(rng), unit(rng), unit(rng));
        while (glm::length(centre) > 1.0);
        const LeafFrame<glm::dvec3> frame = randomLeafFrame<glm::dvec3>(rng, unit);
        const double s = size(rng);
        const auto corner = [&](double cu, double cv) { return double(radius) * centre + s * (cu * frame.u + cv * frame.v); };
        mesh.quad(corner(-1, -1), corner(1, -1), corner(1, 1), corner(-1, 1), leaf + 1);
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
