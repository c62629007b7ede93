// Eq. 3 of the paper (sect. 3.1), on the CPU in double precision: the baked ambient colour of each
// side of each leaf from the bake's visible pixel counts.
//
//   A_side = C * I * (V / V0)^n + alpha * C' * I' * (V' / V0')^n
//
// C, I, V: colour, environment colour and visible pixel count of this side; C', I', V' those of the
// opposite side; alpha the leaf's transparency; n > 0 the darkening exponent. I is the environment
// looked up along the side's normal (the back side looks along -normal).
//
// V0, the unoccluded pixel count, comes in two normalisations:
//   * PerLeaf (default): V0 is the leaf's own unoccluded count over the six bake views. A planar
//     leaf of area a and unit normal n is seen, per side, in exactly the three views whose axis has
//     a positive component along that side's normal, with projected area a*|n_axis| in each, so
//       V0 = a * (|nx| + |ny| + |nz|) * maskCoverage / texelArea     (same for both sides).
//   * Paper: one V0 for every leaf, the count of "a reference leaf without occlusion". It is
//     AmbientParams::referenceCount when > 0, else the median of the leaves' PerLeaf V0 (so a leaf
//     of median size and orientation has ratio 1 when unoccluded). Ratios above 1 are clamped.
//
// Guards (never NaN): V / V0 is clamped to [0, 1]; V = 0 gives a term of exactly 0; V0 <= 0 (an
// edge-on or degenerate leaf) gives ratio 0 when V = 0 and 1 when the raster still saw pixels;
// n must be finite and > 0 (InvalidArgument otherwise), which makes pow(ratio, n) well defined.
#pragma once

#include <canopy/bake.h>
#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace canopy {

enum class Normalisation : uint8_t { PerLeaf, Paper };

struct AmbientParams {
    double exponent = 1.0;                      // n, finite and > 0
    Normalisation normalisation = Normalisation::PerLeaf;
    glm::dvec3 frontColor{1.0};                 // C of the front side (glTF counter-clockwise side)
    glm::dvec3 backColor{1.0};                  // C of the back side
    double referenceCount = 0.0;                // Paper: V0 in pixels; <= 0 = median leaf (see above)
};

struct LeafSample {
    uint32_t visibleFront = 0, visibleBack = 0; // bake counts (readBakeCounts)
    glm::dvec3 normal{0.0, 0.0, 1.0};           // front-side normal (need not be unit length; zero = degenerate)
    double area = 0.0;                          // leaf area in scene units^2 (both triangles of a quad)
    double maskCoverage = 1.0;                  // fraction of the leaf's area its alpha mask keeps, [0, 1]
    double transparency = 0.0;                  // alpha of Eq. 3, [0, 1]
};

struct AmbientTerm {
    glm::dvec3 front{0.0}, back{0.0};           // A of each side
    double ratioFront = 0.0, ratioBack = 0.0;   // clamped V / V0 (before the exponent)
    double referenceCount = 0.0;                // the V0 used (pixels)
};

// The environment light I: a constant colour, or a small cubemap downsampled from an
// equirectangular HDR image.
class Environment {
public:
    Environment() = default;
    static Environment constant(const glm::dvec3& color);
    // `pixels`: width*height*channels floats (channels 3 or 4; alpha ignored), row 0 at the top.
    // Equirectangular convention: direction d maps to u = 0.5 + atan2(d.x, -d.z) / (2 pi), v = acos(d.y) / pi
    // (+Y up at the top row, -Z at the centre column). Each cube texel (faceSize^2 per face, 1..64)
    // is the BOX average of the radiance over its solid angle: every source pixel adds its value
    // weighted by its own solid angle to the texel its centre direction falls in; a texel that no
    // source pixel centre reached (source smaller than the cube) takes the bilinear sample at its centre.
    // Lookups are nearest-texel on the face of the direction's major axis.
    static Result fromEquirect(const float* pixels, uint32_t width, uint32_t height, uint32_t channels, uint32_t faceSize,
                               Environment* out, std::string* error);

    glm::dvec3 lookup(const glm::dvec3& direction) const;   // zero direction: the mean over all texels
    bool isConstant() const { return faceSize_ == 0; }
    uint32_t faceSize() const { return faceSize_; }

private:
    glm::dvec3 constant_{1.0};
    uint32_t faceSize_ = 0;             // 0 = constant
    std::vector<glm::dvec3> texels_;    // 6 * faceSize^2, faces +X,-X,+Y,-Y,+Z,-Z
    glm::dvec3 mean_{1.0};
};

// Fills `out` (one AmbientTerm per sample). texelArea: BakeFraming::texelArea. On bad input returns
// InvalidArgument with `error` naming the field (and leaf index) and the problem.
Result computeAmbient(const AmbientParams& params, const Environment& environment, std::span<const LeafSample> leaves,
                      double texelArea, std::vector<AmbientTerm>* out, std::string* error);

// The PerLeaf V0 of one sample (pixels), as defined above.
double unoccludedPixelCount(const LeafSample& leaf, double texelArea);

// The leaf-to-leaf light Eq. 3 leaves out (issue 23 item 3; docs/bake.md, "The leaf-to-leaf light"):
// the part b = 1 - v of a side's sky that the bake finds blocked sees other leaves, which send back
// diffusely what they receive. A mean field over the bake set: every blocked direction sees the
// crown's mean leaf radiance L, the mean of
//   out_front = R_f E_f + T_b E_b,  out_back = R_b E_b + T_f E_f,  E_side = sky_side + b_side L
// over the sides as the leaves see them: each side weighted by its area and its blocked part b (by
// reciprocity a side is seen by leaves through the part of its view that meets leaves; a side that
// sees only sky is seen by none), so that the light the leaves send each other balances the light
// they receive from each other. Linear in L, solved in closed form (per channel):
//   L = sum a (F_f sky_f + F_b sky_b) / sum a (b_f + b_b - F_f b_f - F_b b_b),
//   F_f = b_f R_f + b_b T_f,  F_b = b_b R_b + b_f T_b  (what a leaf sends to leaves per unit
// irradiance on a side), R + T clamped to kMaxBounceAlbedo so that no leaf creates light. Exact where
// every side of every leaf sees the same mean (a homogeneous medium), and for two facing layers (the
// adding solution between them, any R and T). Weighting every side alike instead (the sky-facing sides,
// which no leaf sees, included) made the default tree's foliage sky 1.13x the path tracer's.
struct BounceSide {
    glm::dvec3 sky{0.0};            // the sky the side receives straight: I (V / V0)^n (Eq. 3's lit term)
    double open = 1.0;              // v = (V / V0)^n, the open part of its sky, [0, 1]
    glm::dvec3 reflectance{0.0};    // R: what the side reflects of its own irradiance
    glm::dvec3 transmittance{0.0};  // T: what the leaf passes from this side to the other
};
struct BounceLeaf {
    BounceSide front, back;
    double area = 0.0;              // one side's area (mask coverage applied), >= 0
};
inline constexpr double kMaxBounceAlbedo = 0.95;
// A side's R and T as the leaf-to-leaf light uses them: non-finite or negative parts 0, both scaled
// so that R + T <= kMaxBounceAlbedo per channel (no leaf sends out more than it gets).
void bounceLobes(const BounceSide& side, glm::dvec3* reflectance, glm::dvec3* transmittance);
struct LeafBounceField {
    glm::dvec3 radiance{0.0};   // L of the sky (the BounceSide::sky given)
    // L per unit of the leaves' mean first-scatter irradiance over all sides (area-weighted): the same
    // solve for a source that lights every side with the same D, sum a (F_f + F_b) / sum a (b_f + b_b -
    // F_f b_f - F_b b_b): the sun's mean-field scattered light (docs/lighting.md, crown_bounce).
    glm::dvec3 gain{0.0};
};
// Per channel; 0 for no leaves or no area. Non-finite or negative inputs count as 0.
LeafBounceField leafBounceField(std::span<const BounceLeaf> leaves);

}  // namespace canopy
