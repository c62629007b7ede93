// `canopy report`: runs the measurement tools (canopy_bake_error, canopy_lighting_error,
// canopy_bench_light, canopy_bench_frame, canopy_peers, canopy_forest_figures, canopy_bench_forest,
// canopy_bench_wind, canopy_bench_lod, canopy_lights_figures, canopy_light_flicker, canopy_picture) as child processes, adds a growth sweep over the leaf count, and
// writes DIR/report.md with tables, gnuplot plots (DIR/*.png, data and scripts in
// DIR/data/) and every tool's raw output (DIR/raw/). Ends by printing the headline figures as
// `name: value` lines followed by PASS/MISS against the goals (kGoals, the one table of them).
//
// The tools print one `kind key=value ...` line per measurement (and `name: value` for their
// headline ratios); the report only parses those lines, it measures nothing itself, so a number in
// the report is always what the tool printed. All ratios of one report come from the same run.
// The tools are built with the test suite (ctest/bench); the report runs them from one folder (--tools-dir,
// else the build's tools folder) and names any that is missing. The lines it reads, tool by tool, are
// docs/report-interface.md.
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "image_io.h"
#include "report_runs.h"
#include "report_sections.h"

namespace canopy::report {

namespace {

// ---- the goals: every threshold of the report, and where each figure is explained ----------------
constexpr Goal kGoals[] = {
    {"light_pass_vs_depth_pass", 1.25, Better::Lower, "docs/lighting.md"},
    {"light_pass_vs_floor", 1.05, Better::Lower, "docs/lighting.md"},
    {"lit_frame_vs_shadowmap_frame", 1.10, Better::Lower, "docs/lighting.md"},
    {"shading_lookup_vs_shadow_lookup", 1.10, Better::Lower, "docs/lighting.md"},
    {"bake_count_vs_copy", 2.0, Better::Lower, "docs/bake.md"},
    {"bake_time_growth_10x_leaves", 10.0, Better::Lower, "docs/reading-the-report.md"},
    {"light_pass_growth_10x_leaves", 10.0, Better::Lower, "docs/reading-the-report.md"},
    {"frame_time_growth_10x_leaves", 10.0, Better::Lower, "docs/reading-the-report.md"},
    {"forest_v_error_foliage_vs_tree_near", 1.5, Better::Lower, "docs/forest.md"},
    {"forest_v_error_receiver_vs_tree_near", 1.5, Better::Lower, "docs/forest.md"},
    {"forest_geometry_bytes_growth_100x_instances", 1.00, Better::Lower, "docs/forest.md"},
    {"forest_frame_vs_cascaded_shadowmap_frame", 1.10, Better::Lower, "docs/forest.md"},
    {"forest_light_pass_growth_100x_instances", 100.0, Better::Lower, "docs/forest.md"},
    {"forest_gltf_bytes_per_instance", 100.0, Better::Lower, "docs/forest.md"},
    {"light_pass_wind_vs_rest", 1.05, Better::Lower, "docs/wind.md"},
    {"wind_posed_v_error_vs_rest", 1.1, Better::Lower, "docs/wind.md"},
    {"lod_forest_speedup", 3.0, Better::Higher, "docs/lod.md"},
    {"lod_error_growth_beyond_30m", 0.01, Better::Lower, "docs/lod.md"},
    {"forest_vista_frame_growth_10x_trees", 1.5, Better::Lower, "docs/lod.md"},
    {"lod_vista_speedup", 10.0, Better::Higher, "docs/lod.md"},
    {"foliage_flicker_vs_exact", 1.5, Better::Lower, "docs/lights.md"},
    {"foliage_acne_lit_pixels_percent", 1.0, Better::Lower, "docs/lights.md"},
};

const Goal& goal(const char* name) {
    for (const Goal& g : kGoals)
        if (std::string(g.name) == name) return g;
    std::fprintf(stderr, "canopy report: internal error: no goal named %s\n", name);
    std::abort();
}

struct ReportOptions {
    bool quick = false;
    std::string outDir = "docs/report";
    std::string toolsDir;
    std::string gnuplot = "gnuplot";
    std::string device;      // --device: CANOPY_VK_DEVICE for every tool (a name substring or an index)
    bool timingOnly = false; // --timing-only: the timing tools alone, DIR/timing/<device>.txt and DIR/timing.md
};

// ---- the tools, found at run time -------------------------------------------------------------------
struct Tools {
    std::string bakeError, lightingError, benchLight, benchFrame, peers, forestFigures, benchForest, benchWind, benchLod;
    std::string lightsFigures, lightFlicker, forestRings, picture;
    std::string forestGltfMemory;
    std::string forestVista;
};

// Where the tools are: --tools-dir when given, else the one folder the build puts them in
// (CANOPY_REPORT_TOOLS_DIR, set by ctest/report.cmake to CANOPY_TOOLS_OUTPUT_DIR). One folder, no
// search: docs/report-interface.md.
std::vector<fs::path> toolFolders(const ReportOptions& o) {
    if (!o.toolsDir.empty()) return {o.toolsDir};
#ifdef CANOPY_REPORT_TOOLS_DIR
    return {CANOPY_REPORT_TOOLS_DIR};
#else
    return {};
#endif
}

bool locateTools(const ReportOptions& o, Tools* out) {
    const std::vector<fs::path> folders = toolFolders(o);
    std::string looked;
    for (const fs::path& f : folders) looked += (looked.empty() ? "" : ", ") + f.string();
    bool ok = true;
    const std::pair<std::string*, const char*> all[] = {{&out->bakeError, "canopy_bake_error"},
                                                        {&out->lightingError, "canopy_lighting_error"},
                                                        {&out->benchLight, "canopy_bench_light"},
                                                        {&out->benchFrame, "canopy_bench_frame"},
                                                        {&out->peers, "canopy_peers"},
                                                        {&out->forestFigures, "canopy_forest_figures"},
                                                        {&out->benchForest, "canopy_bench_forest"},
                                                        {&out->benchWind, "canopy_bench_wind"},
                                                        {&out->benchLod, "canopy_bench_lod"},
                                                        {&out->lightsFigures, "canopy_lights_figures"},
                                                        {&out->lightFlicker, "canopy_light_flicker"},
                                                        {&out->forestRings, "canopy_forest_rings"},
                                                        {&out->picture, "canopy_picture"},
                                                        {&out->forestGltfMemory, "canopy_forest_gltf_memory"},
                                                        {&out->forestVista, "canopy_forest_vista"}};
    for (const auto& [path, name] : all) {
        for (const fs::path& f : folders)
            if (access((f / name).c_str(), X_OK) == 0) {
                *path = (f / name).string();
                break;
            }
        if (!path->empty()) continue;
        const std::string first = folders.empty() ? std::string("(no folder to look in)") : (folders.front() / name).string();
        std::fprintf(stderr,
                     "canopy report: error: measurement tool %s not found at %s (looked in: %s). It is built with the "
                     "test suite: configure with -DCANOPY_BUILD_TESTS=ON and build it (target canopy_report_tools), or "
                     "pass --tools-dir DIR\n",
                     name, first.c_str(), looked.empty() ? "nowhere" : looked.c_str());
        ok = false;
    }
    return ok;
}

// ---- running the sweep ------------------------------------------------------------------------------

std::vector<std::string> with(std::vector<std::string> first, const std::vector<std::string>& rest) {
    first.insert(first.end(), rest.begin(), rest.end());
    return first;
}

// The first tool's run: false, with the tool's message on stderr, when there is no device to measure
// on: none at all, or not the one CANOPY_VK_DEVICE names (the tools exit 3 and list the devices).
bool deviceFound(const ToolRun& first, const fs::path& rawDir) {
    if (first.exitCode == 3) {
        std::ifstream err(rawDir / (first.name + ".stderr"));
        for (std::string line; std::getline(err, line);) std::fprintf(stderr, "canopy report: %s\n", line.c_str());
        return false;
    }
    return !first.noDevice;
}

// "1000,10000,...": the growth sweep's leaf counts as one argument.
std::string leavesArgument(const Sweep& sweep) {
    std::string list;
    for (uint32_t n : sweep.growthLeaves) list += (list.empty() ? "" : ",") + std::to_string(n);
    return list;
}

// The growth runs that time every leaf count in each repetition (the light pass, the Canopy frame):
// the growth headlines' medians and spreads.
void runPairedGrowth(const Tools& tools, const Sweep& sweep, const fs::path& rawDir, Measurements* m) {
    const std::string leavesList = leavesArgument(sweep);
    m->growthLightPaired = runTool("growth_light_paired", tools.benchLight,
                                   {"--growth", "--leaves", leavesList, "--sizes", sweep.growthLightMap, "--reps",
                                    sweep.growthRepsLightPaired, "--warmup", "1"},
                                   rawDir);
    m->growthFrame = runTool("growth_frame", tools.benchFrame,
                             {"--growth", leavesList, "--sizes", sweep.growthFrameSize, "--reps", sweep.growthRepsFrame,
                              "--frames", "1"},
                             rawDir);
}

// --timing-only: the tools whose headlines are timings, at the sweep's settings (the bake at its
// largest face only, against a trivial reference: its errors are not read here).
bool runTimingMeasurements(const Tools& tools, const Sweep& sweep, const fs::path& rawDir, Measurements* m) {
    m->loadBefore = loadAverage();
    m->light = runTool("bench_light", tools.benchLight, with({"--leaves", "4000", "--encodings", "stencil16,rgba32f"}, sweep.benchLight),
                       rawDir);
    if (!deviceFound(m->light, rawDir)) return false;
    m->frame = runTool("bench_frame", tools.benchFrame, sweep.benchFrame, rawDir);
    m->bake = runTool("bake_error", tools.bakeError,
                      {"--sizes", sweep.timingBakeFace, "--supersample-at", "16", "--reference", "16", "--reps", "5"}, rawDir);
    runPairedGrowth(tools, sweep, rawDir, m);
    m->forestFigures = runTool("forest_figures", tools.forestFigures, sweep.forestFigures, rawDir);
    m->forestTime = runTool("forest_time", tools.benchForest, sweep.forestTime, rawDir);
    m->wind = runTool("bench_wind", tools.benchWind, sweep.wind, rawDir);
    m->lodTime.push_back(runTool("lod_time_0", tools.benchLod, with(sweep.lodTime, sweep.lodSettings.front().args), rawDir));
    m->lightsMasks = runTool("lights_masks", tools.lightsFigures, sweep.lightsMasks, rawDir);
    m->loadAfter = loadAverage();
    return true;
}

// False when the tools found no Vulkan device (nothing else is run then).
bool runMeasurements(const Tools& tools, const Sweep& sweep, const fs::path& rawDir, Measurements* m) {
    m->loadBefore = loadAverage();
    m->bake = runTool("bake_error", tools.bakeError, sweep.bakeError, rawDir);
    if (!deviceFound(m->bake, rawDir)) return false;
    m->lighting = runTool("lighting_error", tools.lightingError, sweep.lightingError, rawDir);
    // The headline measures the renderer's default encoding (the first); rgba32f beside it for the table.
    m->light = runTool("bench_light", tools.benchLight, with({"--leaves", "4000", "--encodings", "stencil16,rgba32f"}, sweep.benchLight),
                       rawDir);
    m->frame = runTool("bench_frame", tools.benchFrame, sweep.benchFrame, rawDir);
    // Growth sweep: one bake per leaf count (the --reference 16 bake is only there because the tool
    // always makes one; its errors are ignored here), one light-pass run over all counts, one frame
    // run over all counts (paired, as the light pass's second run).
    const std::string leavesList = leavesArgument(sweep);
    m->growthBake.push_back(runTool("growth_bake", tools.bakeError,
                                    {"--growth", leavesList, "--sizes", sweep.growthBakeFace, "--reps", sweep.growthRepsBake},
                                    rawDir));
    m->growthLight = runTool("growth_light", tools.benchLight,
                             {"--leaves", leavesList, "--sizes", sweep.growthLightMap, "--reps", sweep.growthRepsLight,
                              "--warmup", "1"},
                             rawDir);
    runPairedGrowth(tools, sweep, rawDir, m);
    for (const std::string& scene : sweep.peerScenes)
        m->peers.push_back(runTool("peers_" + scene, tools.peers, with({"--scene", scene}, sweep.peers), rawDir));
    m->forestFigures = runTool("forest_figures", tools.forestFigures, sweep.forestFigures, rawDir);
    m->forestTime = runTool("forest_time", tools.benchForest, sweep.forestTime, rawDir);
    m->forestRings = runTool("forest_rings", tools.forestRings, sweep.forestRings, rawDir);
    m->forestGltfMemory = runTool("forest_gltf_memory", tools.forestGltfMemory, {}, rawDir);
    m->forestVista = runTool("forest_vista", tools.forestVista, sweep.forestVista, rawDir);
    m->wind = runTool("bench_wind", tools.benchWind, sweep.wind, rawDir);
    for (size_t i = 0; i < sweep.lodSettings.size(); ++i) {
        const std::vector<std::string>& setting = sweep.lodSettings[i].args;
        m->lodTime.push_back(runTool("lod_time_" + std::to_string(i), tools.benchLod, with(sweep.lodTime, setting), rawDir));
        m->lodErrors.push_back(runTool("lod_errors_" + std::to_string(i), tools.benchLod, with(sweep.lodErrors, setting), rawDir));
    }
    m->lodImages = runTool("lod_images", tools.benchLod, with({"--images", rawDir.parent_path().string()}, sweep.lodImages), rawDir);
    m->lightsFigures = runTool("lights_figures", tools.lightsFigures, sweep.lightsFigures, rawDir);
    m->lightsMasks = runTool("lights_masks", tools.lightsFigures, sweep.lightsMasks, rawDir);
    m->flicker = runTool("light_flicker", tools.lightFlicker, sweep.flicker, rawDir);
    m->flickerCloseUp = runTool("light_flicker_close_up", tools.lightFlicker, sweep.flickerCloseUp, rawDir);
    m->flickerTemporal = runTool("light_flicker_temporal", tools.lightFlicker, sweep.flickerTemporal, rawDir);
    m->flickerTemporalCloseUp = runTool("light_flicker_temporal_close_up", tools.lightFlicker, sweep.flickerTemporalCloseUp, rawDir);
    for (const auto& [scene, args] : sweep.pictures)
        m->pictures.push_back(runTool("picture_" + scene, tools.picture, with({"--scene", scene}, args), rawDir));
    m->loadAfter = loadAverage();
    return true;
}

// ---- headlines --------------------------------------------------------------------------------------

// light_pass_vs_depth_pass, or with `key` light_pass_vs_floor: the same row of canopy_bench_light.
Headline lightPassHeadline(const Measurements& m, const Sweep& sweep, const char* key) {
    Headline h{key, &goal(key)};
    for (const Record* r : m.light.select("tree"))
        if (r->number("map") == sweep.headlineMap) {
            h.setPaired(pairedOf(*r, key));
            h.measuredOn = "canopy_bench_light, default tree (" + r->text("leaves") + " leaves), map " + r->text("map") +
                           ", the renderer's default encoding (stencil16)" +
                           (std::string(key) == "light_pass_vs_floor" ? " ÷ the two depths alone (R16G16 MIN)" : "");
        }
    return h;
}

// lit_frame_vs_shadowmap_frame, or shading_lookup_vs_shadow_lookup: canopy_bench_frame's first size.
Headline frameHeadline(const Measurements& m, const char* key) {
    Headline h{key, &goal(key)};
    for (const Record& r : m.frame.records)
        if (r.has(key)) {
            h.setPaired(pairedOf(r, key));
            h.measuredOn = "canopy_bench_frame, default tree, " + r.text("size") +
                           (std::string(key) == "shading_lookup_vs_shadow_lookup" ? ", main pass ÷ the shadow-map frame's" : "");
            break;  // the first (largest) size
        }
    return h;
}

Headline bakeCountHeadline(const Measurements& m) {
    Headline h{"bake_count_vs_copy", &goal("bake_count_vs_copy")};
    for (const Record& r : m.bake.records)
        if (r.has("bake_count_vs_copy")) h.setPaired(pairedOf(r, "bake_count_vs_copy"));
    const auto rows = m.bake.select("bake");
    if (!rows.empty()) h.measuredOn = "canopy_bake_error, default tree, face " + rows.back()->text("face");
    return h;
}

// The worst decade of a growth: the paired run's (median and spread of that decade) when it is
// complete, else the ratio of the medians.
Headline growthHeadline(const char* name, const Growth& growth, const std::string& measuredOn) {
    Headline h{name, &goal(name)};
    if (growth.paired.empty()) h.value = growth.worst();
    else h.setPaired(growth.worstPaired());
    h.measuredOn = measuredOn;
    return h;
}

// canopy_forest_vista (docs/lod.md "The vista"), at the issue's size (Sweep::forestVista; --quick: tiny):
// the frame's growth from the smaller forest to 10x its trees, and LOD with the far tier against neither.
std::vector<Headline> vistaHeadlines(const Measurements& m) {
    Headline growth{"forest_vista_frame_growth_10x_trees", &goal("forest_vista_frame_growth_10x_trees")};
    Headline speedup{"lod_vista_speedup", &goal("lod_vista_speedup")};
    growth.setPaired(pairedField(m.forestVista, "forest_vista_frame_growth_10x_trees"));
    speedup.setPaired(pairedField(m.forestVista, "lod_vista_speedup"));
    for (const Record* r : m.forestVista.select("vista_growth")) {
        // The full report runs the issue's size (10,000 -> 100,000 trees of 1,000 leaves, 960x540); --quick a
        // tiny forest whose figures are not the issue's.
        const bool issueSize = r->text("trees") == "10000";
        const std::string view = std::string("canopy_forest_vista (paired), ") +
                                 (issueSize ? "the issue's view and size (960x540, 1,000 leaves a tree)"
                                            : "a REDUCED view, not the issue's figure (docs/lod.md, The vista)") +
                                 ", the forest seen toward its edge, light + main pass, ";
        growth.measuredOn = view + r->text("trees") + " → " + r->text("to") + " trees";
        speedup.measuredOn = view + r->text("trees") + " trees, LOD and the far tier against neither";
    }
    return {growth, speedup};
}

std::vector<Headline> headlines(const Measurements& m, const Sweep& sweep, const GrowthData& g) {
    std::vector<Headline> out{lightPassHeadline(m, sweep, "light_pass_vs_depth_pass"),
                              lightPassHeadline(m, sweep, "light_pass_vs_floor"),
                              frameHeadline(m, "lit_frame_vs_shadowmap_frame"),
                              frameHeadline(m, "shading_lookup_vs_shadow_lookup"), bakeCountHeadline(m)};
    const std::string range = leavesLabel(sweep.growthLeaves.front()) + "–" + leavesLabel(sweep.growthLeaves.back());
    out.push_back(growthHeadline("bake_time_growth_10x_leaves", g.bake,
                                 "canopy_bake_error --growth (paired) GPU raster+count, face " + sweep.growthBakeFace +
                                     ", worst decade of " + range));
    out.push_back(growthHeadline("light_pass_growth_10x_leaves", g.light,
                                 "canopy_bench_light --growth (paired), map " + sweep.growthLightMap + ", worst decade of " + range));
    out.push_back(growthHeadline("frame_time_growth_10x_leaves", g.frame,
                                 "canopy_bench_frame --growth (paired) Canopy frame, " + sweep.growthFrameSize +
                                     ", worst decade of " + range));
    for (Headline& h : forestHeadlines(m, &goal)) out.push_back(std::move(h));
    for (Headline& h : peerHeadlines(m, sweep)) out.push_back(std::move(h));
    for (Headline& h : windHeadlines(m, goal("light_pass_wind_vs_rest"), goal("wind_posed_v_error_vs_rest"))) out.push_back(std::move(h));
    for (Headline& h : lodHeadlines(m, goal("lod_forest_speedup"), goal("lod_error_growth_beyond_30m"))) out.push_back(std::move(h));
    for (Headline& h : vistaHeadlines(m)) out.push_back(std::move(h));
    for (Headline& h : lightsHeadlines(m, goal("foliage_flicker_vs_exact"), goal("foliage_acne_lit_pixels_percent"))) out.push_back(std::move(h));
    return out;
}

// ---- report.md ----------------------------------------------------------------------------------------

void writeMachine(std::ostream& md, const Measurements& m) {
    struct utsname uts{};
    uname(&uts);
    const char* lpThreads = std::getenv("LP_NUM_THREADS");
    const std::string device = m.device();
    md << "## Machine\n\n";
    md << "| | |\n|---|---|\n";
    md << "| device (driver) | " << (device.empty() ? "n/a" : device) << " |\n";
    md << "| CPU | " << cpuModel() << ", " << std::thread::hardware_concurrency() << " hardware threads |\n";
    md << "| OS | " << uts.sysname << " " << uts.release << " " << uts.machine << " |\n";
    md << "| LP_NUM_THREADS | " << (lpThreads ? lpThreads : "unset (lavapipe default)") << " |\n";
    md << "| load average (1/5/15 min) | before " << m.loadBefore << ", after " << m.loadAfter << " |\n\n";
    md << "GPU times are timestamp queries (median or best of the repetitions, as each tool says); on a CPU "
          "device shared with other work they are noisy (±2× between runs is usual on a loaded 2-core host). "
          "Ratios compare two passes measured side by side in the same process, interleaved, and are far more "
          "stable than the times.\n\n";
}

void writeHeadlines(std::ostream& md, const std::vector<Headline>& hs) {
    md << "## Headlines\n\n";
    md << "| figure | value | goal (lavapipe) | verdict | measured on | explained in |\n|---|---|---|---|---|---|\n";
    for (const Headline& h : hs) {
        const std::string goalText =
            h.goal ? std::string(h.goal->direction == Better::Lower ? "≤ " : "≥ ") + fmt(h.goal->threshold) : "—";
        const std::string doc = h.goal ? h.goal->doc : h.doc ? h.doc : "docs/peers.md";
        // report.md lives in docs/report/: docs/X.md is ../X.md from there.
        const std::string link = doc.rfind("docs/", 0) == 0 ? "../" + doc.substr(5) : "../../" + doc;
        md << "| `" << h.name << "` | " << h.valueText() << " | " << goalText << " | "
           << (h.goal ? "**" + h.verdict() + "**" : "—") << " | " << h.measuredOn << " | [" << doc << "](" << link << ") |\n";
    }
    md << "\nA timing figure is the median of its paired repetitions (both sides timed back to back in each) with their "
          "min-max and the pair count; its verdict is PASS or MISS only when the whole min-max lies on that side of the "
          "goal, NOISE when the goal lies inside it (a rerun on an idle machine decides). Errors against the ray cast "
          "are single deterministic values.\n";
    md << "\nWhat each figure costs and, where one misses, what limits it (profiles and variants): the light pass and the "
          "frame in [docs/lighting.md](../lighting.md), the count pass in [docs/bake.md](../bake.md), the growth "
          "statistics in [docs/reading-the-report.md](../reading-the-report.md), the peers in "
          "[docs/peers.md](../peers.md).\n\n";
}

std::string reportMarkdown(const ReportOptions& o, ReportInput& in, const std::vector<Headline>& hs, const GrowthData& g,
                           double seconds, bool haveGnuplot) {
    std::ostringstream md;
    md << "# Canopy measurement report\n\n";
    md << "Generated by `canopy report" << (o.quick ? " --quick" : "") << "` on " << utcNow() << "; whole run "
       << fixed(seconds, 0) << " s. "
       << (o.quick ? "**Quick sweep** (smoke test: few sizes, 1k/10k leaves only; numbers are indicative)."
                   : "Full sweep (chosen to finish in < 10 min on lavapipe: leaves 1k–1M, bake faces 64–2048, maps 256–2048).")
       << " How to read each table: [docs/reading-the-report.md](../reading-the-report.md).\n\n";
    writeMachine(md, in.m);
    writeHeadlines(md, hs);
    writeBakeSection(md, in);
    writeLightErrorSection(md, in);
    writeReceiverSection(md, in);
    writeLightPassSection(md, in);
    writeFrameSection(md, in);
    writeGrowthSection(md, in, g);
    writeSizesSection(md, in);
    writeForestSection(md, in);
    writePeersSection(md, in);
    writeWindSection(md, in);
    writeLodSection(md, in);
    writeLightsSection(md, in);
    writePictureSection(md, in);
    writeCommandsSection(md, in, haveGnuplot);
    return md.str();
}

// The headlines that are timings: the ones --timing-only measures and DIR/timing.md sets side by side
// per device (bake_time_growth_10x_leaves needs the growth bakes, which --timing-only leaves out).
constexpr const char* kTimingHeadlines[] = {
    "light_pass_vs_depth_pass", "light_pass_vs_floor", "lit_frame_vs_shadowmap_frame", "shading_lookup_vs_shadow_lookup",
    "bake_count_vs_copy", "light_pass_growth_10x_leaves", "frame_time_growth_10x_leaves",
    "forest_frame_vs_cascaded_shadowmap_frame", "forest_light_pass_growth_100x_instances", "light_pass_wind_vs_rest",
    "lod_forest_speedup", "spot_pass_vs_spot_shadow_map", "point_pass_vs_cube_shadow_map"};

bool isTiming(const std::string& name) {
    for (const char* t : kTimingHeadlines)
        if (name == t) return true;
    return false;
}

// The device's name out of VulkanHost::deviceDescription(), "NAME (TYPE; DRIVER; Vulkan X.Y.Z)" (the
// name itself may hold parentheses, as llvmpipe's does).
std::string deviceName(const std::string& description) {
    const size_t type = description.rfind(" (", description.find("; "));
    return type == std::string::npos ? description : description.substr(0, type);
}

// "llvmpipe (LLVM 15.0.6, 256 bits)" -> "llvmpipe-llvm-15-0-6-256-bits": a file name per device.
std::string deviceSlug(const std::string& device) {
    std::string slug;
    for (char c : deviceName(device)) {
        const bool keep = std::isalnum(static_cast<unsigned char>(c)) != 0;
        if (keep) slug += char(std::tolower(static_cast<unsigned char>(c)));
        else if (!slug.empty() && slug.back() != '-') slug += '-';
    }
    while (!slug.empty() && slug.back() == '-') slug.pop_back();
    return slug.empty() ? "unknown-device" : slug;
}

// DIR/timing/<device>.txt: the device, the load and one `name: value VERDICT` line per timing
// headline; then DIR/timing.md rebuilt from every such file, one column per device.
bool writeTimingColumn(const fs::path& outDir, const Measurements& m, const std::vector<Headline>& hs, std::string* error) {
    std::ostringstream txt;
    txt << "device: " << m.device() << "\nload: before " << m.loadBefore << ", after " << m.loadAfter << "\n";
    for (const Headline& h : hs)
        if (isTiming(h.name)) txt << h.name << ": " << h.valueText() << (h.goal ? " " + h.verdict() : "") << "\n";
    std::error_code ec;
    fs::create_directories(outDir / "timing", ec);
    if (!image::writeTextFile((outDir / "timing" / (deviceSlug(m.device()) + ".txt")).string(), txt.str(), error)) return false;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(outDir / "timing", ec))
        if (entry.path().extension() == ".txt") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    std::vector<std::map<std::string, std::string>> columns;
    for (const fs::path& f : files) {
        std::ifstream in(f);
        std::map<std::string, std::string> column;
        for (std::string line; std::getline(in, line);)
            if (const size_t colon = line.find(": "); colon != std::string::npos) column[line.substr(0, colon)] = line.substr(colon + 2);
        columns.push_back(std::move(column));
    }
    std::ostringstream md;
    md << "# Timing headlines per Vulkan device\n\nOne column per `canopy report` (full, or `--timing-only --device NAME`) "
          "written to this folder; each cell is the median of the paired repetitions with its min-max and the verdict "
          "against the lavapipe goal (docs/reading-the-report.md). Rebuilt from timing/*.txt on every run.\n\n| figure |";
    for (auto& c : columns) md << " " << deviceName(c["device"]) << " |";
    md << "\n|---|";
    for (size_t i = 0; i < columns.size(); ++i) md << "---|";
    md << "\n| device (driver) |";
    for (auto& c : columns) md << " " << c["device"] << " |";
    md << "\n| load before, after |";
    for (auto& c : columns) md << " " << c["load"] << " |";
    md << "\n";
    for (const char* name : kTimingHeadlines) {
        md << "| `" << name << "` |";
        for (auto& c : columns) md << " " << (c.count(name) ? c[name] : std::string("—")) << " |";
        md << "\n";
    }
    return image::writeTextFile((outDir / "timing.md").string(), md.str(), error);
}

void printHeadlines(const Measurements& m, const std::vector<Headline>& hs, bool timingOnly) {
    const std::string device = m.device();
    std::printf("device: %s\n", device.empty() ? "n/a" : device.c_str());
    std::printf("load: before %s, after %s\n", m.loadBefore.c_str(), m.loadAfter.c_str());
    for (const Headline& h : hs)
        if (!timingOnly || isTiming(h.name)) std::printf("%s: %s\n", h.name.c_str(), h.valueText().c_str());
    for (const Headline& h : hs)
        if (h.goal && (!timingOnly || isTiming(h.name)))
            std::printf("%s %s %s (goal %s %s on lavapipe)\n", h.verdict().c_str(), h.name.c_str(), h.valueText().c_str(),
                        h.goal->direction == Better::Lower ? "<=" : ">=", fmt(h.goal->threshold).c_str());
}

// The output folder with raw/ and data/; false (with a message) when it cannot be made.
bool prepareOutput(const ReportOptions& o, fs::path* outDir) {
    *outDir = fs::absolute(o.outDir);
    std::error_code ec;
    if (fs::exists(*outDir, ec) && !fs::is_directory(*outDir, ec)) {
        std::fprintf(stderr, "canopy report: error: -o %s exists and is not a directory\n", o.outDir.c_str());
        return false;
    }
    fs::create_directories(*outDir / "raw", ec);
    if (!ec) fs::create_directories(*outDir / "data", ec);
    if (ec) {
        std::fprintf(stderr, "canopy report: error: cannot create %s: %s\n", o.outDir.c_str(), ec.message().c_str());
        return false;
    }
    return true;
}

// --timing-only: the timing headlines on stdout and as this device's column of DIR/timing.md.
int finishTimingOnly(const ReportOptions& o, const fs::path& outDir, const Measurements& m, const Sweep& sweep,
                     std::chrono::steady_clock::time_point start) {
    const GrowthData growth = growthData(m, sweep);
    const std::vector<Headline> hs = headlines(m, sweep, growth);
    std::string error;
    if (!writeTimingColumn(outDir, m, hs, &error)) {
        std::fprintf(stderr, "canopy report: error: %s\n", error.c_str());
        return 1;
    }
    printHeadlines(m, hs, true);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("report: %s (%s, %.0f s)\n", (outDir / "timing.md").c_str(), o.quick ? "timing only, quick" : "timing only", seconds);
    bool allOk = true;
    for (const ToolRun* r : {&m.light, &m.frame, &m.bake, &m.growthLightPaired, &m.growthFrame, &m.forestFigures, &m.forestTime,
                             &m.wind, &m.lightsMasks})
        allOk = allOk && r->ok();
    for (const ToolRun& r : m.lodTime) allOk = allOk && r.ok();
    return allOk ? 0 : 1;
}

int runReport(const ReportOptions& o) {
    const auto start = std::chrono::steady_clock::now();
    Tools tools;
    fs::path outDir;
    if (!locateTools(o, &tools) || !prepareOutput(o, &outDir)) return 1;
    const Sweep sweep = makeSweep(o.quick);
    // Every tool is a child process: the variable reaches each one's VulkanHost (choosePhysicalDevice).
    if (!o.device.empty()) setenv("CANOPY_VK_DEVICE", o.device.c_str(), 1);
    Measurements m;
    const bool measured = o.timingOnly ? runTimingMeasurements(tools, sweep, outDir / "raw", &m)
                                       : runMeasurements(tools, sweep, outDir / "raw", &m);
    if (!measured) {
        if (const char* wanted = std::getenv("CANOPY_VK_DEVICE"); wanted && *wanted) {
            std::fprintf(stderr, "canopy report: error: no Vulkan device matches '%s' (--device / CANOPY_VK_DEVICE)\n", wanted);
            return 1;
        }
        std::printf("CANOPY_NO_DEVICE: the measurement tools found no Vulkan device\n");
        return 1;
    }
    if (o.timingOnly) return finishTimingOnly(o, outDir, m, sweep, start);
    Plotter plotter;
    plotter.gnuplot = o.gnuplot;
    plotter.outDir = outDir;
    plotter.dataDir = outDir / "data";
    const bool haveGnuplot = plotter.detect();
    if (!haveGnuplot)
        std::fprintf(stderr, "canopy report: warning: '%s' not found or has no png/svg terminal: no plots "
                             "(Debian: apt install gnuplot-nox)\n", o.gnuplot.c_str());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const GrowthData growth = growthData(m, sweep);
    const std::vector<Headline> hs = headlines(m, sweep, growth);
    ReportInput in{m, sweep, plotter, plotter.dataDir};
    const std::string md = reportMarkdown(o, in, hs, growth, seconds, haveGnuplot);

    // Atomic write: a failed run never leaves a half-written report.md.
    const fs::path reportPath = outDir / "report.md";
    std::string error;
    if (!image::writeTextFile(reportPath.string(), md, &error)) {
        std::fprintf(stderr, "canopy report: error: %s\n", error.c_str());
        return 1;
    }
    if (!writeTimingColumn(outDir, m, hs, &error)) {
        std::fprintf(stderr, "canopy report: error: %s\n", error.c_str());
        return 1;
    }
    printHeadlines(m, hs, false);
    std::printf("report: %s (%zu plots, %.0f s)\n", reportPath.c_str(), plotter.written.size(), seconds);
    bool allOk = true;
    for (const ToolRun* r : m.inOrder()) allOk = allOk && r->ok();
    if (!allOk)
        std::fprintf(stderr, "canopy report: error: some measurements failed; see the Commands table in %s\n", reportPath.c_str());
    return allOk ? 0 : 1;
}

}  // namespace

}  // namespace canopy::report

void addReportCommand(CLI::App& app) {
    using canopy::report::ReportOptions;
    auto options = std::make_shared<ReportOptions>();
    CLI::App* cmd = app.add_subcommand(
        "report", "Run the measurement sweeps (bake, light map, light pass, frame, growth with leaf count, peers) and write "
                  "DIR/report.md with tables and gnuplot plots; prints the headline figures as name: value lines");
    cmd->add_flag("--quick", options->quick, "Small sweep (few sizes, 1k/10k leaves): < 3 min on 2 cores; checks form");
    cmd->add_option("-o,--output", options->outDir, "Output folder (created)")->capture_default_str();
    cmd->add_option("--tools-dir", options->toolsDir,
                    "Folder holding canopy_bake_error, canopy_lighting_error, canopy_bench_light, canopy_bench_frame, "
                    "canopy_peers, canopy_forest_figures, canopy_bench_forest, canopy_bench_wind, canopy_bench_lod, "
                    "canopy_lights_figures, canopy_light_flicker, canopy_forest_rings, canopy_picture, canopy_forest_gltf_memory (default: the build's tools folder, "
#ifdef CANOPY_REPORT_TOOLS_DIR
                    CANOPY_REPORT_TOOLS_DIR
#else
                    "none: this runner was built without them"
#endif
                    "; docs/report-interface.md)");
    cmd->add_option("--gnuplot", options->gnuplot, "gnuplot executable")->capture_default_str();
    cmd->add_option("--device", options->device,
                    "Vulkan device for every tool: a substring of its name or its index (sets CANOPY_VK_DEVICE; "
                    "an absent name fails, listing the devices present)");
    cmd->add_flag("--timing-only", options->timingOnly,
                  "Only the timing tools: writes DIR/timing/<device>.txt and DIR/timing.md (one column per device "
                  "measured into DIR), not report.md");
    cmd->callback([options] { canopy::runner::setExitCode(canopy::report::runReport(*options)); });
}
