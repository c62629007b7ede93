// CPU scene model helpers: leaf splitting, bounds, texture transforms, tangents, and the packing of a
// scene into the flat arrays Canopy's GeometryDesc / AlphaMaskDesc point into (classification:
// classify.cpp).
#include <canopy/scene.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace canopy::scene {

const char* surfaceClassName(SurfaceClass c) {
    switch (c) {
    case SurfaceClass::Foliage: return "foliage";
    case SurfaceClass::Occluder: return "occluder";
    case SurfaceClass::Receiver: return "receiver";
    }
    return "unknown";
}

bool Scene::hasReceivers() const {
    return std::any_of(primitives.begin(), primitives.end(),
                       [](const Primitive& p) { return p.surface == SurfaceClass::Receiver && !p.indices.empty(); });
}

bool Scene::hasBakedAmbient() const {
    bool anyFoliage = false;
    for (const Primitive& p : primitives) {
        if (p.surface != SurfaceClass::Foliage) continue;
        anyFoliage = true;
        if (p.ambientFront.size() != p.positions.size() || p.ambientBack.size() != p.positions.size()) return false;
    }
    return anyFoliage;
}

namespace {

// Empty sets give lo = hi = 0 so callers never meet infinities.
void boundsOf(const Scene& scene, const SurfaceClass* only, glm::vec3* lo, glm::vec3* hi) {
    glm::vec3 mn(INFINITY), mx(-INFINITY);
    bool any = false;
    for (const Primitive& p : scene.primitives) {
        if (only && p.surface != *only) continue;
        glm::vec3 plo(INFINITY), phi(-INFINITY);
        for (const glm::vec3& v : p.positions) {
            plo = glm::min(plo, v);
            phi = glm::max(phi, v);
        }
        if (p.positions.empty()) continue;
        any = true;
        if (p.instanceSet < 0 || size_t(p.instanceSet) >= scene.instanceSets.size()) {
            mn = glm::min(mn, plo);
            mx = glm::max(mx, phi);
            continue;
        }
        // Instanced: the object box's corners through every transform (a box that holds the instances).
        for (const glm::mat4& m : scene.instanceSets[size_t(p.instanceSet)].transforms)
            for (int c = 0; c < 8; ++c) {
                const glm::vec3 corner(c & 1 ? phi.x : plo.x, c & 2 ? phi.y : plo.y, c & 4 ? phi.z : plo.z);
                const glm::vec3 w(m * glm::vec4(corner, 1.f));
                mn = glm::min(mn, w);
                mx = glm::max(mx, w);
            }
    }
    if (!any) mn = mx = glm::vec3(0.f);
    if (lo) *lo = mn;
    if (hi) *hi = mx;
}

struct UnionFind {
    std::vector<uint32_t> parent;
    explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
    uint32_t find(uint32_t x) {
        while (parent[x] != x) {
            parent[x] = parent[parent[x]];  // path halving keeps the trees flat
            x = parent[x];
        }
        return x;
    }
    void unite(uint32_t a, uint32_t b) {
        a = find(a);
        b = find(b);
        if (a == b) return;
        if (a < b) std::swap(a, b);
        parent[a] = b;  // the smaller index becomes the root: deterministic
    }
};

float materialTransparency(const Scene& scene, int material, float fallback) {
    if (material >= 0 && size_t(material) < scene.materials.size()) {
        const float t = scene.materials[size_t(material)].transparency;
        if (std::isfinite(t)) return std::clamp(t, 0.f, 1.f);
    }
    return fallback;
}

}  // namespace

void Scene::bounds(SurfaceClass surface, glm::vec3* lo, glm::vec3* hi) const { boundsOf(*this, &surface, lo, hi); }
void Scene::boundsAll(glm::vec3* lo, glm::vec3* hi) const { boundsOf(*this, nullptr, lo, hi); }

glm::mat3 TextureTransform::matrix() const {
    // KHR_texture_transform: T * R * S with R = [cos sin; -sin cos] (rotation in the extension's sense).
    const float c = std::cos(rotation), s = std::sin(rotation);
    glm::mat3 t(1.f), r(1.f), sc(1.f);
    t[2] = glm::vec3(offset, 1.f);
    r[0] = glm::vec3(c, -s, 0.f);
    r[1] = glm::vec3(s, c, 0.f);
    sc[0][0] = scale.x;
    sc[1][1] = scale.y;
    return t * r * sc;
}

std::vector<glm::vec2> baseColorTexcoords(const Scene& scene, const Primitive& p) {
    const Material* m = p.material >= 0 && size_t(p.material) < scene.materials.size() ? &scene.materials[size_t(p.material)] : nullptr;
    const std::vector<glm::vec2>& uvs = m && m->baseColorTexCoord == 1 ? p.texcoords1 : p.texcoords;
    if (uvs.size() != p.positions.size()) return {};
    if (!m || !m->baseColorTransform.present) return uvs;
    const glm::mat3 transform = m->baseColorTransform.matrix();
    std::vector<glm::vec2> out(uvs.size());
    for (size_t v = 0; v < uvs.size(); ++v) out[v] = glm::vec2(transform * glm::vec3(uvs[v], 1.f));
    return out;
}

void generateTangents(Primitive& p, int texCoord) {
    const std::vector<glm::vec2>& uvs = texCoord == 1 ? p.texcoords1 : p.texcoords;
    const size_t n = p.positions.size();
    p.tangents.clear();
    p.tangentsGenerated = false;
    if (n == 0 || uvs.size() != n || p.normals.size() != n) return;
    std::vector<glm::dvec3> tan(n, glm::dvec3(0.0)), bitan(n, glm::dvec3(0.0));
    for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
        const uint32_t i[3] = {p.indices[t], p.indices[t + 1], p.indices[t + 2]};
        if (i[0] >= n || i[1] >= n || i[2] >= n) continue;
        const glm::dvec3 e1 = glm::dvec3(p.positions[i[1]]) - glm::dvec3(p.positions[i[0]]);
        const glm::dvec3 e2 = glm::dvec3(p.positions[i[2]]) - glm::dvec3(p.positions[i[0]]);
        const glm::dvec2 d1 = glm::dvec2(uvs[i[1]]) - glm::dvec2(uvs[i[0]]), d2 = glm::dvec2(uvs[i[2]]) - glm::dvec2(uvs[i[0]]);
        const double det = d1.x * d2.y - d2.x * d1.y;
        if (!(std::fabs(det) > 1e-20) || !std::isfinite(det)) continue;
        // Area-weighted: the un-normalised derivatives carry the triangle's size.
        const glm::dvec3 sdir = (e1 * d2.y - e2 * d1.y) / det, tdir = (e2 * d1.x - e1 * d2.x) / det;
        const double area = 0.5 * glm::length(glm::cross(e1, e2));
        const double ls = glm::length(sdir), lt = glm::length(tdir);
        for (uint32_t v : i) {
            if (ls > 0 && std::isfinite(ls)) tan[v] += area * sdir / ls;
            if (lt > 0 && std::isfinite(lt)) bitan[v] += area * tdir / lt;
        }
    }
    p.tangents.resize(n);
    for (size_t v = 0; v < n; ++v) {
        const glm::dvec3 nrm(p.normals[v]);
        glm::dvec3 t = tan[v] - nrm * glm::dot(nrm, tan[v]);
        double len = glm::length(t);
        if (!(len > 1e-12) || !std::isfinite(len)) {
            // No uv gradient here: any unit vector perpendicular to the normal.
            t = std::fabs(nrm.x) < 0.9 ? glm::cross(nrm, glm::dvec3(1, 0, 0)) : glm::cross(nrm, glm::dvec3(0, 1, 0));
            len = glm::length(t);
            if (!(len > 1e-12)) t = glm::dvec3(1, 0, 0), len = 1;
        }
        t /= len;
        const double w = glm::dot(glm::cross(nrm, t), bitan[v]) < 0.0 ? -1.0 : 1.0;
        p.tangents[v] = glm::vec4(glm::vec3(t), float(w));
    }
    p.tangentsGenerated = true;
}

void splitLeaves(Scene& scene, bool primitivesHaveLeafIdAttribute) {
    scene.leaves.clear();
    for (uint32_t pi = 0; pi < scene.primitives.size(); ++pi) {
        Primitive& prim = scene.primitives[pi];
        if (prim.surface != SurfaceClass::Foliage) {
            prim.leafIds.clear();
            continue;
        }
        const uint32_t vertexCount = uint32_t(prim.positions.size());
        const uint32_t triangleCount = uint32_t(prim.indices.size() / 3);
        const float transparency = materialTransparency(scene, prim.material, 0.3f);
        bool indicesValid = true;
        for (uint32_t idx : prim.indices) indicesValid = indicesValid && idx < vertexCount;
        if (!indicesValid) {  // loaders validate; a hand-made scene with bad indices gets no leaves
            prim.leafIds.assign(vertexCount, 0);
            continue;
        }

        // Per triangle: a key naming its leaf (explicit id value, or the union-find root).
        std::vector<uint32_t> triangleKey(triangleCount);
        const bool useAttribute = primitivesHaveLeafIdAttribute && prim.leafIds.size() == vertexCount;
        if (useAttribute) {
            for (uint32_t t = 0; t < triangleCount; ++t) triangleKey[t] = prim.leafIds[prim.indices[3 * t]];
        } else {
            UnionFind uf(vertexCount);
            for (uint32_t t = 0; t < triangleCount; ++t) {
                uf.unite(prim.indices[3 * t], prim.indices[3 * t + 1]);
                uf.unite(prim.indices[3 * t], prim.indices[3 * t + 2]);
            }
            // Weld identical positions: exporters split vertices on uv seams and normal creases.
            std::vector<uint32_t> order(vertexCount);
            std::iota(order.begin(), order.end(), 0u);
            auto less = [&](uint32_t a, uint32_t b) {
                const glm::vec3 &p = prim.positions[a], &q = prim.positions[b];
                if (p.x != q.x) return p.x < q.x;
                if (p.y != q.y) return p.y < q.y;
                return p.z < q.z;
            };
            std::sort(order.begin(), order.end(), less);
            for (uint32_t i = 1; i < vertexCount; ++i)
                if (prim.positions[order[i]] == prim.positions[order[i - 1]]) uf.unite(order[i], order[i - 1]);
            for (uint32_t t = 0; t < triangleCount; ++t) triangleKey[t] = uf.find(prim.indices[3 * t]);
        }

        // Number the leaves in the order of their lowest triangle (deterministic, file order).
        std::unordered_map<uint32_t, uint32_t> keyToLeaf;
        keyToLeaf.reserve(triangleCount / 2 + 1);
        std::vector<uint32_t> triangleLeaf(triangleCount);
        for (uint32_t t = 0; t < triangleCount; ++t) {
            auto [it, inserted] = keyToLeaf.try_emplace(triangleKey[t], uint32_t(scene.leaves.size()) + 1);
            if (inserted) scene.leaves.push_back(Leaf{pi, t, 0, transparency});
            scene.leaves[it->second - 1].triangleCount++;
            triangleLeaf[t] = it->second;
        }
        prim.leafIds.assign(vertexCount, 0);  // unreferenced vertices belong to no leaf
        for (uint32_t t = 0; t < triangleCount; ++t)
            for (int k = 0; k < 3; ++k) prim.leafIds[prim.indices[3 * t + k]] = triangleLeaf[t];
    }
}

// ---- Canopy inputs ----

GeometryDesc CanopyGeometry::geometry() const {
    GeometryDesc g;
    g.positions = positions.empty() ? nullptr : positions.data();
    g.texcoords = texcoords.empty() ? nullptr : texcoords.data();
    g.leafIds = leafIds.empty() ? nullptr : leafIds.data();
    g.maskLayers = maskLayers.empty() ? nullptr : maskLayers.data();
    g.vertexCount = uint32_t(positions.size() / 3);
    g.indices = indices.empty() ? nullptr : indices.data();
    g.indexCount = uint32_t(indices.size());
    g.leafCount = leafCount;
    g.leafTransparency = leafTransparency.empty() ? nullptr : leafTransparency.data();
    g.wind = wind.size() == positions.size() / 3 * 8 && !wind.empty() ? wind.data() : nullptr;
    return g;
}

AlphaMaskDesc CanopyGeometry::masks() const {
    AlphaMaskDesc m;
    if (maskLayersCount == 0 || maskAlpha.empty()) return m;
    m.alpha = maskAlpha.data();
    m.width = maskWidth;
    m.height = maskHeight;
    m.layers = maskLayersCount;
    m.cutoff = maskCutoff;
    return m;
}

namespace {

// Bilinear resample of a texture's alpha channel to size x size (texel centres aligned).
void resampleAlpha(const Texture& tex, uint32_t size, uint8_t* out) {
    const float sx = float(tex.width) / float(size), sy = float(tex.height) / float(size);
    auto alphaAt = [&](int x, int y) {
        x = std::clamp(x, 0, int(tex.width) - 1);
        y = std::clamp(y, 0, int(tex.height) - 1);
        return float(tex.rgba[(size_t(y) * tex.width + size_t(x)) * 4 + 3]);
    };
    for (uint32_t y = 0; y < size; ++y) {
        const float fy = (float(y) + 0.5f) * sy - 0.5f;
        const int y0 = int(std::floor(fy));
        const float ty = fy - float(y0);
        for (uint32_t x = 0; x < size; ++x) {
            const float fx = (float(x) + 0.5f) * sx - 0.5f;
            const int x0 = int(std::floor(fx));
            const float tx = fx - float(x0);
            const float top = alphaAt(x0, y0) * (1.f - tx) + alphaAt(x0 + 1, y0) * tx;
            const float bottom = alphaAt(x0, y0 + 1) * (1.f - tx) + alphaAt(x0 + 1, y0 + 1) * tx;
            const float a = top * (1.f - ty) + bottom * ty;
            out[size_t(y) * size + x] = uint8_t(std::clamp(std::lround(a), 0l, 255l));
        }
    }
}

}  // namespace

CanopyGeometry buildCanopyGeometry(const Scene& scene, bool includeOccluders, uint32_t maskSize) {
    CanopyGeometry out;
    maskSize = std::clamp(maskSize, 1u, 4096u);
    out.leafCount = uint32_t(scene.leaves.size());
    out.leafTransparency.resize(scene.leaves.size());
    for (size_t i = 0; i < scene.leaves.size(); ++i) {
        const Leaf& leaf = scene.leaves[i];
        const int material = leaf.primitive < scene.primitives.size() ? scene.primitives[leaf.primitive].material : -1;
        const float fallback = std::isfinite(leaf.transparency) ? std::clamp(leaf.transparency, 0.f, 1.f) : 0.3f;
        out.leafTransparency[i] = materialTransparency(scene, material, fallback);
    }

    std::unordered_map<int, uint32_t> textureLayer;  // texture index -> mask layer
    bool cutoffSet = false;
    out.primitiveFirstVertex.assign(scene.primitives.size(), kNoMask);
    for (size_t pi = 0; pi < scene.primitives.size(); ++pi) {
        const Primitive& prim = scene.primitives[pi];
        const bool foliage = prim.surface == SurfaceClass::Foliage;
        if (!foliage && !(includeOccluders && prim.surface == SurfaceClass::Occluder)) continue;
        const uint32_t first = uint32_t(out.positions.size() / 3);
        const uint32_t vertexCount = uint32_t(prim.positions.size());
        out.primitiveFirstVertex[pi] = first;

        // Does this primitive sample an alpha mask?
        uint32_t layer = kNoMask;
        const std::vector<glm::vec2> uvs = baseColorTexcoords(scene, prim);
        if (foliage && uvs.size() == vertexCount && prim.material >= 0 &&
            size_t(prim.material) < scene.materials.size()) {
            const Material& m = scene.materials[size_t(prim.material)];
            const int t = m.baseColorTexture;
            if (m.alphaMode != AlphaMode::Opaque && t >= 0 && size_t(t) < scene.textures.size() &&
                scene.textures[size_t(t)].width > 0 && scene.textures[size_t(t)].height > 0 &&
                scene.textures[size_t(t)].rgba.size() ==
                    size_t(scene.textures[size_t(t)].width) * scene.textures[size_t(t)].height * 4) {
                auto [it, inserted] = textureLayer.try_emplace(t, uint32_t(textureLayer.size()));
                if (inserted) {
                    out.maskAlpha.resize(size_t(maskSize) * maskSize * textureLayer.size());
                    resampleAlpha(scene.textures[size_t(t)], maskSize, out.maskAlpha.data() + size_t(it->second) * maskSize * maskSize);
                }
                layer = it->second;
                if (!cutoffSet) {
                    // One cutoff for all layers (AlphaMaskDesc); BLEND has none in glTF, 0.5 stands in.
                    out.maskCutoff = m.alphaMode == AlphaMode::Mask && std::isfinite(m.alphaCutoff) ? m.alphaCutoff : 0.5f;
                    cutoffSet = true;
                }
            }
        }

        for (uint32_t v = 0; v < vertexCount; ++v) {
            const glm::vec3& p = prim.positions[v];
            out.positions.insert(out.positions.end(), {p.x, p.y, p.z});
            const glm::vec2 uv = v < uvs.size() ? uvs[v] : glm::vec2(0.f);
            out.texcoords.insert(out.texcoords.end(), {uv.x, uv.y});
            out.leafIds.push_back(foliage && v < prim.leafIds.size() ? prim.leafIds[v] : 0u);
            out.maskLayers.push_back(layer);
        }
        for (uint32_t idx : prim.indices) out.indices.push_back(first + idx);
    }
    if (!textureLayer.empty()) {
        out.maskWidth = out.maskHeight = maskSize;
        out.maskLayersCount = uint32_t(textureLayer.size());
    }
    return out;
}

}  // namespace canopy::scene
