// canopy_forest_gltf_memory: what a glTF forest costs per instance (issue 24, docs/forest.md). Writes
// one small tree drawn N times through EXT_mesh_gpu_instancing (.glb, ctest/gltf_test_assets) for
// the two counts, runs `canopy render` on each as a child process and reads its peak resident set
// (wait4's ru_maxrss):
//   forest_gltf_memory instances=N form=ext_mesh_gpu_instancing|nodes view=away|into file_bytes=B peak_rss_kb=K reps=R
//   forest_gltf_bytes_per_instance: X          ((K_large - K_small) * 1024 / (N_large - N_small))
//   forest_gltf_memory_bound bound_kb=K within=1|0   (the goal: K_large <= 1.2 (K_small + 100 B per extra instance))
// Options: --small N (2500) --large N (100000) --leaves L (20) --size WxH (64x48) --runner PATH
//          --validation (the runner's; also when CANOPY_VALIDATION=1) --keep DIR (keep the files there)
//          --node-instancing (a node per tree, its trunk and leaves child nodes, instead of EXT_mesh_gpu_instancing)
//          --view away|into (away) --reps R (2: the smallest peak of R runs of each file)
//          --shadow-distance M (40: how far the runner's cascades reach; 0 = its default, the far plane).
// The tree is small and by default the camera stands at the forest's corner looking away from it:
// every instance is loaded, uploaded, culled per cascade and drawn (clipped), so the figure is the
// memory that holds the instances, not lavapipe's binning of the triangles it rasterises. The
// cascades reach 40 m (the same empty light map for both files): at the runner's default, the
// camera's far plane, the cascades grow with the forest's extent and the larger file's light map
// rasterised 8,043 trees against the smaller's 179, whose binning in lavapipe (~3-4 KB a drawn tree,
// more with its rasteriser threads) made most of the old 1,095 B per instance (docs/forest.md).
// With --view into (the forest in view, 15.2 M triangles drawn at 100,000) the larger run's peak
// varied by 37 MB between runs.
#include <spawn.h>
#include <unistd.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_cli.h"
#include "gltf_test_assets.h"

extern char** environ;

namespace {

namespace bench = canopy::bench;

struct Options {
    uint32_t small = 2500, large = 100000, reps = 2;
    uint32_t leaves = 20;
    float shadowDistance = 40.f;
    std::string size = "64x48", runner, keep;
    bool validation = false;
    bool nodeInstancing = false;  // --node-instancing: a node per tree instead of EXT_mesh_gpu_instancing
    bool into = false;            // --view into: the camera looks into the forest (default: away from it)
};

bool parse(int argc, char** argv, Options* o) {
    bench::ToolApp app("canopy_forest_gltf_memory: canopy render's peak resident set on a glTF forest of two sizes (docs/forest.md)",
                       "canopy_forest_gltf_memory");
    bench::addUint(app, "--small", &o->small, 1, 10000000, "instances of the smaller file");
    bench::addUint(app, "--large", &o->large, 1, 10000000, "instances of the larger file");
    bench::addUint(app, "--leaves", &o->leaves, 1, 10000000, "leaves of the tree");
    bench::addUint(app, "--reps", &o->reps, 1, 10000000, "runs of each file (the smallest peak counts)");
    bench::addFloat(app, "--shadow-distance", &o->shadowDistance, 0.f, 1e6f, "how far the runner's cascades reach (0: its default, the far plane)");
    bench::ImageSize size{64, 48};
    bench::addImageSize(app, "--size", &size, "the runner's image, WxH");
    app.add_option("--runner", o->runner, "the canopy runner (default: the build's)");
    app.add_option("--keep", o->keep, "keep the files in this folder");
    bench::addChoice<bool>(app, "--view", &o->into, {{"away", false}, {"into", true}}, "the camera looks away from the forest or into it");
    app.add_flag("--validation", o->validation, "the runner under validation (also when CANOPY_VALIDATION=1)");
    app.add_flag("--node-instancing", o->nodeInstancing, "a node per tree instead of EXT_mesh_gpu_instancing");
    if (!bench::parseCommandLine(app, argc, argv)) return false;
    o->size = std::to_string(size.width) + "x" + std::to_string(size.height);
    if (o->small >= o->large) {
        std::fprintf(stderr, "canopy_forest_gltf_memory: error: --small %u must be below --large %u\n", o->small, o->large);
        return false;
    }
    return true;
}

// Runs `args` (argv[0] the program) and returns its exit status (-1 when it could not run or was
// killed); *peakKb = the child's peak resident set in kilobytes.
int runMeasured(const std::vector<std::string>& args, long* peakKb) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
    int status = 0;
    rusage usage{};
    if (wait4(pid, &status, 0, &usage) != pid) return -1;
    *peakKb = usage.ru_maxrss;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

// The runner beside this tool (build/ctest/ -> build/samples/canopy) unless --runner names one.
std::string runnerPath(const Options& o) {
    if (!o.runner.empty()) return o.runner;
#ifdef CANOPY_RUNNER_PATH
    return CANOPY_RUNNER_PATH;
#else
    std::error_code ec;
    return (std::filesystem::read_symlink("/proc/self/exe", ec).parent_path().parent_path() / "samples" / "canopy").string();
#endif
}

int main(int argc, char** argv) {
    Options o;
    if (!parse(argc, argv, &o)) return 2;
    if (const char* v = std::getenv("CANOPY_VALIDATION"); v && std::string(v) == "1") o.validation = true;
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path dir = !o.keep.empty() ? fs::path(o.keep) : fs::temp_directory_path(ec) / ("canopy_forest_gltf_memory_" + std::to_string(getpid()));
    fs::create_directories(dir, ec);
    if (ec) {
        std::fprintf(stderr, "canopy_forest_gltf_memory: error: cannot create %s: %s\n", dir.c_str(), ec.message().c_str());
        return 1;
    }
    canopy::test::InstancedForestLayout layout;
    layout.leaves = o.leaves;
    layout.branches = 2;
    layout.ground = false;
    layout.gpuInstancing = !o.nodeInstancing;
    const std::string runner = runnerPath(o);
    const size_t counts[2] = {o.small, o.large};
    long peakKb[2] = {0, 0};
    const std::string width = o.size.substr(0, o.size.find('x')), height = o.size.substr(o.size.find('x') + 1);
    fs::path files[2];
    for (int k = 0; k < 2; ++k)
        // 4 m apart from the origin along +x and +z; the camera at the corner looks along the diagonal,
        // into the forest or away from it (every tree behind it: still uploaded, lit and drawn).
        files[k] = canopy::test::writeInstancedForest(dir, "forest-" + std::to_string(counts[k]) + ".glb",
                                                       canopy::test::squarePlacements(counts[k], 4.f), layout);
    // The smallest peak of --reps runs each, the two counts alternating: a run's peak varies by tens
    // of MB (lavapipe's threads and allocations), and noise only ever adds.
    for (size_t rep = 0; rep < o.reps; ++rep)
        for (int k = 0; k < 2; ++k) {
            std::vector<std::string> args = {runner, "render", files[k].string(), "-o", (dir / "forest.png").string(), "--width", width,
                                             "--height", height, "--light-map-size", "256", "--bake-resolution", "32", "--camera-pos",
                                             "-6,8,-6", "--camera-target", o.into ? "20,0,20" : "-30,2,-30", "--shadow-distance",
                                             std::to_string(o.shadowDistance)};
            if (o.validation) args.push_back("--validation");
            long peak = 0;
            const int rc = runMeasured(args, &peak);
            if (rc != 0) {
                std::fprintf(stderr, "canopy_forest_gltf_memory: error: %s render %s exited with %d\n", runner.c_str(), files[k].c_str(), rc);
                return 1;
            }
            peakKb[k] = rep == 0 ? peak : std::min(peakKb[k], peak);
        }
    for (int k = 0; k < 2; ++k)
        std::printf("forest_gltf_memory instances=%zu form=%s view=%s shadow_distance=%g file_bytes=%llu peak_rss_kb=%ld reps=%zu\n",
                    counts[k], o.nodeInstancing ? "nodes" : "ext_mesh_gpu_instancing", o.into ? "into" : "away", double(o.shadowDistance),
                    static_cast<unsigned long long>(fs::file_size(files[k], ec)), peakKb[k], size_t(o.reps));
    const double extra = double(o.large - o.small);
    std::printf("forest_gltf_bytes_per_instance: %.1f\n", double(peakKb[1] - peakKb[0]) * 1024.0 / extra);
    const double boundKb = 1.2 * (double(peakKb[0]) + 100.0 * extra / 1024.0);
    std::printf("forest_gltf_memory_bound bound_kb=%.0f within=%d\n", boundKb, double(peakKb[1]) <= boundKb ? 1 : 0);
    if (o.keep.empty()) fs::remove_all(dir, ec);
    return 0;
}
