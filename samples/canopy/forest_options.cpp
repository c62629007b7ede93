// The embedded forest's options, shared by `canopy render` and `canopy bake` (forest_options.h).
#include "forest_options.h"

#include <cmath>

namespace canopy::runner {

void addForestOptions(CLI::App* cmd, ForestOptions* options, const std::string& what) {
    cmd->add_option("--forest", options->trees,
                    "The embedded forest of K trees (a few procedural tree assets with varied seeds, each drawn instanced "
                    "with its own yaw and scale) on a ground, instead of one tree: " + what + " (1..100000)")
        ->check(CLI::Range(1u, 100000u));
    options->spacingOption = cmd->add_option("--forest-spacing", options->spacing,
                                             "Embedded forest: metres between the trees' grid cells (> 0)")
                                 ->capture_default_str();
    options->assetsOption = cmd->add_option("--forest-assets", options->assets, "Embedded forest: distinct tree assets (1..16)")
                                ->check(CLI::Range(1u, 16u))
                                ->capture_default_str();
}

bool checkForestOptions(const ForestOptions& o, bool sceneGiven, std::string* error) {
    if (o.trees == 0) {
        for (const CLI::Option* given : {o.spacingOption, o.assetsOption})
            if (given && given->count() > 0)
                return (*error = given->get_name() + " shapes the embedded forest: give --forest K with it"), false;
        return true;
    }
    if (sceneGiven) return (*error = "--forest builds the embedded forest: give no SCENE with it"), false;
    if (!(o.spacing > 0.f) || !std::isfinite(o.spacing))
        return (*error = "--forest-spacing: must be a finite distance > 0 (metres between the trees)"), false;
    return true;
}

scene::ProceduralForestParams forestParams(const ForestOptions& o, const scene::ProceduralTreeParams& tree) {
    scene::ProceduralForestParams params;
    params.treeCount = o.trees;
    params.assets = o.assets;
    params.spacing = o.spacing;
    params.seed = tree.seed;
    params.tree = tree;
    params.ground = tree.ground;
    return params;
}

}  // namespace canopy::runner
