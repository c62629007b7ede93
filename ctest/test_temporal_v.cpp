// Temporal V in the sample renderer (RenderSettings::temporalV, issue 15 item 3; docs/lights.md "The
// moving sun"), against the exact ray cast (ctest/aov_reference.h) and the renderer without it:
//  * a sun turning 0.25 degrees a frame over a fixed camera: the frame-to-frame change of the foliage's
//    V over the exact's change at the same pixels falls below kFlickerBound, while the renderer
//    without temporal V stays above it (the bound tells the two apart), and the foliage's MAE against
//    the exact V stays within kMaeGrowth of the renderer's without it;
//  * a camera jump: the frame after it shows other surfaces at every pixel, so its history is rejected
//    and its V is the V of the renderer without temporal V, pixel for pixel; with the rejection
//    disabled (an unbounded tolerance) it is not (the test sees the rejection, not a blend that
//    happens to be idle). The first frame, with no history, equals the plain renderer's too;
//  * six lights (both V history images): with everything still, each light's blended V equals the
//    plain renderer's V of that light (a history read from another light's slot would not).
#include <canopy/scene.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "aov_reference.h"
#include "scene_renderer.h"
#include "test_host.h"

using namespace canopy;

namespace {

constexpr double kStepDegrees = 0.25;
constexpr uint32_t kFrames = 8;
// Measured (lavapipe): 1.45 with temporal V (the default weight 0.15), 4.33 without; foliage MAE
// 0.0359 against 0.0298 (the history lags the sun: docs/lights.md gives the weight's trade-off).
constexpr double kFlickerBound = 2.0;
constexpr double kMaeGrowth = 1.3;
// After the jump (lavapipe): no foliage pixel keeps a history at the default tolerance (0.1 pixel; 1.5 %
// at 0.25: the same points, seen from both views), against 44 % with no rejection.
constexpr double kJumpedShareBound = 0.01;
constexpr glm::vec3 kSun{-0.45f, -1.0f, -0.35f};

const scene::Scene& tree() {
    static const scene::Scene scene = [] {
        scene::ProceduralTreeParams params;
        params.leafCount = 1500;
        params.seed = 1;
        return scene::makeProceduralTree(params);
    }();
    return scene;
}

render::RenderSettings settings(bool temporal, float rejectPixels = render::RenderSettings{}.temporalRejectPixels) {
    render::RenderSettings s;
    // V against the ray cast of the leaf transparency alpha: the paper's leaf, whose light map passes
    // alpha straight (the physical leaf's V is its holes' alone, docs/lighting.md "The leaf").
    s.leafModel = render::LeafModel::Paper;
    s.width = 96;
    s.height = 72;
    s.lightMapSize = 512;
    s.aovs = true;
    s.temporalV = temporal;
    s.temporalRejectPixels = rejectPixels;
    return s;
}

glm::vec3 sunAt(double frame) {
    return glm::vec3(glm::rotate(glm::mat4(1.f), float(glm::radians(kStepDegrees * frame)), glm::vec3(0, 1, 0)) * glm::vec4(kSun, 0.f));
}

// The default camera turned `degrees` about the vertical through its target.
render::Camera orbited(const render::Camera& camera, float degrees) {
    render::Camera c = camera;
    const glm::mat4 turn = glm::rotate(glm::mat4(1.f), glm::radians(degrees), glm::vec3(0, 1, 0));
    c.position = camera.target + glm::vec3(turn * glm::vec4(camera.position - camera.target, 0.f));
    return c;
}

// One rendered frame: light 0's V and the exact V per pixel (NaN where not foliage).
struct Frame {
    std::vector<float> v, exact;
};

class Sequence {
public:
    explicit Sequence(const render::RenderSettings& s) {
        std::string error;
        renderer_ = render::SceneRenderer::create(*test::testHost(), tree(), s, &error);
        EXPECT_TRUE(renderer_ && renderer_->frameFromSettings(&frame_, &error)) << error;
        start_ = frame_.camera;
    }
    Frame render(double sunFrame, float orbitDegrees, const reference::LightCasters* casters) {
        Frame out;
        if (!renderer_) return out;
        frame_.lightDirection = sunAt(sunFrame);
        frame_.camera = orbited(start_, orbitDegrees);
        render::RenderedImage image;
        std::string error;
        EXPECT_TRUE(renderer_->renderFrame(frame_, &image, nullptr, &error)) << error;
        const render::AovImages& aov = image.aov;
        aov_ = aov;
        const size_t pixels = size_t(aov.width) * aov.height;
        out.v.resize(pixels);
        out.exact.assign(pixels, NAN);
        for (size_t i = 0; i < pixels && i * 4 + 3 < aov.position.size(); ++i) {
            out.v[i] = aov.visibility[i * 4];
            if (std::lround(aov.position[i * 4 + 3]) != 1) continue;  // not foliage
            const glm::dvec3 p(aov.position[i * 4], aov.position[i * 4 + 1], aov.position[i * 4 + 2]);
            out.exact[i] = casters ? float(casters->transmittance(p, glm::dvec3(frame_.lightDirection), 1e-3)) : 0.f;
        }
        return out;
    }
    // The last frame's AOVs (every light's V).
    const render::AovImages& aov() const { return aov_; }
    // A frame with its lights as created (still lights: RenderSettings::lights).
    void renderStill() {
        if (!renderer_) return;
        render::FrameParams frame = frame_;
        render::RenderedImage image;
        std::string error;
        EXPECT_TRUE(renderer_->renderFrame(frame, &image, nullptr, &error)) << error;
        aov_ = image.aov;
    }

private:
    render::AovImages aov_;
    std::unique_ptr<render::SceneRenderer> renderer_;
    render::FrameParams frame_;
    render::Camera start_;
};

struct Shimmer {
    double flickerRatio = 0.0, mae = 0.0;
};

// kFrames of the turning sun: mean |dV| over the exact's mean |dV| at the pixels foliage in both
// frames of a pair, and the mean |V - exact| over every foliage pixel.
Shimmer shimmer(bool temporal, const reference::LightCasters& casters) {
    Sequence sequence(settings(temporal));
    std::vector<Frame> frames;
    for (uint32_t f = 0; f < kFrames; ++f) frames.push_back(sequence.render(f, 0.f, &casters));
    double dv = 0.0, dExact = 0.0, error = 0.0;
    size_t pairs = 0, foliage = 0;
    for (size_t f = 0; f < frames.size(); ++f)
        for (size_t i = 0; i < frames[f].v.size(); ++i) {
            if (std::isnan(frames[f].exact[i])) continue;
            error += std::abs(frames[f].v[i] - frames[f].exact[i]);
            ++foliage;
            if (f == 0 || std::isnan(frames[f - 1].exact[i])) continue;
            dv += std::abs(frames[f].v[i] - frames[f - 1].v[i]);
            dExact += std::abs(frames[f].exact[i] - frames[f - 1].exact[i]);
            ++pairs;
        }
    EXPECT_GT(pairs, 1000u);
    EXPECT_GT(dExact, 0.0);
    return {dExact > 0.0 ? dv / dExact : 0.0, foliage ? error / double(foliage) : 0.0};
}

// Of the foliage pixels, the share whose V differs from `plain`'s by more than 1e-4.
double differingShare(const Frame& a, const Frame& plain) {
    size_t foliage = 0, differing = 0;
    for (size_t i = 0; i < a.v.size() && i < plain.v.size(); ++i) {
        if (std::isnan(plain.exact[i])) continue;
        ++foliage;
        differing += std::abs(a.v[i] - plain.v[i]) > 1e-4f;
    }
    EXPECT_GT(foliage, 500u);
    return foliage ? double(differing) / double(foliage) : 1.0;
}

}  // namespace

TEST(TemporalV, TurningSunFlickersLikeTheExactWithoutLosingAccuracy) {
    CANOPY_REQUIRE_DEVICE();
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(tree());
    const Shimmer plain = shimmer(false, *casters), temporal = shimmer(true, *casters);
    std::printf("flicker / exact: %.3f (without temporal V %.3f); foliage MAE %.4f (%.4f)\n", temporal.flickerRatio,
                plain.flickerRatio, temporal.mae, plain.mae);
    EXPECT_GT(plain.flickerRatio, kFlickerBound) << "the bound no longer tells the renderer without temporal V apart";
    EXPECT_LT(temporal.flickerRatio, kFlickerBound) << "without temporal V: " << plain.flickerRatio;
    EXPECT_LT(temporal.mae, kMaeGrowth * plain.mae) << "plain MAE " << plain.mae;
    EXPECT_LT(temporal.mae, 0.05);
}

TEST(TemporalV, CameraJumpRejectsTheHistory) {
    CANOPY_REQUIRE_DEVICE();
    // Three frames at the default camera, then the camera 60 degrees round the tree.
    const auto jumped = [](float rejectPixels, Frame* first) {
        Sequence sequence(settings(true, rejectPixels));
        *first = sequence.render(0, 0.f, nullptr);
        for (int f = 1; f < 3; ++f) sequence.render(f, 0.f, nullptr);
        return sequence.render(3, 60.f, nullptr);
    };
    Sequence plainSequence(settings(false));
    const Frame plainFirst = plainSequence.render(0, 0.f, nullptr), plainJumped = plainSequence.render(3, 60.f, nullptr);
    Frame first, unrejectedFirst;
    const Frame rejected = jumped(render::RenderSettings{}.temporalRejectPixels, &first);
    const Frame unrejected = jumped(1e6f, &unrejectedFirst);
    const double rejectedShare = differingShare(rejected, plainJumped), unrejectedShare = differingShare(unrejected, plainJumped);
    std::printf("camera jump: foliage pixels whose V differs from the plain renderer's: %.4f (no rejection: %.4f)\n", rejectedShare,
                unrejectedShare);
    EXPECT_EQ(differingShare(first, plainFirst), 0.0) << "the first frame has no history: V alone";
    // The few left are points the old view saw too, within the tolerance: their history is theirs.
    EXPECT_LT(rejectedShare, kJumpedShareBound);
    EXPECT_GT(unrejectedShare, 10 * kJumpedShareBound) << "with no rejection the jump should blend other surfaces' V";
}

TEST(TemporalV, EveryLightKeepsItsOwnHistory) {
    CANOPY_REQUIRE_DEVICE();
    // Six suns from around the tree: lights 0..3 in the first V history image, 4 and 5 in the second.
    const auto sixLights = [](bool temporal) {
        render::RenderSettings s = settings(temporal);
        s.width = 64;
        s.height = 48;
        s.lightMapSize = 256;
        for (int k = 0; k < 6; ++k) {
            render::SceneLight light;
            light.direction = sunAt(k * 60.0 / kStepDegrees) * glm::vec3(1.f, 0.6f + 0.1f * float(k), 1.f);
            s.lights.push_back(light);
        }
        return s;
    };
    Sequence temporal(sixLights(true)), plain(sixLights(false));
    for (int f = 0; f < 3; ++f) temporal.renderStill();
    plain.renderStill();
    const render::AovImages &a = temporal.aov(), &b = plain.aov();
    ASSERT_EQ(a.lightCount, 6u);
    ASSERT_EQ(b.lightCount, 6u);
    for (uint32_t k = 0; k < 6; ++k) {
        double worst = 0.0;
        size_t shadowed = 0;
        for (uint32_t y = 0; y < a.height; ++y)
            for (uint32_t x = 0; x < a.width; ++x) {
                if (std::lround(b.surfaceClass(x, y)) != 1) continue;
                shadowed += b.v(x, y, k) < 0.9f;
                worst = std::max(worst, double(std::abs(a.v(x, y, k) - b.v(x, y, k))));
            }
        EXPECT_GT(shadowed, 50u) << "light " << k << " shadows too few leaves to tell the histories apart";
        // The history is half precision: a still V settles within a few of its steps (2^-11 near 1).
        EXPECT_LT(worst, 4e-3) << "light " << k;
    }
}
