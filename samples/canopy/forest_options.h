// `--forest K [--forest-spacing D] [--forest-assets A]`: the embedded forest (scene::makeProceduralForest),
// shared by `canopy render` and `canopy bake` so both build it, and refuse bad values, the same way.
#pragma once

#include <canopy/scene.h>

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>

namespace canopy::runner {

struct ForestOptions {
    uint32_t trees = 0;  // 0: no forest (the embedded single tree or a glTF SCENE)
    uint32_t assets = 3;
    float spacing = 6.f;
    CLI::Option* spacingOption = nullptr;  // set by addForestOptions: were they given without --forest?
    CLI::Option* assetsOption = nullptr;
};

// Registers --forest, --forest-spacing and --forest-assets on `cmd`; `what` says what the command
// does with the forest (in --forest's help).
void addForestOptions(CLI::App* cmd, ForestOptions* options, const std::string& what);

// False with *error naming the option when the forest options are unusable: a spacing that is not a
// finite distance > 0, --forest-spacing / --forest-assets without --forest, or --forest with a SCENE.
bool checkForestOptions(const ForestOptions& options, bool sceneGiven, std::string* error);

// The forest's parameters: `tree` is the first asset (leaf count, seed, transparency).
scene::ProceduralForestParams forestParams(const ForestOptions& options, const scene::ProceduralTreeParams& tree);

}  // namespace canopy::runner
