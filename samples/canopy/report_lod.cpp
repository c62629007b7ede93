// The "Level of detail" section of report.md (canopy_bench_lod: one timing run and one error run per
// setting of Sweep::lodSettings, one image run) and its two headlines (issue 17, docs/lod.md).
#include "report_sections.h"

namespace canopy::report {

namespace {

const Record* first(const ToolRun& run, const std::string& kind) {
    const auto rows = run.select(kind);
    return rows.empty() ? nullptr : rows.front();
}


void writeTimeTable(std::ostream& md, const Sweep& sweep, const Measurements& m) {
    md << "| setting | light pass ms off → on | × | main pass ms off → on | × | light + main × | leaves in the far "
          "cascade's draws off / on | leaves shading draws off / on |\n|---|---|---|---|---|---|---|---|\n";
    for (size_t i = 0; i < m.lodTime.size() && i < sweep.lodSettings.size(); ++i) {
        const ToolRun& run = m.lodTime[i];
        const Record* light = first(run, "lod_time");
        const Record* main = first(run, "lod_main_time");
        const Record* frame = first(run, "lod_frame_time");
        const Record* shading = first(run, "lod_shading_leaves");
        const auto leaves = run.select("lod_leaves");
        if (!light || !main || !frame || !shading || leaves.empty()) {
            md << "| " << sweep.lodSettings[i].label << " | n/a | | | | | | |\n";
            continue;
        }
        const Record* far = leaves.back();
        md << "| " << sweep.lodSettings[i].label << " | " << fmt(light->number("off_ms")) << " → " << fmt(light->number("on_ms"))
           << " | " << fixed(light->number("speedup"), 2) << " | " << fmt(main->number("off_ms")) << " → "
           << fmt(main->number("on_ms")) << " | " << fixed(main->number("speedup"), 2) << " | **"
           << fixed(frame->number("speedup"), 2) << "** | " << integer(far->number("off")) << " / " << integer(far->number("on"))
           << " | " << integer(shading->number("off")) << " / " << integer(shading->number("on")) << " |\n";
    }
    md << "\n";
}

void writeErrorTable(std::ostream& md, const Sweep& sweep, const Measurements& m) {
    md << "| setting | trees at | leaves kept (mean per tree) | V MAE, LOD off | LOD on | growth |\n|---|---|---|---|---|---|\n";
    for (size_t i = 0; i < m.lodErrors.size() && i < sweep.lodSettings.size(); ++i)
        for (const Record* r : m.lodErrors[i].select("lod_error"))
            md << "| " << sweep.lodSettings[i].label << " | " << r->text("bin") << " m | " << integer(r->number("leaves_on")) << " | "
               << fixed(r->number("off_mae"), 4) << " | " << fixed(r->number("on_mae"), 4) << " | "
               << (r->number("delta") >= 0 ? "+" : "") << fixed(r->number("delta"), 4) << " |\n";
    md << "\n";
}

void writeImages(std::ostream& md, const ToolRun& images) {
    md << "`" << images.command << "` — one tree, eye at the crown's height, LOD off and on in both passes (images cropped "
          "to the tree; the diff is 255 − 4 |off − on| per channel). Per-pixel differences are large once leaves are "
          "dropped (other leaves in other pixels); what the eye compares from afar is the coverage, the mean colour and "
          "the block means.\n\n";
    md << "| distance | leaf px | leaves kept | growth | covered px off / on | mean colour off → on | per-pixel diff | 4×4 "
          "block diff | 16×16 block diff |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const Record* r : images.select("lod_image"))
        md << "| " << r->text("distance") << " m | " << fixed(r->number("leaf_px"), 2) << " | " << r->text("leaves") << " | "
           << fixed(r->number("growth"), 2) << " | " << r->text("covered_off") << " / " << r->text("covered_on") << " | "
           << r->text("mean_off") << " → " << r->text("mean_on") << " | " << fixed(r->number("mean_abs_diff"), 1) << " | "
           << fixed(r->number("block4_diff"), 1) << " | " << fixed(r->number("block16_diff"), 1) << " |\n";
    md << "\n";
    for (const Record* r : images.select("lod_image")) {
        const std::string d = r->text("distance");
        md << d << " m: ![off](lod_" << d << "m_off.png) ![on](lod_" << d << "m_on.png) ![diff](lod_" << d << "m_diff.png)  \n";
    }
    md << "\n";
}

}  // namespace

void writeLodSection(std::ostream& md, ReportInput& in) {
    md << "## Level of detail\n\n";
    md << "Foliage level of detail (docs/lod.md): a leaf order per tree asset, a level per instance from its projected "
          "leaf size (an index prefix, the kept leaves grown about their centres to keep the leaf area), the light pass "
          "carrying the dropped leaves' opacity in its count weight, optionally at a level of its own per cascade. "
          "Measured by canopy_bench_lod on its default forest view (the procedural tree, 2,000 leaves, planted 5 m "
          "apart, a camera standing in the forest, 3 cascades reaching 60 m); the main pass is the tool's own "
          "(instances drawn one by one, leaves grown in its vertex stage, shaded through canopy_cascades.glsl; "
          "`canopy render --forest K --lod on` draws the same levels in the sample renderer). V: the leaf transmittance against the exact ray cast of the "
          "full-detail forest at points on the leaves as shading draws them.\n\n";
    for (size_t i = 0; i < in.sweep.lodSettings.size() && i < in.m.lodTime.size(); ++i)
        md << "* " << in.sweep.lodSettings[i].label << ": `" << in.m.lodTime[i].command << "` and `"
           << (i < in.m.lodErrors.size() ? in.m.lodErrors[i].command : std::string()) << "`\n";
    md << "\n### Time and leaves drawn\n\n";
    writeTimeTable(md, in.sweep, in.m);
    md << "### V against the exact ray cast, by distance\n\n";
    writeErrorTable(md, in.sweep, in.m);
    md << "### Full detail against LOD, one tree at 10, 30 and 100 m\n\n";
    writeImages(md, in.m.lodImages);
}

std::vector<Headline> lodHeadlines(const Measurements& m, const Goal& speedup, const Goal& errorGrowth) {
    Headline time{"lod_forest_speedup", &speedup};
    Headline error{"lod_error_growth_beyond_30m", &errorGrowth};
    if (!m.lodTime.empty()) {
        time.setPaired(pairedField(m.lodTime.front(), "lod_forest_speedup"));
        if (const Record* r = first(m.lodTime.front(), "lod_time"))
            time.measuredOn = "canopy_bench_lod, default settings, " + r->text("instances") + " trees, light + main pass";
    }
    if (!m.lodErrors.empty())
        if (const Record* r = first(m.lodErrors.front(), "lod_error_beyond")) {
            error.value = r->number("delta");
            error.measuredOn = "canopy_bench_lod --errors, default settings, trees at " + r->text("from") + "–" + r->text("to") + " m";
        }
    return {time, error};
}

}  // namespace canopy::report
