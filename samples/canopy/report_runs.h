// `canopy report`, the parts every section shares: the measurement tools' output lines as records,
// running a tool as a child process, number formatting (never NaN), gnuplot, and the sweep and the
// runs of one report. The report measures nothing itself: every number is a line a tool printed.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace canopy::report {

namespace fs = std::filesystem;

// One output line: its leading word (e.g. "bake", "tree"; empty when the line starts with a
// key=value pair), its key=value fields, and `name: value` pairs stored as fields too.
struct Record {
    std::string kind;
    std::map<std::string, std::string> fields;

    bool has(const std::string& key) const { return fields.count(key) != 0; }
    std::string text(const std::string& key) const;
    double number(const std::string& key) const;  // NaN when absent or not a number
};
Record parseLine(const std::string& line);

// A paired figure (two sides timed back to back in each repetition): the median of the
// per-repetition ratios, their smallest and largest and the pair count; pairs == 0 for a single
// value without a spread (a deterministic figure, or a tool that printed no spread).
struct Paired {
    double value = std::nan(""), min = std::nan(""), max = std::nan("");
    int pairs = 0;
};
// `key` of the record with its spread fields key_min, key_max, key_pairs when it has them.
Paired pairedOf(const Record& r, const std::string& key);
// The first record of the run that has `key`, as pairedOf (NaN, no spread, when none has).
Paired pairedField(const struct ToolRun& run, const std::string& key);

struct ToolRun {
    std::string name;      // file stem under raw/
    std::string command;   // as run (shown in the report)
    std::vector<Record> records;
    std::string device;    // the tool's `device:` line
    double wallSeconds = 0;
    int exitCode = 0;
    bool noDevice = false;
    bool ok() const { return exitCode == 0 && !noDevice; }
    std::vector<const Record*> select(const std::string& kind) const;
};

// Runs `exe args`, stdout captured (and saved as raw/NAME.txt), stderr to raw/NAME.stderr.
ToolRun runTool(const std::string& name, const std::string& exe, const std::vector<std::string>& args, const fs::path& rawDir);
std::string shellQuote(const std::string& s);

// ---- formatting: a missing or non-finite value prints as "n/a" ----
std::string fmt(double v, int significant = 3);
std::string fixed(double v, int decimals);
std::string mib(double bytes);
std::string integer(double v);
std::string leavesLabel(double n);   // 1000 -> "1k", 1000000 -> "1M"
std::string datNumber(double v);     // for .dat files: "NaN" (gnuplot's missing value) when not finite
double largestFinite(const std::vector<double>& values);  // NaN if none

// ---- machine ----
std::string cpuModel();
std::string loadAverage();
std::string utcNow();

// ---- gnuplot ----
struct Plotter {
    std::string gnuplot;
    std::string terminal;    // "pngcairo" / "png" / "svg"; empty = no gnuplot
    std::string extension;   // ".png" / ".svg"
    fs::path outDir, dataDir;
    std::vector<std::string> written, failed;

    bool detect();
    // Writes data/NAME.gp with the common header + body and runs it; returns the image's file name
    // (relative to the report) or "" when it could not be drawn.
    std::string plot(const std::string& name, const std::string& body);
    std::string data(const std::string& name) const;  // the quoted path of data/NAME.dat
};

// ---- the sweep: what each tool is asked to measure ----
struct Sweep {
    // Main measurements (default tree, 4000 leaves).
    std::vector<std::string> bakeError, lightingError, benchLight, benchFrame;
    // Growth: leaves, and the per-leaf-count arguments.
    std::vector<uint32_t> growthLeaves;
    std::string growthBakeFace, growthLightMap, growthFrameSize;
    std::string timingBakeFace;    // --timing-only: the one bake face (bake_count_vs_copy)
    std::string growthRepsBake, growthRepsLight, growthRepsLightPaired, growthRepsFrame;
    uint32_t headlineMap = 1024;   // light_pass_vs_depth_pass is read at this map size
    // Peers (canopy_peers): one run per scene. The forest joins this list when canopy_peers accepts
    // `--scene forest` (the forests issue); the tables and the plot take every scene listed.
    std::vector<std::string> peerScenes;
    std::vector<std::string> peers;  // arguments besides --scene
    std::vector<std::string> wind;   // canopy_bench_wind
    uint32_t peerHeadlineMap = 1024; // peer_best_error_per_ms is read at this map size
    // Level of detail (canopy_bench_lod): one timing and one error run per setting (the first is the
    // headlines'), arguments common to all, and the image run's.
    struct LodSetting {
        std::string label;
        std::vector<std::string> args;
    };
    std::vector<LodSetting> lodSettings;
    std::vector<std::string> lodTime, lodErrors, lodImages;
    // Forests (report_forest.cpp): canopy_forest_figures and canopy_bench_forest's time against the count.
    std::vector<std::string> forestFigures, forestTime;
    std::vector<std::string> forestRings;  // canopy_forest_rings: V by distance ring, the forest seen toward its edge
    std::vector<std::string> forestVista;  // canopy_forest_vista: the frame's growth with 10x the trees, LOD and far tier against neither
    // Lights (report_lights.cpp): canopy_lights_figures (all parts; the cost part again with leaf
    // masks) and canopy_light_flicker (the default view and the close-up, each without and with
    // temporal V).
    std::vector<std::string> lightsFigures, lightsMasks, flicker, flickerCloseUp, flickerTemporal, flickerTemporalCloseUp;
    // The picture against a path tracer (report_picture.cpp): one canopy_picture run per scene, its
    // arguments besides --scene (small sizes and sample counts: the section costs about a minute).
    std::vector<std::pair<std::string, std::vector<std::string>>> pictures;
};
Sweep makeSweep(bool quick);

// Every tool run of one report, in the order they ran.
struct Measurements {
    ToolRun bake, lighting, light, frame, growthLight, growthLightPaired;
    ToolRun growthFrame;                            // canopy_bench_frame --growth: every count, paired
    std::vector<ToolRun> growthBake;                // one per growth leaf count
    std::vector<ToolRun> peers;                     // one per Sweep::peerScenes entry
    std::vector<ToolRun> lodTime, lodErrors;        // one per Sweep::lodSettings entry
    ToolRun lodImages;
    ToolRun forestFigures, forestTime;              // canopy_forest_figures, canopy_bench_forest
    ToolRun forestRings;                            // canopy_forest_rings
    ToolRun forestGltfMemory;                       // canopy_forest_gltf_memory
    ToolRun forestVista;                            // canopy_forest_vista
    ToolRun wind;                                   // canopy_bench_wind
    ToolRun lightsFigures, lightsMasks;             // canopy_lights_figures: all parts; the cost part with masks
    ToolRun flicker, flickerCloseUp;                // canopy_light_flicker: the default view, the close-up
    ToolRun flickerTemporal, flickerTemporalCloseUp;  // the same with --temporal (RenderSettings::temporalV)
    std::vector<ToolRun> pictures;                  // canopy_picture, one per Sweep::pictures entry
    std::string loadBefore, loadAfter;
    std::vector<const ToolRun*> inOrder() const;
    std::string device() const;                     // the first tool's device line
};

// The growth sweep distilled: time per leaf count and the worst ratio per x10 leaves.
struct Growth {
    std::vector<std::pair<double, double>> points;   // leaves, time
    // Where the tool measured the decades side by side (canopy_bench_light --growth: every count timed
    // in each repetition, median of the per-repetition ratios), those ratios; empty otherwise.
    std::vector<Paired> paired;
    std::vector<double> ratios() const;
    double worst() const { return largestFinite(ratios()); }
    Paired worstPaired() const;                      // the decade with the largest median
    double at(double leaves) const;                  // NaN when that count is missing
};
struct GrowthData {
    Growth bake, bakeWall, light, depth, frame, shading;
    std::vector<double> bakeMemory, lightMemory;     // bytes per growth leaf count (NaN: not printed)
};
GrowthData growthData(const Measurements& m, const Sweep& sweep);

}  // namespace canopy::report
