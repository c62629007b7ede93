// Shared by the measurement tools of ctest/bench (canopy_bench_light, canopy_lighting_error):
// the Vulkan host, the default tree packed for the light pass, small statistics and argument
// helpers. Not a test library: these tools print measurements, the smoke test only checks their form.
#pragma once

#include <canopy/canopy.h>
#include <canopy/single_tree.h>
#include <canopy/canopy_layouts.h>
#include <canopy/scene.h>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "bench_cli.h"
#include "leaf_fixtures.h"
#include "vulkan_host.h"

namespace canopy::bench {

// The host the tools run on: lavapipe first (CANOPY_VK_DEVICE overrides, as for the tests).
// CANOPY_VALIDATION=1 turns the validation layer on; validation ERRORs are counted (see
// validationErrors()) and printed, so the smoke test can fail on them.
std::unique_ptr<host::VulkanHost> makeHost(std::string* error);
int validationErrors();
// makeHost for a tool's main(): prints "device: <description><note>" and returns the host; or, when
// no Vulkan device can be had, prints "CANOPY_NO_DEVICE: <why>" and returns null (the tool then
// exits 0 and its smoke test shows as skipped). Both on stdout.
std::unique_ptr<host::VulkanHost> makeHostOrSkip(const std::string& note = "");
// A tool's exit status: 1 when `ok` is false or validation reported ERRORs (their count named on
// stderr after `tool`), else 0. Call it after the host is gone: the layer reports leaks then.
int exitStatus(const char* tool, bool ok);

// The main of a measurement tool: parse the options (exit 2 on a bad one), make the host or skip (exit 0
// without a device), run(host, options, &error), print the error it names, release the host, then
// exitStatus. `Options` is default-constructed; parse(argc, argv, &options) and run return false on failure.
template <class Options, class Parse, class Run>
int runTool(const char* tool, int argc, char** argv, Parse&& parse, Run&& run) {
    Options options;
    if (!parse(argc, argv, &options)) return 2;
    std::unique_ptr<host::VulkanHost> host = makeHostOrSkip();
    if (!host) return 0;
    std::string error;
    const bool ok = run(*host, options, &error);
    if (!ok && !error.empty()) std::fprintf(stderr, "%s: error: %s\n", tool, error.c_str());
    host.reset();  // the validation layer reports leaks at device destruction: count those too
    return exitStatus(tool, ok);
}

struct ContextDeleter {
    void operator()(Context* c) const { destroyContext(c); }
};
using ContextPtr = std::unique_ptr<Context, ContextDeleter>;
ContextPtr makeContext(host::VulkanHost& host);

using test::LightPassPtr;
using test::SingleTreePassPtr;

// The procedural default tree (makeProceduralTree) with `leafCount` leaves (0 = the default
// count), packed foliage-only the way the light pass gets it (buildCanopyGeometry).
struct Foliage {
    scene::Scene scene;
    scene::CanopyGeometry geometry;
    uint32_t leafCount = 0;
    uint32_t triangleCount = 0;
};
Foliage makeTree(uint32_t leafCount);

// The vertex layout of canopy_layouts.h, built on the host side from the same arrays
// geometry_upload.cpp interleaves, so a host pipeline reads the same stream as Canopy's pass.
using PackedVertex = layout::PackedVertex;
std::vector<PackedVertex> packVertices(const scene::CanopyGeometry& geometry);

// The light direction the tools use unless told otherwise: a high sun, slightly oblique.
inline constexpr float kDefaultLight[3] = {0.35f, -1.0f, 0.25f};

// A fixed LCG: the same sample points on every run and platform (canopy_lighting_error's and
// canopy_peers' points come from it, with the same seeds).
struct FixedRandom {
    uint64_t state;
    double uniform() {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) * (1.0 / 9007199254740992.0);
    }
    // Index into `areas` with probability proportional to the area (total = their sum).
    size_t pickByArea(const std::vector<double>& areas, double total) {
        double pick = uniform() * total;
        size_t which = 0;
        while (which + 1 < areas.size() && pick > areas[which]) pick -= areas[which++];
        return which;
    }
    // Barycentrics (u, v) of the second and third corner of a uniformly distributed point on a triangle.
    void barycentric(double* u, double* v) {
        *u = uniform();
        *v = uniform();
        if (*u + *v > 1) *u = 1 - *u, *v = 1 - *v;
    }
    // A uniformly distributed point on the triangle (a, b, c).
    glm::dvec3 pointOnTriangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
        double u = 0, v = 0;
        barycentric(&u, &v);
        return a + u * (b - a) + v * (c - a);
    }
};

// The ground receivers of canopy_lighting_error and canopy_peers: a kGroundGrid^2 grid of points on
// y = 0 over the rectangle that `positions` (x,y,z triples) shade along `light`; empty when the
// light is horizontal or there are no positions.
inline constexpr uint32_t kGroundGrid = 64;
std::vector<glm::dvec3> groundGrid(const std::vector<float>& positions, const glm::dvec3& light);

double median(std::vector<double> values);
double percentile(std::vector<double> values, double p);  // p in [0, 1], nearest rank
// Mean absolute error, root mean square and 95th percentile (nearest rank) of absolute errors; all 0
// for an empty set.
struct ErrorStats {
    double mae = 0, rms = 0, p95 = 0;
};
ErrorStats errorStats(const std::vector<double>& absErrors);
// Paired comparison of two passes timed side by side: the median over repetitions i of
// numerator[i] / denominator[i]. Repetition i of both ran back to back, so a slow stretch of the
// machine (a shared CPU device drifts by tens of percent over seconds) lands in both terms of the
// same ratio instead of in one of two separate medians. Pairs with a non-positive term are skipped.
double medianOfPairedRatios(const std::vector<double>& numerator, const std::vector<double>& denominator);
// The same per-repetition ratios summarised with their spread: the median, the smallest and the
// largest ratio and how many pairs there were (0 pairs: all zero). A headline prints all of it, so
// the reader sees whether the goal lies inside the spread (canopy report's NOISE verdict).
struct PairedRatios {
    double median = 0, min = 0, max = 0;
    size_t pairs = 0;
};
PairedRatios pairedRatios(const std::vector<double>& numerator, const std::vector<double>& denominator);
// "1.210 (1.170-1.300, 7 pairs)": the form `canopy report` reads after a `name:` (report_runs.cpp,
// parseLine), and its key=value twin "KEY=1.210 KEY_min=1.170 KEY_max=1.300 KEY_pairs=7".
std::string pairedText(const PairedRatios& r);
std::string pairedFields(const char* key, const PairedRatios& r);

// The command line of canopy_picture, the one tool not yet on bench_cli.h (it moves there with the
// tool's move into ctest/bench/CMakeLists.txt): `while (args.next())` visits each argument (arg());
// --help and -h print `usage` on stdout and exit 0. value() takes the argument after the current one;
// when there is none it prints "error: <argument> needs a value" on stderr and returns false.
class ArgCursor {
public:
    ArgCursor(int argc, char** argv, const char* usage) : argc_(argc), argv_(argv), usage_(usage) {}
    bool next();
    const std::string& arg() const { return arg_; }
    bool value(std::string* out);

private:
    int argc_;
    char** argv_;
    const char* usage_;
    int index_ = 0;
    std::string arg_;
};
bool parseUint(const std::string& text, const char* what, uint32_t* out);
// A number in [lo, hi]; false with a message naming `what` otherwise (NaN included).
bool parseFloat(const std::string& text, const char* what, float lo, float hi, float* out);

// One light pass recorded by `record` (a call returning the module's Result), submitted and waited
// for, then its GPU time in ns; -1 when the submission, the record or the timing read failed. Pass is
// LightPass or SingleTreeLightPass: each has its readLightPassTiming.
template <class Pass, class Record>
double submitAndTime(host::VulkanHost& host, const Pass* pass, Record&& record) {
    Result r = Result::Success;
    if (host.submitAndWait([&](VkCommandBuffer cmd) { r = record(cmd); }) != VK_SUCCESS || r != Result::Success) return -1.0;
    double ns = -1.0;
    return readLightPassTiming(pass, &ns) == Result::Success ? ns : -1.0;
}

}  // namespace canopy::bench
