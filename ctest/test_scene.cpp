// CPU scene model: the procedural tree (counts, determinism, leaf topology, crown bounds), leaf
// splitting on hand-made meshes, name classification and the packing into Canopy's flat arrays.
#include <canopy/scene.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <set>

using namespace canopy;
using namespace canopy::scene;

namespace {

const Primitive* findPrimitive(const Scene& s, SurfaceClass c) {
    for (const Primitive& p : s.primitives)
        if (p.surface == c) return &p;
    return nullptr;
}

size_t countClass(const Scene& s, SurfaceClass c) {
    size_t n = 0;
    for (const Primitive& p : s.primitives) n += p.surface == c;
    return n;
}

// A quad as two triangles over 4 vertices at an offset, CCW seen from +Z.
void appendQuad(Primitive& p, glm::vec3 origin) {
    const uint32_t b = uint32_t(p.positions.size());
    p.positions.insert(p.positions.end(), {origin, origin + glm::vec3(1, 0, 0), origin + glm::vec3(1, 1, 0), origin + glm::vec3(0, 1, 0)});
    p.indices.insert(p.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// procedural tree
// ---------------------------------------------------------------------------------------------

class ProceduralLeafCount : public ::testing::TestWithParam<uint32_t> {};

TEST_P(ProceduralLeafCount, ExactCountAndLeafTopology) {
    ProceduralTreeParams params;
    params.leafCount = GetParam();
    params.seed = 7;
    const Scene s = makeProceduralTree(params);
    ASSERT_EQ(s.leaves.size(), size_t(params.leafCount));
    const Primitive* foliage = findPrimitive(s, SurfaceClass::Foliage);
    ASSERT_NE(foliage, nullptr);
    ASSERT_EQ(foliage->positions.size(), 4u * params.leafCount);
    ASSERT_EQ(foliage->indices.size(), 6u * params.leafCount);
    ASSERT_EQ(foliage->leafIds.size(), foliage->positions.size());
    ASSERT_EQ(foliage->normals.size(), foliage->positions.size());
    ASSERT_EQ(foliage->texcoords.size(), foliage->positions.size());

    // Every leaf: 2 triangles whose 4 distinct vertices carry its id and no other triangle uses.
    std::vector<uint32_t> vertexOwner(foliage->positions.size(), 0);
    for (size_t li = 0; li < s.leaves.size(); ++li) {
        const Leaf& leaf = s.leaves[li];
        ASSERT_EQ(leaf.triangleCount, 2u);
        ASSERT_EQ(&s.primitives[leaf.primitive], foliage);
        std::set<uint32_t> verts;
        for (uint32_t t = leaf.firstTriangle; t < leaf.firstTriangle + 2; ++t)
            for (int k = 0; k < 3; ++k) verts.insert(foliage->indices[3 * t + k]);
        ASSERT_EQ(verts.size(), 4u) << "leaf " << li + 1;
        for (uint32_t v : verts) {
            ASSERT_EQ(foliage->leafIds[v], uint32_t(li + 1));
            ASSERT_EQ(vertexOwner[v], 0u) << "vertex shared between leaves";
            vertexOwner[v] = uint32_t(li + 1);
            const glm::vec2 uv = foliage->texcoords[v];
            ASSERT_TRUE(uv.x >= 0.f && uv.x <= 1.f && uv.y >= 0.f && uv.y <= 1.f);
        }
        // Counter-clockwise = front: the geometric normal agrees with the stored normals.
        const uint32_t* tri = &foliage->indices[3 * leaf.firstTriangle];
        const glm::vec3 gn = glm::cross(foliage->positions[tri[1]] - foliage->positions[tri[0]],
                                        foliage->positions[tri[2]] - foliage->positions[tri[0]]);
        ASSERT_GT(glm::dot(gn, foliage->normals[tri[0]]), 0.f);
        ASSERT_NEAR(glm::length(foliage->normals[tri[0]]), 1.f, 1e-4f);
        ASSERT_NEAR(std::sqrt(glm::length(gn)), params.leafSize, 1e-3f);  // |gn| = edge^2
    }
    EXPECT_EQ(s.source, "procedural(seed=7,leaves=" + std::to_string(params.leafCount) + ")");
}

INSTANTIATE_TEST_SUITE_P(Counts, ProceduralLeafCount, ::testing::Values(1u, 100u, 100000u));

TEST(ProceduralTree, LeavesInsideCrownAndAboveGround) {
    ProceduralTreeParams params;
    params.leafCount = 20000;
    const Scene s = makeProceduralTree(params);
    const Primitive* foliage = findPrimitive(s, SurfaceClass::Foliage);
    ASSERT_NE(foliage, nullptr);
    const glm::vec3 centre(0.f, 0.65f * params.height, 0.f);
    const glm::vec3 radii = glm::vec3(params.crownRadius, 0.35f * params.height, params.crownRadius) + params.leafSize;
    for (const glm::vec3& p : foliage->positions) {
        const glm::vec3 q = (p - centre) / radii;
        ASSERT_LE(glm::dot(q, q), 1.f) << p.x << " " << p.y << " " << p.z;
        ASSERT_GT(p.y, 0.f);
    }
    // The crown is filled, not a thin shell or a clump: leaves reach both far sides and the middle.
    glm::vec3 lo, hi;
    s.bounds(SurfaceClass::Foliage, &lo, &hi);
    EXPECT_LT(lo.x, -0.7f * params.crownRadius);
    EXPECT_GT(hi.x, 0.7f * params.crownRadius);
    EXPECT_GT(hi.y, 0.85f * params.height);
    EXPECT_LT(lo.y, 0.45f * params.height);
    // The trunk stands on the ground along +Y.
    glm::vec3 tlo, thi;
    s.bounds(SurfaceClass::Occluder, &tlo, &thi);
    EXPECT_NEAR(tlo.y, 0.f, 1e-5f);
    EXPECT_GT(thi.y, 0.5f * params.height);
    EXPECT_LE(thi.y, params.height);
}

TEST(ProceduralTree, DeterministicBySeed) {
    ProceduralTreeParams params;
    params.leafCount = 5000;
    params.seed = 42;
    const Scene a = makeProceduralTree(params), b = makeProceduralTree(params);
    params.seed = 43;
    const Scene c = makeProceduralTree(params);
    ASSERT_EQ(a.primitives.size(), b.primitives.size());
    for (size_t i = 0; i < a.primitives.size(); ++i) {
        ASSERT_EQ(a.primitives[i].positions.size(), b.primitives[i].positions.size());
        EXPECT_EQ(0, std::memcmp(a.primitives[i].positions.data(), b.primitives[i].positions.data(),
                                 a.primitives[i].positions.size() * sizeof(glm::vec3)));
        EXPECT_EQ(a.primitives[i].indices, b.primitives[i].indices);
    }
    const Primitive *fa = findPrimitive(a, SurfaceClass::Foliage), *fc = findPrimitive(c, SurfaceClass::Foliage);
    ASSERT_EQ(fa->positions.size(), fc->positions.size());
    EXPECT_NE(0, std::memcmp(fa->positions.data(), fc->positions.data(), fa->positions.size() * sizeof(glm::vec3)));
}

TEST(ProceduralTree, GroundPresentOrAbsent) {
    ProceduralTreeParams params;
    params.leafCount = 10;
    params.ground = true;
    Scene s = makeProceduralTree(params);
    EXPECT_TRUE(s.hasReceivers());
    ASSERT_EQ(countClass(s, SurfaceClass::Receiver), 1u);
    const Primitive* g = findPrimitive(s, SurfaceClass::Receiver);
    ASSERT_EQ(g->indices.size(), 6u);
    for (const glm::vec3& p : g->positions) EXPECT_EQ(p.y, 0.f);
    const glm::vec3 gn = glm::cross(g->positions[g->indices[1]] - g->positions[g->indices[0]],
                                    g->positions[g->indices[2]] - g->positions[g->indices[0]]);
    EXPECT_GT(gn.y, 0.f) << "ground must face +Y";
    params.ground = false;
    s = makeProceduralTree(params);
    EXPECT_FALSE(s.hasReceivers());
    EXPECT_EQ(countClass(s, SurfaceClass::Receiver), 0u);
    EXPECT_EQ(countClass(s, SurfaceClass::Occluder), 1u);
    EXPECT_EQ(countClass(s, SurfaceClass::Foliage), 1u);
}

TEST(ProceduralTree, MaterialsAndTransparency) {
    ProceduralTreeParams params;
    params.leafCount = 50;
    params.leafTransparency = 0.45f;
    const Scene s = makeProceduralTree(params);
    const Primitive* f = findPrimitive(s, SurfaceClass::Foliage);
    ASSERT_GE(f->material, 0);
    const Material& m = s.materials[size_t(f->material)];
    EXPECT_EQ(m.transparency, 0.45f);
    EXPECT_EQ(m.alphaMode, AlphaMode::Opaque);
    EXPECT_EQ(m.baseColorTexture, -1);
    for (const Leaf& l : s.leaves) EXPECT_EQ(l.transparency, 0.45f);
    // Names the classifier agrees with.
    EXPECT_EQ(classify(m.name, f->name, ClassifyRules{}), SurfaceClass::Foliage);
    const Primitive* t = findPrimitive(s, SurfaceClass::Occluder);
    EXPECT_EQ(classify(s.materials[size_t(t->material)].name, t->name, ClassifyRules{}), SurfaceClass::Occluder);
}

TEST(ProceduralTree, TrunkIsClosed) {
    // A closed surface: every edge is shared by exactly two triangles, in opposite directions.
    ProceduralTreeParams params;
    params.leafCount = 1;
    const Scene s = makeProceduralTree(params);
    const Primitive* t = findPrimitive(s, SurfaceClass::Occluder);
    // Weld positions first (the side seam and the caps duplicate vertices for normals/uvs).
    std::vector<uint32_t> canon(t->positions.size());
    for (size_t i = 0; i < t->positions.size(); ++i) {
        canon[i] = uint32_t(i);
        for (size_t j = 0; j < i; ++j)
            if (glm::length(t->positions[i] - t->positions[j]) < 1e-6f) {
                canon[i] = canon[j];
                break;
            }
    }
    std::map<std::pair<uint32_t, uint32_t>, int> directed;
    for (size_t k = 0; k < t->indices.size(); k += 3)
        for (int e = 0; e < 3; ++e) directed[{canon[t->indices[k + e]], canon[t->indices[k + (e + 1) % 3]]}]++;
    for (const auto& [edge, count] : directed) {
        ASSERT_EQ(count, 1) << "edge used twice in one direction";
        ASSERT_EQ(directed.count({edge.second, edge.first}), 1u) << "open edge";
    }
}

TEST(ProceduralTree, MillionLeavesFast) {
    ProceduralTreeParams params;
    params.leafCount = 1000000;
    const auto t0 = std::chrono::steady_clock::now();
    const Scene s = makeProceduralTree(params);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_EQ(s.leaves.size(), 1000000u);
    std::printf("1M-leaf procedural tree: %.3f s\n", seconds);
    EXPECT_LT(seconds, 5.0);
    RecordProperty("million_leaf_seconds", std::to_string(seconds));
}

// ---------------------------------------------------------------------------------------------
// splitLeaves
// ---------------------------------------------------------------------------------------------

TEST(SplitLeaves, DisjointQuadsAreTwoLeaves) {
    Scene s;
    Material m;
    m.name = "leaf";
    m.transparency = 0.25f;
    s.materials.push_back(m);
    Primitive p;
    p.surface = SurfaceClass::Foliage;
    p.material = 0;
    appendQuad(p, {0, 0, 0});
    appendQuad(p, {5, 0, 0});
    s.primitives.push_back(p);
    splitLeaves(s);
    ASSERT_EQ(s.leaves.size(), 2u);
    EXPECT_EQ(s.leaves[0].firstTriangle, 0u);
    EXPECT_EQ(s.leaves[0].triangleCount, 2u);
    EXPECT_EQ(s.leaves[1].firstTriangle, 2u);
    EXPECT_EQ(s.leaves[1].triangleCount, 2u);
    EXPECT_EQ(s.leaves[0].transparency, 0.25f);
    EXPECT_EQ(s.primitives[0].leafIds, (std::vector<uint32_t>{1, 1, 1, 1, 2, 2, 2, 2}));
}

TEST(SplitLeaves, UvSeamWithDuplicatedPositionsIsOneLeaf) {
    // A quad whose two triangles share no vertex index, only positions (an exporter's uv seam).
    Scene s;
    Primitive p;
    p.surface = SurfaceClass::Foliage;
    p.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    p.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0.5f, 0}, {1, 1}, {0, 1}};
    p.indices = {0, 1, 2, 3, 4, 5};
    s.primitives.push_back(p);
    // plus an occluder and a second foliage primitive: ids are global and continue.
    Primitive wood;
    wood.surface = SurfaceClass::Occluder;
    appendQuad(wood, {0, 0, 3});
    s.primitives.push_back(wood);
    Primitive more;
    more.surface = SurfaceClass::Foliage;
    appendQuad(more, {0, 0, 7});
    s.primitives.push_back(more);
    splitLeaves(s);
    ASSERT_EQ(s.leaves.size(), 2u);
    EXPECT_EQ(s.leaves[0].primitive, 0u);
    EXPECT_EQ(s.leaves[0].triangleCount, 2u);
    EXPECT_EQ(s.leaves[1].primitive, 2u);
    EXPECT_EQ(s.primitives[0].leafIds, std::vector<uint32_t>(6, 1));
    EXPECT_TRUE(s.primitives[1].leafIds.empty());
    EXPECT_EQ(s.primitives[2].leafIds, std::vector<uint32_t>(4, 2));
}

TEST(SplitLeaves, ExplicitLeafIdAttribute) {
    // Four quads, all touching (one connected mesh), but the attribute says two leaves: 0 and 5.
    Scene s;
    Primitive p;
    p.surface = SurfaceClass::Foliage;
    appendQuad(p, {0, 0, 0});
    appendQuad(p, {1, 0, 0});
    appendQuad(p, {2, 0, 0});
    appendQuad(p, {3, 0, 0});
    p.leafIds = {5, 5, 5, 5, 0, 0, 0, 0, 5, 5, 5, 5, 0, 0, 0, 0};
    s.primitives.push_back(p);
    Scene connected = s;
    splitLeaves(connected, false);
    EXPECT_EQ(connected.leaves.size(), 1u) << "touching quads weld into one component";
    splitLeaves(s, true);
    ASSERT_EQ(s.leaves.size(), 2u);
    EXPECT_EQ(s.leaves[0].firstTriangle, 0u);
    EXPECT_EQ(s.leaves[0].triangleCount, 4u);
    EXPECT_EQ(s.leaves[1].firstTriangle, 2u);
    EXPECT_EQ(s.leaves[1].triangleCount, 4u);
    EXPECT_EQ(s.primitives[0].leafIds, (std::vector<uint32_t>{1, 1, 1, 1, 2, 2, 2, 2, 1, 1, 1, 1, 2, 2, 2, 2}));
}

// ---------------------------------------------------------------------------------------------
// classify, bounds, buildCanopyGeometry
// ---------------------------------------------------------------------------------------------

TEST(Classify, NamePatterns) {
    const ClassifyRules rules;
    EXPECT_EQ(classify("Leaves", "meshname.019_0", rules), SurfaceClass::Foliage);
    EXPECT_EQ(classify("Material.002", "Oak_LEAF_cards", rules), SurfaceClass::Foliage);
    EXPECT_EQ(classify("BarkMat", "tree", rules), SurfaceClass::Occluder);
    EXPECT_EQ(classify("", "Branch_03", rules), SurfaceClass::Occluder);
    EXPECT_EQ(classify("Grass", "Terrain", rules), SurfaceClass::Receiver);
    EXPECT_EQ(classify("", "", rules), SurfaceClass::Receiver);
    EXPECT_EQ(classify("twig_leaves", "", rules), SurfaceClass::Foliage) << "foliage patterns first";
    EXPECT_EQ(classify("bark", "leaves", rules), SurfaceClass::Occluder) << "the material name decides first";
    ClassifyRules custom;
    custom.foliage = {"Blatt"};
    custom.occluder = {"Stamm"};
    EXPECT_EQ(classify("GRUENES_BLATT", "x", custom), SurfaceClass::Foliage);
    EXPECT_EQ(classify("stamm", "x", custom), SurfaceClass::Occluder);
    EXPECT_EQ(classify("leaf", "x", custom), SurfaceClass::Receiver);
    EXPECT_STREQ(surfaceClassName(SurfaceClass::Foliage), "foliage");
    EXPECT_STREQ(surfaceClassName(SurfaceClass::Occluder), "occluder");
    EXPECT_STREQ(surfaceClassName(SurfaceClass::Receiver), "receiver");
}

TEST(SceneModel, BoundsAndBakedAmbient) {
    Scene s;
    glm::vec3 lo(9), hi(9);
    s.boundsAll(&lo, &hi);
    EXPECT_EQ(lo, glm::vec3(0));
    EXPECT_EQ(hi, glm::vec3(0));
    EXPECT_FALSE(s.hasBakedAmbient());
    Primitive p;
    p.surface = SurfaceClass::Foliage;
    appendQuad(p, {-1, 2, 3});
    s.primitives.push_back(p);
    Primitive g;
    g.surface = SurfaceClass::Receiver;
    appendQuad(g, {10, -4, 0});
    s.primitives.push_back(g);
    s.bounds(SurfaceClass::Foliage, &lo, &hi);
    EXPECT_EQ(lo, glm::vec3(-1, 2, 3));
    EXPECT_EQ(hi, glm::vec3(0, 3, 3));
    s.boundsAll(&lo, &hi);
    EXPECT_EQ(lo, glm::vec3(-1, -4, 0));
    EXPECT_EQ(hi, glm::vec3(11, 3, 3));
    EXPECT_FALSE(s.hasBakedAmbient());
    s.primitives[0].ambientFront.assign(4, glm::vec3(0.5f));
    EXPECT_FALSE(s.hasBakedAmbient());
    s.primitives[0].ambientBack.assign(4, glm::vec3(0.2f));
    EXPECT_TRUE(s.hasBakedAmbient());
}

TEST(CanopyGeometryTest, CountsAndPacking) {
    ProceduralTreeParams params;
    params.leafCount = 300;
    params.leafTransparency = 0.4f;
    const Scene s = makeProceduralTree(params);
    size_t foliageVerts = 0, woodVerts = 0, foliageIdx = 0, woodIdx = 0;
    for (const Primitive& p : s.primitives) {
        if (p.surface == SurfaceClass::Foliage) foliageVerts += p.positions.size(), foliageIdx += p.indices.size();
        if (p.surface == SurfaceClass::Occluder) woodVerts += p.positions.size(), woodIdx += p.indices.size();
    }
    const CanopyGeometry light = buildCanopyGeometry(s, false);
    EXPECT_EQ(light.positions.size(), 3 * foliageVerts);
    EXPECT_EQ(light.indices.size(), foliageIdx);
    EXPECT_EQ(light.leafCount, 300u);
    ASSERT_EQ(light.leafTransparency.size(), 300u);
    for (float a : light.leafTransparency) EXPECT_EQ(a, 0.4f);
    for (uint32_t id : light.leafIds) EXPECT_TRUE(id >= 1 && id <= 300);
    const GeometryDesc g = light.geometry();
    EXPECT_EQ(g.vertexCount, foliageVerts);
    EXPECT_EQ(g.indexCount, foliageIdx);
    EXPECT_EQ(g.leafCount, 300u);
    EXPECT_EQ(light.masks().alpha, nullptr);
    for (uint32_t layer : light.maskLayers) EXPECT_EQ(layer, kNoMask);

    const CanopyGeometry bake = buildCanopyGeometry(s, true);
    EXPECT_EQ(bake.positions.size(), 3 * (foliageVerts + woodVerts));
    EXPECT_EQ(bake.indices.size(), foliageIdx + woodIdx);
    size_t zeroIds = 0;
    for (uint32_t id : bake.leafIds) zeroIds += id == 0;
    EXPECT_EQ(zeroIds, woodVerts);
    ASSERT_EQ(bake.primitiveFirstVertex.size(), s.primitives.size());
    for (size_t i = 0; i < s.primitives.size(); ++i) {
        if (s.primitives[i].surface == SurfaceClass::Receiver) {
            EXPECT_EQ(bake.primitiveFirstVertex[i], kNoMask);
            continue;
        }
        // The packed position equals the primitive's own vertex.
        const uint32_t first = bake.primitiveFirstVertex[i];
        const glm::vec3 v = s.primitives[i].positions.back();
        const size_t at = 3 * (first + s.primitives[i].positions.size() - 1);
        EXPECT_EQ(bake.positions[at], v.x);
        EXPECT_EQ(bake.positions[at + 1], v.y);
        EXPECT_EQ(bake.positions[at + 2], v.z);
    }
    for (uint32_t idx : bake.indices) ASSERT_LT(idx, bake.positions.size() / 3);
}

TEST(CanopyGeometryTest, AlphaMaskResampled) {
    // A 2x2 texture with alpha (0, 255 / 255, 0) resampled to 4x4: the analytic bilinear values.
    Scene s;
    Texture t;
    t.width = 2;
    t.height = 2;
    t.rgba = {0, 0, 0, 0, 0, 0, 0, 255, 0, 0, 0, 255, 0, 0, 0, 0};
    s.textures.push_back(t);
    Material m;
    m.name = "leaf";
    m.alphaMode = AlphaMode::Mask;
    m.alphaCutoff = 0.3f;
    m.baseColorTexture = 0;
    m.transparency = 0.1f;
    s.materials.push_back(m);
    Material opaque = m;
    opaque.alphaMode = AlphaMode::Opaque;
    s.materials.push_back(opaque);
    Primitive p;
    p.surface = SurfaceClass::Foliage;
    p.material = 0;
    appendQuad(p, {0, 0, 0});
    p.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    s.primitives.push_back(p);
    p.material = 1;  // same texture but opaque: no mask
    s.primitives.push_back(p);
    splitLeaves(s);
    const CanopyGeometry cg = buildCanopyGeometry(s, false, 4);
    const AlphaMaskDesc md = cg.masks();
    ASSERT_NE(md.alpha, nullptr);
    EXPECT_EQ(md.width, 4u);
    EXPECT_EQ(md.height, 4u);
    EXPECT_EQ(md.layers, 1u);
    EXPECT_FLOAT_EQ(md.cutoff, 0.3f);
    // Row 0 of a 4x4 resample from a 2x2: source x = -0.25, 0.25, 0.75, 1.25 (clamped) -> weights.
    const uint8_t expectedRow0[4] = {0, 64, 191, 255};
    for (int x = 0; x < 4; ++x) EXPECT_NEAR(md.alpha[x], expectedRow0[x], 1) << x;
    const uint8_t expectedRow1[4] = {64, 96, 159, 191};  // y weight 0.25 towards row 1
    for (int x = 0; x < 4; ++x) EXPECT_NEAR(md.alpha[4 + x], expectedRow1[x], 1) << x;
    for (int v = 0; v < 4; ++v) EXPECT_EQ(cg.maskLayers[size_t(v)], 0u);
    for (int v = 4; v < 8; ++v) EXPECT_EQ(cg.maskLayers[size_t(v)], kNoMask);
    EXPECT_EQ(cg.leafCount, 2u);
    EXPECT_EQ(cg.leafTransparency[0], 0.1f);
}
