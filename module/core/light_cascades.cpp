// Where the light map's texels go: the CPU math of the fit, in double precision.
//
// Every window uses one light basis that depends on the light direction alone, a texel size that
// depends only on the extent being covered (quantised, so equal extents give bit-equal texels) and
// an origin that is a whole number of texels. Two fits follow from it:
//   * the single-tree fit (setLight, or a frame without a camera): the window over the light-space
//     box of everything drawn, so the camera never moves the grid and translating the foliage moves
//     it by whole texels only;
//   * cascades (a frame with a CascadeCamera): cascade c holds the bounding sphere of the view
//     frustum from the near plane to split c. The sphere's radius depends on the projection only,
//     so turning the camera keeps the texel size; its centre moves with the camera and the origin
//     snaps to whole texels, so the grid never crawls. Each cascade's depth range is fitted to the
//     instances it draws.
#include <algorithm>
#include <cmath>

#include "light_pass_internal.h"

namespace canopy {

// Rounds a texel size up to 7 significant bits (<= 1/64 relative waste). Texel sizes computed from
// the bounds of the same foliage at a different place differ in their last bits; rounding makes
// them identical so the snapped grid is the same lattice.
double quantiseTexelSize(double size) noexcept {
    int exponent = 0;
    const double mantissa = std::frexp(size, &exponent);  // [0.5, 1)
    return std::ldexp(std::ceil(mantissa * 128.0) / 128.0, exponent);
}

LightBasis lightBasis(const glm::dvec3& direction) noexcept {
    // A basis that depends on the direction only: any other input (camera, time) would move the grid.
    const glm::dvec3 helper = std::abs(direction.y) < 0.99 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    LightBasis basis;
    basis.z = direction;
    basis.x = glm::normalize(glm::cross(helper, direction));
    basis.y = glm::cross(direction, basis.x);
    return basis;
}

static LightBox boxOfCorners(const LightBasis& basis, const glm::dvec3* corners) {
    LightBox box;
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 l(glm::dot(corners[c], basis.x), glm::dot(corners[c], basis.y), glm::dot(corners[c], basis.z));
        box.lo = glm::min(box.lo, l);
        box.hi = glm::max(box.hi, l);
    }
    return box;
}

namespace {
float roundedDown(double v) {
    const float f = float(v);
    return double(f) > v ? std::nextafter(f, -INFINITY) : f;
}
float roundedUp(double v) {
    const float f = float(v);
    return double(f) < v ? std::nextafter(f, INFINITY) : f;
}
}  // namespace

StoredLightBox StoredLightBox::of(const LightBox& box) noexcept {
    StoredLightBox s;
    for (int k = 0; k < 3; ++k) {
        s.lo[k] = roundedDown(box.lo[k]);
        s.hi[k] = roundedUp(box.hi[k]);
    }
    s.growthMargin = roundedUp(box.growthMargin);
    return s;
}

LightBox StoredLightBox::box() const noexcept {
    LightBox b;
    b.lo = glm::dvec3(lo);
    b.hi = glm::dvec3(hi);
    b.growthMargin = double(growthMargin);
    return b;
}

LightBox lightBoxOfWorldBox(const LightBasis& basis, const double lo[3], const double hi[3]) noexcept {
    glm::dvec3 corners[8];
    for (int c = 0; c < 8; ++c) corners[c] = glm::dvec3(c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]);
    return boxOfCorners(basis, corners);
}

LightBox lightBoxOfInstance(const LightBasis& basis, const float boundsMin[3], const float boundsMax[3],
                            const float transform[12]) noexcept {
    glm::dvec3 corners[8];
    for (int c = 0; c < 8; ++c) {
        const double p[3] = {c & 1 ? boundsMax[0] : boundsMin[0], c & 2 ? boundsMax[1] : boundsMin[1],
                             c & 4 ? boundsMax[2] : boundsMin[2]};
        for (int row = 0; row < 3; ++row) {
            const float* r = transform + 4 * row;
            corners[c][row] = double(r[0]) * p[0] + double(r[1]) * p[1] + double(r[2]) * p[2] + double(r[3]);
        }
    }
    return boxOfCorners(basis, corners);
}

LightBox lightBoxOfOutline(const LightBasis& basis, const FoliageOutline& o, const float* transform, double grow) noexcept {
    // Each light axis as a linear function of object coordinates: coefficient[j] . p + offset[j].
    const glm::dvec3 axes[3] = {basis.x, basis.y, basis.z};
    glm::dvec3 coefficient[3];
    double offset[3];
    for (int j = 0; j < 3; ++j) {
        if (!transform) {
            coefficient[j] = axes[j];
            offset[j] = 0.0;
            continue;
        }
        // world = rows * p + t, so axis . world = (rows^T axis) . p + axis . t.
        for (int k = 0; k < 3; ++k)
            coefficient[j][k] = axes[j].x * transform[k] + axes[j].y * transform[4 + k] + axes[j].z * transform[8 + k];
        offset[j] = axes[j].x * transform[3] + axes[j].y * transform[7] + axes[j].z * transform[11];
    }
    LightBox box;
    for (uint32_t k = 0; k < kOutlineGrid; ++k)
        for (uint32_t i = 0; i < kOutlineGrid; ++i) {
            const uint32_t column = k * kOutlineGrid + i;
            if (!(o.xMin[column] <= o.xMax[column])) continue;  // empty
            const double y0 = o.origin[1] + o.cell[1] * i, z0 = o.origin[2] + o.cell[2] * k;
            const double lo[3] = {o.xMin[column] - grow, y0 - grow, z0 - grow};
            const double hi[3] = {o.xMax[column] + grow, y0 + o.cell[1] + grow, z0 + o.cell[2] + grow};
            // A linear function over a box: its least and greatest values at the corners, axis by axis.
            for (int j = 0; j < 3; ++j) {
                double least = offset[j], greatest = offset[j];
                for (int a = 0; a < 3; ++a) {
                    const double u = coefficient[j][a] * lo[a], v = coefficient[j][a] * hi[a];
                    least += std::min(u, v);
                    greatest += std::max(u, v);
                }
                box.lo[j] = std::min(box.lo[j], least);
                box.hi[j] = std::max(box.hi[j], greatest);
            }
        }
    return box;
}

static LightWindow snappedWindowWithFloor(double loX, double loY, double spanX, double spanY, double floorSize,
                                          uint32_t width, uint32_t height) {
    // Width-4 texels hold the span (plus a relative hair for rounding), so after snapping the origin
    // down by up to one texel and backing off one more, at least one texel of margin remains above.
    LightWindow w;
    w.texelX = quantiseTexelSize(std::max(spanX * (1.0 + 1e-6) / double(width - 4), floorSize));
    w.texelY = quantiseTexelSize(std::max(spanY * (1.0 + 1e-6) / double(height - 4), floorSize));
    w.originX = (std::floor(loX / w.texelX) - 1.0) * w.texelX;
    w.originY = (std::floor(loY / w.texelY) - 1.0) * w.texelY;
    return w;
}

LightWindow snappedWindow(double loX, double loY, double spanX, double spanY, uint32_t width, uint32_t height) noexcept {
    return snappedWindowWithFloor(loX, loY, spanX, spanY, std::max(std::max(spanX, spanY) * 1e-6, 1e-20), width, height);
}

void fitDepth(LightWindow* window, double loZ, double hiZ) noexcept {
    if (!(loZ <= hiZ)) {  // nothing drawn: any finite range
        window->zNear = 0.0;
        window->zFar = 1.0;
        return;
    }
    // Tight depth range with a small margin so the nearest and farthest leaves land inside [0, 1].
    const double span = hiZ - loZ;
    const double depthMargin = std::max(span * 1e-4, 1e-6 * std::max({1.0, std::abs(loZ), std::abs(hiZ)}));
    window->zNear = loZ - depthMargin;
    window->zFar = hiZ + depthMargin;
}

LightWindow fitWindowToBox(const LightBox& box, uint32_t width, uint32_t height) noexcept {
    if (box.empty()) {
        LightWindow w;
        fitDepth(&w, 1.0, 0.0);
        return w;
    }
    const glm::dvec3 span = box.hi - box.lo;
    const double largest = std::max({span.x, span.y, span.z});
    // A flat or point-like set must still give a finite, invertible matrix.
    const double floorSize = std::max(largest * 1e-6, 1e-20);
    LightWindow w = snappedWindowWithFloor(box.lo.x, box.lo.y, span.x, span.y, floorSize, width, height);
    fitDepth(&w, box.lo.z, box.hi.z);
    return w;
}

bool windowMatrix(const LightBasis& basis, const LightWindow& w, uint32_t width, uint32_t height, double m[16]) noexcept {
    const double scaleX = 2.0 / (double(width) * w.texelX);
    const double scaleY = 2.0 / (double(height) * w.texelY);
    const double scaleZ = 1.0 / (w.zFar - w.zNear);
    for (int i = 0; i < 16; ++i) m[i] = 0.0;
    for (int k = 0; k < 3; ++k) {
        m[4 * k + 0] = scaleX * basis.x[k];
        m[4 * k + 1] = scaleY * basis.y[k];
        m[4 * k + 2] = scaleZ * basis.z[k];
    }
    m[12] = -w.originX * scaleX - 1.0;
    m[13] = -w.originY * scaleY - 1.0;
    m[14] = -w.zNear * scaleZ;
    m[15] = 1.0;
    for (int i = 0; i < 16; ++i)
        if (!std::isfinite(float(m[i]))) return false;
    return true;
}

const char* cascadeCameraProblem(const CascadeCamera& camera) noexcept {
    const glm::dvec3 forward(camera.forward[0], camera.forward[1], camera.forward[2]);
    const double length = glm::length(forward);
    const bool positionFinite = std::isfinite(camera.position[0]) && std::isfinite(camera.position[1]) && std::isfinite(camera.position[2]);
    if (!positionFinite || !std::isfinite(length) || length < 1e-12)
        return "CascadeCamera position and forward must be finite, forward non-zero";
    if (!(camera.tanHalfFovY > 0.f && camera.tanHalfFovY < 1e6f) || !(camera.aspect > 0.f && camera.aspect < 1e6f))
        return "CascadeCamera tanHalfFovY and aspect must be in (0, 1e6)";
    if (!(camera.nearDistance > 0.f) || !(camera.shadowDistance > camera.nearDistance) || !std::isfinite(camera.shadowDistance))
        return "CascadeCamera needs 0 < nearDistance < shadowDistance (finite)";
    if (!(camera.splitLambda >= 0.f && camera.splitLambda <= 1.f)) return "CascadeCamera.splitLambda must be in [0, 1]";
    if (camera.innerCascadesReach != 0.f &&
        !(camera.innerCascadesReach > camera.nearDistance && camera.innerCascadesReach <= camera.shadowDistance))
        return "CascadeCamera.innerCascadesReach must be 0 or in (nearDistance, shadowDistance]";
    return nullptr;
}

double cascadeSplit(const CascadeCamera& camera, uint32_t count, uint32_t cascade) noexcept {
    const double n = camera.nearDistance, lambda = camera.splitLambda;
    if (cascade + 1 == count) return camera.shadowDistance;
    // With an inner reach the first count - 1 cascades split [n, reach] among themselves.
    const bool inner = camera.innerCascadesReach > 0.f;
    const double f = inner ? camera.innerCascadesReach : camera.shadowDistance;
    const double t = double(cascade + 1) / double(inner ? count - 1 : count);
    return lambda * n * std::pow(f / n, t) + (1.0 - lambda) * (n + (f - n) * t);
}

float cascadeSplitDistance(const CascadeCamera& camera, uint32_t count, uint32_t cascade) noexcept {
    if (cascade >= count || cascadeCameraProblem(camera)) return 0.f;
    return float(cascadeSplit(camera, count, cascade));
}

void cascadeSpheres(const CascadeCamera& camera, uint32_t count, CascadeSphere* out) noexcept {
    const double n = camera.nearDistance;
    const double tanY = camera.tanHalfFovY, tanX = tanY * double(camera.aspect);
    const double k2 = tanX * tanX + tanY * tanY;  // (corner distance from the axis / depth)^2
    const glm::dvec3 position(camera.position[0], camera.position[1], camera.position[2]);
    const glm::dvec3 forward = glm::normalize(glm::dvec3(camera.forward[0], camera.forward[1], camera.forward[2]));
    for (uint32_t c = 0; c < count; ++c) {
        const double split = cascadeSplit(camera, count, c);
        // The smallest sphere through the near and far corners of the frustum part [n, split] has its
        // centre on the axis at (split + n)(1 + k^2) / 2; beyond the far plane the far rectangle's
        // circumscribed sphere (centre on the far plane) already holds the near corners.
        const double axial = std::min(0.5 * (split + n) * (1.0 + k2), split);
        const double radius = std::sqrt((split - axial) * (split - axial) + split * split * k2);
        out[c].centre = position + forward * axial;
        out[c].radius = radius;
        out[c].split = split;
    }
}

// Spot and point layers (canopy.h "Lights"). The axes of each layer as rows on the light-relative
// position r: clip x = u.r, y = v.r, w = a.r, and z = A (a.r) + B with the projective near plane at
// n0 and the far plane at range. n0 is the near distance times the cosine of the layer's widest
// angle from its axis, so no point at distance >= near inside the layer is clipped; the depth the map
// stores is the distance (light_pass.frag), z only clips.
void localLayerProjection(LightType type, const LightBasis& basis, uint32_t layer, double nearDistance, double range,
                          double tanOuterCone, double out[16]) noexcept {
    glm::dvec3 u, v, a;
    double widestTan = 1.0;
    if (type == LightType::Spot) {
        u = basis.x / tanOuterCone;
        v = basis.y / tanOuterCone;
        a = basis.z;
        widestTan = tanOuterCone;
    } else {
        // Vulkan's cube faces (spec "Cube Map Face Selection"): sc = u.r / |r_major|, tc = v.r / |r_major|.
        static const double kFaces[6][3][3] = {
            {{0, 0, -1}, {0, -1, 0}, {1, 0, 0}},  {{0, 0, 1}, {0, -1, 0}, {-1, 0, 0}}, {{1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
            {{1, 0, 0}, {0, 0, -1}, {0, -1, 0}}, {{1, 0, 0}, {0, -1, 0}, {0, 0, 1}},  {{-1, 0, 0}, {0, -1, 0}, {0, 0, -1}}};
        const double(*f)[3] = kFaces[layer % 6];
        u = glm::dvec3(f[0][0], f[0][1], f[0][2]);
        v = glm::dvec3(f[1][0], f[1][1], f[1][2]);
        a = glm::dvec3(f[2][0], f[2][1], f[2][2]);
    }
    // The layer's corners lie sqrt(2) tan from the axis.
    const double n0 = nearDistance / std::sqrt(1.0 + 2.0 * widestTan * widestTan);
    const double A = range / (range - n0), B = -range * n0 / (range - n0);
    for (int i = 0; i < 16; ++i) out[i] = 0.0;
    for (int k = 0; k < 3; ++k) {
        out[4 * k + 0] = u[k];
        out[4 * k + 1] = v[k];
        out[4 * k + 2] = A * a[k];
        out[4 * k + 3] = a[k];
    }
    out[14] = B;
}

}  // namespace canopy
