// The cascades' split distances (canopy::cascadeSplitDistance, CascadeCamera's rule in canopy.h)
// against values worked out by hand from the rule: lambda * logarithmic + (1 - lambda) * uniform
// between nearDistance and a far distance, which is shadowDistance for every split, or, with
// innerCascadesReach, that reach for the cascades before the last (split among themselves) while the
// last reaches shadowDistance. The inner splits then do not move when shadowDistance grows (a bigger
// scene's far plane), which is the point of the field (docs/lod.md "The vista"). Cameras the light
// pass refuses give 0. No device: the rule is pure.
#include <canopy/canopy.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace canopy;

namespace {

CascadeCamera cameraWith(float nearDistance, float shadowDistance, float lambda, float innerReach) {
    CascadeCamera c;
    c.nearDistance = nearDistance;
    c.shadowDistance = shadowDistance;
    c.splitLambda = lambda;
    c.innerCascadesReach = innerReach;
    return c;
}

}  // namespace

TEST(CascadeSplits, WithoutAnInnerReachEverySplitFollowsTheShadowDistance) {
    // Uniform (lambda 0), near 1, far 100, 4 cascades: 1 + 99 t for t = 1/4, 1/2, 3/4, then 100.
    const CascadeCamera uniform = cameraWith(1.f, 100.f, 0.f, 0.f);
    EXPECT_NEAR(cascadeSplitDistance(uniform, 4, 0), 25.75f, 1e-4f);
    EXPECT_NEAR(cascadeSplitDistance(uniform, 4, 1), 50.5f, 1e-4f);
    EXPECT_NEAR(cascadeSplitDistance(uniform, 4, 2), 75.25f, 1e-4f);
    EXPECT_EQ(cascadeSplitDistance(uniform, 4, 3), 100.f);
    // Logarithmic (lambda 1), near 1, far 1000, 3 cascades: 1000^(1/3) = 10, 1000^(2/3) = 100.
    const CascadeCamera logarithmic = cameraWith(1.f, 1000.f, 1.f, 0.f);
    EXPECT_NEAR(cascadeSplitDistance(logarithmic, 3, 0), 10.f, 1e-4f);
    EXPECT_NEAR(cascadeSplitDistance(logarithmic, 3, 1), 100.f, 1e-3f);
    EXPECT_EQ(cascadeSplitDistance(logarithmic, 3, 2), 1000.f);
    // The default mix (0.75), near 1, far 1000, 3 cascades: 0.75 * 10 + 0.25 * (1 + 999 / 3) = 91,
    // 0.75 * 100 + 0.25 * (1 + 1998 / 3) = 241.75.
    const CascadeCamera mixed = cameraWith(1.f, 1000.f, 0.75f, 0.f);
    EXPECT_NEAR(cascadeSplitDistance(mixed, 3, 0), 91.f, 1e-3f);
    EXPECT_NEAR(cascadeSplitDistance(mixed, 3, 1), 241.75f, 1e-3f);
    // One cascade reaches the shadow distance.
    EXPECT_EQ(cascadeSplitDistance(mixed, 1, 0), 1000.f);
}

TEST(CascadeSplits, AnInnerReachSplitsTheCascadesBeforeTheLastUpToIt) {
    // Near 1, reach 100, far 5000, 3 cascades, lambda 0.75: the first two split [1, 100] as two
    // cascades: 0.75 * 100^(1/2) + 0.25 * (1 + 99 / 2) = 20.125, then 100 exactly; the last 5000.
    const CascadeCamera c = cameraWith(1.f, 5000.f, 0.75f, 100.f);
    EXPECT_NEAR(cascadeSplitDistance(c, 3, 0), 20.125f, 1e-4f);
    EXPECT_NEAR(cascadeSplitDistance(c, 3, 1), 100.f, 1e-4f);
    EXPECT_EQ(cascadeSplitDistance(c, 3, 2), 5000.f);
    // 4 cascades, uniform, near 2, reach 32: 2 + 30 t for t = 1/3, 2/3, then 32, and the far distance.
    const CascadeCamera u = cameraWith(2.f, 900.f, 0.f, 32.f);
    EXPECT_NEAR(cascadeSplitDistance(u, 4, 0), 12.f, 1e-4f);
    EXPECT_NEAR(cascadeSplitDistance(u, 4, 1), 22.f, 1e-4f);
    EXPECT_NEAR(cascadeSplitDistance(u, 4, 2), 32.f, 1e-4f);
    EXPECT_EQ(cascadeSplitDistance(u, 4, 3), 900.f);
    // Two cascades: the first reaches the inner reach, whatever lambda.
    EXPECT_NEAR(cascadeSplitDistance(cameraWith(0.5f, 300.f, 0.3f, 40.f), 2, 0), 40.f, 1e-4f);
    // One cascade: the reach has nothing to split.
    EXPECT_EQ(cascadeSplitDistance(cameraWith(0.5f, 300.f, 0.3f, 40.f), 1, 0), 300.f);
    // A reach at the shadow distance: the last two cascades reach it alike.
    const CascadeCamera atFar = cameraWith(1.f, 100.f, 0.f, 100.f);
    EXPECT_NEAR(cascadeSplitDistance(atFar, 3, 0), 50.5f, 1e-4f);
    EXPECT_NEAR(cascadeSplitDistance(atFar, 3, 1), 100.f, 1e-4f);
}

TEST(CascadeSplits, TheInnerSplitsDoNotMoveWithTheShadowDistance) {
    // The vista's case: the far plane follows the scene (x3 for 10x the trees); with a reach the
    // inner splits stay, without one every split moves by nearly the same factor.
    for (float far : {800.f, 2400.f, 1e5f}) {
        SCOPED_TRACE(far);
        const CascadeCamera with = cameraWith(0.4f, far, 0.75f, 200.f);
        EXPECT_NEAR(cascadeSplitDistance(with, 3, 0), 0.75f * std::sqrt(0.4f * 200.f) + 0.25f * (0.4f + 199.6f / 2.f), 1e-3f);
        EXPECT_NEAR(cascadeSplitDistance(with, 3, 1), 200.f, 1e-3f);
        EXPECT_EQ(cascadeSplitDistance(with, 3, 2), far);
    }
    const float small = cascadeSplitDistance(cameraWith(0.4f, 800.f, 0.75f, 0.f), 3, 0);
    const float large = cascadeSplitDistance(cameraWith(0.4f, 2400.f, 0.75f, 0.f), 3, 0);
    EXPECT_GT(large / small, 2.5f) << "without a reach the first split follows the far distance";
}

TEST(CascadeSplits, RefusedCamerasGiveZero) {
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    for (float reach : {nan, inf, -1.f, 0.5f /* below near */, 1.f /* at near */, 101.f /* beyond the shadow distance */}) {
        SCOPED_TRACE(reach);
        EXPECT_EQ(cascadeSplitDistance(cameraWith(1.f, 100.f, 0.75f, reach), 3, 0), 0.f);
    }
    EXPECT_EQ(cascadeSplitDistance(cameraWith(1.f, 100.f, 1.5f, 0.f), 3, 0), 0.f) << "lambda outside [0, 1]";
    EXPECT_EQ(cascadeSplitDistance(cameraWith(1.f, 0.5f, 0.75f, 0.f), 3, 0), 0.f) << "shadow distance below near";
    EXPECT_EQ(cascadeSplitDistance(cameraWith(1.f, 100.f, 0.75f, 0.f), 3, 3), 0.f) << "cascade beyond the count";
    EXPECT_EQ(cascadeSplitDistance(cameraWith(1.f, 100.f, 0.75f, 0.f), 0, 0), 0.f) << "no cascades";
}
