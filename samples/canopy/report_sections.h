// `canopy report`: the goals, the headline figures, and one writer per section of report.md.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "report_runs.h"

namespace canopy::report {

// ---- the report's goals: ONE table (cmd_report.cpp, kGoals) ----
enum class Better { Lower, Higher };
struct Goal {
    const char* name;       // the headline's name (`name: value` on stdout)
    double threshold;       // on lavapipe
    Better direction;       // PASS when the value is at most (Lower) or at least (Higher) the threshold
    const char* doc;        // where the figure, its cost and its limits are explained (repository path)
};

// A headline: a figure with a goal (PASS/MISS), or a finding without one (a text value).
struct Headline {
    std::string name;
    const Goal* goal = nullptr;   // null: a finding, printed as `name: text`
    double value = std::nan("");
    std::string text;             // findings only
    std::string measuredOn;
    const char* doc = nullptr;    // findings only: where explained (a goal names its own; unset: docs/peers.md)
    // A timing headline's spread over its paired repetitions (pairs == 0: a single value).
    double min = std::nan(""), max = std::nan("");
    int pairs = 0;
    // PASS / MISS / n/a; "" for a finding. With a spread, PASS or MISS only when min and max both
    // lie on that side of the goal, else NOISE.
    std::string verdict() const;
    std::string valueText() const;   // "1.210 (1.170-1.300, 7 pairs)" with a spread, "1.210" without
    std::string spreadText() const;  // "(1.170-1.300, 7 pairs)", or "" without a spread
    bool hasSpread() const;
    void setPaired(const Paired& p);
};

// Everything a section writer reads.
struct ReportInput {
    const Measurements& m;
    const Sweep& sweep;
    Plotter& plotter;
    const fs::path& dataDir;
};

void writeBakeSection(std::ostream& md, ReportInput& in);
void writeLightErrorSection(std::ostream& md, ReportInput& in);
void writeReceiverSection(std::ostream& md, ReportInput& in);
void writeLightPassSection(std::ostream& md, ReportInput& in);
void writeFrameSection(std::ostream& md, ReportInput& in);
void writeGrowthSection(std::ostream& md, ReportInput& in, const GrowthData& growth);
void writeSizesSection(std::ostream& md, ReportInput& in);
void writeCommandsSection(std::ostream& md, ReportInput& in, bool haveGnuplot);

// ---- level of detail (report_lod.cpp) ----
void writeLodSection(std::ostream& md, ReportInput& in);
// lod_forest_speedup and lod_error_growth_beyond_30m, against their goals.
std::vector<Headline> lodHeadlines(const Measurements& m, const Goal& speedup, const Goal& errorGrowth);
// ---- forests (report_forest.cpp) ----
void writeForestSection(std::ostream& md, ReportInput& in);
// forest_v_error_*_vs_tree_near, forest_geometry_bytes_growth_100x_instances,
// forest_frame_vs_cascaded_shadowmap_frame, forest_light_pass_growth_100x_instances (goals from kGoals).
std::vector<Headline> forestHeadlines(const Measurements& m, const Goal& (*goalOf)(const char*));

// ---- peers (report_peers.cpp) ----
void writePeersSection(std::ostream& md, ReportInput& in);
// peer_pareto_dominated_by and peer_best_error_per_ms.
std::vector<Headline> peerHeadlines(const Measurements& m, const Sweep& sweep);

// ---- lights (report_lights.cpp) ----
void writeLightsSection(std::ostream& md, ReportInput& in);
// foliage_flicker_vs_exact and foliage_acne_lit_pixels_percent against their goals (kGoals), and the
// findings spot_pass_vs_spot_shadow_map and point_pass_vs_cube_shadow_map (no goal).
std::vector<Headline> lightsHeadlines(const Measurements& m, const Goal& flicker, const Goal& acne);

// ---- wind (report_wind.cpp) ----
void writeWindSection(std::ostream& md, ReportInput& in);
// light_pass_wind_vs_rest and wind_posed_v_error_vs_rest, with their goals from kGoals.
std::vector<Headline> windHeadlines(const Measurements& m, const Goal& lightPass, const Goal& vError);

// ---- the picture against a path tracer (report_picture.cpp) ----
void writePictureSection(std::ostream& md, ReportInput& in);

}  // namespace canopy::report
