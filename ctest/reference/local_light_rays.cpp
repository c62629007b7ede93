#include "local_light_rays.h"

#include <cmath>

namespace canopy::reference {

glm::dvec3 cubeTexelDirection(uint32_t face, uint32_t x, uint32_t y, uint32_t size) {
    const double sc = 2.0 * (double(x) + 0.5) / double(size) - 1.0;
    const double tc = 2.0 * (double(y) + 0.5) / double(size) - 1.0;
    // Vulkan spec table "Cube map face selection": (major axis, sc, tc) per face.
    glm::dvec3 d;
    switch (face) {
        case 0: d = glm::dvec3(1.0, -tc, -sc); break;   // +X: sc = -rz, tc = -ry
        case 1: d = glm::dvec3(-1.0, -tc, sc); break;   // -X: sc = +rz, tc = -ry
        case 2: d = glm::dvec3(sc, 1.0, tc); break;     // +Y: sc = +rx, tc = +rz
        case 3: d = glm::dvec3(sc, -1.0, -tc); break;   // -Y: sc = +rx, tc = -rz
        case 4: d = glm::dvec3(sc, -tc, 1.0); break;    // +Z: sc = +rx, tc = -ry
        default: d = glm::dvec3(-sc, -tc, -1.0); break; // -Z: sc = -rx, tc = -ry
    }
    return glm::normalize(d);
}

uint32_t cubeFaceOf(const glm::dvec3& r, glm::dvec2* st) {
    const glm::dvec3 a = glm::abs(r);
    uint32_t face;
    double sc, tc, ma;
    if (a.x >= a.y && a.x >= a.z) {
        face = r.x >= 0 ? 0 : 1;
        ma = a.x;
        sc = r.x >= 0 ? -r.z : r.z;
        tc = -r.y;
    } else if (a.y >= a.z) {
        face = r.y >= 0 ? 2 : 3;
        ma = a.y;
        sc = r.x;
        tc = r.y >= 0 ? r.z : -r.z;
    } else {
        face = r.z >= 0 ? 4 : 5;
        ma = a.z;
        sc = r.z >= 0 ? r.x : -r.x;
        tc = -r.y;
    }
    *st = glm::dvec2(0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0));
    return face;
}

glm::dvec3 perspectiveTexelDirection(const glm::dmat4& worldToClip, const glm::dvec3& lightPosition, uint32_t x, uint32_t y,
                                     uint32_t width, uint32_t height) {
    const glm::dmat4 inverse = glm::inverse(worldToClip);
    const glm::dvec4 clip(-1.0 + (2.0 * x + 1.0) / width, -1.0 + (2.0 * y + 1.0) / height, 0.5, 1.0);
    const glm::dvec4 world = inverse * clip;
    return glm::normalize(glm::dvec3(world) / world.w - lightPosition);
}

}  // namespace canopy::reference
