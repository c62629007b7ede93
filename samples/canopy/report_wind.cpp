// The "Foliage in the wind" section of report.md (canopy_bench_wind, docs/wind.md) and its two
// headlines: the light pass with the wind on / off (light_pass_wind_vs_rest) and V's error against the
// exact ray cast on posed frames against the rest pose (wind_posed_v_error_vs_rest).
#include <cmath>

#include "report_sections.h"

namespace canopy::report {

namespace {

// The GPU estimate of a re-bake from the work it does (rebake_work lines): an ASSUMPTION, not a
// measurement (no GPU was measured): 1e9 triangles/s of setup over the six views, 1e10 texels/s for
// the raster's fill and as much again for the count pass's read, and 0.1 ms per re-bake of fixed cost
// (submission, the counts' readback). Round numbers below a 2019 mid-range GPU's published rates.
constexpr double kAssumedTrianglesPerSecond = 1e9, kAssumedTexelsPerSecond = 1e10, kAssumedFixedMs = 0.1;

double gpuEstimateMs(const Record& work) {
    const double triangles = 6.0 * work.number("triangles"), texels = work.number("texels");
    return 1e3 * (triangles / kAssumedTrianglesPerSecond + 2.0 * texels / kAssumedTexelsPerSecond) + kAssumedFixedMs;
}

std::vector<const Record*> ofKind(const ToolRun& run, const std::string& kind) {
    std::vector<const Record*> out;
    for (const Record* r : run.select("wind"))
        if (r->text("kind") == kind) out.push_back(r);
    return out;
}

void writeLightPass(std::ostream& md, const ToolRun& run) {
    md << "**Light pass, wind on and off.** The same pass and mesh recorded alternately with `LightPassFrame::wind` "
          "null and set (then the `kSpecWind` pipeline poses every vertex), timed side by side; one host-transform "
          "draw whose bounds hold every pose, so both records fit the same map and the ratio is the vertex stage's "
          "wind code alone (median of the per-repetition ratios).\n\n";
    md << "| leaves | map | rest (ms) | wind (ms) | wind ÷ rest |\n|---|---|---|---|---|\n";
    for (const Record* r : ofKind(run, "light_pass"))
        md << "| " << r->text("leaves") << " | " << r->text("map") << "² | " << fmt(r->number("rest_ms")) << " | "
           << fmt(r->number("wind_ms")) << " | **" << fixed(r->number("ratio"), 3) << "** |\n";
    md << "\n";
}

void writeVError(std::ostream& md, const ToolRun& run) {
    md << "**V under wind against the exact ray cast.** The renderer's per-pixel V (the transmittance applied to "
          "the direct light, `--aov`) at the rest pose and at posed frames, each against the exact ray cast from the "
          "pixel's P towards the light through the scene posed on the CPU by the shaders' twin "
          "(`canopy::scene::poseScene`; `canopy render --save-posed` writes the same geometry).\n\n";
    md << "| pose | t (s) | foliage pixels | foliage V MAE | receiver V MAE |\n|---|---|---|---|---|\n";
    const auto rows = ofKind(run, "v_error");
    for (size_t i = 0; i + 1 < rows.size(); i += 2)
        md << "| " << rows[i]->text("pose") << " | " << rows[i]->text("time") << " | " << rows[i]->text("pixels") << " | "
           << fixed(rows[i]->number("mae"), 4) << " | " << fixed(rows[i + 1]->number("mae"), 4) << " |\n";
    for (const Record* s : ofKind(run, "v_summary"))
        md << "\nMean foliage MAE over the posed frames " << fixed(s->number("posed_mae"), 4) << " against "
           << fixed(s->number("rest_mae"), 4) << " at rest: **" << fixed(s->number("ratio"), 3)
           << "×** (strength " << s->text("strength") << ", map " << s->text("map") << "², " << s->text("size") << ").\n";
    md << "\n";
}

void writeBake(std::ostream& md, const ToolRun& run) {
    const auto setup = ofKind(run, "bake_setup");
    const double fps = setup.empty() ? std::nan("") : setup.front()->number("fps");
    md << "**The bake under wind.** Baked ambient is computed at the rest pose. Over the animation ("
       << (setup.empty() ? "n/a" : setup.front()->text("frames") + " frames at " + setup.front()->text("fps") + " fps, strength " +
                                       setup.front()->text("strength") + ", " + setup.front()->text("leaves") + " leaves")
       << "), each pose re-baked at N = " << (setup.empty() ? "n/a" : setup.front()->text("reference_n"))
       << " is the reference; per leaf side, the error of Eq. 3's term (luminance of A, relative to the mean "
          "reference term). The per-frame re-bake (`canopy animate --rebake-per-frame N`) is one bake over host "
          "buffers re-recorded at every pose; its cost per frame as measured here:\n\n";
    md << "| ambient used | N | error mean | error p95 | GPU raster (ms) | GPU count (ms) | Eq. 3 (ms) | whole re-bake (ms) | every frame on "
          "this device? | GPU estimate (ms, assumed rates) |\n|---|---|---|---|---|---|---|---|---|---|\n";
    const auto work = ofKind(run, "rebake_work");
    for (const Record* r : ofKind(run, "bake_error")) {
        const bool rebake = r->text("source") == "rebake";
        const Record* w = nullptr;
        for (const Record* x : work)
            if (x->text("n") == r->text("n")) w = x;
        const double wall = r->number("wall_ms");
        md << "| " << (rebake ? "re-bake per frame" : "rest pose") << " | " << r->text("n") << " | " << fixed(r->number("mean"), 3)
           << " | " << fixed(r->number("p95"), 3) << " | " << (rebake ? fmt(r->number("raster_ms")) : "—") << " | "
           << (rebake ? fmt(r->number("count_ms")) : "—") << " | " << (rebake ? fmt(r->number("eq3_ms")) : "—") << " | "
           << (rebake ? fmt(wall) : "—") << " | "
           << (rebake ? (wall <= 1000.0 / fps ? "yes (≤ " : "no (> ") + fmt(1000.0 / fps) + " ms)" : "—") << " | "
           << (rebake && w ? fmt(gpuEstimateMs(*w)) : "—") << " |\n";
    }
    md << "\nThe GPU column is an estimate, not a measurement (no GPU was available): the work each re-bake did (6 views "
          "of the bake set's triangles, 6·N² texels filled, the same texels read by the count pass) at assumed rates of "
       << fmt(kAssumedTrianglesPerSecond) << " triangles/s, " << fmt(kAssumedTexelsPerSecond) << " texels/s each for fill and read, plus "
       << fmt(kAssumedFixedMs) << " ms of fixed cost; the estimate covers the raster and the count only, the pose and Eq. 3 "
          "on the CPU add what they cost here (the whole re-bake column holds them).\n\n";
}

}  // namespace

void writeWindSection(std::ostream& md, ReportInput& in) {
    const ToolRun& run = in.m.wind;
    md << "## Foliage in the wind\n\n`" << run.command << "` — docs/wind.md explains the model and these figures.\n\n";
    if (!run.ok()) {
        md << "Not measured (the tool failed or found no device; see the Commands table).\n\n";
        return;
    }
    writeLightPass(md, run);
    writeVError(md, run);
    writeBake(md, run);
}

std::vector<Headline> windHeadlines(const Measurements& m, const Goal& lightPass, const Goal& vError) {
    Headline light{"light_pass_wind_vs_rest", &lightPass};
    Headline v{"wind_posed_v_error_vs_rest", &vError};
    for (const Record& r : m.wind.records) {
        if (r.has("light_pass_wind_vs_rest")) light.setPaired(pairedOf(r, "light_pass_wind_vs_rest"));
        if (r.has("wind_posed_v_error_vs_rest")) v.value = r.number("wind_posed_v_error_vs_rest");
    }
    for (const Record* r : m.wind.select("wind")) {
        if (r->text("kind") == "light_pass")
            light.measuredOn = "canopy_bench_wind, default tree (" + r->text("leaves") + " leaves), map " + r->text("map");
        if (r->text("kind") == "v_summary")
            v.measuredOn = "canopy_bench_wind, foliage V MAE posed ÷ rest, strength " + r->text("strength") + ", " + r->text("size");
    }
    return {light, v};
}

}  // namespace canopy::report
