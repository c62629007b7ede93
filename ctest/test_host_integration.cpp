// The example host (samples/host_integration) against the independent ray cast: it runs the sample
// with --dump-maps and checks both light maps of its last frame -- the sun's and the spot's, each
// drawn from the host's own vertex and transform buffers -- texel by texel against ray casts of the
// same four trees (ctest/reference), so a light, an instance or a transform the sample drops fails
// here. The scene comes from the sample's demo_forest.h (its input); the maps are its output.
#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "demo_forest.h"
#include "instanced_scene.h"
#include "leaf_fixtures.h"
#include "light_map_compare.h"
#include "local_light_rays.h"
#include "test_host.h"

using namespace canopy;

namespace {

struct DumpedMap {
    LightType type = LightType::Directional;
    VkExtent2D extent{};
    double worldToLight[16]{};
    std::vector<float> texels;
};

// The sample's --dump-maps file (main.cpp, dumpMaps): the sun's map, then the spot's.
bool readDump(const std::filesystem::path& path, std::vector<DumpedMap>* maps) {
    std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "rb"), std::fclose);
    if (!file) return false;
    for (int m = 0; m < 2; ++m) {
        DumpedMap map;
        uint32_t header[3];
        if (std::fread(header, sizeof(header), 1, file.get()) != 1 || header[1] == 0 || header[1] > 4096 ||
            header[2] == 0 || header[2] > 4096)
            return false;
        map.type = LightType(header[0]);
        map.extent = {header[1], header[2]};
        map.texels.resize(size_t(header[1]) * header[2] * 4);
        if (std::fread(map.worldToLight, sizeof(map.worldToLight), 1, file.get()) != 1 ||
            std::fread(map.texels.data(), map.texels.size() * sizeof(float), 1, file.get()) != 1)
            return false;
        maps->push_back(std::move(map));
    }
    return true;
}

// The sample's tree, as the reference reads it (foliage only, as the sample's buffers hold it).
test::LeafMesh sampleTree() {
    const scene::CanopyGeometry tree = scene::buildCanopyGeometry(scene::makeProceduralTree(host_demo::treeParams()), false);
    // LeafMesh's fields in order: positions, texcoords, transparency, leafIds, maskLayers, indices, leafCount.
    return {tree.positions, {}, tree.leafTransparency, tree.leafIds, {}, tree.indices, tree.leafCount};
}

std::vector<reference::Transform34> sampleTransforms() {
    std::vector<reference::Transform34> transforms;
    for (const host_demo::Placement& p : host_demo::kPlacements) transforms.push_back(host_demo::instanceTransform(p));
    return transforms;
}

// Where `worldToLight` puts an instance's crown centre (x, y after the divide): every instance must be
// well inside both maps, or dropping it could go unseen.
glm::dvec2 crownInMap(const double worldToLight[16], const reference::Transform34& t) {
    const glm::dvec3 crown = reference::transformPoint(t, glm::dvec3(0.0, 0.65 * host_demo::treeParams().height, 0.0));
    const glm::dvec4 clip = test::matrixOf(worldToLight) * glm::dvec4(crown, 1.0);
    return glm::dvec2(clip) / clip.w;
}

}  // namespace

TEST(HostIntegration, BothLightMapsMatchTheRayCastOfItsForest) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path dump = test::processTempDir() / "host_integration_maps.bin";
    // With CANOPY_SYNC_VALIDATION=1 (ctest sets it) the sample runs under synchronization validation too.
    const std::string layerEnables = test::env("CANOPY_SYNC_VALIDATION", "0") == "1"
                                         ? "VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT "
                                         : "";
    std::string stderrText;
    const int status =
        test::runCommand(layerEnables + CANOPY_HOST_INTEGRATION_PATH + std::string(" --dump-maps '") + dump.string() + "'", &stderrText);
    ASSERT_EQ(status, 0) << stderrText;
    EXPECT_EQ(stderrText.find("validation ERROR"), std::string::npos) << stderrText;
    std::vector<DumpedMap> maps;
    ASSERT_TRUE(readDump(dump, &maps)) << "cannot read " << dump;
    ASSERT_EQ(maps[0].type, LightType::Directional);
    ASSERT_EQ(maps[1].type, LightType::Spot);

    const test::LeafMesh tree = sampleTree();
    const std::vector<reference::Transform34> transforms = sampleTransforms();
    for (const DumpedMap& map : maps)
        for (size_t i = 0; i < transforms.size(); ++i) {
            const glm::dvec2 at = crownInMap(map.worldToLight, transforms[i]);
            EXPECT_LT(std::fmax(std::abs(at.x), std::abs(at.y)), 0.9) << "instance " << i << " is not inside map " << int(map.type);
        }
    const reference::InstancedScene scene(tree.positions, tree.indices, tree.leafIds, transforms);
    const uint32_t texels = host_demo::kMapSize * host_demo::kMapSize;

    SCOPED_TRACE("sun");
    const test::CompareStats sun = test::compareLayer(scene, tree.transparency, maps[0].worldToLight, maps[0].extent, maps[0].texels);
    std::printf("sun: %u texels compared, %u non-empty, %u excluded\n", sun.compared, sun.nonEmpty, sun.excluded);
    EXPECT_GT(sun.nonEmpty, texels / 10);

    SCOPED_TRACE("spot");
    const LightDesc spot = host_demo::spotLight();
    const glm::dvec3 origin(spot.position[0], spot.position[1], spot.position[2]);
    const glm::dmat4 spotMatrix = test::matrixOf(maps[1].worldToLight);
    const double texelAngle = 2.0 * std::tan(double(spot.outerConeDegrees) * M_PI / 180.0) / maps[1].extent.width;
    const test::CompareStats spotStats = test::compareTexelRays(
        scene, tree.transparency, spot, spot.nearDistance, texelAngle, maps[1].extent, maps[1].texels, [&](uint32_t x, uint32_t y) {
            return reference::perspectiveTexelDirection(spotMatrix, origin, x, y, maps[1].extent.width, maps[1].extent.height);
        });
    std::printf("spot: %u texels compared, %u non-empty, %u excluded\n", spotStats.compared, spotStats.nonEmpty, spotStats.excluded);
    EXPECT_GT(spotStats.nonEmpty, texels / 10);
}

TEST(HostIntegration, RefusesADumpItCannotWriteByName) {
    CANOPY_REQUIRE_DEVICE();
    const std::filesystem::path missing = test::processTempDir() / "no-such-folder" / "maps.bin";
    std::string stderrText;
    const int status =
        test::runCommand(CANOPY_HOST_INTEGRATION_PATH + std::string(" --dump-maps '") + missing.string() + "'", &stderrText);
    EXPECT_NE(status, 0);
    EXPECT_NE(stderrText.find("cannot write " + missing.string()), std::string::npos) << stderrText;
    EXPECT_FALSE(std::filesystem::exists(missing));
    EXPECT_NE(test::runCommand(CANOPY_HOST_INTEGRATION_PATH + std::string(" --no-such-option"), &stderrText), 0);
    EXPECT_NE(stderrText.find("usage"), std::string::npos) << stderrText;
}
