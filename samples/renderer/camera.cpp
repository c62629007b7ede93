#include "camera.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace canopy::render {

namespace {

using Polygon = std::vector<glm::vec3>;

// Sutherland-Hodgman against one axis-aligned plane: keeps the side where sign * (p[axis] - value) <= 0.
// Points on the cut get the plane's coordinate exactly, so clipped bounds never creep past it.
Polygon clip(const Polygon& polygon, int axis, float value, float sign) {
    Polygon out;
    for (size_t i = 0; i < polygon.size(); ++i) {
        const glm::vec3& a = polygon[i];
        const glm::vec3& b = polygon[(i + 1) % polygon.size()];
        const float da = sign * (a[axis] - value), db = sign * (b[axis] - value);
        if (da <= 0.f) out.push_back(a);
        if ((da < 0.f && db > 0.f) || (da > 0.f && db < 0.f)) {
            glm::vec3 cut = a + (b - a) * (da / (da - db));
            cut[axis] = value;
            out.push_back(cut);
        }
    }
    return out;
}

void grow(glm::vec3* lo, glm::vec3* hi, const glm::vec3& p) {
    *lo = glm::min(*lo, p);
    *hi = glm::max(*hi, p);
}

// The receivers' triangles inside the box x in [lo.x, hi.x], z in [lo.z, hi.z], y <= hi.y.
// The world-space box of a primitive's finite positions, through every instance's transform (the
// object box's corners) for an instanced one.
void growByPrimitive(const scene::Scene& scene, const scene::Primitive& p, glm::vec3* lo, glm::vec3* hi) {
    glm::vec3 plo(INFINITY), phi(-INFINITY);
    for (const glm::vec3& v : p.positions)
        if (isFinite(v)) grow(&plo, &phi, v);
    if (!(plo.x <= phi.x)) return;
    if (p.instanceSet < 0 || size_t(p.instanceSet) >= scene.instanceSets.size()) {
        grow(lo, hi, plo);
        grow(lo, hi, phi);
        return;
    }
    for (const glm::mat4& m : scene.instanceSets[size_t(p.instanceSet)].transforms)
        for (int c = 0; c < 8; ++c) {
            const glm::vec3 w(m * glm::vec4((c & 1) ? phi.x : plo.x, (c & 2) ? phi.y : plo.y, (c & 4) ? phi.z : plo.z, 1.f));
            if (isFinite(w)) grow(lo, hi, w);
        }
}

void addReceiversUnder(const scene::Scene& scene, const glm::vec3& treeLo, const glm::vec3& treeHi, glm::vec3* lo,
                       glm::vec3* hi) {
    for (const scene::Primitive& p : scene.primitives) {
        if (p.surface != scene::SurfaceClass::Receiver) continue;
        if (p.instanceSet >= 0) {  // instanced receivers: their boxes, clipped to the tree's footprint
            glm::vec3 rlo(INFINITY), rhi(-INFINITY);
            growByPrimitive(scene, p, &rlo, &rhi);
            if (!(rlo.x <= rhi.x)) continue;
            const glm::vec3 clo(std::max(rlo.x, treeLo.x), rlo.y, std::max(rlo.z, treeLo.z));
            const glm::vec3 chi(std::min(rhi.x, treeHi.x), std::min(rhi.y, treeHi.y), std::min(rhi.z, treeHi.z));
            if (clo.x <= chi.x && clo.z <= chi.z && clo.y <= chi.y) grow(lo, hi, clo), grow(lo, hi, chi);
            continue;
        }
        for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
            Polygon polygon;
            for (size_t k = 0; k < 3; ++k)
                if (p.indices[t + k] < p.positions.size()) polygon.push_back(p.positions[p.indices[t + k]]);
            if (polygon.size() != 3 || !isFinite(polygon[0]) || !isFinite(polygon[1]) || !isFinite(polygon[2])) continue;
            polygon = clip(polygon, 0, treeLo.x, -1.f);
            polygon = clip(polygon, 0, treeHi.x, 1.f);
            polygon = clip(polygon, 2, treeLo.z, -1.f);
            polygon = clip(polygon, 2, treeHi.z, 1.f);
            polygon = clip(polygon, 1, treeHi.y, 1.f);
            for (const glm::vec3& v : polygon) grow(lo, hi, v);
        }
    }
}

}  // namespace

bool isFinite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

bool sceneBounds(const scene::Scene& scene, glm::vec3* lo, glm::vec3* hi) {
    *lo = glm::vec3(INFINITY);
    *hi = glm::vec3(-INFINITY);
    for (const scene::Primitive& p : scene.primitives) growByPrimitive(scene, p, lo, hi);
    return lo->x <= hi->x;
}

bool framingBounds(const scene::Scene& scene, glm::vec3* lo, glm::vec3* hi) {
    glm::vec3 treeLo(INFINITY), treeHi(-INFINITY);
    for (const scene::Primitive& p : scene.primitives)
        if (p.surface != scene::SurfaceClass::Receiver) growByPrimitive(scene, p, &treeLo, &treeHi);
    if (!(treeLo.x <= treeHi.x)) return sceneBounds(scene, lo, hi);
    *lo = treeLo;
    *hi = treeHi;
    addReceiversUnder(scene, treeLo, treeHi, lo, hi);
    return true;
}

Camera defaultCamera(const scene::Scene& scene, float aspect, float fovYDegrees) {
    glm::vec3 lo, hi;
    if (!framingBounds(scene, &lo, &hi)) lo = hi = glm::vec3(0.f);
    const glm::vec3 center = 0.5f * (lo + hi);
    const float radius = std::max(0.5f * glm::length(hi - lo), 1e-3f);
    const float fovY = glm::radians(fovYDegrees);
    const float fovX = 2.f * std::atan(std::tan(fovY * 0.5f) * aspect);
    const float distance = radius / std::sin(0.5f * std::min(fovX, fovY));
    Camera camera;
    camera.target = center;
    camera.position = center + glm::normalize(glm::vec3(0.75f, 0.35f, 1.0f)) * distance;
    camera.fovYDegrees = fovYDegrees;
    return camera;
}

bool resolveCamera(Camera camera, const glm::vec3* position, const glm::vec3* target, Camera* out, std::string* error) {
    if (target) camera.target = *target;
    if (position) camera.position = *position;
    if (!isFinite(camera.position) || !isFinite(camera.target) || glm::length(camera.position - camera.target) < 1e-6f) {
        *error = "the camera position and target must be finite and distinct";
        return false;
    }
    const glm::vec3 forward = glm::normalize(camera.target - camera.position);
    if (std::abs(forward.y) > 0.9999f) camera.up = glm::vec3(0.f, 0.f, -1.f);
    *out = camera;
    return true;
}

glm::mat4 perspectiveVk(float fovY, float aspect, float zNear, float zFar) {
    const float f = 1.f / std::tan(fovY * 0.5f);
    glm::mat4 m(0.f);
    m[0][0] = f / aspect;
    m[1][1] = -f;
    m[2][2] = zFar / (zNear - zFar);
    m[2][3] = -1.f;
    m[3][2] = zNear * zFar / (zNear - zFar);
    return m;
}

glm::mat4 orthoVk(float l, float r, float b, float t, float n, float f) {
    glm::mat4 m(1.f);
    m[0][0] = 2.f / (r - l);
    m[1][1] = 2.f / (t - b);
    m[2][2] = -1.f / (f - n);
    m[3][0] = -(r + l) / (r - l);
    m[3][1] = -(t + b) / (t - b);
    m[3][2] = -n / (f - n);
    return m;
}

void cameraDepthRange(const Camera& camera, const glm::vec3& sceneLo, const glm::vec3& sceneHi, float* zNear, float* zFar) {
    const glm::vec3 center = 0.5f * (sceneLo + sceneHi);
    const float radius = std::max(0.5f * glm::length(sceneHi - sceneLo), 1e-3f);
    const float distance = glm::length(camera.position - center);
    *zNear = std::max(distance - radius * 1.05f, radius * 1e-3f);
    *zFar = distance + radius * 1.05f;
}

glm::mat4 cameraViewProj(const Camera& camera, float aspect, const glm::vec3& sceneLo, const glm::vec3& sceneHi) {
    float zNear = 0.f, zFar = 0.f;
    cameraDepthRange(camera, sceneLo, sceneHi, &zNear, &zFar);
    const glm::mat4 view = glm::lookAt(camera.position, camera.target, camera.up);
    return perspectiveVk(glm::radians(camera.fovYDegrees), aspect, zNear, zFar) * view;
}

ViewFrustum viewFrustum(const glm::mat4& m) {
    // Gribb and Hartmann: the planes are sums of the matrix's rows (glm is column-major: row r is m[c][r]).
    const auto row = [&](int r) { return glm::vec4(m[0][r], m[1][r], m[2][r], m[3][r]); };
    ViewFrustum f;
    f.planes[0] = row(3) + row(0), f.planes[1] = row(3) - row(0);
    f.planes[2] = row(3) + row(1), f.planes[3] = row(3) - row(1);
    f.planes[4] = row(2), f.planes[5] = row(3) - row(2);  // depth in [0, w]
    return f;
}

bool ViewFrustum::holds(const glm::vec3& centre, float radius) const { return holdsCapsule(centre, centre, radius); }

bool ViewFrustum::holdsCapsule(const glm::vec3& a, const glm::vec3& b, float radius) const {
    // Outside one plane with both ends: the whole segment is (the signed distance is linear along it).
    for (const glm::vec4& p : planes) {
        const float reach = -radius * glm::length(glm::vec3(p));
        if (glm::dot(glm::vec3(p), a) + p.w < reach && glm::dot(glm::vec3(p), b) + p.w < reach) return false;
    }
    return true;
}

void instanceSphere(const glm::vec4 rows[3], const glm::vec3& lo, const glm::vec3& hi, glm::vec3* centre, float* radius) {
    const glm::vec4 mid(0.5f * (lo + hi), 1.f);
    *centre = glm::vec3(glm::dot(rows[0], mid), glm::dot(rows[1], mid), glm::dot(rows[2], mid));
    float scale = 0.f;  // the largest column of the 3x3 part
    for (int c = 0; c < 3; ++c) scale = std::max(scale, glm::length(glm::vec3(rows[0][c], rows[1][c], rows[2][c])));
    *radius = 0.5f * glm::length(hi - lo) * scale;
}

}  // namespace canopy::render
