// The bake driver (canopy/scene_bake.h). Where the two earlier drivers (the samples' render-time
// bake and `canopy bake`) differed, this keeps the better of the two, per step:
//   * leaf triangles: every triangle of a foliage primitive counts for the leaf of its first
//     vertex (`canopy bake`), not the range [firstTriangle, firstTriangle + triangleCount) (the
//     render-time bake), which is right only when a leaf's triangles are contiguous in the index list;
//   * mask coverage: a barycentric grid whose density follows the triangle's footprint in mask
//     texels, 4..96 per edge (`canopy bake`), not a fixed 12 x 12 grid, which under-samples a leaf
//     card spanning a whole 256^2 mask (~33,000 texels against 144 samples);
//   * colours: C = C' = the leaf material's base colour factor unless given (the render-time bake),
//     not white: the renderer shows the baked A modulated by the base colour texture only, so a
//     file baked with white C rendered brighter than the scene it came from;
//   * write-back: every foliage primitive gets the three attributes (zero where a vertex has no
//     leaf), so hasBakedAmbient() holds after any successful bake.
#include <canopy/diagnostics.h>
#include <canopy/leaf_neighbours.h>
#include <canopy/scene_bake.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <new>

namespace canopy::scene {

namespace {

Result failWith(Result result, std::string* error, const std::string& message) {
    if (error) *error = message;
    return result;
}
Result refuse(std::string* error, const std::string& message) { return failWith(Result::InvalidArgument, error, message); }

bool finiteNonNegative(const glm::dvec3& c) {
    return std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z) && c.x >= 0 && c.y >= 0 && c.z >= 0;
}

Result checkSettings(const SceneBakeSettings& s, std::string* error) {
    if (s.resolution < kMinBakeResolution || s.resolution > kMaxBakeResolution)
        return refuse(error, "bake resolution " + std::to_string(s.resolution) + " is out of range (" +
                                 std::to_string(kMinBakeResolution) + ".." + std::to_string(kMaxBakeResolution) + ")");
    if (!bakeSizeSupported(s.resolution, s.supersample))
        return refuse(error, "bake supersample " + std::to_string(s.supersample) + " must be >= 1 with N * s <= " +
                                 std::to_string(kMaxBakeFaceSize));
    if (s.maskSize < 1 || s.maskSize > kMaxAlphaMaskSize)
        return refuse(error, "bake mask size " + std::to_string(s.maskSize) + " is out of range (1.." +
                                 std::to_string(kMaxAlphaMaskSize) + ")");
    if (!std::isfinite(s.exponent) || !(s.exponent > 0.0)) return refuse(error, "the Eq. 3 exponent n must be finite and > 0");
    if (!std::isfinite(s.referenceCount) || s.referenceCount < 0.0)
        return refuse(error, "the reference count V0 must be finite and >= 0 (0 = the median leaf)");
    if (!finiteNonNegative(s.ambientColor)) return refuse(error, "the ambient colour must be finite and >= 0");
    if (s.leafNeighbourRays > kMaxNeighbourRays)
        return refuse(error, "leaf neighbour rays " + std::to_string(s.leafNeighbourRays) + " per side is out of range (0.." +
                                 std::to_string(kMaxNeighbourRays) + ")");
    if ((s.frontColor && !finiteNonNegative(*s.frontColor)) || (s.backColor && !finiteNonNegative(*s.backColor)))
        return refuse(error, "the leaf colours C and C' must be finite and >= 0");
    return Result::Success;
}

// ---- mask coverage ----

// Bilinear sample of one mask layer with REPEAT wrapping: the sampler the bake raster uses.
double sampleMask(const CanopyGeometry& g, uint32_t layer, glm::dvec2 uv) {
    const int64_t w = g.maskWidth, h = g.maskHeight;
    const uint8_t* texels = g.maskAlpha.data() + size_t(layer) * size_t(w) * size_t(h);
    const double x = uv.x * double(w) - 0.5, y = uv.y * double(h) - 0.5;
    const double fx = std::floor(x), fy = std::floor(y);
    const double tx = x - fx, ty = y - fy;
    const auto at = [&](double cx, double cy) {
        const int64_t ix = ((int64_t(cx) % w) + w) % w, iy = ((int64_t(cy) % h) + h) % h;
        return double(texels[size_t(iy * w + ix)]) / 255.0;
    };
    return (1 - ty) * ((1 - tx) * at(fx, fy) + tx * at(fx + 1, fy)) + ty * ((1 - tx) * at(fx, fy + 1) + tx * at(fx + 1, fy + 1));
}

// Fraction of a triangle's area whose mask sample passes the cutoff: the centres of the k^2 equal
// sub-triangles of a k-grid (upward ones at ((i+1/3)/k, (j+1/3)/k), downward ones at
// ((i+2/3)/k, (j+2/3)/k)), k from the triangle's footprint in mask texels, 4..96.
double triangleMaskCoverage(const CanopyGeometry& g, uint32_t layer, glm::dvec2 t0, glm::dvec2 t1, glm::dvec2 t2) {
    const glm::dvec2 e1 = t1 - t0, e2 = t2 - t0;
    const double texels = 0.5 * std::abs(e1.x * e2.y - e1.y * e2.x) * g.maskWidth * g.maskHeight;
    const int k = int(std::clamp(std::ceil(std::sqrt(2.0 * texels) * 2.0), 4.0, 96.0));
    size_t kept = 0, total = 0;
    for (int i = 0; i < k; ++i)
        for (int j = 0; i + j < k; ++j)
            for (int down = 0; down < 2; ++down) {
                if (down && i + j + 1 >= k) continue;
                const double offset = down ? 2.0 / 3.0 : 1.0 / 3.0;
                const glm::dvec2 uv = t0 + ((i + offset) / k) * e1 + ((j + offset) / k) * e2;
                kept += sampleMask(g, layer, uv) >= double(g.maskCutoff);
                ++total;
            }
    return total ? double(kept) / double(total) : 1.0;
}

// ---- the GPU part: ID cube raster + count pass ----

struct BakeDeleter {
    void operator()(Bake* b) const { destroyBake(b); }
};

struct GpuCounts {
    std::vector<uint32_t> counts;   // per leaf: front, back
    BakeFraming framing{};
    double rasterNs = 0.0, countNs = 0.0, idCopyNs = 0.0;
};

Result countVisiblePixels(Context* context, const SubmitAndWait& submitAndWait, const CanopyGeometry& geometry,
                          const SceneBakeSettings& settings, GpuCounts* out, std::string* error) {
    BakeDesc desc;
    desc.geometry = geometry.geometry();
    desc.masks = geometry.masks();
    desc.resolution = settings.resolution;
    desc.supersample = settings.supersample;
    Bake* raw = nullptr;
    if (Result r = createBake(context, desc, &raw); r != Result::Success)
        return failWith(r, error, std::string("canopy::createBake (") + resultString(r) + ")");
    const std::unique_ptr<Bake, BakeDeleter> bake(raw);
    if (settings.progress)
        settings.progress("rasterising six " + std::to_string(settings.resolution * settings.supersample) +
                          "^2 ID views and counting");
    Result recorded = Result::Success, copied = Result::Success;
    std::string submitError;
    const bool submitted = submitAndWait(
        [&](VkCommandBuffer cmd) {
            recorded = recordBake(bake.get(), cmd);
            if (recorded == Result::Success && settings.timeIdCopy) copied = recordBakeIdCopy(bake.get(), cmd);
        },
        &submitError);
    if (recorded != Result::Success) return failWith(recorded, error, std::string("canopy::recordBake (") + resultString(recorded) + ")");
    if (copied != Result::Success) return failWith(copied, error, std::string("canopy::recordBakeIdCopy (") + resultString(copied) + ")");
    if (!submitted) return failWith(Result::VulkanError, error, "the bake submission failed: " + submitError);
    out->counts.assign(2 * size_t(geometry.leafCount), 0u);
    if (Result r = readBakeCounts(bake.get(), out->counts.data(), out->counts.size()); r != Result::Success)
        return failWith(r, error, std::string("canopy::readBakeCounts (") + resultString(r) + ")");
    readBakeTimings(bake.get(), &out->rasterNs, &out->countNs);
    if (settings.timeIdCopy) readBakeIdCopyTiming(bake.get(), &out->idCopyNs);
    out->framing = bakeFraming(bake.get());
    return Result::Success;
}

// ---- per-leaf samples from the leaf's own triangles ----

std::vector<LeafSample> leafSamples(const Scene& scene, const CanopyGeometry& geometry, const std::vector<uint32_t>& counts) {
    const uint32_t leafCount = geometry.leafCount;
    std::vector<glm::dvec3> vectorArea(leafCount, glm::dvec3(0.0));
    std::vector<double> area(leafCount, 0.0), keptArea(leafCount, 0.0);
    for (size_t pi = 0; pi < scene.primitives.size(); ++pi) {
        const Primitive& prim = scene.primitives[pi];
        if (prim.surface != SurfaceClass::Foliage || prim.leafIds.size() != prim.positions.size()) continue;
        const uint32_t first = geometry.primitiveFirstVertex[pi];
        const std::vector<glm::vec2> uvs = baseColorTexcoords(scene, prim);
        const bool hasUv = uvs.size() == prim.positions.size();
        for (size_t t = 0; t + 2 < prim.indices.size(); t += 3) {
            const uint32_t i0 = prim.indices[t], i1 = prim.indices[t + 1], i2 = prim.indices[t + 2];
            const uint32_t id = prim.leafIds[i0];
            if (id == 0 || id > leafCount) continue;
            const glm::dvec3 a(prim.positions[i0]), b(prim.positions[i1]), c(prim.positions[i2]);
            const glm::dvec3 cross = glm::cross(b - a, c - a);
            const double triangleArea = 0.5 * glm::length(cross);
            vectorArea[id - 1] += 0.5 * cross;
            area[id - 1] += triangleArea;
            // The mask layer of the leaf's vertices (kNoMask: unmasked, fully covered).
            const uint32_t layer =
                first != kNoMask && first + i0 < geometry.maskLayers.size() ? geometry.maskLayers[first + i0] : kNoMask;
            const bool masked = layer != kNoMask && layer < geometry.maskLayersCount && hasUv;
            keptArea[id - 1] +=
                triangleArea * (masked ? triangleMaskCoverage(geometry, layer, uvs[i0], uvs[i1], uvs[i2])
                                       : 1.0);
        }
    }
    std::vector<LeafSample> samples(leafCount);
    for (uint32_t l = 0; l < leafCount; ++l) {
        LeafSample& s = samples[l];
        s.visibleFront = counts[2 * size_t(l)];
        s.visibleBack = counts[2 * size_t(l) + 1];
        s.normal = vectorArea[l];   // zero for a degenerate leaf: computeAmbient guards it
        s.area = area[l];
        s.maskCoverage = area[l] > 0.0 ? std::clamp(keptArea[l] / area[l], 0.0, 1.0) : 1.0;
        s.transparency = std::clamp(double(l < scene.leaves.size() ? scene.leaves[l].transparency : 0.f), 0.0, 1.0);
    }
    return samples;
}

// ---- Eq. 3 with each leaf's own C and C' ----

// The leaf's material base colour factor (linear RGB); white without a material.
glm::dvec3 materialColor(const Scene& scene, uint32_t leafIndex) {
    if (leafIndex >= scene.leaves.size()) return glm::dvec3(1.0);
    const uint32_t p = scene.leaves[leafIndex].primitive;
    if (p >= scene.primitives.size()) return glm::dvec3(1.0);
    const int m = scene.primitives[p].material;
    if (m < 0 || size_t(m) >= scene.materials.size()) return glm::dvec3(1.0);
    return glm::dvec3(glm::vec3(scene.materials[size_t(m)].baseColor));
}

// The mean linear colour of each material's base colour texture over the texels its alpha mask keeps
// (white without one). Eq. 3's A holds the factor alone (the renderer modulates it by the texture), but
// what a leaf sends to its neighbours is its albedo: factor x texture. A white factor over a dark
// texture (the birch) would otherwise bounce as a white leaf.
std::vector<glm::dvec3> baseColorTextureMeans(const Scene& scene) {
    double linear[256];
    for (int i = 0; i < 256; ++i) {
        const double c = i / 255.0;
        linear[i] = c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    }
    std::vector<glm::dvec3> means(scene.materials.size(), glm::dvec3(1.0));
    for (size_t m = 0; m < scene.materials.size(); ++m) {
        const Material& material = scene.materials[m];
        const int t = material.baseColorTexture;
        if (t < 0 || size_t(t) >= scene.textures.size()) continue;
        const std::vector<uint8_t>& rgba = scene.textures[size_t(t)].rgba;
        const bool masked = material.alphaMode == AlphaMode::Mask;
        glm::dvec3 sum(0.0);
        size_t kept = 0;
        for (size_t i = 0; i + 3 < rgba.size(); i += 4) {
            if (masked && double(rgba[i + 3]) / 255.0 < double(material.alphaCutoff)) continue;
            sum += glm::dvec3(linear[rgba[i]], linear[rgba[i + 1]], linear[rgba[i + 2]]);
            ++kept;
        }
        if (kept > 0) means[m] = sum / double(kept);
    }
    return means;
}

glm::dvec3 textureMeanOf(const Scene& scene, const std::vector<glm::dvec3>& means, uint32_t leafIndex) {
    if (leafIndex >= scene.leaves.size() || scene.leaves[leafIndex].primitive >= scene.primitives.size()) return glm::dvec3(1.0);
    const int m = scene.primitives[scene.leaves[leafIndex].primitive].material;
    return m >= 0 && size_t(m) < means.size() ? means[size_t(m)] : glm::dvec3(1.0);
}

// The leaf-to-leaf light on top of Eq. 3's terms: each side shows the leaf light its blocked part
// gathers as Eq. 3 shows the sky, R of its own side's and T of the other's. The mean field gathers
// (1 - v) L on every side; with neighbour lists (settings.leafNeighbourRays) each side's sky is the part
// of its rays that escape and it gathers what the leaves, the wood and the ground it sees send. `leaves` carry the albedo the solve weighs (texture included); `textureMeans[l]`
// divides it back out of what is added to A, which holds the factor alone.
LeafBounceField addLeafBounce(const Scene& scene, const SceneBakeSettings& settings, const Environment& environment,
                              const std::vector<BounceLeaf>& leaves,
                              const std::vector<glm::dvec3>& textureMeans, const std::vector<LeafSample>& samples,
                              std::vector<AmbientTerm>* terms, std::shared_ptr<const LeafLightNetwork>* network) {
    const LeafBounceField field = leafBounceField(leaves);
    std::vector<glm::dvec3> gathered(2 * leaves.size());
    if (settings.leafNeighbourRays > 0) {
        std::vector<double> coverage(samples.size());
        for (size_t l = 0; l < samples.size(); ++l) coverage[l] = samples[l].maskCoverage;
        LeafNeighbourSettings neighbours;
        neighbours.raysPerSide = settings.leafNeighbourRays;
        if (settings.progress)
            settings.progress("casting " + std::to_string(neighbours.raysPerSide) + " rays per leaf side for its neighbours");
        const LeafNeighbourLists lists = leafNeighbourLists(scene, coverage, neighbours);
        // The rays' sky replaces the ID cube's (V / V0)^n: cosine-weighted, and the ground and the wood
        // block it (the ID cube sees neither the ground nor the horizon). Eq. 3's part of A moves with it.
        std::vector<BounceLeaf> rayLeaves = leaves;
        for (size_t l = 0; l < leaves.size(); ++l) {
            const glm::dvec3 texture = glm::max(textureMeans[l], glm::dvec3(1e-6));
            BounceSide& front = rayLeaves[l].front;
            BounceSide& back = rayLeaves[l].back;
            front.open = lists.sky[2 * l];
            back.open = lists.sky[2 * l + 1];
            front.sky = environment.lookup(samples[l].normal) * front.open;
            back.sky = environment.lookup(-samples[l].normal) * back.open;
            const glm::dvec3 moreFront = (front.sky - leaves[l].front.sky) / texture, moreBack = (back.sky - leaves[l].back.sky) / texture;
            (*terms)[l].front += front.reflectance * moreFront + back.transmittance * moreBack;
            (*terms)[l].back += back.reflectance * moreBack + front.transmittance * moreFront;
        }
        gathered = gatherNeighbourLight(lists, rayLeaves, field.radiance, environment.lookup(glm::dvec3(0.0, 1.0, 0.0)));
        *network = std::make_shared<const LeafLightNetwork>(LeafLightNetwork{lists, rayLeaves, coverage});
    } else {
        for (size_t l = 0; l < leaves.size(); ++l) {
            gathered[2 * l] = (1.0 - leaves[l].front.open) * field.radiance;
            gathered[2 * l + 1] = (1.0 - leaves[l].back.open) * field.radiance;
        }
    }
    for (size_t l = 0; l < leaves.size(); ++l) {
        const glm::dvec3 texture = glm::max(textureMeans[l], glm::dvec3(1e-6));
        const glm::dvec3 onFront = gathered[2 * l] / texture, onBack = gathered[2 * l + 1] / texture;
        const BounceSide& front = leaves[l].front;
        const BounceSide& back = leaves[l].back;
        (*terms)[l].front += front.reflectance * onFront + back.transmittance * onBack;
        (*terms)[l].back += back.reflectance * onBack + front.transmittance * onFront;
    }
    return field;
}

// Eq. 3 is linear in C and C': A_front = C F + alpha C' B', A_back = C' B + alpha C F with F, B the
// lit terms of the front and back side. One computeAmbient with (C, C') = (1, 0) gives (F, alpha F),
// one with (0, 1) gives (alpha B, B); each leaf then combines them with its own colours.
Result ambientTerms(const Scene& scene, const SceneBakeSettings& settings, const std::vector<LeafSample>& samples,
                    double texelArea, std::vector<AmbientTerm>* terms, LeafBounceRecord* record, std::string* error) {
    AmbientParams params;
    params.exponent = settings.exponent;
    params.normalisation = settings.normalisation;
    params.referenceCount = settings.referenceCount;
    const Environment environment =
        settings.environment ? *settings.environment : Environment::constant(settings.ambientColor);
    std::vector<AmbientTerm> frontLit, backLit;
    std::string problem;
    params.frontColor = glm::dvec3(1.0);
    params.backColor = glm::dvec3(0.0);
    Result r = computeAmbient(params, environment, samples, texelArea, &frontLit, &problem);
    params.frontColor = glm::dvec3(0.0);
    params.backColor = glm::dvec3(1.0);
    if (r == Result::Success) r = computeAmbient(params, environment, samples, texelArea, &backLit, &problem);
    if (r != Result::Success) return failWith(r, error, "Eq. 3 (canopy::computeAmbient) refused the bake: " + problem);
    *terms = frontLit;
    std::vector<BounceLeaf> bounce(settings.leafBounce ? terms->size() : 0);
    std::vector<glm::dvec3> textureMean(bounce.size());
    const std::vector<glm::dvec3> materialTextureMeans = settings.leafBounce ? baseColorTextureMeans(scene) : std::vector<glm::dvec3>{};
    for (size_t l = 0; l < terms->size(); ++l) {
        const glm::dvec3 material = materialColor(scene, uint32_t(l));
        const glm::dvec3 c = settings.frontColor.value_or(material), cBack = settings.backColor.value_or(material);
        (*terms)[l].front = c * frontLit[l].front + cBack * backLit[l].front;
        (*terms)[l].back = cBack * backLit[l].back + c * frontLit[l].back;
        if (!settings.leafBounce) continue;
        const LeafSample& s = samples[l];
        textureMean[l] = textureMeanOf(scene, materialTextureMeans, uint32_t(l));
        const auto side = [&](double ratio, const glm::dvec3& toward, const glm::dvec3& colour) {
            const double open = ratio > 0.0 ? std::pow(ratio, settings.exponent) : 0.0;
            const glm::dvec3 albedo = colour * textureMean[l];
            return BounceSide{environment.lookup(toward) * open, open, albedo, s.transparency * albedo};
        };
        bounce[l] = {side(frontLit[l].ratioFront, s.normal, c), side(frontLit[l].ratioBack, -s.normal, cBack),
                     s.area * s.maskCoverage};
    }
    *record = {};
    if (!settings.leafBounce) return Result::Success;
    std::shared_ptr<const LeafLightNetwork> network;
    const LeafBounceField field = addLeafBounce(scene, settings, environment, bounce, textureMean, samples, terms, &network);
    *record = {true, glm::vec3(environment.lookup(glm::dvec3(0.0))), glm::vec3(field.radiance), glm::vec3(field.gain), network};
    return Result::Success;
}

// ---- per-vertex results ----

void writeVertexAttributes(Scene& scene, const std::vector<AmbientTerm>& terms, const std::vector<LeafSample>& samples) {
    for (Primitive& prim : scene.primitives) {
        if (prim.surface != SurfaceClass::Foliage) continue;
        const size_t n = prim.positions.size();
        prim.ambientFront.assign(n, glm::vec3(0.f));
        prim.ambientBack.assign(n, glm::vec3(0.f));
        prim.visibility.assign(n, glm::vec2(0.f));
        for (size_t v = 0; v < n && v < prim.leafIds.size(); ++v) {
            const uint32_t id = prim.leafIds[v];
            if (id == 0 || id > terms.size()) continue;
            prim.ambientFront[v] = glm::vec3(terms[id - 1].front);
            prim.ambientBack[v] = glm::vec3(terms[id - 1].back);
            prim.visibility[v] = glm::vec2(float(samples[id - 1].visibleFront), float(samples[id - 1].visibleBack));
        }
    }
}

std::string bakeSetSummary(const Scene& scene, const CanopyGeometry& geometry) {
    size_t occluders = 0;
    for (const Primitive& p : scene.primitives) occluders += p.surface == SurfaceClass::Occluder;
    return std::to_string(geometry.leafCount) + " leaves, " + std::to_string(occluders) + " occluder primitive(s), " +
           std::to_string(geometry.indices.size() / 3) + " triangles in the bake set, " +
           std::to_string(geometry.maskLayersCount) + " alpha mask(s)";
}

// One bake set: the whole scene, or (issue 13) one tree asset of an instanced scene.
Result bakeOneSet(Context* context, const SubmitAndWait& submitAndWait, Scene& scene, const SceneBakeSettings& settings,
                  SceneBakeResult* out, std::string* error) {
    const CanopyGeometry geometry = buildCanopyGeometry(scene, /*includeOccluders*/ true, settings.maskSize);
    if (settings.progress) settings.progress(bakeSetSummary(scene, geometry));
    GpuCounts gpu;
    if (Result r = countVisiblePixels(context, submitAndWait, geometry, settings, &gpu, error); r != Result::Success) return r;
    if (Result r = ambientFromCounts(scene, geometry, gpu.counts, gpu.framing, settings, out, error); r != Result::Success) return r;
    out->rasterNs = gpu.rasterNs;
    out->countNs = gpu.countNs;
    out->idCopyNs = gpu.idCopyNs;
    return Result::Success;
}

// The bake sets of a scene: every instance set with foliage is baked once, alone with its own
// occluders, in object space, and its instances share the result; the world-space primitives form
// one more set. Neighbouring instances do not darken each other's ambient (docs/bake.md).
std::vector<std::vector<uint32_t>> bakeSets(const Scene& scene) {
    std::vector<std::vector<uint32_t>> sets(scene.instanceSets.size() + 1);
    for (uint32_t p = 0; p < scene.primitives.size(); ++p) {
        const int set = scene.primitives[p].instanceSet;
        sets[set >= 0 && size_t(set) < scene.instanceSets.size() ? size_t(set) + 1 : 0].push_back(p);
    }
    std::vector<std::vector<uint32_t>> withFoliage;
    for (auto& set : sets)
        if (std::any_of(set.begin(), set.end(), [&](uint32_t p) { return scene.primitives[p].surface == SurfaceClass::Foliage; }))
            withFoliage.push_back(std::move(set));
    return withFoliage;
}

// The primitives of one bake set as a scene of their own, leaves renumbered from 1 (`leafOf[new id - 1]`
// = the scene's id).
Scene bakeSetScene(const Scene& scene, const std::vector<uint32_t>& primitives, std::vector<uint32_t>* leafOf) {
    Scene sub;
    sub.source = scene.source;
    sub.materials = scene.materials;
    sub.textures = scene.textures;
    leafOf->clear();
    std::vector<uint32_t> newId(scene.leaves.size(), 0);
    for (uint32_t p : primitives) {
        Primitive prim = scene.primitives[p];
        prim.instanceSet = -1;
        for (uint32_t& id : prim.leafIds) {
            if (id == 0 || id > scene.leaves.size()) continue;
            if (newId[id - 1] == 0) {
                Leaf leaf = scene.leaves[id - 1];
                leaf.primitive = uint32_t(sub.primitives.size());
                sub.leaves.push_back(leaf);
                leafOf->push_back(id);
                newId[id - 1] = uint32_t(sub.leaves.size());
            }
            id = newId[id - 1];
        }
        sub.primitives.push_back(std::move(prim));
    }
    return sub;
}

Result bakeSceneUnguarded(Context* context, const SubmitAndWait& submitAndWait, Scene& scene,
                          const SceneBakeSettings& settings, SceneBakeResult* result, std::string* error) {
    const auto start = std::chrono::steady_clock::now();
    if (!context) return refuse(error, "no canopy::Context given");
    if (!submitAndWait) return refuse(error, "no submit function given");
    if (!scene.hasFoliage()) return refuse(error, "the scene has no foliage to bake");
    if (Result r = checkSettings(settings, error); r != Result::Success) return r;
    SceneBakeResult out;
    if (scene.instanceSets.empty()) {
        if (Result r = bakeOneSet(context, submitAndWait, scene, settings, &out, error); r != Result::Success) return r;
    } else {
        // Baked into copies, written back only when every set succeeded: a failure leaves the scene alone.
        const std::vector<std::vector<uint32_t>> sets = bakeSets(scene);
        std::vector<Scene> baked(sets.size());
        out.leafCount = uint32_t(scene.leaves.size());
        out.samples.resize(scene.leaves.size());
        out.terms.resize(scene.leaves.size());
        for (size_t k = 0; k < sets.size(); ++k) {
            std::vector<uint32_t> leafOf;
            baked[k] = bakeSetScene(scene, sets[k], &leafOf);
            SceneBakeResult part;
            if (Result r = bakeOneSet(context, submitAndWait, baked[k], settings, &part, error); r != Result::Success) return r;
            for (size_t l = 0; l < leafOf.size(); ++l) {
                out.samples[leafOf[l] - 1] = part.samples[l];
                out.terms[leafOf[l] - 1] = part.terms[l];
            }
            if (k == 0) out.framing = part.framing;
            out.rasterNs += part.rasterNs;
            out.countNs += part.countNs;
            out.idCopyNs += part.idCopyNs;
        }
        for (size_t k = 0; k < sets.size(); ++k)
            for (size_t i = 0; i < sets[k].size(); ++i) {
                Primitive& target = scene.primitives[sets[k][i]];
                const Primitive& source = baked[k].primitives[i];
                if (target.surface != SurfaceClass::Foliage) continue;
                target.ambientFront = source.ambientFront;
                target.ambientBack = source.ambientBack;
                target.visibility = source.visibility;
            }
        scene.leafBounce = {};   // one record per asset: none for the whole scene
    }
    out.wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (result) *result = std::move(out);
    return Result::Success;
}

}  // namespace

Result ambientFromCounts(Scene& scene, const CanopyGeometry& geometry, const std::vector<uint32_t>& counts, const BakeFraming& framing,
                         const SceneBakeSettings& settings, SceneBakeResult* result, std::string* error) {
    if (counts.size() != 2 * size_t(geometry.leafCount) || geometry.leafCount != scene.leaves.size())
        return refuse(error, "ambientFromCounts: the counts do not hold 2 per leaf of the scene");
    SceneBakeResult out;
    out.leafCount = geometry.leafCount;
    out.samples = leafSamples(scene, geometry, counts);
    LeafBounceRecord bounce;
    if (Result r = ambientTerms(scene, settings, out.samples, framing.texelArea, &out.terms, &bounce, error); r != Result::Success)
        return r;
    scene.leafBounce = bounce;
    writeVertexAttributes(scene, out.terms, out.samples);
    out.framing = framing;
    if (result) *result = std::move(out);
    return Result::Success;
}

Result bakeScene(Context* context, const SubmitAndWait& submitAndWait, Scene& scene, const SceneBakeSettings& settings,
                 SceneBakeResult* result, std::string* error) {
    try {
        return bakeSceneUnguarded(context, submitAndWait, scene, settings, result, error);
    } catch (const std::bad_alloc&) {
        return failWith(Result::OutOfHostMemory, error, "the bake ran out of host memory");
    } catch (const std::exception& e) {
        return failWith(Result::InvalidArgument, error, std::string("the bake failed: ") + e.what());
    }
}

}  // namespace canopy::scene
