// The embedded default scene: a deterministic procedural tree (trunk, branches, leaf quads in an
// ellipsoidal crown, optional ground). Same seed -> same bytes on every platform: the random
// numbers come from a PCG32 written here, never from std:: distributions (whose output differs
// between standard libraries), and only float arithmetic with a fixed order is used.
#include <canopy/scene.h>

#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace canopy::scene {

namespace {

// PCG32 (O'Neill): small state, good statistics, identical output everywhere.
class Pcg32 {
public:
    explicit Pcg32(uint64_t seed, uint64_t stream = 0x9E3779B97F4A7C15ull) : inc_((stream << 1u) | 1u) {
        next();
        state_ += seed;
        next();
    }
    uint32_t next() {
        const uint64_t old = state_;
        state_ = old * 6364136223846793005ull + inc_;
        const uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        const uint32_t rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }
    // Uniform in [0, 1): the top 24 bits, exactly representable in a float.
    float uniform() { return float(next() >> 8) * (1.0f / 16777216.0f); }
    float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
    uint32_t below(uint32_t n) { return uint32_t((uint64_t(next()) * n) >> 32); }
    // Uniform in the unit ball, by rejection (expected 1.9 tries).
    glm::vec3 inBall() {
        for (;;) {
            const glm::vec3 p(uniform(-1.f, 1.f), uniform(-1.f, 1.f), uniform(-1.f, 1.f));
            if (glm::dot(p, p) <= 1.f) return p;
        }
    }
    glm::vec3 unitVector() {
        for (;;) {
            const glm::vec3 p = inBall();
            const float len2 = glm::dot(p, p);
            if (len2 > 1e-4f) return p / std::sqrt(len2);
        }
    }

private:
    uint64_t state_ = 0;
    uint64_t inc_;
};

// Crown: an ellipsoid, documented in scene.h (ProceduralTreeParams).
struct Crown {
    glm::vec3 center;
    glm::vec3 radii;
    bool contains(const glm::vec3& p) const {
        const glm::vec3 q = (p - center) / radii;
        return glm::dot(q, q) <= 1.f;
    }
    // Distance along the ray from `origin` (inside) in unit direction `dir` to the surface.
    float exitDistance(const glm::vec3& origin, const glm::vec3& dir) const {
        const glm::vec3 o = (origin - center) / radii, d = dir / radii;
        const float a = glm::dot(d, d), b = glm::dot(o, d), c = glm::dot(o, o) - 1.f;
        const float disc = std::max(b * b - a * c, 0.f);
        return std::max((-b + std::sqrt(disc)) / a, 0.f);
    }
};

// An orthonormal frame (u, v, w) with u x v = w.
void frameAround(const glm::vec3& w, glm::vec3* u, glm::vec3* v) {
    const glm::vec3 helper = std::fabs(w.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    *u = glm::normalize(glm::cross(helper, w));
    *v = glm::cross(w, *u);
}

// A closed tapered cylinder from a (radius ra) to b (radius rb), outward-facing CCW triangles.
void appendCylinder(Primitive& prim, const glm::vec3& a, const glm::vec3& b, float ra, float rb, uint32_t segments) {
    const glm::vec3 axis = b - a;
    const float length = glm::length(axis);
    if (length <= 0.f) return;
    const glm::vec3 w = axis / length;
    glm::vec3 u, v;
    frameAround(w, &u, &v);
    const float slope = (ra - rb) / length;  // the side normal leans along the axis by the taper

    // Side: two rings of segments + 1 vertices (the seam is duplicated for the uv wrap).
    const uint32_t side = uint32_t(prim.positions.size());
    for (uint32_t ring = 0; ring < 2; ++ring) {
        const glm::vec3 c = ring == 0 ? a : b;
        const float r = ring == 0 ? ra : rb;
        for (uint32_t i = 0; i <= segments; ++i) {
            const float t = glm::two_pi<float>() * float(i) / float(segments);
            const glm::vec3 radial = std::cos(t) * u + std::sin(t) * v;
            prim.positions.push_back(c + r * radial);
            prim.normals.push_back(glm::normalize(radial + slope * w));
            prim.texcoords.emplace_back(float(i) / float(segments), float(ring));
        }
    }
    for (uint32_t i = 0; i < segments; ++i) {
        const uint32_t b0 = side + i, b1 = side + i + 1, t0 = side + segments + 1 + i, t1 = t0 + 1;
        prim.indices.insert(prim.indices.end(), {b0, b1, t1, b0, t1, t0});
    }
    // Caps: a centre vertex and a ring each, with the cap normal.
    for (uint32_t cap = 0; cap < 2; ++cap) {
        const glm::vec3 c = cap == 0 ? a : b;
        const float r = cap == 0 ? ra : rb;
        const glm::vec3 n = cap == 0 ? -w : w;
        const uint32_t centre = uint32_t(prim.positions.size());
        prim.positions.push_back(c);
        prim.normals.push_back(n);
        prim.texcoords.emplace_back(0.5f, 0.5f);
        for (uint32_t i = 0; i < segments; ++i) {
            const float t = glm::two_pi<float>() * float(i) / float(segments);
            const float cs = std::cos(t), sn = std::sin(t);
            prim.positions.push_back(c + r * (cs * u + sn * v));
            prim.normals.push_back(n);
            prim.texcoords.emplace_back(0.5f + 0.5f * cs, 0.5f + 0.5f * sn);
        }
        for (uint32_t i = 0; i < segments; ++i) {
            const uint32_t p0 = centre + 1 + i, p1 = centre + 1 + (i + 1) % segments;
            if (cap == 0)
                prim.indices.insert(prim.indices.end(), {centre, p1, p0});
            else
                prim.indices.insert(prim.indices.end(), {centre, p0, p1});
        }
    }
}

struct Branch {
    glm::vec3 start, end;
};

}  // namespace

Scene makeProceduralTree(const ProceduralTreeParams& inParams) {
    ProceduralTreeParams params = inParams;
    // Sanitise: the generator never produces NaN or degenerate geometry from odd parameters.
    auto finitePositive = [](float x, float fallback) { return std::isfinite(x) && x > 0.f ? x : fallback; };
    params.height = finitePositive(params.height, 6.f);
    params.crownRadius = finitePositive(params.crownRadius, 2.2f);
    params.crownHalfHeight = finitePositive(params.crownHalfHeight, 0.35f * params.height);
    params.leafSize = finitePositive(params.leafSize, 0.18f);
    params.groundHalfSize = finitePositive(params.groundHalfSize, 8.f);
    if (!std::isfinite(params.leafTransparency)) params.leafTransparency = 0.3f;
    params.leafTransparency = std::clamp(params.leafTransparency, 0.f, 1.f);
    params.leafCount = std::max(params.leafCount, 1u);

    Scene scene;
    char source[96];
    std::snprintf(source, sizeof source, "procedural(seed=%u,leaves=%u)", params.seed, params.leafCount);
    scene.source = source;

    Material bark;
    bark.name = "bark";
    bark.baseColor = glm::vec4(0.30f, 0.22f, 0.15f, 1.f);
    Material leaf;
    leaf.name = "leaf";
    leaf.baseColor = glm::vec4(0.25f, 0.50f, 0.15f, 1.f);
    leaf.alphaMode = AlphaMode::Opaque;
    leaf.doubleSided = true;
    leaf.transparency = params.leafTransparency;
    Material groundMaterial;
    groundMaterial.name = "ground";
    groundMaterial.baseColor = glm::vec4(0.35f, 0.33f, 0.28f, 1.f);
    scene.materials = {bark, leaf, groundMaterial};

    const float h = params.height;
    const Crown crown{glm::vec3(0.f, 0.65f * h, 0.f), glm::vec3(params.crownRadius, params.crownHalfHeight, params.crownRadius)};
    Pcg32 rng(params.seed);

    // ---- trunk and branches (occluders) ----
    Primitive wood;
    wood.name = "trunk";
    wood.surface = SurfaceClass::Occluder;
    wood.material = 0;
    const float trunkRadius = 0.035f * h;
    const float trunkTop = 0.85f * h;
    appendCylinder(wood, glm::vec3(0.f), glm::vec3(0.f, trunkTop, 0.f), trunkRadius, 0.3f * trunkRadius, 12);

    std::vector<Branch> branches;
    const float crownBottom = crown.center.y - crown.radii.y;
    for (uint32_t i = 0; i < params.branchCount; ++i) {
        // Golden-angle azimuths with jitter spread the branches evenly around the trunk.
        const float azimuth = 2.39996323f * float(i) + rng.uniform(-0.3f, 0.3f);
        const float along = (float(i) + rng.uniform(0.2f, 0.8f)) / float(params.branchCount);
        const float y = crownBottom + 0.05f * h + along * (trunkTop - crownBottom - 0.1f * h);
        const float elevation = rng.uniform(0.35f, 0.9f);  // radians above horizontal
        const glm::vec3 dir(std::cos(elevation) * std::cos(azimuth), std::sin(elevation),
                            std::cos(elevation) * std::sin(azimuth));
        const glm::vec3 start(0.f, y, 0.f);
        const float length = 0.8f * crown.exitDistance(start, dir);
        const glm::vec3 end = start + length * dir;
        branches.push_back({start, end});
        const float rootRadius = trunkRadius * 0.45f * (1.f - 0.5f * (y / trunkTop));
        appendCylinder(wood, start, end, rootRadius, 0.25f * rootRadius, 8);
    }
    scene.primitives.push_back(std::move(wood));

    // ---- leaves (foliage): 4 unique vertices and 2 triangles each ----
    Primitive foliage;
    foliage.name = "leaves";
    foliage.surface = SurfaceClass::Foliage;
    foliage.material = 1;
    const size_t leafCount = params.leafCount;
    foliage.positions.reserve(4 * leafCount);
    foliage.normals.reserve(4 * leafCount);
    foliage.texcoords.reserve(4 * leafCount);
    foliage.leafIds.reserve(4 * leafCount);
    foliage.indices.reserve(6 * leafCount);
    scene.leaves.reserve(leafCount);
    const uint32_t foliageIndex = uint32_t(scene.primitives.size());
    const float half = 0.5f * params.leafSize;
    const float clusterRadius = 0.45f * params.crownRadius;
    for (uint32_t l = 0; l < params.leafCount; ++l) {
        // Three in four leaves cluster around the outer part of a branch; the rest fill the crown.
        glm::vec3 centre;
        bool placed = false;
        if (!branches.empty() && rng.below(4) != 0) {
            const Branch& b = branches[rng.below(uint32_t(branches.size()))];
            for (int attempt = 0; attempt < 8 && !placed; ++attempt) {
                centre = b.start + rng.uniform(0.35f, 1.f) * (b.end - b.start) + clusterRadius * rng.inBall();
                placed = crown.contains(centre);
            }
        }
        if (!placed) centre = crown.center + crown.radii * rng.inBall();

        // Orientation: random, biased outwards from the crown centre and upwards (leaves face the sky).
        const glm::vec3 outward = (centre - crown.center) / crown.radii;
        glm::vec3 normal = rng.unitVector() + 0.8f * outward + glm::vec3(0.f, 0.6f, 0.f);
        const float len = glm::length(normal);
        normal = len > 1e-4f ? normal / len : glm::vec3(0.f, 1.f, 0.f);
        glm::vec3 u, v;
        frameAround(normal, &u, &v);
        const float spin = rng.uniform(0.f, glm::two_pi<float>());
        const glm::vec3 du = half * (std::cos(spin) * u + std::sin(spin) * v);
        const glm::vec3 dv = glm::cross(normal, du);  // du x dv = half^2 * normal -> CCW seen from the front

        const uint32_t base = uint32_t(foliage.positions.size());
        foliage.positions.insert(foliage.positions.end(), {centre - du - dv, centre + du - dv, centre + du + dv, centre - du + dv});
        foliage.normals.insert(foliage.normals.end(), 4, normal);
        foliage.texcoords.insert(foliage.texcoords.end(), {{0.f, 1.f}, {1.f, 1.f}, {1.f, 0.f}, {0.f, 0.f}});
        foliage.leafIds.insert(foliage.leafIds.end(), 4, l + 1);
        foliage.indices.insert(foliage.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
        scene.leaves.push_back(Leaf{foliageIndex, 2 * l, 2, params.leafTransparency});
    }
    scene.primitives.push_back(std::move(foliage));

    // ---- ground (receiver) ----
    if (params.ground) {
        Primitive ground;
        ground.name = "ground";
        ground.surface = SurfaceClass::Receiver;
        ground.material = 2;
        const float g = params.groundHalfSize;
        ground.positions = {{-g, 0.f, -g}, {-g, 0.f, g}, {g, 0.f, g}, {g, 0.f, -g}};
        ground.normals.assign(4, glm::vec3(0.f, 1.f, 0.f));
        ground.texcoords = {{0.f, 0.f}, {0.f, 1.f}, {1.f, 1.f}, {1.f, 0.f}};
        ground.indices = {0, 1, 2, 0, 2, 3};
        scene.primitives.push_back(std::move(ground));
    }
    return scene;
}

}  // namespace canopy::scene
