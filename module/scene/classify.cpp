// Foliage / occluder / receiver classification of a loaded scene: what the file says first
// (materials, alpha masks, extensions, the shape of the geometry), names as hints, user overrides
// above everything. The rules and their order are listed in canopy/scene.h and docs/assets.md.
#include <canopy/scene.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>

namespace canopy::scene {

namespace {

// Thresholds of the geometric rules, chosen on the assets in ctest/data and the made-up assets of
// ctest/test_gltf.cpp (docs/assets.md gives the measured values).
constexpr float kAlphaCutFoliage = 0.05f;        // fraction of the surface the alpha mask removes
constexpr size_t kCardsMinParts = 8;             // disconnected parts for "many cards"
constexpr size_t kCardsMaxPartTriangles = 64;    // median triangles per part
constexpr float kCardsMaxPartSize = 0.35f;       // median part diagonal / primitive diagonal (stylised cards are large)
constexpr float kCardsMinDepth = 0.1f;           // smallest / largest extent: cards fill a volume, tiles do not
constexpr float kCardsMinBoundary = 0.25f;       // open edges / edges: cards are open
constexpr float kClosedMaxBoundary = 0.30f;      // open edges / edges of a "closed" mesh
constexpr float kFlatMaxThickness = 0.05f;       // vertical extent / horizontal extent of a flat surface
constexpr float kBelowMargin = 0.05f;            // of the foliage height
constexpr float kTouchMargin = 0.01f;            // of the foliage bounds' diagonal
constexpr size_t kMaxAlphaSampledTriangles = 200000;

std::string lowercase(const std::string& s) {
    std::string out(s);
    for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

// The first pattern that is a substring of `name` (case-insensitive), or null.
const std::string* matchHint(const std::string& name, const std::vector<std::string>& patterns) {
    const std::string lower = lowercase(name);
    for (const std::string& p : patterns)
        if (!p.empty() && lower.find(lowercase(p)) != std::string::npos) return &p;
    return nullptr;
}

// "mesh / 0" -> "mesh" (loaders name primitives "<mesh> / <index>").
std::string meshNameOf(const Primitive& p) {
    const size_t at = p.name.rfind(" / ");
    return at == std::string::npos ? p.name : p.name.substr(0, at);
}

const Material* materialOf(const Scene& s, const Primitive& p) {
    return p.material >= 0 && size_t(p.material) < s.materials.size() ? &s.materials[size_t(p.material)] : nullptr;
}

struct Box {
    glm::vec3 lo{INFINITY}, hi{-INFINITY};
    bool empty() const { return !(lo.x <= hi.x); }
    void add(glm::vec3 p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    void add(const Box& b) {
        if (!b.empty()) add(b.lo), add(b.hi);
    }
    glm::vec3 extent() const { return empty() ? glm::vec3(0.f) : hi - lo; }
    float diagonal() const { return glm::length(extent()); }
    bool touches(const Box& b, float margin) const {
        return !empty() && !b.empty() && lo.x <= b.hi.x + margin && b.lo.x <= hi.x + margin && lo.y <= b.hi.y + margin &&
               b.lo.y <= hi.y + margin && lo.z <= b.hi.z + margin && b.lo.z <= hi.z + margin;
    }
};

Box boxOf(const Primitive& p) {
    Box b;
    for (const glm::vec3& v : p.positions) b.add(v);
    return b;
}

// Where a primitive stands in the world: its own box, or one box per instance of its set (the
// object box's corners through the transform: a little looser than the instance's vertices, at
// the cost of 8 points an instance instead of every vertex).
std::vector<Box> worldBoxesOf(const Scene& s, const Primitive& p) {
    const Box object = boxOf(p);
    if (p.instanceSet < 0 || size_t(p.instanceSet) >= s.instanceSets.size() || object.empty()) return {object};
    std::vector<Box> out;
    out.reserve(s.instanceSets[size_t(p.instanceSet)].transforms.size());
    for (const glm::mat4& m : s.instanceSets[size_t(p.instanceSet)].transforms) {
        Box b;
        for (int c = 0; c < 8; ++c)
            b.add(glm::vec3(m * glm::vec4(c & 1 ? object.hi.x : object.lo.x, c & 2 ? object.hi.y : object.lo.y,
                                          c & 4 ? object.hi.z : object.lo.z, 1.f)));
        out.push_back(b);
    }
    return out;
}

// World boxes sorted by their low x, so that a query visits only the boxes whose x range can
// overlap (a forest's occluders against its foliage would otherwise be instances squared).
struct BoxIndex {
    std::vector<Box> boxes;
    float widest = 0.f;  // largest x extent

    void finish() {
        std::sort(boxes.begin(), boxes.end(), [](const Box& a, const Box& b) { return a.lo.x < b.lo.x; });
        for (const Box& b : boxes) widest = std::max(widest, b.extent().x);
    }
    bool touches(const Box& q, float margin) const {
        if (q.empty()) return false;
        const float from = q.lo.x - margin - widest;
        auto it = std::lower_bound(boxes.begin(), boxes.end(), from, [](const Box& b, float x) { return b.lo.x < x; });
        for (; it != boxes.end() && it->lo.x <= q.hi.x + margin; ++it)
            if (q.touches(*it, margin)) return true;
        return false;
    }
};

// Shape of one primitive's triangles, on positions welded by exact equality (exporters split
// vertices on uv seams and normal creases).
struct Shape {
    size_t triangles = 0, parts = 0, medianPartTriangles = 0;
    float medianPartSize = 0.f, size = 0.f;
    float boundaryFraction = 0.f;  // edges used by one triangle / distinct edges
};

std::vector<uint32_t> weldedIds(const Primitive& p) {
    const uint32_t n = uint32_t(p.positions.size());
    std::vector<uint32_t> order(n), weld(n);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        const glm::vec3 &u = p.positions[a], &v = p.positions[b];
        if (u.x != v.x) return u.x < v.x;
        if (u.y != v.y) return u.y < v.y;
        return u.z < v.z;
    });
    for (uint32_t i = 0; i < n; ++i)
        weld[order[i]] = i > 0 && p.positions[order[i]] == p.positions[order[i - 1]] ? weld[order[i - 1]] : order[i];
    return weld;
}

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
}

Shape shapeOf(const Primitive& p) {
    Shape s;
    const uint32_t n = uint32_t(p.positions.size());
    s.triangles = p.indices.size() / 3;
    s.size = boxOf(p).diagonal();
    if (s.triangles == 0 || n == 0) return s;
    for (uint32_t i : p.indices)
        if (i >= n) return s;  // loaders validate; a hand-made scene with bad indices has no shape
    const std::vector<uint32_t> weld = weldedIds(p);
    std::vector<uint32_t> parent(n);
    std::iota(parent.begin(), parent.end(), 0u);
    std::vector<uint64_t> edges;
    edges.reserve(p.indices.size());
    for (size_t t = 0; t < s.triangles; ++t) {
        for (int k = 0; k < 3; ++k) {
            uint32_t a = weld[p.indices[3 * t + size_t(k)]], b = weld[p.indices[3 * t + size_t(k + 1) % 3]];
            if (a == b) continue;
            const uint32_t ra = findRoot(parent, a), rb = findRoot(parent, b);
            if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
            if (a > b) std::swap(a, b);
            edges.push_back((uint64_t(a) << 32) | b);
        }
    }
    std::sort(edges.begin(), edges.end());
    size_t distinct = 0, open = 0;
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        while (j < edges.size() && edges[j] == edges[i]) ++j;
        ++distinct;
        open += j - i == 1;
        i = j;
    }
    s.boundaryFraction = distinct ? float(open) / float(distinct) : 0.f;

    // Parts: triangle count and bounds per connected component (numbered by first appearance).
    std::vector<uint32_t> partOfRoot(n, UINT32_MAX);
    std::vector<size_t> triangles;
    std::vector<Box> boxes;
    for (size_t t = 0; t < s.triangles; ++t) {
        uint32_t& part = partOfRoot[findRoot(parent, weld[p.indices[3 * t]])];
        if (part == UINT32_MAX) {
            part = uint32_t(triangles.size());
            triangles.push_back(0);
            boxes.emplace_back();
        }
        triangles[part]++;
        for (int k = 0; k < 3; ++k) boxes[part].add(p.positions[p.indices[3 * t + size_t(k)]]);
    }
    s.parts = triangles.size();
    std::vector<float> sizes;
    sizes.reserve(boxes.size());
    for (const Box& b : boxes) sizes.push_back(b.diagonal());
    std::nth_element(triangles.begin(), triangles.begin() + long(triangles.size() / 2), triangles.end());
    std::nth_element(sizes.begin(), sizes.begin() + long(sizes.size() / 2), sizes.end());
    s.medianPartTriangles = triangles[triangles.size() / 2];
    s.medianPartSize = sizes[sizes.size() / 2];
    return s;
}

// Fraction of the primitive's area whose base-colour alpha falls below the cutoff (MASK) or 0.5
// (BLEND), sampled at four points per triangle (nearest texel, REPEAT); -1 when it cannot be told
// (opaque material, no decoded texture, no uvs).
float alphaCutFraction(const Scene& s, const Primitive& p) {
    const Material* m = materialOf(s, p);
    if (!m || m->alphaMode == AlphaMode::Opaque || m->baseColorTexture < 0 || size_t(m->baseColorTexture) >= s.textures.size())
        return -1.f;
    const Texture& tex = s.textures[size_t(m->baseColorTexture)];
    const std::vector<glm::vec2> uvs = baseColorTexcoords(s, p);
    if (tex.width == 0 || tex.height == 0 || tex.rgba.size() != size_t(tex.width) * tex.height * 4 || uvs.size() != p.positions.size())
        return -1.f;
    const float cutoff = (m->alphaMode == AlphaMode::Mask ? m->alphaCutoff : 0.5f) * 255.f;
    const glm::vec4 factorAlpha(m->baseColor.a);
    const auto alphaAt = [&](glm::vec2 uv) {
        const float fx = uv.x - std::floor(uv.x), fy = uv.y - std::floor(uv.y);
        if (!std::isfinite(fx) || !std::isfinite(fy)) return 255.f;
        const uint32_t x = std::min(uint32_t(fx * float(tex.width)), tex.width - 1);
        const uint32_t y = std::min(uint32_t(fy * float(tex.height)), tex.height - 1);
        return float(tex.rgba[(size_t(y) * tex.width + x) * 4 + 3]) * factorAlpha.a;
    };
    const size_t triangles = p.indices.size() / 3;
    const size_t step = std::max<size_t>(1, triangles / kMaxAlphaSampledTriangles);
    double total = 0, cut = 0;
    for (size_t t = 0; t < triangles; t += step) {
        const uint32_t i0 = p.indices[3 * t], i1 = p.indices[3 * t + 1], i2 = p.indices[3 * t + 2];
        if (i0 >= uvs.size() || i1 >= uvs.size() || i2 >= uvs.size()) continue;
        const double area = 0.5 * glm::length(glm::cross(p.positions[i1] - p.positions[i0], p.positions[i2] - p.positions[i0]));
        if (!(area > 0.0) || !std::isfinite(area)) continue;
        const glm::vec2 a = uvs[i0], b = uvs[i1], c = uvs[i2];
        const glm::vec2 samples[4] = {(a + b + c) / 3.f, (4.f * a + b + c) / 6.f, (a + 4.f * b + c) / 6.f, (a + b + 4.f * c) / 6.f};
        int below = 0;
        for (const glm::vec2& uv : samples) below += alphaAt(uv) < cutoff;
        total += area;
        cut += area * below / 4.0;
    }
    return total > 0 ? float(cut / total) : -1.f;
}

std::string percent(float f) {
    char b[16];
    std::snprintf(b, sizeof b, "%.0f%%", double(f) * 100.0);
    return b;
}

const char* alphaModeName(AlphaMode m) { return m == AlphaMode::Mask ? "MASK" : m == AlphaMode::Blend ? "BLEND" : "OPAQUE"; }

// Instances of one glTF primitive (or one procedural part) decided together.
struct Group {
    std::vector<size_t> members;  // indices into Scene::primitives, first = representative
    Box bounds;
    Shape shape;
    float alphaCut = -1.f;
    bool decided = false;
    SurfaceClass surface = SurfaceClass::Receiver;
    std::string reason;
};

std::vector<Group> groupsOf(const Scene& s) {
    std::map<std::pair<int, int>, size_t> byKey;
    std::vector<Group> groups;
    for (size_t i = 0; i < s.primitives.size(); ++i) {
        const Primitive& p = s.primitives[i];
        const std::pair<int, int> key = p.gltfMesh >= 0 ? std::make_pair(p.gltfMesh, p.gltfPrimitive) : std::make_pair(-1, -1 - int(i));
        auto [it, inserted] = byKey.try_emplace(key, groups.size());
        if (inserted) groups.emplace_back();
        groups[it->second].members.push_back(i);
    }
    return groups;
}

void decide(Group& g, SurfaceClass c, std::string reason) {
    g.decided = true;
    g.surface = c;
    g.reason = std::move(reason);
}

// Rules 1-4: overrides, recorded classes, foliage evidence, foliage name hints.
void decideFoliage(const Scene& s, const ClassifyRules& rules, Group& g) {
    const Primitive& p = s.primitives[g.members[0]];
    const Material* m = materialOf(s, p);
    const std::string materialName = m ? m->name : std::string();
    const std::string meshName = meshNameOf(p);
    for (const auto& [pattern, surface] : rules.overrides) {
        for (const std::string* name : {&meshName, &materialName})
            if (!pattern.empty() && lowercase(*name).find(lowercase(pattern)) != std::string::npos)
                return decide(g, surface, std::string("override --") + surfaceClassName(surface) + " " + pattern);
    }
    if (p.recordedClass >= 0 && p.recordedClass <= int(SurfaceClass::Receiver)) {
        // A file baked twice recorded "recorded in the file (...)" the second time: keep it as it is.
        const std::string& was = p.classReason;
        const char* prefix = "recorded in the file";
        return decide(g, SurfaceClass(p.recordedClass),
                      was.rfind(prefix, 0) == 0 ? was : prefix + (was.empty() ? std::string() : " (" + was + ")"));
    }
    if (m && m->hasTransmission) return decide(g, SurfaceClass::Foliage, "KHR_materials_diffuse_transmission");
    if (g.alphaCut >= kAlphaCutFoliage)
        return decide(g, SurfaceClass::Foliage,
                      std::string("alpha ") + alphaModeName(m->alphaMode) + ": the base-colour alpha cuts away " + percent(g.alphaCut) +
                          " of the surface");
    if (m && (m->hasSpecularTransmission || m->hasVolume))
        return decide(g, SurfaceClass::Foliage, m->hasSpecularTransmission ? "KHR_materials_transmission" : "KHR_materials_volume");
    const Shape& sh = g.shape;
    const glm::vec3 e = g.bounds.extent();
    const bool fillsVolume = std::min({e.x, e.y, e.z}) >= kCardsMinDepth * std::max({e.x, e.y, e.z});
    if (sh.parts >= kCardsMinParts && sh.medianPartTriangles <= kCardsMaxPartTriangles &&
        sh.medianPartSize <= kCardsMaxPartSize * sh.size && sh.boundaryFraction >= kCardsMinBoundary && fillsVolume)
        return decide(g, SurfaceClass::Foliage,
                      std::to_string(sh.parts) + " small disconnected open parts (cards, median " + std::to_string(sh.medianPartTriangles) +
                          " triangles)" + (m && m->doubleSided ? ", double-sided" : ""));
    if (const std::string* hint = matchHint(materialName, rules.foliage))
        return decide(g, SurfaceClass::Foliage, "name hint '" + *hint + "' in the material name");
    if (const std::string* hint = matchHint(meshName, rules.foliage))
        return decide(g, SurfaceClass::Foliage, "name hint '" + *hint + "' in the mesh name");
}

// Rules 5-8 for what is not foliage, given the foliage's instances' bounds.
void decideRest(const Scene& s, const ClassifyRules& rules, const BoxIndex& foliageBoxes, const std::vector<size_t>& foliagePrimitives,
                const Box& foliage, Group& g) {
    const Primitive& p = s.primitives[g.members[0]];
    const Material* m = materialOf(s, p);
    if (!foliage.empty()) {
        const glm::vec3 e = g.bounds.extent(), fe = foliage.extent();
        const float horizontal = std::max(e.x, e.z);
        const bool below = g.bounds.hi.y <= foliage.lo.y + kBelowMargin * fe.y;
        if (below && e.y <= kFlatMaxThickness * horizontal) return decide(g, SurfaceClass::Receiver, "flat surface below the foliage");
        if (e.x >= 2.f * fe.x && e.z >= 2.f * fe.z && g.bounds.hi.y <= foliage.lo.y + 0.5f * fe.y)
            return decide(g, SurfaceClass::Receiver, "surface much wider than the foliage, below it");
        const float margin = kTouchMargin * foliage.diagonal();
        bool touches = false;
        // Parts of one tree asset touch in every instance when they touch in its object space: a
        // forest's trunks are decided without a query per instance.
        for (size_t i = 0; i < g.members.size() && !touches; ++i)
            for (size_t f : foliagePrimitives) {
                const Primitive &q = s.primitives[f], &member = s.primitives[g.members[i]];
                touches = touches || (member.instanceSet >= 0 && q.instanceSet == member.instanceSet &&
                                      boxOf(member).touches(boxOf(q), kTouchMargin * boxOf(q).diagonal()));
            }
        for (size_t i = 0; i < g.members.size() && !touches; ++i)
            for (const Box& b : worldBoxesOf(s, s.primitives[g.members[i]])) touches = touches || foliageBoxes.touches(b, margin);
        const bool opaque = g.alphaCut < kAlphaCutFoliage;
        if (touches && opaque && g.shape.triangles > 0 && g.shape.boundaryFraction <= kClosedMaxBoundary)
            return decide(g, SurfaceClass::Occluder,
                          "opaque closed mesh touching the foliage (" + percent(g.shape.boundaryFraction) + " open edges)");
    }
    const std::string materialName = m ? m->name : std::string();
    const std::string meshName = meshNameOf(p);
    for (const auto& [names, surface] : {std::make_pair(&rules.occluder, SurfaceClass::Occluder), std::make_pair(&rules.receiver, SurfaceClass::Receiver)}) {
        if (const std::string* hint = matchHint(materialName, *names))
            return decide(g, surface, "name hint '" + *hint + "' in the material name");
        if (const std::string* hint = matchHint(meshName, *names)) return decide(g, surface, "name hint '" + *hint + "' in the mesh name");
    }
    decide(g, SurfaceClass::Receiver, foliage.empty() ? "no foliage to relate it to: receives shadows" : "unmatched: receives shadows");
}

}  // namespace

void ClassifyRules::addOverrides(const std::vector<std::string>& foliageNames, const std::vector<std::string>& occluderNames,
                                 const std::vector<std::string>& receiverNames) {
    for (const std::string& n : receiverNames) overrides.emplace_back(n, SurfaceClass::Receiver);
    for (const std::string& n : foliageNames) overrides.emplace_back(n, SurfaceClass::Foliage);
    for (const std::string& n : occluderNames) overrides.emplace_back(n, SurfaceClass::Occluder);
}

SurfaceClass classify(const std::string& materialName, const std::string& meshName, const ClassifyRules& rules) {
    // The material says what a surface looks like, so it is asked first; foliage patterns win over
    // occluder patterns within one name ("leaf_twig" is foliage).
    for (const std::string* name : {&materialName, &meshName}) {
        if (matchHint(*name, rules.foliage)) return SurfaceClass::Foliage;
        if (matchHint(*name, rules.occluder)) return SurfaceClass::Occluder;
    }
    return SurfaceClass::Receiver;
}

void classifyScene(Scene& scene, const ClassifyRules& rules) {
    std::vector<Group> groups = groupsOf(scene);
    for (Group& g : groups) {
        for (size_t i : g.members)
            for (const Box& b : worldBoxesOf(scene, scene.primitives[i])) g.bounds.add(b);
        g.shape = shapeOf(scene.primitives[g.members[0]]);
        g.alphaCut = alphaCutFraction(scene, scene.primitives[g.members[0]]);
        decideFoliage(scene, rules, g);
    }
    BoxIndex foliageBoxes;
    std::vector<size_t> foliagePrimitives;
    Box foliage;
    for (const Group& g : groups)
        if (g.decided && g.surface == SurfaceClass::Foliage)
            for (size_t i : g.members)
                for (const Box& b : worldBoxesOf(scene, scene.primitives[i])) {
                    foliageBoxes.boxes.push_back(b);
                    foliage.add(b);
                }
    for (const Group& g : groups)
        if (g.decided && g.surface == SurfaceClass::Foliage) foliagePrimitives.insert(foliagePrimitives.end(), g.members.begin(), g.members.end());
    foliageBoxes.finish();
    for (Group& g : groups)
        if (!g.decided) decideRest(scene, rules, foliageBoxes, foliagePrimitives, foliage, g);
    for (const Group& g : groups)
        for (size_t i : g.members) {
            scene.primitives[i].surface = g.surface;
            scene.primitives[i].classReason = g.reason;
        }
}

std::vector<ClassificationRow> classificationTable(const Scene& scene) {
    std::vector<ClassificationRow> rows;
    const bool procedural = scene.source.rfind("procedural", 0) == 0;
    for (const Group& g : groupsOf(scene)) {
        const Primitive& p = scene.primitives[g.members[0]];
        const Material* m = materialOf(scene, p);
        ClassificationRow row;
        row.mesh = p.name;
        row.material = m ? m->name : std::string();
        row.triangles = p.indices.size() / 3;
        row.instances = 0;
        for (size_t i : g.members) row.instances += scene.instanceCount(scene.primitives[i]);
        row.surface = p.surface;
        row.reason = !p.classReason.empty() ? p.classReason : procedural ? "part of the procedural tree" : "set by the scene's maker";
        rows.push_back(std::move(row));
    }
    return rows;
}

std::string formatClassificationTable(const Scene& scene, const std::string& prefix) {
    const std::vector<ClassificationRow> rows = classificationTable(scene);
    size_t meshWidth = 4, materialWidth = 8;
    for (const ClassificationRow& r : rows) {
        meshWidth = std::max(meshWidth, std::min<size_t>(r.mesh.size(), 40));
        materialWidth = std::max(materialWidth, std::min<size_t>(r.material.size(), 32));
    }
    std::string out;
    char line[512];
    std::snprintf(line, sizeof line, "%s%-*s  %-*s  %9s  %9s  %-8s  %s\n", prefix.c_str(), int(meshWidth), "mesh", int(materialWidth),
                  "material", "triangles", "instances", "class", "reason");
    out += line;
    for (const ClassificationRow& r : rows) {
        std::snprintf(line, sizeof line, "%s%-*.*s  %-*.*s  %9zu  %9zu  %-8s  ", prefix.c_str(), int(meshWidth), int(meshWidth),
                      r.mesh.c_str(), int(materialWidth), int(materialWidth), r.material.empty() ? "-" : r.material.c_str(), r.triangles,
                      r.instances, surfaceClassName(r.surface));
        out += line + r.reason + "\n";
    }
    return out;
}

std::string noFoliageMessage(const Scene& scene) {
    std::string seen;
    const std::vector<Group> groups = groupsOf(scene);
    size_t listed = 0;
    std::map<std::string, size_t> materialUse;
    for (const Group& g : groups)
        if (const Material* m = materialOf(scene, scene.primitives[g.members[0]])) materialUse[m->name]++;
    // The most card-like part is the best guess for the flag to suggest.
    const Group* best = nullptr;
    size_t bestParts = 0;
    for (const Group& g : groups) {
        const Primitive& p = scene.primitives[g.members[0]];
        const Material* m = materialOf(scene, p);
        if (listed < 16) {
            seen += std::string(listed ? ", " : "") + "mesh '" + meshNameOf(p) + "'" +
                    (m && !m->name.empty() ? " (material '" + m->name + "')" : std::string());
        }
        ++listed;
        const size_t parts = shapeOf(p).parts;
        if (!best || parts > bestParts) best = &g, bestParts = parts;
    }
    if (listed > 16) seen += ", and " + std::to_string(listed - 16) + " more";
    std::string msg = "the scene has no foliage: nothing in it has an alpha mask that cuts its surface, "
                      "KHR_materials_diffuse_transmission, many small disconnected cards or a leaf-like name";
    msg += listed ? "; it has " + seen : "; it has no triangles";
    if (best) {
        const Primitive& p = scene.primitives[best->members[0]];
        const Material* m = materialOf(scene, p);
        // A material name used by that part only picks exactly it; else the mesh name.
        const std::string name = m && !m->name.empty() && materialUse[m->name] == 1 ? m->name : meshNameOf(p);
        msg += ". If one of them is the foliage, name it: --foliage NAME (a mesh or material name, e.g. --foliage " + name + ")";
    }
    return msg;
}

}  // namespace canopy::scene
