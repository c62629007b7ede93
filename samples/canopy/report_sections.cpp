// The sections of report.md that the bake, lighting-error, light-pass, frame and growth tools feed
// (docs/reading-the-report.md explains each). Every number is a field a tool printed.
#include <algorithm>
#include <fstream>

#include "report_sections.h"

namespace canopy::report {

std::string Headline::verdict() const {
    if (!goal) return "";
    if (!std::isfinite(value)) return "n/a";
    auto passes = [this](double v) { return goal->direction == Better::Lower ? v <= goal->threshold : v >= goal->threshold; };
    if (!hasSpread()) return passes(value) ? "PASS" : "MISS";
    // A paired figure: a verdict only when the whole spread lies on one side of the goal.
    if (passes(min) && passes(max)) return "PASS";
    if (!passes(min) && !passes(max)) return "MISS";
    return "NOISE";
}

bool Headline::hasSpread() const { return pairs > 0 && std::isfinite(min) && std::isfinite(max); }

void Headline::setPaired(const Paired& p) {
    value = p.value;
    min = p.min;
    max = p.max;
    pairs = p.pairs;
}

std::string Headline::spreadText() const {
    return hasSpread() ? "(" + fixed(min, 3) + "-" + fixed(max, 3) + ", " + std::to_string(pairs) + " pairs)" : "";
}

std::string Headline::valueText() const {
    if (!goal) return text;
    return hasSpread() ? fixed(value, 3) + " " + spreadText() : fixed(value, 3);
}

void writeBakeSection(std::ostream& md, ReportInput& in) {
    const ToolRun& bake = in.m.bake;
    md << "## Bake: error against run time\n\n";
    md << "`" << bake.command << "` — default tree; errors are relative L1 over leaves and both sides against the "
          "reference bake";
    for (const Record* r : bake.select("reference"))
        md << " (face " << r->text("face") << ", " << r->text("leaves") << " leaves, " << fmt(r->number("wall_ms")) << " ms wall)";
    md << ". GPU = raster (six ID views) + count pass.\n\n";
    md << "| N | s | face | visible area L1 | Eq. 3 L1 | raster ms | count ms | GPU ms | copy ms | count/copy | wall ms |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::ofstream dat(in.dataDir / "bake_pareto.dat");
    dat << "# face gpu_ms wall_ms area_l1 ambient_l1 N s (rows by face: the plot's line joins growing faces)\n";
    std::vector<const Record*> rows = bake.select("bake");
    std::stable_sort(rows.begin(), rows.end(), [](const Record* a, const Record* b) { return a->number("face") < b->number("face"); });
    for (const Record* r : rows) {
        const double gpu = r->number("raster_ms") + r->number("count_ms");
        md << "| " << r->text("N") << " | " << r->text("s") << " | " << r->text("face") << " | " << fmt(r->number("area_l1"))
           << " | " << fmt(r->number("ambient_l1")) << " | " << fmt(r->number("raster_ms")) << " | " << fmt(r->number("count_ms"))
           << " | " << fmt(gpu) << " | " << fmt(r->number("copy_ms")) << " | " << fmt(r->number("count_vs_copy")) << " | "
           << fmt(r->number("wall_ms")) << " |\n";
        dat << r->text("face") << " " << gpu << " " << r->text("wall_ms") << " " << r->text("area_l1") << " "
            << r->text("ambient_l1") << " " << r->text("N") << " " << r->text("s") << "\n";
    }
    dat.close();
    const std::string plot = in.plotter.plot(
        "bake_pareto",
        "set title 'Bake: error against GPU time (default tree; labels N x s)'\nset logscale xy\n"
        "set xlabel 'GPU time per bake, raster + count (ms)'\nset ylabel 'relative L1 error'\n"
        "plot " + in.plotter.data("bake_pareto") + " using 2:4 with linespoints pt 7 title 'visible area', \\\n"
        "     '' using 2:5 with linespoints pt 5 title 'Eq. 3 ambient', \\\n"
        "     '' using 2:4:($7 == 1 ? sprintf('%dx%d', $6, $7) : '') with labels offset 0,0.9 font ',9' notitle, \\\n"
        "     '' using 2:5:($7 != 1 ? sprintf('%dx%d', $6, $7) : '') with labels offset 0,-0.9 font ',9' tc rgb 'gray30' notitle\n");
    if (!plot.empty()) md << "\n![bake error against GPU time](" << plot << ")\n";
    md << "\n";
}

namespace {
// canopy_lighting_error's models (its `model=` rows) and their names in the tables.
struct LightingModel {
    const char* key;
    const char* label;
};
constexpr LightingModel kLightingModels[] = {
    {"eq4", "Eq. 4 (paper)"}, {"transmittance", "transmittance"}, {"stepped", "stepped (default)"}};

// The light-pass time canopy_lighting_error printed with the model rows of that map size.
double lightPassMsAt(const ToolRun& lighting, const std::string& map) {
    for (const Record& m : lighting.records)
        if (m.has("model") && m.has("light_pass_ms") && m.text("map") == map) return m.number("light_pass_ms");
    return std::nan("");
}
}  // namespace

void writeLightErrorSection(std::ostream& md, ReportInput& in) {
    const ToolRun& lighting = in.m.lighting;
    md << "## Light map: self-shadow error against light-pass time\n\n";
    md << "`" << lighting.command << "` — the three models against the exact ray cast (CPU reference); "
          "leaves in front and light (transmittance) errors. The stepped model is the renderer's default.\n\n";
    md << "| map | light pass ms | model | leaves in front MAE | RMS | p95 | light MAE | RMS | p95 |\n";
    md << "|---|---|---|---|---|---|---|---|---|\n";
    std::ofstream dat(in.dataDir / "light_pareto.dat");
    for (const LightingModel& model : kLightingModels) {
        dat << "# model " << model.key << ": map light_pass_ms light_mae leaves_mae\n";
        for (const Record& r : lighting.records) {
            // The model rows of each map (the ray-exact rows name a model too, but no map or pass time).
            if (r.text("model") != model.key || !r.has("light_pass_ms")) continue;
            md << "| " << r.text("map") << " | " << fmt(r.number("light_pass_ms")) << " | " << model.label << " | "
               << fmt(r.number("leaves_mae"))
               << " | " << fmt(r.number("leaves_rms")) << " | " << fmt(r.number("leaves_p95")) << " | "
               << fmt(r.number("light_mae")) << " | " << fmt(r.number("light_rms")) << " | " << fmt(r.number("light_p95")) << " |\n";
            dat << r.text("map") << " " << r.text("light_pass_ms") << " " << r.text("light_mae") << " " << r.text("leaves_mae") << "\n";
        }
        dat << "\n\n";
    }
    // Fourth block: the receiver term on the ground (visibility MAE, the transmittance model's), same maps and times.
    dat << "# receivers ground: map light_pass_ms visibility_mae\n";
    for (const Record& r : lighting.records)
        if (r.text("receivers") == "ground" && r.has("points"))
            dat << r.text("map") << " " << fmt(lightPassMsAt(lighting, r.text("map")), 6) << " " << r.text("visibility_mae") << "\n";
    dat << "\n\n";
    dat.close();
    const std::string plot = in.plotter.plot(
        "light_pareto",
        "set title 'Light map: shadow error against light-pass time (default tree)'\nset logscale xy\n"
        "set key bottom left\n"
        "set xlabel 'light pass GPU time (ms)'\nset ylabel 'MAE against the exact ray cast'\n"
        "plot " + in.plotter.data("light_pareto") + " index 0 using 2:3 with linespoints pt 7 title 'leaves, Eq. 4 (paper)', \\\n"
        "     '' index 1 using 2:3 with linespoints pt 5 title 'leaves, transmittance', \\\n"
        "     '' index 2 using 2:3 with linespoints pt 11 title 'leaves, stepped', \\\n"
        "     '' index 3 using 2:3 with linespoints pt 9 title 'ground receivers', \\\n"
        "     '' index 2 using 2:3:(sprintf('%d', $1)) with labels offset 0,1 font ',9' notitle\n");
    if (!plot.empty()) md << "\n![light error against light-pass time](" << plot << ")\n";
    md << "\n";
}

void writeReceiverSection(std::ostream& md, ReportInput& in) {
    const ToolRun& lighting = in.m.lighting;
    md << "## Light map: receiver shadows against exact transmittance\n\n";
    md << "Same run. Ground: a grid on y = 0 under the crown's shadow; wood: random points on the trunk and branches "
          "(inside the crown). Canopy's receiver term (`canopyReceiverVisibility` for the transmittance model, "
          "`canopyReceiverVisibilityStepped` for the stepped one; the scene's mean leaf transparency) "
          "against the exact transmittance, the product of the transparencies of every leaf on the ray to the light "
          "(CPU ray cast). \"shadowed\" counts the points whose exact transmittance is below 1.\n\n";
    md << "| map | light pass ms | receivers | model | points | shadowed | exact mean | visibility MAE | RMS | p95 |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Record& r : lighting.records) {
        if (!r.has("receivers") || !r.has("points")) continue;
        // The same receivers under the stepped model: `receiver_set=... model=stepped` of this map.
        std::vector<std::pair<const char*, const Record*>> rows{{"transmittance", &r}};
        for (const Record& s : lighting.records)
            if (s.text("receiver_set") == r.text("receivers") && s.text("map") == r.text("map") && s.text("model") == "stepped")
                rows.push_back({"stepped", &s});
        for (const auto& [model, v] : rows)
            md << "| " << r.text("map") << " | " << fmt(lightPassMsAt(lighting, r.text("map"))) << " | " << r.text("receivers")
               << " | " << model << " | " << v->text("points") << " | " << r.text("shadowed") << " | " << fmt(r.number("exact_mean"))
               << " | " << fmt(v->number("visibility_mae")) << " | " << fmt(v->number("visibility_rms")) << " | "
               << fmt(v->number("visibility_p95")) << " |\n";
    }
    md << "\n";
}

namespace {
// A paired ratio of a record as a table cell: "1.210 (1.170-1.300, 7 pairs)", "1.210" without a spread.
std::string pairedCell(const Record& r, const std::string& key) {
    Headline h{key, nullptr};
    h.setPaired(pairedOf(r, key));
    return fixed(h.value, 3) + (h.hasSpread() ? " " + h.spreadText() : "");
}
}  // namespace

void writeLightPassSection(std::ostream& md, ReportInput& in) {
    const ToolRun& light = in.m.light;
    md << "## Light pass against a depth-only shadow pass\n\n";
    md << "`" << light.command << "` — same foliage, light matrix and map size; GPU timestamps. The floor: the same "
          "geometry, alpha test and map writing only the two depths (R16G16_UNORM, blend MIN), timed in the same "
          "repetitions next to the light pass. Ratios: median of the paired repetitions (min-max, pairs).\n\n";
    md << "| leaves | triangles | map | light pass ms | depth pass ms | floor ms | light_pass_vs_depth_pass | light_pass_vs_floor |\n"
          "|---|---|---|---|---|---|---|---|\n";
    for (const Record* r : light.select("tree"))
        md << "| " << r->text("leaves") << " | " << r->text("triangles") << " | " << r->text("map") << " | "
           << fmt(r->number("light_pass_ms")) << " | " << fmt(r->number("depth_pass_ms")) << " | " << fmt(r->number("floor_pass_ms"))
           << " | " << pairedCell(*r, "light_pass_vs_depth_pass") << " | " << pairedCell(*r, "light_pass_vs_floor") << " |\n";
    md << "\n";
    // Every encoding timed (--encodings; the first is the one above, the renderer's default).
    const std::vector<const Record*> encodings = light.select("encoding");
    if (encodings.empty()) return;
    md << "Per light-map encoding (docs/lighting.md, \"Encodings\"; the first is the one above):\n\n";
    md << "| leaves | map | encoding | light pass ms | ÷ depth pass | ÷ first encoding |\n|---|---|---|---|---|---|\n";
    for (const Record* r : encodings)
        md << "| " << r->text("leaves") << " | " << r->text("map") << " | " << r->text("name") << " | " << fmt(r->number("light_pass_ms"))
           << " | " << fixed(r->number("vs_depth_pass"), 3) << " | " << fixed(r->number("vs_first"), 3) << " |\n";
    md << "\n";
}

void writeFrameSection(std::ostream& md, ReportInput& in) {
    const ToolRun& frame = in.m.frame;
    md << "## Whole frame: Canopy against a standard shadow map\n\n";
    md << "`" << frame.command << "` — Canopy = light pass + main pass with Canopy shading; shadow map = depth pass + "
          "main pass with one shadow tap.\n\n";
    md << "| size | config | light pass ms | depth pass ms | main pass ms | frame ms |\n|---|---|---|---|---|---|\n";
    for (const Record& r : frame.records)
        if (r.has("config"))
            md << "| " << r.text("size") << " | " << r.text("config") << " | " << fmt(r.number("light_pass_ms")) << " | "
               << fmt(r.number("depth_pass_ms")) << " | " << fmt(r.number("main_pass_ms")) << " | " << fmt(r.number("frame_ms"))
               << " |\n";
    md << "\n";
    for (const Record& r : frame.records)
        if (r.has("lit_frame_vs_shadowmap_frame"))
            md << "* " << r.text("size") << ": `lit_frame_vs_shadowmap_frame` = " << pairedCell(r, "lit_frame_vs_shadowmap_frame")
               << "; `shading_lookup_vs_shadow_lookup` (main pass ÷ main pass) = " << pairedCell(r, "shading_lookup_vs_shadow_lookup")
               << "\n";
    // A light pass that costs nothing means the renderer reused the light map (static light): say so,
    // the ratio then compares shading only, not the light pass against the depth pass.
    for (const Record& r : frame.records)
        if (r.text("config") == "canopy" && r.number("light_pass_ms") < 0.01 * r.number("frame_ms")) {
            md << "\n**Note:** the Canopy frames above spent " << fmt(r.number("light_pass_ms"))
               << " ms in the light pass: the renderer re-used the light map (the light does not move between "
                  "the timed frames), so this ratio compares shading plus a reused map against shading plus a "
                  "fresh depth pass. The cost of re-rendering the map is the light-pass table above.\n";
            break;
        }
    md << "\n";
}

namespace {

// One decade of a paired growth column: "×9.61 (9.20-10.30, 9 pairs)", or "n/a".
std::string decadeCell(const std::vector<Paired>& paired, size_t i) {
    if (i >= paired.size()) return "n/a";
    Headline h{"", nullptr};
    h.setPaired(paired[i]);
    return "×" + fmt(h.value) + (h.hasSpread() ? " " + h.spreadText() : "");
}

void writeGrowthTables(std::ostream& md, ReportInput& in, const GrowthData& g) {
    const Sweep& sweep = in.sweep;
    md << "| leaves | bake GPU ms | bake wall ms | bake memory MiB | light pass ms | depth pass ms | light pass memory MiB "
          "| Canopy shading (main pass) ms | Canopy frame ms |\n|---|---|---|---|---|---|---|---|---|\n";
    std::ofstream dat(in.dataDir / "growth.dat");
    dat << "# leaves bake_gpu_ms bake_wall_ms light_pass_ms depth_pass_ms frame_ms\n";
    for (size_t i = 0; i < sweep.growthLeaves.size(); ++i) {
        const double n = sweep.growthLeaves[i];
        const double bakeMemory = i < g.bakeMemory.size() ? g.bakeMemory[i] : std::nan("");
        const double lightMemory = i < g.lightMemory.size() ? g.lightMemory[i] : std::nan("");
        md << "| " << leavesLabel(n) << " | " << fmt(g.bake.at(n)) << " | " << fmt(g.bakeWall.at(n)) << " | " << mib(bakeMemory)
           << " | " << fmt(g.light.at(n)) << " | " << fmt(g.depth.at(n)) << " | " << mib(lightMemory) << " | "
           << fmt(g.shading.at(n)) << " | " << fmt(g.frame.at(n)) << " |\n";
        dat << n << " " << datNumber(g.bake.at(n)) << " " << datNumber(g.bakeWall.at(n)) << " " << datNumber(g.light.at(n)) << " "
            << datNumber(g.depth.at(n)) << " " << datNumber(g.frame.at(n)) << "\n";
    }
    md << "\nTime ratio per ×10 leaves (goal ≤ 10, i.e. at most linear):\n\n";
    md << "| step | bake GPU | bake wall | light pass | light pass, paired | depth pass | Canopy frame | Canopy frame, paired |\n"
          "|---|---|---|---|---|---|---|---|\n";
    const auto b = g.bake.ratios(), bw = g.bakeWall.ratios(), l = g.light.ratios(), d = g.depth.ratios(), f = g.frame.ratios();
    auto get = [](const std::vector<double>& v, size_t i) { return i < v.size() ? v[i] : std::nan(""); };
    for (size_t i = 1; i < sweep.growthLeaves.size(); ++i)
        md << "| " << leavesLabel(sweep.growthLeaves[i - 1]) << " → " << leavesLabel(sweep.growthLeaves[i]) << " | ×"
           << fmt(get(b, i - 1)) << " | ×" << fmt(get(bw, i - 1)) << " | ×" << fmt(get(l, i - 1)) << " | ×"
           << decadeCell(g.light.paired, i - 1) << " | ×" << fmt(get(d, i - 1)) << " | ×" << fmt(get(f, i - 1)) << " | "
           << decadeCell(g.frame.paired, i - 1) << " |\n";
}

}  // namespace

void writeGrowthSection(std::ostream& md, ReportInput& in, const GrowthData& g) {
    const Sweep& sweep = in.sweep;
    const std::string range = leavesLabel(sweep.growthLeaves.front()) + "–" + leavesLabel(sweep.growthLeaves.back());
    md << "## Growth with the leaf count\n\n";
    md << "Procedural trees of " << range << " leaves (trunk and branches included in the bake). Bake: `canopy_bake_error "
          "--sizes " << sweep.growthBakeFace << "` (GPU = raster + count; wall = one whole bake with its readback); light "
          "pass: `" << in.m.growthLight.command << "`; frame: `" << in.m.growthFrame.command
       << "` (Canopy configuration; shading = its main pass, every surface lit with the light map). Memory is Canopy's own "
          "MemoryReport: what createBake allocated (bakeAllocatedMemory, at that face) and what the light pass needs at that "
          "map (queryLightPassMemory). A ratio near 10 per decade is linear; the verdicts are strict (×10.03 would be a MISS).\n\n";
    writeGrowthTables(md, in, g);
    md << "\nThe light pass's and the frame's headlines use the paired columns (`" << in.m.growthLightPaired.command << "`, `"
       << in.m.growthFrame.command
       << "`): every leaf count is timed in each repetition, back to back, and each decade's ratio is the median of the "
          "per-repetition ratios with their min-max, as the other headline ratios are. The light pass's unpaired column "
          "divides medians taken over the sweep of the table above, one count after the other, so a slow stretch of the "
          "machine lands on one count only; the frame's unpaired column divides the medians of the paired run.\n";
    const double first = sweep.growthLeaves.front(), last = sweep.growthLeaves.back();
    const double firstLight = std::isfinite(g.light.at(first)) ? g.light.at(first) : 1.0;
    const std::string plot = in.plotter.plot(
        "growth",
        "set title 'Time against leaf count (log-log)'\nset logscale xy\nset format x '10^{%L}'\n"
        "set xrange [" + std::to_string(uint32_t(first) / 2) + ":" + std::to_string(uint32_t(last) * 2) + "]\n"
        "set xlabel 'leaves'\nset ylabel 'time (ms)'\nset key bottom right\n"
        "set datafile missing 'NaN'\n"
        "plot " + in.plotter.data("growth") + " using 1:2 with linespoints pt 7 title 'bake GPU (raster + count)', \\\n"
        "     '' using 1:3 with linespoints pt 6 dt 2 title 'bake wall', \\\n"
        "     '' using 1:4 with linespoints pt 5 title 'light pass', \\\n"
        "     '' using 1:5 with linespoints pt 4 dt 2 title 'depth pass (reference)', \\\n"
        "     '' using 1:6 with linespoints pt 9 title 'Canopy frame', \\\n"
        "     [x=" + std::to_string(uint32_t(first)) + ":" + std::to_string(uint32_t(last)) + "] x * " + fmt(firstLight / first, 6) +
            " with lines dt 3 lc rgb 'gray40' title '∝ leaves (through first light-pass point)'\n");
    if (!plot.empty()) md << "\n![time against leaf count](" << plot << ")\n";
    md << "\n";
}

void writeSizesSection(std::ostream& md, ReportInput& in) {
    md << "## Cube and map size ×2\n\n";
    md << "Bake (default tree, s = 1 rows of the bake table) and light pass (default tree, the light-pass table): time "
          "against face / map size, and the ratio per doubling (pixels ×4).\n\n";
    md << "| bake face | GPU ms | × per doubling | | light map | light pass ms | × per doubling | depth pass ms | × per doubling |\n";
    md << "|---|---|---|---|---|---|---|---|---|\n";
    std::vector<std::pair<double, double>> bakeSizes, lightSizes, depthSizes;
    for (const Record* r : in.m.bake.select("bake"))
        if (r->number("s") == 1) bakeSizes.push_back({r->number("face"), r->number("raster_ms") + r->number("count_ms")});
    for (const Record* r : in.m.light.select("tree")) {
        lightSizes.push_back({r->number("map"), r->number("light_pass_ms")});
        depthSizes.push_back({r->number("map"), r->number("depth_pass_ms")});
    }
    const size_t rows = std::max(bakeSizes.size(), lightSizes.size());
    std::ofstream bdat(in.dataDir / "sizes_bake.dat"), ldat(in.dataDir / "sizes_light.dat");
    bdat << "# face gpu_ms\n";
    ldat << "# map light_pass_ms depth_pass_ms\n";
    for (size_t i = 0; i < rows; ++i) {
        auto cell = [&](const std::vector<std::pair<double, double>>& v, bool withSize) {
            if (i >= v.size()) return std::string(withSize ? " | | " : " | ");
            const std::string ratio = i > 0 && v[i - 1].second > 0 ? "×" + fmt(v[i].second / v[i - 1].second) : "";
            return (withSize ? integer(v[i].first) + " | " : std::string()) + fmt(v[i].second) + " | " + ratio;
        };
        md << "| " << cell(bakeSizes, true) << " | | " << cell(lightSizes, true) << " | " << cell(depthSizes, false) << " |\n";
        if (i < bakeSizes.size()) bdat << bakeSizes[i].first << " " << bakeSizes[i].second << "\n";
        if (i < lightSizes.size()) ldat << lightSizes[i].first << " " << lightSizes[i].second << " " << depthSizes[i].second << "\n";
    }
    bdat.close();
    ldat.close();
    const std::string plot = in.plotter.plot(
        "sizes",
        "set title 'Time against cube face / light map size (log-log, default tree)'\nset logscale xy\nset logscale x 2\n"
        "set xlabel 'face or map size (pixels per side)'\nset ylabel 'GPU time (ms)'\n"
        "plot " + in.plotter.data("sizes_bake") + " using 1:2 with linespoints pt 7 title 'bake (raster + count)', \\\n"
        "     " + in.plotter.data("sizes_light") + " using 1:2 with linespoints pt 5 title 'light pass', \\\n"
        "     '' using 1:3 with linespoints pt 4 dt 2 title 'depth pass'\n");
    if (!plot.empty()) md << "\n![time against size](" << plot << ")\n";
    md << "\n";
}

void writeCommandsSection(std::ostream& md, ReportInput& in, bool haveGnuplot) {
    md << "## Commands run\n\n";
    md << "Raw output of each (stdout as `raw/NAME.txt`, stderr as `raw/NAME.stderr`); plot data and gnuplot "
          "scripts in `data/`.\n\n";
    md << "| raw | command | wall s | status |\n|---|---|---|---|\n";
    for (const ToolRun* r : in.m.inOrder())
        md << "| " << r->name << " | `" << r->command << "` | " << fixed(r->wallSeconds, 1) << " | "
           << (r->ok() ? "ok" : "FAILED (" + std::to_string(r->exitCode) + ")") << " |\n";
    if (!haveGnuplot) md << "\nNo plots: gnuplot was not found (Debian: `apt install gnuplot-nox`).\n";
    if (!in.plotter.failed.empty()) md << "\nSome plots failed to draw; see `data/*.gnuplot-log`.\n";
}

}  // namespace canopy::report
