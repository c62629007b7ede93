#include "path_scene.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "aov_reference.h"

namespace canopy::test {

namespace {

// What varies over one triangle: its corners' uvs into a base-colour texture and their COLOR_0.
struct TintedTriangle {
    glm::dvec2 uv[3]{};
    glm::dvec3 colour[3]{glm::dvec3(1.0), glm::dvec3(1.0), glm::dvec3(1.0)};
    int texture = -1;  // index into the tint's own copy of Scene::textures
};

const scene::Texture* usableTexture(const scene::Scene& s, const scene::Material& m) {
    if (m.baseColorTexture < 0 || size_t(m.baseColorTexture) >= s.textures.size()) return nullptr;
    const scene::Texture& t = s.textures[size_t(m.baseColorTexture)];
    return t.width > 0 && t.height > 0 && t.rgba.size() == size_t(t.width) * t.height * 4 ? &t : nullptr;
}

}  // namespace

double srgbToLinear(uint8_t value) {
    const double c = double(value) / 255.0;
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

glm::dvec3 bilinearLinearRgb(const scene::Texture& t, glm::dvec2 uv) {
    // Texel centres at (i + 0.5) / width: the sampler's convention.
    const double fx = uv.x * double(t.width) - 0.5, fy = uv.y * double(t.height) - 0.5;
    const double x0 = std::floor(fx), y0 = std::floor(fy);
    const double wx = fx - x0, wy = fy - y0;
    auto wrap = [](double i, uint32_t n) {
        const int64_t m = int64_t(i) % int64_t(n);
        return uint32_t(m < 0 ? m + int64_t(n) : m);
    };
    auto texel = [&](double x, double y) {
        const size_t at = (size_t(wrap(y, t.height)) * t.width + wrap(x, t.width)) * 4;
        return glm::dvec3(srgbToLinear(t.rgba[at]), srgbToLinear(t.rgba[at + 1]), srgbToLinear(t.rgba[at + 2]));
    };
    return (1.0 - wy) * ((1.0 - wx) * texel(x0, y0) + wx * texel(x0 + 1.0, y0)) +
           wy * ((1.0 - wx) * texel(x0, y0 + 1.0) + wx * texel(x0 + 1.0, y0 + 1.0));
}

namespace {

// Each triangle's corner normals (zero where its primitive has none), for PathScene::shadingNormal.
reference::PathShadingNormal shadingNormalsOf(const scene::Scene& s, const reference::LightCasters& geometry,
                                              const std::vector<CasterSource>& sourceOf) {
    auto corners = std::make_shared<std::vector<std::array<glm::dvec3, 3>>>(sourceOf.size());
    for (const reference::Triangle& t : geometry.triangles()) {
        const scene::Primitive& primitive = s.primitives[sourceOf[t.index].primitive];
        if (primitive.normals.size() != primitive.positions.size()) continue;
        for (uint32_t corner = 0; corner < 3; ++corner)
            (*corners)[t.index][corner] = glm::dvec3(primitive.normals[primitive.indices[sourceOf[t.index].firstIndex + corner]]);
    }
    return [corners](uint32_t triangle, double u, double v) {
        const std::array<glm::dvec3, 3>& n = (*corners)[triangle];
        return (1.0 - u - v) * n[0] + u * n[1] + v * n[2];
    };
}

}  // namespace

PathScene pathSceneOf(const scene::Scene& instanced, bool shadingNormals) {
    // Flattened here so that the casters' sources index this scene's primitives.
    const scene::Scene flat = instanced.instanceSets.empty() ? scene::Scene{} : scene::expandInstances(instanced);
    const scene::Scene& s = instanced.instanceSets.empty() ? instanced : flat;
    PathScene r;
    std::vector<int> materialOf;
    std::vector<CasterSource> sourceOf;
    r.geometry = castersOf(s, true, &materialOf, &sourceOf);
    r.surfaces.resize(materialOf.size());
    auto tinted = std::make_shared<std::vector<TintedTriangle>>(materialOf.size());
    std::vector<std::vector<glm::vec2>> uvsOf(s.primitives.size());
    for (size_t p = 0; p < s.primitives.size(); ++p) uvsOf[p] = scene::baseColorTexcoords(s, s.primitives[p]);
    for (const reference::Triangle& t : r.geometry->triangles()) {
        const int m = materialOf[t.index];
        const scene::Material material = m >= 0 && size_t(m) < s.materials.size() ? s.materials[size_t(m)] : scene::Material{};
        const glm::dvec3 colour(material.baseColor);
        r.surfaces[t.index].reflectance = colour;
        // A leaf transmits t C diffusely (Leaf::transparency: the material's, the one Eq. 3 assumes).
        if (t.leafId > 0) r.surfaces[t.index].transmittance = double(s.leaves[t.leafId - 1].transparency) * colour;
        const scene::Primitive& primitive = s.primitives[sourceOf[t.index].primitive];
        const std::vector<glm::vec2>& uvs = uvsOf[sourceOf[t.index].primitive];
        TintedTriangle& tint = (*tinted)[t.index];
        // A COLOR_0 Canopy's bake wrote is its display copy of the ambient, no albedo.
        const bool coloured = primitive.colors.size() == primitive.positions.size() && !primitive.colorsFromBake;
        const scene::Texture* texture = usableTexture(s, material);
        const bool textured = texture && uvs.size() == primitive.positions.size();
        for (int corner = 0; corner < 3; ++corner) {
            const uint32_t vertex = primitive.indices[sourceOf[t.index].firstIndex + uint32_t(corner)];
            if (coloured) tint.colour[corner] = glm::dvec3(primitive.colors[vertex]);
            if (textured) tint.uv[corner] = glm::dvec2(uvs[vertex]);
        }
        if (textured) tint.texture = int(texture - s.textures.data());
        r.colouredTriangles += coloured;
        r.texturedTriangles += textured;
    }
    if (shadingNormals) r.shadingNormal = shadingNormalsOf(s, *r.geometry, sourceOf);
    if (r.colouredTriangles == 0 && r.texturedTriangles == 0) return r;
    // The textures outlive `s` (the flattened copy): the tint keeps its own.
    auto textures = std::make_shared<std::vector<scene::Texture>>(s.textures);
    r.tint = [tinted, textures](uint32_t triangle, double u, double v) {
        const TintedTriangle& t = (*tinted)[triangle];
        const double w = 1.0 - u - v;
        glm::dvec3 factor = w * t.colour[0] + u * t.colour[1] + v * t.colour[2];
        if (t.texture >= 0) factor *= bilinearLinearRgb((*textures)[size_t(t.texture)], w * t.uv[0] + u * t.uv[1] + v * t.uv[2]);
        return factor;
    };
    return r;
}

}  // namespace canopy::test
