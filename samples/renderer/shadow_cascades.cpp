#include "shadow_cascades.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

#include "camera.h"

namespace canopy::render {

CascadeCamera cascadeCamera(const CascadeView& view) {
    CascadeCamera camera;
    for (int k = 0; k < 3; ++k) {
        camera.position[k] = view.position[k];
        camera.forward[k] = view.forward[k];
    }
    camera.tanHalfFovY = view.tanHalfFovY;
    camera.aspect = view.aspect;
    camera.nearDistance = view.nearDistance;
    camera.shadowDistance = view.shadowDistance;
    camera.splitLambda = view.splitLambda;
    camera.innerCascadesReach = view.innerCascadesReach;
    return camera;
}

ShadowCascades fitShadowMap(const glm::vec3& toLight, const Bounds& casters, const Bounds& all, uint32_t mapSize) {
    const Bounds& fit = casters.empty() ? all : casters;
    const glm::vec3 center = 0.5f * (all.lo + all.hi);
    const float radius = std::max(0.5f * glm::length(all.hi - all.lo), 1e-3f);
    const glm::vec3 lightUp = std::abs(toLight.y) > 0.99f ? glm::vec3(0.f, 0.f, 1.f) : glm::vec3(0.f, 1.f, 0.f);
    const glm::mat4 lightView = glm::lookAt(center + toLight * radius * 2.f, center, lightUp);
    Bounds window, depth;
    for (int corner = 0; corner < 8; ++corner) {
        auto pick = [corner](const Bounds& b) {
            return glm::vec3((corner & 1) ? b.hi.x : b.lo.x, (corner & 2) ? b.hi.y : b.lo.y, (corner & 4) ? b.hi.z : b.lo.z);
        };
        window.add(glm::vec3(lightView * glm::vec4(pick(fit), 1.f)));
        depth.add(glm::vec3(lightView * glm::vec4(pick(all), 1.f)));
    }
    const float pad = 0.02f * std::max(window.hi.x - window.lo.x, window.hi.y - window.lo.y) + 1e-3f;
    const glm::vec3 lo = window.lo - glm::vec3(pad), hi = window.hi + glm::vec3(pad);
    const float depthNear = -depth.hi.z - pad, depthFar = -depth.lo.z + pad;
    ShadowCascades out;
    out.count = 1;
    out.viewProj[0] = orthoVk(lo.x, hi.x, lo.y, hi.y, depthNear, depthFar) * lightView;
    const float texelWorld = std::max(hi.x - lo.x, hi.y - lo.y) / float(mapSize);
    out.params[0] = glm::vec4(1.5f * texelWorld, 2.f * texelWorld / (depthFar - depthNear), 1.f / float(mapSize), 0.f);
    return out;
}

ShadowCascades fitShadowCascades(const glm::vec3& toLight, const CascadeView& v, const Bounds& all, uint32_t mapSize,
                                 uint32_t count) {
    ShadowCascades out;
    out.count = std::clamp(count, 1u, kMaxShadowCascades);
    // A light basis from the direction alone (the grid never turns with the camera).
    const glm::dvec3 z = -glm::normalize(glm::dvec3(toLight));  // the way the light travels
    const glm::dvec3 helper = std::abs(z.y) < 0.99 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    const glm::dvec3 x = glm::normalize(glm::cross(helper, z)), y = glm::cross(z, x);
    // Depth along the light over the whole scene: every caster of a layer lies in front of it.
    double zLo = INFINITY, zHi = -INFINITY;
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 p((c & 1) ? all.hi.x : all.lo.x, (c & 2) ? all.hi.y : all.lo.y, (c & 4) ? all.hi.z : all.lo.z);
        zLo = std::min(zLo, glm::dot(p, z));
        zHi = std::max(zHi, glm::dot(p, z));
    }
    const double zPad = 1e-3 * std::max(1.0, zHi - zLo);
    zLo -= zPad;
    zHi += zPad;
    const CascadeCamera camera = cascadeCamera(v);
    const double n = v.nearDistance;
    const double tanY = v.tanHalfFovY, tanX = tanY * double(v.aspect), k2 = tanX * tanX + tanY * tanY;
    const glm::dvec3 position(v.position), forward = glm::normalize(glm::dvec3(v.forward));
    for (uint32_t c = 0; c < out.count; ++c) {
        double split = cascadeSplitDistance(camera, out.count, c);
        // 0 only for a camera the light pass would refuse (cascadeView makes none): a finite map all the same.
        if (!(split > 0.0)) split = v.shadowDistance;
        const double axial = std::min(0.5 * (split + n) * (1.0 + k2), split);
        const double radius = std::sqrt((split - axial) * (split - axial) + split * split * k2);
        const glm::dvec3 centre = position + forward * axial;
        // Snapped window: 2 * radius across, origin on whole texels of the light basis.
        const double texel = 2.0 * radius / double(mapSize - 4);
        const double ox = (std::floor((glm::dot(centre, x) - radius) / texel) - 1.0) * texel;
        const double oy = (std::floor((glm::dot(centre, y) - radius) / texel) - 1.0) * texel;
        const double span = texel * double(mapSize);
        glm::dmat4 m(0.0);  // world -> clip: x, y over the window to [-1, 1], depth zLo..zHi to [0, 1]
        for (int k = 0; k < 3; ++k) {
            m[k][0] = 2.0 / span * x[k];
            m[k][1] = 2.0 / span * y[k];
            m[k][2] = z[k] / (zHi - zLo);
        }
        m[3] = glm::dvec4(-2.0 * ox / span - 1.0, -2.0 * oy / span - 1.0, -zLo / (zHi - zLo), 1.0);
        out.viewProj[c] = glm::mat4(m);
        // Lookups stay a PCF radius and a texel inside the window, so the next cascade takes over.
        out.params[c] = glm::vec4(float(1.5 * texel), float(2.0 * texel / (zHi - zLo)), 1.f / float(mapSize),
                                  float(4.0 * 2.0 / double(mapSize)));
    }
    return out;
}

}  // namespace canopy::render
