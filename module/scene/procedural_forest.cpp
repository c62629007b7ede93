// The embedded forest (`canopy render --forest K`): a few procedural tree assets, each an instance
// set, placed on a jittered grid with their own yaw and scale, on one ground.
#include <canopy/scene.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace canopy::scene {

namespace {

// SplitMix64: a fixed sequence on every platform.
struct Random {
    uint64_t state;
    double uniform() {
        uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return double((z ^ (z >> 31)) >> 11) * (1.0 / 9007199254740992.0);
    }
};

// The K cells of a square grid nearest its centre (ties in row-major order): a round forest.
std::vector<glm::ivec2> nearestCells(uint32_t count) {
    const int half = int(std::ceil(std::sqrt(double(count)) * 0.5)) + 1;
    std::vector<glm::ivec2> cells;
    for (int z = -half; z <= half; ++z)
        for (int x = -half; x <= half; ++x) cells.emplace_back(x, z);
    std::stable_sort(cells.begin(), cells.end(), [](const glm::ivec2& a, const glm::ivec2& b) {
        return a.x * a.x + a.y * a.y < b.x * b.x + b.y * b.y;
    });
    cells.resize(std::min<size_t>(count, cells.size()));
    return cells;
}

// Asset a: the first tree's parameters with its own seed, a leaf count and height varied around them.
ProceduralTreeParams assetParams(const ProceduralForestParams& f, uint32_t a) {
    static const float kLeafFactor[3] = {1.f, 0.8f, 1.2f}, kHeightFactor[3] = {1.f, 0.9f, 1.1f};
    ProceduralTreeParams p = f.tree;
    p.seed = f.seed + a;
    p.leafCount = std::max(1u, uint32_t(std::lround(double(p.leafCount) * kLeafFactor[a % 3])));
    p.height *= kHeightFactor[a % 3];
    p.ground = false;
    return p;
}

// Appends the asset's trunk and leaves as instance set `set`, leaf ids after the scene's.
void appendAsset(Scene& forest, const Scene& tree, int set) {
    const uint32_t firstLeaf = uint32_t(forest.leaves.size());
    for (const Primitive& source : tree.primitives) {
        Primitive p = source;
        p.instanceSet = set;
        p.name = source.name + " (tree " + std::to_string(set) + ")";
        const uint32_t index = uint32_t(forest.primitives.size());
        for (uint32_t& id : p.leafIds)
            if (id) id += firstLeaf;
        forest.primitives.push_back(std::move(p));
        for (const Leaf& leaf : tree.leaves)
            if (&tree.primitives[leaf.primitive] == &source) {
                Leaf l = leaf;
                l.primitive = index;
                forest.leaves.push_back(l);
            }
    }
}

Primitive groundUnder(float halfSize) {
    Primitive g;
    g.name = "ground";
    g.surface = SurfaceClass::Receiver;
    g.material = 2;
    const float h = halfSize;
    g.positions = {{-h, 0.f, h}, {h, 0.f, h}, {h, 0.f, -h}, {-h, 0.f, -h}};
    g.normals.assign(4, glm::vec3(0.f, 1.f, 0.f));
    g.texcoords = {{0.f, 0.f}, {1.f, 0.f}, {1.f, 1.f}, {0.f, 1.f}};
    g.indices = {0, 1, 2, 0, 2, 3};
    return g;
}

}  // namespace

Scene makeProceduralForest(const ProceduralForestParams& in) {
    ProceduralForestParams f = in;
    f.treeCount = std::max(f.treeCount, 1u);
    f.assets = std::clamp(f.assets, 1u, f.treeCount);
    f.spacing = std::isfinite(f.spacing) && f.spacing > 0.f ? f.spacing : 6.f;
    f.jitter = std::isfinite(f.jitter) ? std::clamp(f.jitter, 0.f, 0.5f) : 0.3f;
    if (!(f.minScale > 0.f) || !(f.maxScale >= f.minScale) || !std::isfinite(f.maxScale)) f.minScale = f.maxScale = 1.f;

    Scene forest;
    char source[160];
    std::snprintf(source, sizeof source, "procedural-forest(trees=%u,assets=%u,spacing=%g,seed=%u,leaves=%u)", f.treeCount,
                  f.assets, double(f.spacing), f.seed, f.tree.leafCount);
    forest.source = source;
    for (uint32_t a = 0; a < f.assets; ++a) {
        const Scene tree = makeProceduralTree(assetParams(f, a));
        if (a == 0) forest.materials = tree.materials;  // bark, leaf, ground: the same for every asset
        forest.instanceSets.push_back({"tree " + std::to_string(a), {}});
        appendAsset(forest, tree, int(a));
    }
    Random rng{uint64_t(f.seed) * 0x2545F4914F6CDD1Dull + 7};
    float reach = 0.f;
    uint32_t placed = 0;
    for (const glm::ivec2& cell : nearestCells(f.treeCount)) {
        const double jx = (rng.uniform() * 2.0 - 1.0) * f.jitter, jz = (rng.uniform() * 2.0 - 1.0) * f.jitter;
        const glm::vec3 at(float((cell.x + jx) * f.spacing), 0.f, float((cell.y + jz) * f.spacing));
        const float yaw = float(rng.uniform() * 6.283185307179586);
        const float scale = f.minScale + float(rng.uniform()) * (f.maxScale - f.minScale);
        // The first trees take one asset each (every asset is drawn), then the assets are drawn at random.
        const uint32_t pick = std::min(uint32_t(rng.uniform() * f.assets), f.assets - 1);
        const uint32_t asset = placed < f.assets ? placed : pick;
        ++placed;
        const glm::mat4 m = glm::scale(glm::rotate(glm::translate(glm::mat4(1.f), at), yaw, glm::vec3(0.f, 1.f, 0.f)), glm::vec3(scale));
        forest.instanceSets[asset].transforms.push_back(m);
        reach = std::max({reach, std::abs(at.x), std::abs(at.z)});
    }
    if (f.ground) forest.primitives.push_back(groundUnder(reach + f.spacing + f.tree.crownRadius * f.maxScale));
    return forest;
}

}  // namespace canopy::scene
