// The sample renderer reads every light-map encoding (issue 16 item 4): the same scene rendered with
// RenderSettings::lightMapEncoding rgba32f, rgba16f, unorm16, stencil and stencil16 gives V (the AOV)
// within a stated tolerance of the exact ray cast (ctest/aov_reference.h) -- for a sun, a spot and a
// point light, the sun's cascades and the filtered lookup, i.e. every fetch form of the main shader --
// and the stencil encodings are read through their count image (stencil_counts = 1 in the pipelines).
#include <gtest/gtest.h>

#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "aov_reference.h"
#include "bench/renderer_figures.h"
#include "json_text.h"
#include "scene_renderer.h"
#include "test_host.h"
#include "test_scenes.h"

using namespace canopy;

namespace {

const std::vector<LightMapEncoding> kEveryEncoding = {LightMapEncoding::Rgba32f, LightMapEncoding::Rgba16f, LightMapEncoding::Rgba16Unorm,
                                                     LightMapEncoding::Rg32fStencil, LightMapEncoding::Rg16UnormStencil};
// The stencil encodings alone (the forms the RGBA ones share with rgba32f are read by the test above).
const std::vector<LightMapEncoding> kStencilEncodings = {LightMapEncoding::Rg32fStencil, LightMapEncoding::Rg16UnormStencil};

render::RenderSettings small() {
    render::RenderSettings s;
    // V against the ray cast of the leaf transparency alpha: the paper's leaf, whose light map passes
    // alpha straight (the physical leaf's V is its holes' alone, docs/lighting.md "The leaf").
    s.leafModel = render::LeafModel::Paper;
    s.width = 96;
    s.height = 72;
    s.lightMapSize = 256;
    s.shadowMapSize = 256;
    s.aovs = true;
    return s;
}

render::SceneLight spotLight() {
    render::SceneLight l;
    l.kind = canopy::LightType::Spot;
    l.position = {-3.f, 1.f, 2.f};
    l.direction = {0.6f, 0.5f, -0.4f};
    l.halfAngleDegrees = 30.f;
    return l;
}

render::SceneLight pointLight() {
    render::SceneLight l;
    l.kind = canopy::LightType::Point;
    l.position = {1.5f, 3.5f, 1.5f};
    return l;
}

struct EncodingError {
    std::vector<test::AovError> perLight;
    std::string features;
};

EncodingError renderAndMeasure(const scene::Scene& scene, const reference::LightCasters& casters, render::RenderSettings s,
                               LightMapEncoding encoding) {
    s.lightMapEncoding = encoding;
    render::RenderedImage img;
    render::RenderStats stats;
    std::string error;
    EncodingError out;
    EXPECT_TRUE(render::renderScene(*test::testHost(), scene, s, &img, &stats, &error)) << error;
    EXPECT_EQ(img.nonFiniteValues, 0u);
    out.features = test::compactJson(render::featuresJson(stats.features));
    const std::vector<render::SceneLight> lights = render::createdLights(s);
    for (uint32_t k = 0; k < lights.size() && !img.aov.empty(); ++k)
        out.perLight.push_back(test::aovError(bench::aovPlanesOf(img.aov, k), casters, bench::aovLightOf(lights[k]), 1e-3));
    return out;
}

// Each encoding against rgba32f's own error: the foliage and the shadowed receivers of every light
// within `leafSlack` / `groundSlack` of it (the encoding's added error), and a stencil encoding's
// pipelines read the counts. A count image not read (N = 0: V = 1 everywhere) misses by ~0.4.
void expectEncodingsNearTheRayCast(const scene::Scene& scene, const render::RenderSettings& s,
                                   const std::vector<LightMapEncoding>& encodings, double leafSlack, double groundSlack) {
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(scene);
    const EncodingError base = renderAndMeasure(scene, *casters, s, LightMapEncoding::Rgba32f);
    ASSERT_EQ(base.perLight.size(), render::createdLights(s).size());
    for (LightMapEncoding encoding : encodings) {
        const EncodingError e = renderAndMeasure(scene, *casters, s, encoding);
        const std::string name = render::lightMapEncodingName(encoding);
        const bool stencil = render::isStencilEncoding(encoding);
        EXPECT_NE(e.features.find(stencil ? "\"stencil_counts\":1,\"temporal_v\":0,\"leaf_model\":0" : "\"stencil_counts\":0,\"temporal_v\":0,\"leaf_model\":0"), std::string::npos) << name << e.features;
        EXPECT_NE(e.features.find(std::string("\"stencil_counts\":{\"enabled\":") + (stencil ? "true" : "false")), std::string::npos)
            << name;
        ASSERT_EQ(e.perLight.size(), base.perLight.size()) << name;
        for (size_t k = 0; k < e.perLight.size(); ++k) {
            const test::AovError& got = e.perLight[k];
            const test::AovError& ref = base.perLight[k];
            EXPECT_GT(got.foliage.pixels, 300u) << name << " light " << k;
            EXPECT_LE(got.foliage.meanAbsolute, ref.foliage.meanAbsolute + leafSlack)
                << name << " light " << k << ": foliage MAE " << got.foliage.meanAbsolute << " against rgba32f's " << ref.foliage.meanAbsolute;
            EXPECT_LT(got.foliage.meanAbsolute, 0.08) << name << " light " << k;
            EXPECT_LE(got.receiverShadowed.meanAbsolute, ref.receiverShadowed.meanAbsolute + groundSlack)
                << name << " light " << k << ": shadowed-ground MAE " << got.receiverShadowed.meanAbsolute << " against rgba32f's "
                << ref.receiverShadowed.meanAbsolute;
            std::printf("encoding=%s light=%zu foliage_mae=%.4f shadowed_ground_mae=%.4f (rgba32f %.4f / %.4f)\n", name.c_str(), k,
                        got.foliage.meanAbsolute, got.receiverShadowed.meanAbsolute, ref.foliage.meanAbsolute,
                        ref.receiverShadowed.meanAbsolute);
        }
    }
}

}  // namespace

// A sun, a spot and a point light on one tree (one leaf transparency): the single-map, spot and point
// fetches. With one leaf transparency no encoding adds more than 0.005 to the foliage or ground MAE
// (docs/lighting.md, "Encodings": the stencil's unweighted count is exact then; mixed transparencies
// are measured by canopy_lighting_error --mixed-transparency).
TEST(LightMapEncodings, SunSpotAndPointReadEveryEncoding) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene tree = test::makeTestTree(400, 3, true);
    render::RenderSettings s = small();
    s.lights = {render::SceneLight{}, spotLight(), pointLight()};
    expectEncodingsNearTheRayCast(tree, s, kEveryEncoding, 0.005, 0.005);
}

// The sun's camera-following cascades (the forest path, forced on one tree) and the filtered lookup
// (the 2x2 footprint of the single map): the cascade and footprint fetches of the stencil encodings.
TEST(LightMapEncodings, CascadesAndFilteredLookupReadTheStencilEncodings) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene tree = test::makeTestTree(400, 3, true);
    render::RenderSettings cascaded = small();
    cascaded.cascades = 2;
    expectEncodingsNearTheRayCast(tree, cascaded, kStencilEncodings, 0.005, 0.005);
    render::RenderSettings filtered = small();
    filtered.lightLookup = render::LightLookup::Filtered;
    expectEncodingsNearTheRayCast(tree, filtered, kStencilEncodings, 0.005, 0.005);
}

// --light-lookup acts on the sun's cascades too (issue 25 item 3: on an instanced forest it used to
// write a V byte-identical to the nearest lookup's). The filtered and smooth lookups through two
// cascades change V on the foliage, and stay within 0.02 of the nearest lookup's error against the
// exact ray cast (the footprints trade a little per-frame error for less flicker, docs/lights.md; on
// two 256^2 cascades, coarser than the one fitted map, measured +0.006 filtered, +0.014 smooth).
// Fails when the cascade path ignores the option (no pixel differs).
TEST(LightMapEncodings, FilteredAndSmoothLookupsActOnTheCascades) {
    CANOPY_REQUIRE_DEVICE();
    const scene::Scene tree = test::makeTestTree(400, 3, true);
    const std::unique_ptr<reference::LightCasters> casters = test::castersOf(tree);
    auto render = [&](render::LightLookup lookup, test::AovError* error) {
        render::RenderSettings s = small();
        s.cascades = 2;
        s.lightLookup = lookup;
        render::RenderedImage img;
        render::RenderStats stats;
        std::string message;
        EXPECT_TRUE(render::renderScene(*test::testHost(), tree, s, &img, &stats, &message)) << message;
        const test::AovPlanes planes = bench::aovPlanesOf(img.aov, 0);
        *error = test::aovError(planes, *casters, bench::aovLightOf(render::createdLights(s).front()), 1e-3);
        return planes;
    };
    test::AovError nearestError;
    const test::AovPlanes nearest = render(render::LightLookup::Nearest, &nearestError);
    for (render::LightLookup lookup : {render::LightLookup::Filtered, render::LightLookup::Smooth}) {
        test::AovError error;
        const test::AovPlanes planes = render(lookup, &error);
        ASSERT_EQ(planes.v.size(), nearest.v.size());
        size_t changed = 0, foliage = 0;
        for (size_t i = 0; i < planes.v.size(); ++i) {
            if (nearest.positionClass[i].w != 1.f) continue;
            ++foliage;
            changed += std::abs(planes.v[i] - nearest.v[i]) > 0.01f;
        }
        EXPECT_GT(foliage, 300u);
        EXPECT_GT(changed, foliage / 20) << "lookup " << int(lookup) << ": " << changed << " of " << foliage << " foliage pixels changed";
        EXPECT_LE(error.foliage.meanAbsolute, nearestError.foliage.meanAbsolute + 0.02)
            << "lookup " << int(lookup) << ": foliage MAE " << error.foliage.meanAbsolute << " against the nearest lookup's "
            << nearestError.foliage.meanAbsolute;
        std::printf("cascades=2 lookup=%d foliage_changed=%zu/%zu foliage_mae=%.4f (nearest %.4f)\n", int(lookup), changed, foliage,
                    error.foliage.meanAbsolute, nearestError.foliage.meanAbsolute);
    }
}

#ifdef CANOPY_RUNNER_PATH
// canopy render --light-map-encoding: a name that is not one of the five is refused naming the
// option, with a non-zero exit and no image written.
TEST(LightMapEncodingsRunner, UnknownEncodingIsRefusedWithNothingWritten) {
    const std::filesystem::path png = test::processTempDir() / "encoding.png";
    std::string err;
    EXPECT_NE(test::runCommand(std::string(CANOPY_RUNNER_PATH) + " render -o " + png.string() + " --light-map-encoding rgb8", &err), 0);
    EXPECT_NE(err.find("--light-map-encoding"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(png));
}
#endif
