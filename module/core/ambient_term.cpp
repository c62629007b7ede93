// Eq. 3 (paper sect. 3.1) on the CPU: visible pixel counts -> baked ambient colour per leaf side.
// See canopy/ambient.h for the normalisations and the guards.
#include <canopy/ambient.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <new>

namespace canopy {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Same face order and bases as the bake views (canopy.h, BakeFraming): major axis, right, up.
struct CubeFace {
    glm::dvec3 axis, right, up;
};
constexpr CubeFace kCubeFaces[6] = {
    {{+1, 0, 0}, {0, 0, -1}, {0, 1, 0}}, {{-1, 0, 0}, {0, 0, +1}, {0, 1, 0}}, {{0, +1, 0}, {1, 0, 0}, {0, 0, -1}},
    {{0, -1, 0}, {1, 0, 0}, {0, 0, +1}}, {{0, 0, +1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}},
};

void setError(std::string* error, const char* format, ...) __attribute__((format(printf, 2, 3)));
void setError(std::string* error, const char* format, ...) {
    if (!error) return;
    char buffer[512];
    va_list args;
    va_start(args, format);
    std::vsnprintf(buffer, sizeof buffer, format, args);
    va_end(args);
    *error = buffer;
}

bool finite3(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Face and texel of a non-zero direction (major axis; ties go to the lower face index).
void cubeTexel(const glm::dvec3& d, uint32_t faceSize, uint32_t* face, uint32_t* col, uint32_t* row) {
    const glm::dvec3 a = glm::abs(d);
    uint32_t f;
    if (a.x >= a.y && a.x >= a.z) f = d.x >= 0 ? 0 : 1;
    else if (a.y >= a.z) f = d.y >= 0 ? 2 : 3;
    else f = d.z >= 0 ? 4 : 5;
    const double major = std::max({a.x, a.y, a.z});
    const double u = glm::dot(d, kCubeFaces[f].right) / major;   // [-1, 1]
    const double v = glm::dot(d, kCubeFaces[f].up) / major;
    const auto toIndex = [faceSize](double x) {
        const double i = std::floor(x * double(faceSize));
        return uint32_t(std::clamp(i, 0.0, double(faceSize - 1)));
    };
    *face = f;
    *col = toIndex(0.5 * (u + 1.0));
    *row = toIndex(0.5 * (1.0 - v));
}

glm::dvec3 texelCentreDirection(uint32_t face, uint32_t col, uint32_t row, uint32_t faceSize) {
    const double u = 2.0 * (col + 0.5) / faceSize - 1.0;
    const double v = 1.0 - 2.0 * (row + 0.5) / faceSize;
    const CubeFace& f = kCubeFaces[face];
    return f.axis + u * f.right + v * f.up;
}

// Solid angle of a cube texel (exact, from the area-element integral of the face).
double texelSolidAngle(uint32_t col, uint32_t row, uint32_t faceSize) {
    const auto corner = [](double x, double y) { return std::atan2(x * y, std::sqrt(x * x + y * y + 1.0)); };
    const double x0 = 2.0 * col / faceSize - 1.0, x1 = 2.0 * (col + 1) / faceSize - 1.0;
    const double y0 = 2.0 * row / faceSize - 1.0, y1 = 2.0 * (row + 1) / faceSize - 1.0;
    return corner(x1, y1) - corner(x0, y1) - corner(x1, y0) + corner(x0, y0);
}

glm::dvec3 equirectPixel(const float* pixels, uint32_t width, uint32_t channels, uint32_t x, uint32_t y) {
    const float* p = pixels + (size_t(y) * width + x) * channels;
    return {p[0], p[1], p[2]};
}

glm::dvec3 equirectBilinear(const float* pixels, uint32_t width, uint32_t height, uint32_t channels, const glm::dvec3& dir) {
    const glm::dvec3 d = glm::normalize(dir);
    const double u = 0.5 + std::atan2(d.x, -d.z) / (2.0 * kPi);
    const double v = std::acos(std::clamp(d.y, -1.0, 1.0)) / kPi;
    const double x = u * width - 0.5, y = std::clamp(v * height - 0.5, 0.0, double(height - 1));
    const double fx = std::floor(x), fy = std::floor(y);
    const double tx = x - fx, ty = y - fy;
    const auto wrapX = [width](double i) { return uint32_t(((int64_t(i) % width) + width) % width); };
    const uint32_t x0 = wrapX(fx), x1 = wrapX(fx + 1);
    const uint32_t y0 = uint32_t(fy), y1 = std::min(y0 + 1, height - 1);
    const glm::dvec3 top = glm::mix(equirectPixel(pixels, width, channels, x0, y0), equirectPixel(pixels, width, channels, x1, y0), tx);
    const glm::dvec3 bottom =
        glm::mix(equirectPixel(pixels, width, channels, x0, y1), equirectPixel(pixels, width, channels, x1, y1), tx);
    return glm::mix(top, bottom, ty);
}

double ratioOf(uint32_t visible, double reference) {
    if (visible == 0) return 0.0;
    if (!(reference > 0.0)) return 1.0;   // edge-on/degenerate reference but pixels seen: fully visible
    return std::min(double(visible) / reference, 1.0);
}

double darkening(double ratio, double exponent) { return ratio == 0.0 ? 0.0 : std::pow(ratio, exponent); }

}  // namespace

Environment Environment::constant(const glm::dvec3& color) {
    Environment e;
    e.constant_ = color;
    e.mean_ = color;
    return e;
}

Result Environment::fromEquirect(const float* pixels, uint32_t width, uint32_t height, uint32_t channels, uint32_t faceSize,
                                 Environment* out, std::string* error) {
    if (!out) return Result::InvalidArgument;
    if (!pixels || width == 0 || height == 0) {
        setError(error, "environment image: no pixels (%ux%u)", width, height);
        return Result::InvalidArgument;
    }
    if (width > 65536 || height > 65536) {
        setError(error, "environment image: %ux%u exceeds 65536 per side", width, height);
        return Result::InvalidArgument;
    }
    if (channels != 3 && channels != 4) {
        setError(error, "environment image: %u channels (expected 3 or 4)", channels);
        return Result::InvalidArgument;
    }
    if (faceSize < 1 || faceSize > 64) {
        setError(error, "environment cubemap face size %u is outside 1..64", faceSize);
        return Result::InvalidArgument;
    }
    for (uint32_t y = 0; y < height; ++y) {
        for (uint32_t x = 0; x < width; ++x) {
            const glm::dvec3 p = equirectPixel(pixels, width, channels, x, y);
            if (!finite3(p) || p.x < 0 || p.y < 0 || p.z < 0) {
                setError(error, "environment image: pixel (%u, %u) is negative or not finite", x, y);
                return Result::InvalidArgument;
            }
        }
    }
    try {
        const size_t texelCount = size_t(6) * faceSize * faceSize;
        std::vector<glm::dvec3> sum(texelCount, glm::dvec3(0.0));
        std::vector<double> weight(texelCount, 0.0);
        for (uint32_t y = 0; y < height; ++y) {
            const double theta0 = kPi * y / height, theta1 = kPi * (y + 1) / height;
            const double thetaC = kPi * (y + 0.5) / height;
            const double solidAngle = (2.0 * kPi / width) * (std::cos(theta0) - std::cos(theta1));
            for (uint32_t x = 0; x < width; ++x) {
                const double phi = ((x + 0.5) / width - 0.5) * 2.0 * kPi;
                const glm::dvec3 d(std::sin(thetaC) * std::sin(phi), std::cos(thetaC), -std::sin(thetaC) * std::cos(phi));
                uint32_t f, c, r;
                cubeTexel(d, faceSize, &f, &c, &r);
                const size_t i = (size_t(f) * faceSize + r) * faceSize + c;
                sum[i] += solidAngle * equirectPixel(pixels, width, channels, x, y);
                weight[i] += solidAngle;
            }
        }
        Environment e;
        e.faceSize_ = faceSize;
        e.texels_.resize(texelCount);
        glm::dvec3 total(0.0);
        double totalAngle = 0.0;
        for (uint32_t f = 0; f < 6; ++f) {
            for (uint32_t r = 0; r < faceSize; ++r) {
                for (uint32_t c = 0; c < faceSize; ++c) {
                    const size_t i = (size_t(f) * faceSize + r) * faceSize + c;
                    e.texels_[i] = weight[i] > 0.0 ? sum[i] / weight[i]
                                                   : equirectBilinear(pixels, width, height, channels,
                                                                      texelCentreDirection(f, c, r, faceSize));
                    const double angle = texelSolidAngle(c, r, faceSize);
                    total += angle * e.texels_[i];
                    totalAngle += angle;
                }
            }
        }
        e.mean_ = total / totalAngle;
        *out = std::move(e);
        return Result::Success;
    } catch (const std::bad_alloc&) {
        setError(error, "environment cubemap: out of host memory");
        return Result::OutOfHostMemory;
    }
}

glm::dvec3 Environment::lookup(const glm::dvec3& direction) const {
    if (faceSize_ == 0) return constant_;
    if (!finite3(direction) || glm::dot(direction, direction) == 0.0) return mean_;
    uint32_t f, c, r;
    cubeTexel(direction, faceSize_, &f, &c, &r);
    return texels_[(size_t(f) * faceSize_ + r) * faceSize_ + c];
}

double unoccludedPixelCount(const LeafSample& leaf, double texelArea) {
    const double length = glm::length(leaf.normal);
    if (!(length > 0.0) || !std::isfinite(length) || !(texelArea > 0.0)) return 0.0;
    const glm::dvec3 n = glm::abs(leaf.normal / length);
    return leaf.area * (n.x + n.y + n.z) * leaf.maskCoverage / texelArea;
}

Result computeAmbient(const AmbientParams& params, const Environment& environment, std::span<const LeafSample> leaves,
                      double texelArea, std::vector<AmbientTerm>* out, std::string* error) {
    if (!out) {
        setError(error, "computeAmbient: output vector is null");
        return Result::InvalidArgument;
    }
    if (!std::isfinite(params.exponent) || !(params.exponent > 0.0)) {
        setError(error, "AmbientParams.exponent n = %g: must be finite and > 0 (pow(0, n <= 0) is undefined)", params.exponent);
        return Result::InvalidArgument;
    }
    if (!std::isfinite(texelArea) || !(texelArea > 0.0)) {
        setError(error, "texelArea %g: must be finite and > 0 (BakeFraming::texelArea)", texelArea);
        return Result::InvalidArgument;
    }
    for (const auto& [name, color] : {std::pair{"frontColor", params.frontColor}, std::pair{"backColor", params.backColor}}) {
        if (!finite3(color) || color.x < 0 || color.y < 0 || color.z < 0) {
            setError(error, "AmbientParams.%s (%g, %g, %g) must be finite and >= 0", name, color.x, color.y, color.z);
            return Result::InvalidArgument;
        }
    }
    if (!std::isfinite(params.referenceCount)) {
        setError(error, "AmbientParams.referenceCount is not finite");
        return Result::InvalidArgument;
    }
    for (size_t i = 0; i < leaves.size(); ++i) {
        const LeafSample& l = leaves[i];
        const char* problem = nullptr;
        if (!finite3(l.normal)) problem = "normal is not finite";
        else if (!std::isfinite(l.area) || l.area < 0) problem = "area must be finite and >= 0";
        else if (!(l.maskCoverage >= 0.0 && l.maskCoverage <= 1.0)) problem = "maskCoverage must be in [0, 1]";
        else if (!(l.transparency >= 0.0 && l.transparency <= 1.0)) problem = "transparency must be in [0, 1]";
        if (problem) {
            setError(error, "leaf sample %zu (leaf id %zu): %s", i, i + 1, problem);
            return Result::InvalidArgument;
        }
    }
    try {
        std::vector<double> perLeaf(leaves.size());
        for (size_t i = 0; i < leaves.size(); ++i) perLeaf[i] = unoccludedPixelCount(leaves[i], texelArea);
        double paperReference = params.referenceCount;
        if (params.normalisation == Normalisation::Paper && !(paperReference > 0.0) && !perLeaf.empty()) {
            // The median leaf's own unoccluded count (upper median for an even number of leaves).
            std::vector<double> sorted = perLeaf;
            std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
            paperReference = sorted[sorted.size() / 2];
        }
        out->assign(leaves.size(), AmbientTerm{});
        for (size_t i = 0; i < leaves.size(); ++i) {
            const LeafSample& l = leaves[i];
            const double reference = params.normalisation == Normalisation::Paper ? paperReference : perLeaf[i];
            const double ratioFront = ratioOf(l.visibleFront, reference);
            const double ratioBack = ratioOf(l.visibleBack, reference);
            const glm::dvec3 lightFront = environment.lookup(l.normal);
            const glm::dvec3 lightBack = environment.lookup(-l.normal);
            const glm::dvec3 front = params.frontColor * lightFront * darkening(ratioFront, params.exponent);
            const glm::dvec3 back = params.backColor * lightBack * darkening(ratioBack, params.exponent);
            AmbientTerm& t = (*out)[i];
            t.front = front + l.transparency * back;
            t.back = back + l.transparency * front;
            t.ratioFront = ratioFront;
            t.ratioBack = ratioBack;
            t.referenceCount = reference;
        }
        return Result::Success;
    } catch (const std::bad_alloc&) {
        setError(error, "computeAmbient: out of host memory");
        return Result::OutOfHostMemory;
    }
}

namespace {
double cleanPositive(double x) { return std::isfinite(x) && x > 0.0 ? x : 0.0; }
glm::dvec3 cleanPositive3(const glm::dvec3& c) { return glm::dvec3(cleanPositive(c.x), cleanPositive(c.y), cleanPositive(c.z)); }
}  // namespace

void bounceLobes(const BounceSide& side, glm::dvec3* reflectance, glm::dvec3* transmittance) {
    const glm::dvec3 r = cleanPositive3(side.reflectance), t = cleanPositive3(side.transmittance);
    const glm::dvec3 sum = r + t, rho = glm::min(sum, glm::dvec3(kMaxBounceAlbedo));
    for (int c = 0; c < 3; ++c) {
        const double scale = sum[c] > 0.0 ? rho[c] / sum[c] : 0.0;
        (*reflectance)[c] = r[c] * scale;
        (*transmittance)[c] = t[c] * scale;
    }
}

LeafBounceField leafBounceField(std::span<const BounceLeaf> leaves) {
    const auto clean = cleanPositive;
    const auto clean3 = cleanPositive3;
    const auto albedo = [&](const BounceSide& s) {
        return glm::min(clean3(s.reflectance) + clean3(s.transmittance), glm::dvec3(kMaxBounceAlbedo));
    };
    const auto lobes = [](const BounceSide& s, glm::dvec3* r, glm::dvec3* t) { bounceLobes(s, r, t); };
    glm::dvec3 emitted(0.0), emittedAll(0.0), seenBlocked(0.0), sentToLeaves(0.0), kept(0.0), albedoSum(0.0);
    double blockedSum = 0.0;
    for (const BounceLeaf& leaf : leaves) {
        const double a = clean(leaf.area);
        if (a == 0.0) continue;
        const glm::dvec3 rhoFront = albedo(leaf.front), rhoBack = albedo(leaf.back);
        glm::dvec3 rFront, tFront, rBack, tBack;
        lobes(leaf.front, &rFront, &tFront);
        lobes(leaf.back, &rBack, &tBack);
        const double blockedFront = 1.0 - std::clamp(clean(leaf.front.open), 0.0, 1.0);
        const double blockedBack = 1.0 - std::clamp(clean(leaf.back.open), 0.0, 1.0);
        // What the leaf sends towards other leaves per unit irradiance on its front and on its back:
        // each side sends its radiance out over its blocked part only (reciprocity: the part of a
        // side's view that meets leaves is the part from which leaves see it).
        const glm::dvec3 fromFront = blockedFront * rFront + blockedBack * tFront;
        const glm::dvec3 fromBack = blockedBack * rBack + blockedFront * tBack;
        emitted += a * (fromFront * clean3(leaf.front.sky) + fromBack * clean3(leaf.back.sky));
        emittedAll += a * (rhoFront * clean3(leaf.front.sky) + rhoBack * clean3(leaf.back.sky));
        seenBlocked += a * (fromFront * blockedFront + fromBack * blockedBack);
        sentToLeaves += a * (fromFront + fromBack);
        blockedSum += a * (blockedFront + blockedBack);
        kept += a * (2.0 - rhoFront * blockedFront - rhoBack * blockedBack);
        albedoSum += a * (rhoFront + rhoBack);
    }
    LeafBounceField field;
    for (int c = 0; c < 3; ++c) {
        // blockedSum - seenBlocked >= (1 - kMaxBounceAlbedo) blockedSum > 0 whenever some side is blocked.
        // No side blocked: no leaf sees another, and L is the limit of a crown opening up, the mean of
        // what every side sends out (nothing receives it; crown_neighbours reads I - L).
        // kept >= 2 (1 - kMaxBounceAlbedo) sum a > 0 whenever some leaf has area.
        const double exchanged = blockedSum - seenBlocked[c];
        if (exchanged > 0.0) {
            field.radiance[c] = emitted[c] / exchanged;
            field.gain[c] = sentToLeaves[c] / exchanged;
        } else if (kept[c] > 0.0) {
            field.radiance[c] = emittedAll[c] / kept[c];
            field.gain[c] = albedoSum[c] / kept[c];
        }
    }
    return field;
}

}  // namespace canopy
