#include "picture_peers.h"

#include <algorithm>
#include <sstream>

#include "peer_scene.h"

namespace canopy::picture {

namespace {

glm::dvec3 rgbAt(const render::RenderedImage& image, size_t i) {
    return {image.rgba[i * 4], image.rgba[i * 4 + 1], image.rgba[i * 4 + 2]};
}

double median(std::vector<double> values) {
    if (values.empty()) return 0.0;
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    return values[values.size() / 2];
}

const peers::MethodSpec* methodNamed(const std::string& name) {
    for (const peers::MethodSpec& m : peers::allMethods())
        if (name == m.name) return &m;
    return nullptr;
}

// The AOV's covered pixels as canopy_peers' points: its class gives the kind (the depth maps' bias
// and Canopy's receiver model depend on it), the shading normal the stepped model's leaf plane.
std::vector<peers::SamplePoint> pointsOf(const render::AovImages& aov, double sceneAlpha, std::vector<size_t>* pixelOfPoint) {
    std::vector<peers::SamplePoint> points;
    for (size_t i = 0; i < size_t(aov.width) * aov.height; ++i) {
        const int surface = int(aov.position[i * 4 + 3] + 0.5f);
        if (surface < 1 || surface > 3) continue;
        peers::SamplePoint p;
        p.position = glm::dvec3(aov.position[i * 4], aov.position[i * 4 + 1], aov.position[i * 4 + 2]);
        p.kind = surface == 1 ? peers::PointKind::Leaf : surface == 2 ? peers::PointKind::Wood : peers::PointKind::Ground;
        p.alpha = sceneAlpha;
        p.normal = glm::dvec3(aov.normal[i * 4], aov.normal[i * 4 + 1], aov.normal[i * 4 + 2]);
        points.push_back(p);
        pixelOfPoint->push_back(i);
    }
    return points;
}

// One method's V at the points (the temporal hashed map: the mean of its window of seeds 0..N-1, as
// canopy_peers converges it) and its light pass's and lookup's median GPU times over `reps`.
bool measureMethod(peers::PeerPasses& passes, peers::PeerEvaluator& evaluator, const peers::MethodSpec& m, uint32_t reps,
                   size_t points, std::vector<float>* values, PixelVisibility* row) {
    std::vector<double> lightNs, lookupNs;
    for (uint32_t r = 0; r < reps; ++r) {
        passes.setFrame(r);
        lightNs.push_back(passes.render(m));
        lookupNs.push_back(evaluator.timeShading(m, passes, uint32_t(points)));
        if (lightNs.back() < 0.0 || lookupNs.back() < 0.0) return false;
    }
    row->lightPassMs = median(lightNs) * 1e-6;
    row->lookupMs = median(lookupNs) * 1e-6;
    if (m.technique != peers::Technique::HashedTemporal) return passes.render(m) >= 0.0 && evaluator.evaluate(m, passes, true, values);
    peers::TemporalWindow window;
    for (uint32_t f = 0; f < m.parameter; ++f)
        if (!window.frame(passes, evaluator, m, f, true, values)) return false;
    return true;
}

}  // namespace

BaselineParts baselineParts(const render::RenderedImage& ambient, const render::RenderedImage& albedo, const render::AovImages& aov,
                            const glm::dvec3& lightDirection, const glm::dvec3& lightColor) {
    BaselineParts parts;
    parts.width = aov.width;
    parts.height = aov.height;
    const size_t pixels = size_t(aov.width) * aov.height;
    parts.ambient.resize(pixels);
    parts.unshadowedSun.resize(pixels);
    const glm::dvec3 toLight = -glm::normalize(lightDirection);
    for (size_t i = 0; i < pixels; ++i) {
        parts.ambient[i] = rgbAt(ambient, i);
        const glm::dvec3 n(aov.normal[i * 4], aov.normal[i * 4 + 1], aov.normal[i * 4 + 2]);
        // The baseline's direct term (scene_main.frag directFromLight): radiance × max(n·l, 0) × V, times the albedo.
        parts.unshadowedSun[i] = rgbAt(albedo, i) * lightColor * std::max(glm::dot(n, toLight), 0.0);
    }
    return parts;
}

std::vector<glm::dvec3> composeWithV(const BaselineParts& parts, const std::vector<float>& v, bool withAmbient) {
    std::vector<glm::dvec3> out(parts.unshadowedSun.size());
    for (size_t i = 0; i < out.size(); ++i) out[i] = (withAmbient ? parts.ambient[i] : glm::dvec3(0.0)) + parts.unshadowedSun[i] * double(v[i]);
    return out;
}

bool parsePeerList(const std::string& list, std::vector<std::string>* out, std::string* error) {
    out->clear();
    if (list == "all") {
        for (const char* name : {"canopy_stepped", "shadow_map_pcf", "opacity_shadow_maps_16", "deep_opacity_maps_3", "fourier_opacity_maps_7",
                                 "moment_shadow_maps_4", "moment_shadow_maps_4_interp", "hashed_shadow_map", "hashed_shadow_map_temporal"})
            out->push_back(name);
        return true;
    }
    std::stringstream items(list);
    for (std::string name; std::getline(items, name, ',');) {
        if (!methodNamed(name)) return (*error = "'" + name + "' is not a canopy_peers method (docs/peers.md) nor all"), false;
        if (std::find(out->begin(), out->end(), name) == out->end()) out->push_back(name);
    }
    if (out->empty()) return (*error = "no method named"), false;
    return true;
}

bool peerVisibilities(host::VulkanHost& host, const scene::Scene& tree, const render::AovImages& aov, const glm::dvec3& lightDirection,
                      uint32_t mapSize, const std::vector<std::string>& methods, bool straightTransparency, uint32_t reps, PeerRun* out,
                      std::string* error) {
    peers::PeerScene scene;
    scene.name = "picture";
    scene.scene = tree.instanceSets.empty() ? tree : scene::expandInstances(tree);  // one map over every tree, as canopy_peers' forest
    scene.foliage = scene::buildCanopyGeometry(scene.scene, /*includeOccluders*/ false);
    scene.wood = peers::woodTrianglesOf(scene.scene);
    if (!straightTransparency) std::fill(scene.foliage.leafTransparency.begin(), scene.foliage.leafTransparency.end(), 0.f);
    double sum = 0.0;
    for (float t : scene.foliage.leafTransparency) sum += t;
    scene.sceneAlpha = sum / double(std::max<size_t>(scene.foliage.leafTransparency.size(), 1));

    std::vector<const peers::MethodSpec*> specs;
    for (const std::string& name : methods) {
        specs.push_back(methodNamed(name));
        if (!specs.back()) return (*error = "no canopy_peers method " + name), false;
    }
    // Canopy's light projection is every method's (PeerPasses needs one Canopy row for it).
    std::vector<peers::MethodSpec> passMethods = {*methodNamed("canopy_stepped")};
    for (const peers::MethodSpec* m : specs) passMethods.push_back(*m);
    bench::ContextPtr context = bench::makeContext(host);
    if (!context) return (*error = "cannot create the Canopy context for the peers' passes"), false;
    peers::PeerOptions options;
    options.firstSize = mapSize;
    peers::PeerPasses passes(host, context.get(), scene, passMethods, options);
    const glm::dvec3 light = glm::normalize(lightDirection);
    if (!passes.ok() || !passes.setLight(light)) return (*error = "the peers' light passes could not be created"), false;

    std::vector<size_t> pixelOfPoint;
    const std::vector<peers::SamplePoint> points = pointsOf(aov, scene.sceneAlpha, &pixelOfPoint);
    if (points.empty()) return (*error = "no covered pixel to look the peers up at"), false;
    peers::PeerEvaluator evaluator(host, points, uint32_t(points.size()), scene.sceneAlpha);
    out->mapSize = mapSize;
    out->points = points.size();
    out->occluderMapMs = passes.woodNanoseconds() * 1e-6;
    const size_t pixels = size_t(aov.width) * aov.height;
    std::vector<float> values;
    for (const peers::MethodSpec* m : specs) {
        PixelVisibility row;
        row.name = m->name;
        if (!measureMethod(passes, evaluator, *m, reps, points.size(), &values, &row))
            return (*error = std::string("the light pass or the lookup of ") + m->name + " failed"), false;
        row.v.assign(pixels, 1.f);
        for (size_t k = 0; k < points.size(); ++k) row.v[pixelOfPoint[k]] = values[k];
        out->rows.push_back(std::move(row));
    }
    // The exact V: the ray cast's. An AOV's point has no leaf id, so its own surface (which the ray
    // leaves at distance ~0, within the AOV's float precision) is skipped by distance.
    peers::ExactReference exact(scene);
    exact.setSelfDistance(1e-3);
    std::vector<double> exactV;
    exact.transmittance(light, points, &exactV);
    PixelVisibility row;
    row.name = "exact";
    row.v.assign(pixels, 1.f);
    for (size_t k = 0; k < points.size(); ++k) row.v[pixelOfPoint[k]] = float(exactV[k]);
    out->rows.push_back(std::move(row));
    return true;
}

}  // namespace canopy::picture
