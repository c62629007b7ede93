#include "test_scenes.h"

#include <cmath>
#include <string>

namespace canopy::test {

namespace {

struct Random {
    uint32_t state;
    float next() {  // xorshift32 -> [0,1): the same sequence on every platform
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        return float(state >> 8) / 16777216.f;
    }
    glm::vec3 inUnitBall() {
        glm::vec3 p;
        do p = glm::vec3(next(), next(), next()) * 2.f - 1.f;
        while (glm::dot(p, p) > 1.f);
        return p;
    }
};

std::vector<scene::Material> testTreeMaterials() {
    scene::Material bark;
    bark.name = "bark";
    bark.baseColor = glm::vec4(0.30f, 0.20f, 0.12f, 1.f);
    scene::Material leaf;
    leaf.name = "leaf";
    leaf.baseColor = glm::vec4(1.f);
    leaf.baseColorTexture = 0;
    leaf.alphaMode = scene::AlphaMode::Mask;
    leaf.doubleSided = true;
    scene::Material soil;
    soil.name = "ground";
    soil.baseColor = glm::vec4(0.35f, 0.33f, 0.25f, 1.f);
    return {bark, leaf, soil};
}

// 16x16: a green ellipse, transparent outside.
scene::Texture leafTexture() {
    scene::Texture tex;
    tex.name = "test-leaf";
    tex.width = tex.height = 16;
    for (uint32_t y = 0; y < 16; ++y)
        for (uint32_t x = 0; x < 16; ++x) {
            const float dx = (x + 0.5f) / 8.f - 1.f, dy = (y + 0.5f) / 8.f - 1.f;
            const bool inside = dx * dx / 0.55f + dy * dy < 1.f;
            tex.rgba.insert(tex.rgba.end(), {uint8_t(70 + 4 * x), uint8_t(140 + 3 * y), 40, uint8_t(inside ? 255 : 0)});
        }
    return tex;
}

scene::Primitive trunkBox() {
    scene::Primitive trunk;
    trunk.name = "trunk";
    trunk.surface = scene::SurfaceClass::Occluder;
    trunk.material = 0;
    const float r = 0.15f, h = 3.2f;
    addQuad(trunk, {-r, 0, r}, {2 * r, 0, 0}, {0, h, 0}, {0, 0, 1});
    addQuad(trunk, {r, 0, -r}, {-2 * r, 0, 0}, {0, h, 0}, {0, 0, -1});
    addQuad(trunk, {r, 0, r}, {0, 0, -2 * r}, {0, h, 0}, {1, 0, 0});
    addQuad(trunk, {-r, 0, -r}, {0, 0, 2 * r}, {0, h, 0}, {-1, 0, 0});
    return trunk;
}

void addLeaves(scene::Scene& s, uint32_t leafCount, uint32_t seed, float transparency) {
    scene::Primitive leaves;
    leaves.name = "leaves";
    leaves.surface = scene::SurfaceClass::Foliage;
    leaves.material = 1;
    Random rng{seed * 2654435761u + 12345u};
    const glm::vec3 crown(0.f, 3.8f, 0.f);
    for (uint32_t i = 0; i < leafCount; ++i) {
        const glm::vec3 center = crown + rng.inUnitBall() * glm::vec3(1.7f, 1.2f, 1.7f);
        glm::vec3 n;
        do n = glm::vec3(rng.next(), rng.next(), rng.next()) * 2.f - 1.f;
        while (glm::dot(n, n) > 1.f || glm::dot(n, n) < 0.01f);
        n = glm::normalize(n);
        const glm::vec3 helper = std::abs(n.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
        const glm::vec3 u = glm::normalize(glm::cross(helper, n)) * 0.4f;
        const glm::vec3 v = glm::cross(n, u);
        const uint32_t firstTriangle = uint32_t(leaves.indices.size() / 3);
        addQuad(leaves, center - 0.5f * (u + v), u, v, n);
        for (int k = 0; k < 4; ++k) leaves.leafIds.push_back(i + 1);
        scene::Leaf l;
        l.primitive = uint32_t(s.primitives.size());
        l.firstTriangle = firstTriangle;
        l.triangleCount = 2;
        l.transparency = transparency;
        s.leaves.push_back(l);
    }
    s.primitives.push_back(leaves);
}

}  // namespace

void addQuad(scene::Primitive& p, glm::vec3 origin, glm::vec3 u, glm::vec3 v, glm::vec3 normal) {
    const uint32_t base = uint32_t(p.positions.size());
    const glm::vec3 corners[4] = {origin, origin + u, origin + u + v, origin + v};
    const glm::vec2 uvs[4] = {{0.f, 1.f}, {1.f, 1.f}, {1.f, 0.f}, {0.f, 0.f}};
    for (int i = 0; i < 4; ++i) {
        p.positions.push_back(corners[i]);
        p.normals.push_back(normal);
        p.texcoords.push_back(uvs[i]);
    }
    for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) p.indices.push_back(base + i);
}

scene::Primitive quadPrimitive(const char* name, scene::SurfaceClass surface, int material, glm::vec3 origin, glm::vec3 u,
                               glm::vec3 v) {
    scene::Primitive p;
    p.name = name;
    p.surface = surface;
    p.material = material;
    addQuad(p, origin, u, v, glm::normalize(glm::cross(u, v)));
    return p;
}

scene::Scene makeTestTree(uint32_t leafCount, uint32_t seed, bool ground) {
    scene::Scene s;
    s.source = "test-tree(leaves=" + std::to_string(leafCount) + ", seed=" + std::to_string(seed) + ")";
    s.materials = testTreeMaterials();
    s.textures.push_back(leafTexture());
    s.primitives.push_back(trunkBox());
    addLeaves(s, leafCount, seed, s.materials[1].transparency);
    if (ground) {
        scene::Primitive g;
        g.name = "ground";
        g.surface = scene::SurfaceClass::Receiver;
        g.material = 2;
        addQuad(g, {-5, 0, 5}, {10, 0, 0}, {0, 0, -10}, {0, 1, 0});
        s.primitives.push_back(g);
    }
    return s;
}

}  // namespace canopy::test
