// recordLightPassFrame: one frame of the light pass for a list of instanced foliage draws.
//
// Order of work, so that a refusal records nothing: validate the whole frame; fit the cascades
// (light_cascades.cpp); make sure every mesh has its pipeline; then record the uploads of meshes
// drawn for the first time, and per cascade one rendering into its layer with one instanced draw per
// FoliageDraw that survives culling.
//
// Instances from CPU arrays are culled one by one against each cascade's window (their object box
// through their transform, in the light basis); the survivors' transforms are folded with the
// cascade's light matrix on the CPU in double and written as three float rows into this record's
// slot of the ring, so the vertex stage computes light clip coordinates from object coordinates and
// a forest far from the origin keeps its precision (the push constant matrix is then the identity).
// Host-buffer transforms are bound in place and culled as one box per draw; the vertex stage applies
// the cascade matrix from the push constant after the host's object -> world rows.
//
// Wind (LightPassFrame::wind): meshes with wind streams are drawn by the kSpecWind pipeline, which
// poses each vertex in object space with glsl/canopy_wind.glsl before the instance rows. The wind's
// object-space direction comes from the rows and the push constant's windVector: the world direction
// for host rows (object -> world), L^-T w for CPU rows folded with the cascade's linear part L (so
// both give transpose(object -> world) * w). CPU-array meshes' boxes grow by the wind's reach.
#include <canopy/canopy_layouts.h>
#include <canopy/wind.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "light_pass_internal.h"

namespace canopy {

namespace {

// Coordinates beyond this are refused: the fitted matrices would lose every bit of the map's precision.
constexpr double kMaxWorldCoordinate = 1e18;
// FoliageDraw::leafGrowth above this is refused (a leaf 1000 times its size is no level of detail).
constexpr float kMaxLeafGrowth = 1000.f;

bool finite(const float* v, int n) {
    for (int i = 0; i < n; ++i)
        if (!std::isfinite(v[i])) return false;
    return true;
}

bool boxWithinLimit(const LightBox& box) {
    for (int k = 0; k < 3; ++k)
        if (!(std::abs(box.lo[k]) <= kMaxWorldCoordinate && std::abs(box.hi[k]) <= kMaxWorldCoordinate)) return false;
    return true;
}

// The light box of a host-transform draw's world bounds.
LightBox drawBox(const LightBasis& basis, const FoliageDraw& draw) {
    const double lo[3] = {draw.worldBoundsMin[0], draw.worldBoundsMin[1], draw.worldBoundsMin[2]};
    const double hi[3] = {draw.worldBoundsMax[0], draw.worldBoundsMax[1], draw.worldBoundsMax[2]};
    return lightBoxOfWorldBox(basis, lo, hi);
}

Result checkCamera(const Context* context, const LightPass* pass, const CascadeCamera* camera, const char* caller) {
    if (!camera) {
        if (pass->cascadeCount == 1) return Result::Success;
        context->message(MessageSeverity::Error, "%s: LightPassFrame.camera is null but the pass has %u cascades (they follow a camera)",
                         caller, pass->cascadeCount);
        return Result::InvalidArgument;
    }
    if (const char* problem = cascadeCameraProblem(*camera)) {
        context->message(MessageSeverity::Error, "%s: %s", caller, problem);
        return Result::InvalidArgument;
    }
    return Result::Success;
}

// A draw's level of detail in one layer (FoliageDraw or one of its cascadeDetail entries); `what`
// names it in messages ("" or "cascadeDetail[c].").
Result checkDetail(const Context* context, const FoliageMesh* mesh, const FoliageDetail& detail, uint32_t d, const char* what,
                   const char* caller) {
    if (detail.indexCount > mesh->indexCount || detail.indexCount % 3 != 0) {
        context->message(MessageSeverity::Error,
                         "%s: draws[%u].%sindexCount %u must be a multiple of 3 and at most the mesh's %u (0 = all)", caller, d,
                         what, detail.indexCount, mesh->indexCount);
        return Result::InvalidArgument;
    }
    if (!(std::isfinite(detail.countWeightScale) && detail.countWeightScale >= 0.f)) {
        context->message(MessageSeverity::Error, "%s: draws[%u].%scountWeightScale must be finite and >= 0", caller, d, what);
        return Result::InvalidArgument;
    }
    if (!(detail.leafGrowth > 0.f && detail.leafGrowth <= kMaxLeafGrowth)) {
        context->message(MessageSeverity::Error, "%s: draws[%u].%sleafGrowth must be in (0, %g]", caller, d, what,
                         double(kMaxLeafGrowth));
        return Result::InvalidArgument;
    }
    if (detail.leafGrowth != 1.f && !mesh->format.leafGrowth) {
        context->message(MessageSeverity::Error,
                         "%s: draws[%u].%sleafGrowth is not 1 but the mesh was made without FoliageMeshDesc::leafGrowth (no leaf "
                         "centres to grow about)",
                         caller, d, what);
        return Result::InvalidArgument;
    }
    return Result::Success;
}

FoliageDetail baseDetail(const FoliageDraw& draw) { return {draw.indexCount, draw.countWeightScale, draw.leafGrowth}; }

// The level of detail a draw has in layer c.
FoliageDetail layerDetail(const FoliageDraw& draw, uint32_t c) { return draw.cascadeDetail ? draw.cascadeDetail[c] : baseDetail(draw); }

// A bound on how much a CPU instance's transform lengthens a vector (its Frobenius norm >= the
// spectral norm), for the growth margin of its box.
double scaleBound(const float t[12]) {
    double sum = 0.0;
    for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) sum += double(t[4 * row + col]) * double(t[4 * row + col]);
    return std::sqrt(sum);
}

// Instance i's 12 floats of a CPU-array draw: records of transformStride bytes (48: packed rows; a
// host's larger records, e.g. rows then its own normal rows, are read in place, never copied).
const float* cpuTransform(const FoliageDraw& draw, uint32_t i) {
    return reinterpret_cast<const float*>(reinterpret_cast<const unsigned char*>(draw.transforms) + size_t(draw.transformStride) * i);
}

// One draw: its mesh, index range and transforms. *cpuInstances grows by its CPU-array instances,
// whose light boxes go to pass->instanceBoxes from there (while they fit; the capacity is checked
// after the last draw).
Result checkDraw(const LightPass* pass, const FoliageDraw& draw, uint32_t d, const LightBasis& basis, const WindDesc* wind,
                 const char* caller, uint64_t* cpuInstances) {
    const Context* context = pass->context;
    if (!draw.mesh || draw.mesh->context != pass->context) {
        context->message(MessageSeverity::Error, "%s: draws[%u].mesh is null or was made on another context", caller, d);
        return Result::InvalidArgument;
    }
    Result r = checkDetail(context, draw.mesh, baseDetail(draw), d, "", caller);
    for (uint32_t c = 0; r == Result::Success && draw.cascadeDetail && c < pass->cascadeCount; ++c) {
        char what[32];
        std::snprintf(what, sizeof what, "cascadeDetail[%u].", c);
        r = checkDetail(context, draw.mesh, draw.cascadeDetail[c], d, what, caller);
    }
    if (r != Result::Success) return r;
    if (countsWithStencil(pass->encoding) && !draw.mesh->meanOpacityKnown) {
        context->message(MessageSeverity::Error,
                         "%s: draws[%u].mesh reads its opacity from a host buffer, but the pass's stencil encoding counts "
                         "leaves unweighted and scales them by their mean opacity, which Canopy cannot read from host "
                         "buffers (use an RGBA encoding for this mesh's pass)",
                         caller, d);
        return Result::InvalidArgument;
    }
    if (draw.instanceCount == 0) return Result::Success;
    if ((draw.transforms != nullptr) == (draw.transformBuffer != VK_NULL_HANDLE)) {
        context->message(MessageSeverity::Error, "%s: draws[%u] needs exactly one of transforms (CPU) and transformBuffer (host)",
                         caller, d);
        return Result::InvalidArgument;
    }
    if (draw.transformBuffer) {
        if (draw.transformStride < layout::kInstanceStride || draw.transformStride % 4 != 0 || draw.transformOffset % 4 != 0 ||
            draw.transformStride > context->properties.limits.maxVertexInputBindingStride) {
            context->message(MessageSeverity::Error,
                             "%s: draws[%u].transformStride %u must be >= 48, <= maxVertexInputBindingStride, and it and "
                             "transformOffset multiples of 4",
                             caller, d, draw.transformStride);
            return Result::InvalidArgument;
        }
        const float *lo = draw.worldBoundsMin, *hi = draw.worldBoundsMax;
        const bool ordered = lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2];
        if (!finite(lo, 3) || !finite(hi, 3) || !ordered || !boxWithinLimit(drawBox(basis, draw))) {
            context->message(MessageSeverity::Error,
                             "%s: draws[%u].worldBoundsMin/Max must be finite, ordered and within 1e18 (they enclose the "
                             "instances of a transformBuffer draw)",
                             caller, d);
            return Result::InvalidArgument;
        }
        return Result::Success;
    }
    if (draw.transformStride < layout::kInstanceStride || draw.transformStride % 4 != 0 ||
        reinterpret_cast<uintptr_t>(draw.transforms) % alignof(float) != 0) {
        context->message(MessageSeverity::Error,
                         "%s: draws[%u].transformStride %u must be >= 48 and a multiple of 4, and transforms aligned to a float",
                         caller, d, draw.transformStride);
        return Result::InvalidArgument;
    }
    float lo[3], hi[3];
    meshBounds(draw.mesh, wind, lo, hi);
    for (uint32_t i = 0; i < draw.instanceCount; ++i) {
        const float* t = cpuTransform(draw, i);
        if (!finite(t, 12)) {
            context->message(MessageSeverity::Error, "%s: draws[%u] instance %u: the transform has a non-finite entry", caller, d, i);
            return Result::InvalidArgument;
        }
        LightBox box = lightBoxOfInstance(basis, lo, hi, t);
        box.growthMargin = double(draw.mesh->leafRadius) * scaleBound(t);  // level of detail: grown leaves
        if (*cpuInstances + i < pass->maxInstances) pass->instanceBoxes[*cpuInstances + i] = StoredLightBox::of(box);
        if (!boxWithinLimit(box)) {
            context->message(MessageSeverity::Error,
                             "%s: draws[%u] instance %u: the transform places the mesh beyond 1e18 units (scale or translation)",
                             caller, d, i);
            return Result::InvalidArgument;
        }
    }
    *cpuInstances += draw.instanceCount;
    return Result::Success;
}

// A spot or point light (canopy.h "Lights"): position, range, near distance, cones.
Result checkLocalLight(const Context* context, const LightDesc& light, const char* caller) {
    if (!finite(light.position, 3)) {
        context->message(MessageSeverity::Error, "%s: LightPassFrame.light.position (%g, %g, %g) must be finite", caller,
                         double(light.position[0]), double(light.position[1]), double(light.position[2]));
        return Result::InvalidArgument;
    }
    const float* p = light.position;
    if (!(std::abs(p[0]) <= kMaxWorldCoordinate && std::abs(p[1]) <= kMaxWorldCoordinate && std::abs(p[2]) <= kMaxWorldCoordinate)) {
        context->message(MessageSeverity::Error, "%s: LightPassFrame.light.position lies beyond 1e18 units", caller);
        return Result::InvalidArgument;
    }
    if (!(light.nearDistance >= 0.f) || !std::isfinite(light.nearDistance)) {
        context->message(MessageSeverity::Error, "%s: LightPassFrame.light.nearDistance %g must be finite and >= 0 (0: range x 1e-4)",
                         caller, double(light.nearDistance));
        return Result::InvalidArgument;
    }
    if (!(light.range > light.nearDistance) || !std::isfinite(light.range) || !(light.range > 0.f)) {
        context->message(MessageSeverity::Error,
                         "%s: LightPassFrame.light.range %g must be finite and greater than 0 and than nearDistance %g (the "
                         "map holds the distances between them)",
                         caller, double(light.range), double(light.nearDistance));
        return Result::InvalidArgument;
    }
    if (light.type != LightType::Spot) return Result::Success;
    if (!(light.outerConeDegrees > 0.f && light.outerConeDegrees <= kMaxSpotConeDegrees)) {
        context->message(MessageSeverity::Error,
                         "%s: LightPassFrame.light.outerConeDegrees %g must be in (0, %g]: a spot's one perspective layer "
                         "cannot hold a wider cone (use a point light)",
                         caller, double(light.outerConeDegrees), double(kMaxSpotConeDegrees));
        return Result::InvalidArgument;
    }
    if (!(light.innerConeDegrees >= 0.f && light.innerConeDegrees <= light.outerConeDegrees)) {
        context->message(MessageSeverity::Error, "%s: LightPassFrame.light.innerConeDegrees %g must be in [0, outerConeDegrees %g]",
                         caller, double(light.innerConeDegrees), double(light.outerConeDegrees));
        return Result::InvalidArgument;
    }
    return Result::Success;
}

Result checkFrame(const LightPass* pass, const LightPassFrame& frame, const char* caller, glm::dvec3* outDirection) {
    const Context* context = pass->context;
    if (uint32_t(frame.light.type) != uint32_t(pass->lightType)) {
        context->message(MessageSeverity::Error, "%s: LightPassFrame.light.type %u is not the pass's light type %u", caller,
                         uint32_t(frame.light.type), uint32_t(pass->lightType));
        return Result::InvalidArgument;
    }
    Result r = Result::Success;
    if (pass->lightType != LightType::Directional) r = checkLocalLight(context, frame.light, caller);
    if (r != Result::Success) return r;
    // A point light has no direction: its instance boxes are taken in the basis of straight down.
    const glm::dvec3 d = pass->lightType == LightType::Point
                             ? glm::dvec3(0.0, -1.0, 0.0)
                             : glm::dvec3(frame.light.direction[0], frame.light.direction[1], frame.light.direction[2]);
    const double length = glm::length(d);
    if (!std::isfinite(length) || length < 1e-12) {
        context->message(MessageSeverity::Error, "%s: the light direction (%g, %g, %g) must be finite and non-zero", caller,
                         double(frame.light.direction[0]), double(frame.light.direction[1]), double(frame.light.direction[2]));
        return Result::InvalidArgument;
    }
    *outDirection = d / length;
    // Spot and point maps depend on the light alone: a camera is allowed and ignored.
    if (pass->lightType == LightType::Directional) r = checkCamera(context, pass, frame.camera, caller);
    if (r != Result::Success) return r;
    if (frame.wind) {
        if (const char* problem = wind::problem(*frame.wind)) {
            context->message(MessageSeverity::Error, "%s: LightPassFrame.wind: %s", caller, problem);
            return Result::InvalidArgument;
        }
    }
    if (frame.drawCount > 0 && !frame.draws) {
        context->message(MessageSeverity::Error, "%s: LightPassFrame.draws is null with drawCount %u", caller, frame.drawCount);
        return Result::InvalidArgument;
    }
    const LightBasis basis = lightBasis(*outDirection);
    uint64_t cpuInstances = 0;
    for (uint32_t d = 0; d < frame.drawCount && r == Result::Success; ++d)
        r = checkDraw(pass, frame.draws[d], d, basis, frame.wind, caller, &cpuInstances);
    if (r == Result::Success && cpuInstances > pass->maxInstances) {
        context->message(MessageSeverity::Error,
                         "%s: %llu instances from CPU arrays exceed the pass's maxInstances %u (InstancedLightPassDesc)", caller,
                         static_cast<unsigned long long>(cpuInstances), pass->maxInstances);
        return Result::InvalidArgument;
    }
    return r == Result::Success ? checkSelfShadowFrame(pass, frame, *outDirection, caller) : r;
}

// Calls visit(box, draw) for the light box of every instance (CPU arrays: the boxes validation
// stored) or draw (host transforms; their world bounds hold grown leaves, canopy.h).
template <class Visit>
void forEachBox(const LightPass* pass, const LightPassFrame& frame, Visit&& visit) {
    uint32_t next = 0;
    for (uint32_t d = 0; d < frame.drawCount; ++d) {
        const FoliageDraw& draw = frame.draws[d];
        if (draw.instanceCount == 0) continue;
        if (draw.transformBuffer) {
            visit(drawBox(pass->basis, draw), draw);
            continue;
        }
        for (uint32_t i = 0; i < draw.instanceCount; ++i) visit(pass->instanceBoxes[next++].box(), draw);
    }
}

// The box a frame without a camera is fitted to: every instance's mesh box through its transform,
// or with LightMapFit::Foliage the outline of its mesh where Canopy knows the transform on the CPU
// (CPU-array instances).
LightBox fitBoxWithoutCamera(const LightPass* pass, const LightPassFrame& frame) {
    LightBox all;
    uint32_t next = 0;
    for (uint32_t d = 0; d < frame.drawCount; ++d) {
        const FoliageDraw& draw = frame.draws[d];
        if (draw.instanceCount == 0) continue;
        const FoliageOutline* outline = pass->fit == LightMapFit::Foliage ? draw.mesh->outline : nullptr;
        const double grow = windGrowth(draw.mesh, frame.wind);  // the outline is of the rest pose
        const float leafGrowth = layerDetail(draw, 0).leafGrowth;  // and of the leaves as given
        if (draw.transformBuffer) {
            all.add(drawBox(pass->basis, draw));  // host transforms: their world bounds hold grown leaves (canopy.h)
            continue;
        }
        for (uint32_t i = 0; i < draw.instanceCount; ++i, ++next) {
            LightBox box = outline ? lightBoxOfOutline(pass->basis, *outline, cpuTransform(draw, i), grow)
                                   : pass->instanceBoxes[next].box();
            box.growthMargin = pass->instanceBoxes[next].growthMargin;
            all.add(box.grown(leafGrowth));
        }
    }
    return all;
}

// Stencil encodings: what one counted leaf weighs, the mean opacity of the leaves the frame draws
// (each mesh's, weighted by the indices it draws times its instances).
float frameCountScale(const LightPassFrame& frame) {
    double weight = 0.0, sum = 0.0;
    for (uint32_t d = 0; d < frame.drawCount; ++d) {
        const FoliageDraw& draw = frame.draws[d];
        const double w = double(draw.indexCount ? draw.indexCount : draw.mesh->indexCount) * double(draw.instanceCount);
        sum += w * double(draw.mesh->meanOpacity);
        weight += w;
    }
    return weight > 0.0 ? float(sum / weight) : 1.f;
}

// The cascade windows of a camera: each one's sphere, snapped; depth from what overlaps it.
void fitCameraWindows(LightPass* pass, const LightPassFrame& frame) {
    CascadeSphere spheres[kMaxCascades];
    cascadeSpheres(*frame.camera, pass->cascadeCount, spheres);
    const uint32_t W = pass->lightMap.extent.width, H = pass->lightMap.extent.height;
    LightBox depth[kMaxCascades];
    for (uint32_t c = 0; c < pass->cascadeCount; ++c) {
        const double cx = glm::dot(spheres[c].centre, pass->basis.x), cy = glm::dot(spheres[c].centre, pass->basis.y);
        const double r = spheres[c].radius;
        pass->windows[c] = snappedWindow(cx - r, cy - r, 2.0 * r, 2.0 * r, W, H);
        pass->cascades[c].splitDistance = float(spheres[c].split);
    }
    forEachBox(pass, frame, [&](const LightBox& box, const FoliageDraw& draw) {
        for (uint32_t c = 0; c < pass->cascadeCount; ++c) {
            const LightBox grown = box.grown(layerDetail(draw, c).leafGrowth);
            if (pass->windows[c].overlaps(grown, W, H)) depth[c].add(grown);
        }
    });
    for (uint32_t c = 0; c < pass->cascadeCount; ++c) fitDepth(&pass->windows[c], depth[c].lo.z, depth[c].hi.z);
}

// A spot's or point's layers: each one's projection (light-relative), its world -> clip matrix for
// the shading side, and the fold of CPU instances (the translation to the light).
void fitLocalLight(LightPass* pass, const LightDesc& light) {
    LightDesc resolved = light;
    if (!(resolved.nearDistance > 0.f)) resolved.nearDistance = resolved.range * 1e-4f;
    pass->localLight = resolved;
    const glm::dvec3 position(light.position[0], light.position[1], light.position[2]);
    const double tanOuter = std::tan(double(light.outerConeDegrees) * M_PI / 180.0);
    for (uint32_t c = 0; c < pass->cascadeCount; ++c) {
        double projection[16];
        localLayerProjection(pass->lightType, pass->basis, c, resolved.nearDistance, resolved.range, tanOuter, projection);
        double world[16];
        std::memcpy(world, projection, sizeof world);
        for (int row = 0; row < 4; ++row)
            world[12 + row] = projection[12 + row] - (projection[row] * position.x + projection[4 + row] * position.y +
                                                      projection[8 + row] * position.z);
        double* fold = pass->worldToLight[c];
        for (int i = 0; i < 16; ++i) fold[i] = i % 5 == 0 ? 1.0 : 0.0;
        for (int k = 0; k < 3; ++k) fold[12 + k] = -position[k];
        LightCascade& layer = pass->cascades[c];
        for (int i = 0; i < 16; ++i) {
            pass->localProjection[c][i] = float(projection[i]);
            layer.worldToLight[i] = float(world[i]);
        }
        std::memcpy(layer.worldToLightPrecise, world, sizeof world);
        layer.splitDistance = 0.f;
        layer.texelSize = 0.f;  // angular: 2 tan(half angle) / width at distance 1
        layer.instancesDrawn = layer.drawsRecorded = 0;
        pass->windows[c] = LightWindow{};
    }
    pass->fitWithCamera = false;  // each layer draws the instances that reach it (localLayerMayHold)
}

// Whether a box in the light basis can reach layer c of a spot or point light. Its clip space has
// x = u.r, y = v.r, w = a.r for r = p - light (localLayerProjection): the layer holds |x| <= w and
// |y| <= w, four planes through the light, and a box whose eight corners all lie outside one of them
// misses the layer (a linear function's extremes on a box are at its corners). A box wholly beyond
// the range misses every layer. So a point light's instances go to the faces they reach, and spot
// and point lights skip the trees beyond their range.
bool localLayerMayHold(const LightPass* pass, uint32_t c, const LightBox& box) {
    const glm::dvec3 light(pass->localLight.position[0], pass->localLight.position[1], pass->localLight.position[2]);
    const glm::dvec3 lightInBasis(glm::dot(light, pass->basis.x), glm::dot(light, pass->basis.y), glm::dot(light, pass->basis.z));
    if (glm::length(glm::clamp(lightInBasis, box.lo, box.hi) - lightInBasis) > double(pass->localLight.range)) return false;
    const double* m = pass->cascades[c].worldToLightPrecise;
    bool inside[4] = {false, false, false, false};  // some corner inside w - x, w + x, w - y, w + y >= 0
    for (int k = 0; k < 8; ++k) {
        const glm::dvec3 b(k & 1 ? box.hi.x : box.lo.x, k & 2 ? box.hi.y : box.lo.y, k & 4 ? box.hi.z : box.lo.z);
        const glm::dvec3 p = b.x * pass->basis.x + b.y * pass->basis.y + b.z * pass->basis.z;
        double clip[4];
        for (int row = 0; row < 4; ++row) clip[row] = m[row] * p.x + m[4 + row] * p.y + m[8 + row] * p.z + m[12 + row];
        inside[0] |= clip[3] - clip[0] >= 0.0;
        inside[1] |= clip[3] + clip[0] >= 0.0;
        inside[2] |= clip[3] - clip[1] >= 0.0;
        inside[3] |= clip[3] + clip[1] >= 0.0;
    }
    return inside[0] && inside[1] && inside[2] && inside[3];
}

// Whether layer c draws what lies in `box`: the cascade's window (a camera-fitted sun), the layer's
// pyramid and range (spot, point), or everything (a sun fitted to the whole foliage).
bool layerMayHold(const LightPass* pass, uint32_t c, const LightBox& box) {
    if (pass->lightType != LightType::Directional) return localLayerMayHold(pass, c, box);
    return !pass->fitWithCamera || pass->windows[c].overlaps(box, pass->lightMap.extent.width, pass->lightMap.extent.height);
}

// The three light-clip rows of instance `t` in cascade `c`: the cascade's matrix times the
// object -> world rows, in double.
void foldInstance(const double m[16], const float t[12], float out[12]) {
    for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 4; ++col) {
            double v = col == 3 ? m[12 + row] : 0.0;
            for (int i = 0; i < 3; ++i) v += m[4 * i + row] * double(t[4 * i + col]);
            out[4 * row + col] = float(v);
        }
}

// LightPassFrame::keepMap: the map as the last raster left it, moved to the new consumer state only
// (when it differs).
Result recordKeptMap(LightPass* pass, VkCommandBuffer cmd, const ImageState& consumer, const char* caller) {
    if (pass->rasterCount == 0) {
        pass->context->message(MessageSeverity::Error, "%s: frame.keepMap before the pass has rasterised its map once", caller);
        return Result::InvalidArgument;
    }
    const ImageState from{pass->mapState.layout, pass->mapState.stage, VK_ACCESS_2_NONE};
    if (from.layout != consumer.layout || from.stage != consumer.stage || pass->mapState.access != consumer.access)
        mapBarriers(pass, cmd, from, from, consumer, consumer);
    pass->mapState = consumer;
    pass->lightMap.layout = consumer.layout;
    return Result::Success;
}

}  // namespace

Result fitLightPassFrame(LightPass* pass, const LightPassFrame& frame, const char* caller) noexcept {
    glm::dvec3 direction;
    Result r = checkFrame(pass, frame, caller, &direction);
    if (r != Result::Success) return r;
    pass->basis = lightBasis(direction);
    setSelfShadowLight(pass, frame, direction);
    if (pass->lightType != LightType::Directional) {
        fitLocalLight(pass, frame.light);
        if (countsWithStencil(pass->encoding)) pass->countScale = frameCountScale(frame);
        for (int k = 0; k < 3; ++k) pass->lightDirection[k] = float(direction[k]);
        return Result::Success;
    }
    pass->fitWithCamera = frame.camera != nullptr;
    const uint32_t W = pass->lightMap.extent.width, H = pass->lightMap.extent.height;
    if (frame.camera) {
        fitCameraWindows(pass, frame);
    } else {
        pass->windows[0] = fitWindowToBox(fitBoxWithoutCamera(pass, frame), W, H);
        pass->cascades[0].splitDistance = 0.f;
    }
    if (countsWithStencil(pass->encoding)) pass->countScale = frameCountScale(frame);
    for (uint32_t c = 0; c < pass->cascadeCount; ++c) {
        if (!windowMatrix(pass->basis, pass->windows[c], W, H, pass->worldToLight[c])) {
            pass->context->message(MessageSeverity::Error, "%s: the light projection fitted to the foliage bounds is not finite",
                                   caller);
            return Result::InvalidArgument;
        }
        for (int i = 0; i < 16; ++i) pass->cascades[c].worldToLight[i] = float(pass->worldToLight[c][i]);
        std::memcpy(pass->cascades[c].worldToLightPrecise, pass->worldToLight[c], sizeof pass->worldToLight[c]);
        pass->cascades[c].texelSize = float(pass->windows[c].texelX);
        pass->cascades[c].instancesDrawn = pass->cascades[c].drawsRecorded = 0;
    }
    for (int k = 0; k < 3; ++k) pass->lightDirection[k] = float(direction[k]);
    return Result::Success;
}

namespace {

// Everything before the renderings that can fail: pipelines for every mesh drawn.
Result preparePipelines(LightPass* pass, const LightPassFrame& frame) {
    for (uint32_t d = 0; d < frame.drawCount; ++d) {
        if (frame.draws[d].instanceCount == 0) continue;
        VkPipeline pipeline = VK_NULL_HANDLE;
        const Result r = lightPassPipeline(pass, drawFormat(frame.draws[d].mesh, frame.wind), &pipeline);
        if (r != Result::Success) return r;
    }
    return Result::Success;
}

// The wind of one draw as the vertex stage reads it (kSpecWind): windVector.xyz in the rows' space.
struct DrawWind {
    glm::vec4 vector{0.f}, phases{0.f};
};

// The wind vector for rows folded with cascade matrix m (column-major, double): L^-T w, L the linear
// part. The object-space direction the shader derives is then transpose(object -> world) * w.
glm::vec3 foldedWindVector(const double m[16], const glm::vec3& w) {
    const glm::dmat3 linear(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    return glm::vec3(glm::inverse(glm::transpose(linear)) * glm::dvec3(w));
}

// `hostRows`: the draw's rows map to world space (host transforms), else they were folded on the
// CPU. Spot and point lights subtract the light's position from host rows in the vertex stage.
void pushMatrix(const LightPass* pass, VkCommandBuffer cmd, const float* worldToLight, float maskCutoff,
                const DrawWind& wind = {}, const FoliageDetail& detail = {}, bool hostRows = false) {
    layout::LightPassPush push{};
    std::memcpy(&push.worldToLight[0][0], worldToLight, sizeof push.worldToLight);
    push.maskCutoff = glm::vec4(maskCutoff, detail.countWeightScale, detail.leafGrowth, 0.f);
    if (pass->lightType != LightType::Directional) {
        const LightDesc& light = pass->localLight;
        push.maskCutoff.w = light.nearDistance;
        const float inverseRange = 1.f / (light.range - light.nearDistance);
        push.localLight = hostRows ? glm::vec4(light.position[0], light.position[1], light.position[2], inverseRange)
                                   : glm::vec4(0.f, 0.f, 0.f, inverseRange);
    }
    push.windVector = wind.vector;
    push.windPhases = wind.phases;
    pass->context->vk.vkCmdPushConstants(cmd, pass->pipelineLayout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                                         sizeof push, &push);
}

}  // namespace

void pushHostRowsMatrix(const LightPass* pass, VkCommandBuffer cmd, const float* matrix, float maskCutoff) noexcept {
    pushMatrix(pass, cmd, matrix, maskCutoff, {}, {}, true);
}

namespace {

constexpr float kIdentity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

// The draws of one cascade. `ringBase` is this cascade's region of the record's ring slot.
void recordCascade(LightPass* pass, VkCommandBuffer cmd, const LightPassFrame& frame, uint32_t c, VkDeviceSize ringBase) {
    const auto& vk = pass->context->vk;
    LightCascade& stats = pass->cascades[c];
    auto* ring = static_cast<uint8_t*>(pass->ring.mapped);
    uint32_t written = 0;  // instances written into this cascade's region so far
    uint32_t boxes = 0;    // CPU instances of the frame so far (their index in pass->instanceBoxes)
    VkPipeline bound = VK_NULL_HANDLE;
    DrawWind hostWind, foldedWind;  // for host rows (world) and for CPU rows folded with this cascade
    if (frame.wind) {
        const layout::WindFrame block = wind::frameBlock(*frame.wind);
        hostWind = {block.direction, block.phases};
        foldedWind = {glm::vec4(foldedWindVector(pass->worldToLight[c], glm::vec3(block.direction)), block.direction.w),
                      block.phases};
    }
    for (uint32_t d = 0; d < frame.drawCount; ++d) {
        const FoliageDraw& draw = frame.draws[d];
        if (draw.instanceCount == 0) continue;
        const FoliageMesh* mesh = draw.mesh;
        uint32_t instances = 0;
        VkBuffer instanceBuffer = draw.transformBuffer;
        VkDeviceSize instanceOffset = draw.transformOffset, instanceStride = draw.transformStride;
        if (draw.transformBuffer) {
            if (layerMayHold(pass, c, drawBox(pass->basis, draw).grown(layerDetail(draw, c).leafGrowth))) instances = draw.instanceCount;
        } else {
            instanceBuffer = pass->ring.buffer;
            instanceOffset = ringBase + VkDeviceSize(written) * layout::kInstanceStride;
            instanceStride = layout::kInstanceStride;
            const StoredLightBox* box = pass->instanceBoxes + boxes;
            boxes += draw.instanceCount;
            const double growth = layerDetail(draw, c).leafGrowth;
            for (uint32_t i = 0; i < draw.instanceCount; ++i) {
                const float* t = cpuTransform(draw, i);
                if (!layerMayHold(pass, c, box[i].box().grown(growth))) continue;
                float rows[12];
                foldInstance(pass->worldToLight[c], t, rows);
                std::memcpy(ring + instanceOffset + VkDeviceSize(instances) * layout::kInstanceStride, rows, sizeof rows);
                ++instances;
            }
            written += instances;
        }
        if (instances == 0) continue;
        VkPipeline pipeline = VK_NULL_HANDLE;
        const MeshVertexFormat format = drawFormat(mesh, frame.wind);
        lightPassPipeline(pass, format, &pipeline);  // made by preparePipelines: cannot fail here
        pass->lastRecordWind |= format.wind;
        if (pipeline != bound) vk.vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline);
        bound = pipeline;
        vk.vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pass->pipelineLayout, 0, 1, &mesh->descriptorSet, 0, nullptr);
        // Directional: host rows take the layer's matrix, folded rows are light clip already. Spot,
        // point: both take the light-relative projection (host rows minus the position in the shader).
        const bool local = pass->lightType != LightType::Directional;
        const float* matrix = local ? pass->localProjection[c] : draw.transformBuffer ? stats.worldToLight : kIdentity;
        const FoliageDetail detail = layerDetail(draw, c);
        pushMatrix(pass, cmd, matrix, mesh->maskCutoff, draw.transformBuffer ? hostWind : foldedWind, detail,
                   draw.transformBuffer != VK_NULL_HANDLE);
        bindMeshStreams(pass->context, cmd, mesh, pass->defaults.buffer, instanceBuffer, instanceOffset, instanceStride);
        vk.vkCmdDrawIndexed(cmd, detail.indexCount ? detail.indexCount : mesh->indexCount, instances, 0, 0, 0);
        stats.instancesDrawn += instances;
        ++stats.drawsRecorded;
    }
}

}  // namespace

Result recordFrame(LightPass* pass, VkCommandBuffer cmd, const LightPassFrame& frame, const char* caller) noexcept {
    const Context* context = pass->context;
    const ImageState& consumer = frame.consumer;
    if (consumer.layout == VK_IMAGE_LAYOUT_UNDEFINED || consumer.layout == VK_IMAGE_LAYOUT_PREINITIALIZED) {
        context->message(MessageSeverity::Error, "%s: consumer.layout %d cannot be a destination layout", caller, int(consumer.layout));
        return Result::InvalidArgument;
    }
    if (frame.keepMap) {
        const Result kept = recordKeptMap(pass, cmd, consumer, caller);
        if (kept == Result::Success) recordSelfShadowMaps(pass, cmd, frame, consumer, false);
        return kept;
    }
    Result r = fitLightPassFrame(pass, frame, caller);
    if (r == Result::Success) r = preparePipelines(pass, frame);
    if (r == Result::Success) r = prepareSelfShadowPipelines(pass, frame);
    if (r != Result::Success) return r;
    pass->lastRecordWind = false;
    const auto& vk = context->vk;

    // Meshes drawn for the first time: their staging copy (the upload state lives in the mesh, so the
    // first record that draws it, in any pass, carries the copy).
    for (uint32_t d = 0; d < frame.drawCount; ++d)
        if (frame.draws[d].instanceCount > 0)
            recordFoliageMeshUpload(context, cmd, const_cast<FoliageMesh*>(frame.draws[d].mesh));
    const VkDeviceSize cascadeBytes = VkDeviceSize(pass->maxInstances) * layout::kInstanceStride;
    const VkDeviceSize slotBase = VkDeviceSize(pass->ringSlot % pass->framesInFlight) * pass->cascadeCount * cascadeBytes;
    if (pass->maxInstances > 0) pass->ringSlot = (pass->ringSlot + 1) % pass->framesInFlight;

    vk.vkCmdResetQueryPool(cmd, pass->queryPool, 0, 2);
    // From wherever the consumer left it; the contents are cleared, only the earlier reads must finish.
    // The count image (stencil encodings) goes to its attachment layout in a barrier of its own.
    const ImageState from{pass->mapState.layout, pass->mapState.stage, VK_ACCESS_2_NONE};
    mapBarriers(pass, cmd, from, from, kColourAttachment, kStencilAttachment);
    vk.vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, pass->queryPool, 0);
    // The initialising draw's shaders declare the push block and the mask set: give them defined
    // values (any mesh's set; a frame without meshes clears with the load op instead).
    pushMatrix(pass, cmd, kIdentity, 0.5f);
    bool setBound = false;
    for (uint32_t d = 0; d < frame.drawCount && !setBound; ++d) {
        vk.vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pass->pipelineLayout, 0, 1,
                                   &frame.draws[d].mesh->descriptorSet, 0, nullptr);
        setBound = true;
    }
    for (uint32_t c = 0; c < pass->cascadeCount; ++c) {
        beginMapRendering(pass, cmd, c, setBound);
        recordCascade(pass, cmd, frame, c, slotBase + c * cascadeBytes);
        endMapRendering(pass, cmd);
    }
    // The self-shadow maps whose slot changed (their time is the pass's), left in the consumer state.
    recordSelfShadowMaps(pass, cmd, frame, consumer, true);
    vk.vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, pass->queryPool, 1);
    const ImageState colourWritten{VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, kColourAttachment.stage,
                                   VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT};
    const ImageState stencilWritten{VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL, kStencilAttachment.stage,
                                    VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT};
    mapBarriers(pass, cmd, colourWritten, stencilWritten, consumer, consumer);
    pass->mapState = consumer;
    pass->lightMap.layout = consumer.layout;
    pass->timingRecorded = true;
    ++pass->rasterCount;
    return Result::Success;
}

}  // namespace canopy
