#include "leaf_fixtures.h"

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

glm::dmat4 matrixOf(const LightMapInfo& info) {
    glm::dmat4 m;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) m[c][r] = double(info.worldToLight[4 * c + r]);
    return m;
}

}  // namespace canopy::test
