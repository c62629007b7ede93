#include "aov_reference.h"

#include <algorithm>
#include <cmath>

namespace canopy::test {

namespace {

struct MaskedTriangle {
    glm::vec2 uv[3];
    const scene::Texture* texture = nullptr;
    float cutoff = 0.5f;
};

// Nearest texel of the texture's alpha at uv (repeat), as a renderer's alpha test sees it closely enough.
float alphaAt(const scene::Texture& t, glm::vec2 uv) {
    const float u = uv.x - std::floor(uv.x), v = uv.y - std::floor(uv.y);
    const uint32_t x = std::min(uint32_t(u * float(t.width)), t.width - 1), y = std::min(uint32_t(v * float(t.height)), t.height - 1);
    return float(t.rgba[(size_t(y) * t.width + x) * 4 + 3]) / 255.f;
}

const scene::Texture* maskTexture(const scene::Scene& s, const scene::Primitive& p, float* cutoff) {
    if (p.material < 0 || size_t(p.material) >= s.materials.size()) return nullptr;
    const scene::Material& m = s.materials[size_t(p.material)];
    if (m.alphaMode == scene::AlphaMode::Opaque || m.baseColorTexture < 0 || size_t(m.baseColorTexture) >= s.textures.size())
        return nullptr;
    const scene::Texture& t = s.textures[size_t(m.baseColorTexture)];
    if (t.width == 0 || t.height == 0 || t.rgba.size() != size_t(t.width) * t.height * 4 ||
        p.texcoords.size() != p.positions.size())
        return nullptr;
    *cutoff = m.alphaMode == scene::AlphaMode::Mask ? m.alphaCutoff : 0.5f;
    return &t;
}

}  // namespace

std::unique_ptr<reference::LightCasters> castersOf(const scene::Scene& instanced, bool withReceivers, std::vector<int>* materialOf,
                                                   std::vector<CasterSource>* sourceOf) {
    // Instance sets are flattened: every instance's triangles in world space, its leaves its own.
    const scene::Scene flat = instanced.instanceSets.empty() ? scene::Scene{} : scene::expandInstances(instanced);
    const scene::Scene& s = instanced.instanceSets.empty() ? instanced : flat;
    std::vector<reference::Triangle> triangles;
    std::vector<double> transparency(s.leaves.size());
    for (size_t i = 0; i < s.leaves.size(); ++i) transparency[i] = s.leaves[i].transparency;
    auto masked = std::make_shared<std::vector<MaskedTriangle>>();
    for (size_t primitive = 0; primitive < s.primitives.size(); ++primitive) {
        const scene::Primitive& p = s.primitives[primitive];
        if (p.surface == scene::SurfaceClass::Receiver && !withReceivers) continue;
        const bool leaf = p.surface == scene::SurfaceClass::Foliage;
        float cutoff = 0.5f;
        const scene::Texture* mask = leaf ? maskTexture(s, p, &cutoff) : nullptr;
        for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
            reference::Triangle tri;
            const uint32_t i0 = p.indices[t], i1 = p.indices[t + 1], i2 = p.indices[t + 2];
            tri.a = glm::dvec3(p.positions[i0]);
            tri.b = glm::dvec3(p.positions[i1]);
            tri.c = glm::dvec3(p.positions[i2]);
            tri.leafId = leaf && i0 < p.leafIds.size() ? p.leafIds[i0] : 0u;
            if (leaf && tri.leafId == 0) continue;
            tri.index = uint32_t(masked->size());
            MaskedTriangle m;
            if (mask) {
                m.uv[0] = p.texcoords[i0];
                m.uv[1] = p.texcoords[i1];
                m.uv[2] = p.texcoords[i2];
                m.texture = mask;
                m.cutoff = cutoff;
            }
            masked->push_back(m);
            triangles.push_back(tri);
            if (materialOf) materialOf->push_back(p.material);
            if (sourceOf) sourceOf->push_back({uint32_t(primitive), uint32_t(t)});
        }
    }
    // The textures outlive `s` when it is the flattened copy: the masks keep their own.
    auto textures = std::make_shared<std::vector<scene::Texture>>(s.textures);
    for (MaskedTriangle& m : *masked)
        if (m.texture) m.texture = &(*textures)[size_t(m.texture - s.textures.data())];
    auto holds = [masked, textures](uint32_t index, const reference::Hit& hit) {
        const MaskedTriangle& m = (*masked)[index];
        if (!m.texture) return true;
        const glm::vec2 uv = m.uv[0] * float(1.0 - hit.u - hit.v) + m.uv[1] * float(hit.u) + m.uv[2] * float(hit.v);
        return alphaAt(*m.texture, uv) >= m.cutoff;
    };
    return std::make_unique<reference::LightCasters>(std::move(triangles), std::move(transparency), holds);
}

namespace {

void add(ClassError& e, double rendered, double exact) {
    const double d = std::abs(rendered - exact);
    e.pixels++;
    e.meanAbsolute += d;
    e.maxAbsolute = std::max(e.maxAbsolute, d);
    e.meanExact += exact;
    e.meanRendered += rendered;
}

void finish(ClassError& e) {
    if (e.pixels == 0) return;
    e.meanAbsolute /= double(e.pixels);
    e.meanExact /= double(e.pixels);
    e.meanRendered /= double(e.pixels);
}

}  // namespace

bool AovLight::exact(const reference::LightCasters& casters, const glm::dvec3& point, double selfDistance, double* v) const {
    if (kind == Kind::Directional) {
        *v = casters.transmittance(point, direction, selfDistance);
        return true;
    }
    const glm::dvec3 offset = point - position;
    const double distance = glm::length(offset);
    if (!(distance <= range)) return false;
    if (kind == Kind::Spot && !(glm::dot(offset, glm::normalize(direction)) >= distance * std::cos(glm::radians(halfAngleDegrees))))
        return false;
    *v = casters.transmittanceFrom(point, position, selfDistance);
    return true;
}

AovError aovError(const AovPlanes& aov, const reference::LightCasters& casters, const AovLight& light, double selfDistance,
                  uint32_t stride) {
    AovError out;
    stride = std::max(stride, 1u);
    for (uint32_t y = 0; y < aov.height; y += stride)
        for (uint32_t x = 0; x < aov.width; x += stride) {
            const size_t i = size_t(y) * aov.width + x;
            const glm::vec4& pc = aov.positionClass[i];
            const int cls = int(std::lround(pc.w));
            if (cls < 1 || cls > 3) continue;
            double exact = 1.0;
            if (!light.exact(casters, glm::dvec3(pc), selfDistance, &exact)) continue;
            add(cls == 1 ? out.foliage : cls == 2 ? out.occluder : out.receiver, double(aov.v[i]), exact);
            if (cls == 3 && std::min(exact, double(aov.v[i])) < 0.99) add(out.receiverShadowed, double(aov.v[i]), exact);
        }
    finish(out.foliage);
    finish(out.occluder);
    finish(out.receiver);
    finish(out.receiverShadowed);
    return out;
}

AovError aovError(const AovPlanes& aov, const reference::LightCasters& casters, const glm::dvec3& lightDirection,
                  double selfDistance, uint32_t stride) {
    AovLight light;
    light.direction = lightDirection;
    return aovError(aov, casters, light, selfDistance, stride);
}

}  // namespace canopy::test
