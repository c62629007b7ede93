// The "Forests" section of report.md (issue 13) and its headlines: canopy_forest_figures (V against
// the exact ray cast on the embedded forest and the single tree, geometry bytes against the instance
// count, the frame against a cascaded shadow map) and canopy_bench_forest (light-pass time against
// the instance count for a fixed camera). Every number is a line those tools printed.
#include <fstream>

#include "report_sections.h"

namespace canopy::report {

namespace {

const Record* vError(const ToolRun& run, const std::string& scene, const std::string& view) {
    for (const Record* r : run.select("forest_v_error"))
        if (r->text("scene") == scene && r->text("view") == view) return r;
    return nullptr;
}

const Record* ratioOf(const ToolRun& run, const std::string& view) {
    for (const Record* r : run.select("forest_v_error_vs_tree"))
        if (r->text("view") == view) return r;
    return nullptr;
}

double field(const ToolRun& run, const std::string& name) {
    for (const Record& r : run.records)
        if (r.has(name)) return r.number(name);
    return std::nan("");
}

void writeVErrorTable(std::ostream& md, const ToolRun& run) {
    md << "| scene | view | foliage px | foliage MAE | receiver px | receiver MAE | shadowed receiver px | shadowed receiver MAE "
          "| near-camera foliage MAE | near-camera shadowed receiver MAE |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const char* view : {"ground", "above"})
        for (const char* scene : {"forest", "tree"}) {
            const Record* r = vError(run, scene, view);
            if (!r) continue;
            const bool near = std::string(view) == "ground";
            md << "| " << (std::string(scene) == "tree" ? "single tree" : "forest") << " | " << view << " | "
               << r->text("foliage_pixels") << " | " << fixed(r->number("foliage_mae"), 4) << " | " << r->text("receiver_pixels")
               << " | " << fixed(r->number("receiver_mae"), 4) << " | " << r->text("shadowed_receiver_pixels") << " | "
               << fixed(r->number("shadowed_receiver_mae"), 4) << " | "
               << (near ? fixed(r->number("near_foliage_mae"), 4) : std::string("—")) << " | "
               << (near ? fixed(r->number("near_shadowed_receiver_mae"), 4) : std::string("—")) << " |\n";
        }
    md << "\n";
    for (const char* view : {"ground", "above"})
        if (const Record* r = ratioOf(run, view))
            md << "* " << view << ": forest ÷ single tree (" << (std::string(view) == "ground" ? "forest near the camera" : "whole picture")
               << "): foliage ×" << fixed(r->number("foliage"), 2) << ", shadowed receivers ×" << fixed(r->number("shadowed_receiver"), 2)
               << ", all receivers ×" << fixed(r->number("receiver"), 2) << "\n";
    md << "\n";
}

// Where the near shadowed receivers' error lies (by distance from the ground camera, with the texels
// they read) and the single tree at the forest's texel (canopy_forest_figures' texel-matched run).
void writeReceiverRings(std::ostream& md, const ToolRun& run) {
    md << "**Receivers near the camera, by distance** (ground views; the texel is the mean, over the shadowed receiver "
          "pixels, of the texel of the layer each reads):\n\n"
          "| scene | distance | shadowed receiver px | MAE | too light | too dark | texel read |\n|---|---|---|---|---|---|---|\n";
    for (const Record* r : run.select("forest_receiver_ring")) {
        if (r->number("pixels") <= 0) continue;
        const std::string scene = r->text("scene");
        md << "| " << (scene == "forest" ? "forest" : scene == "tree" ? "single tree" : "single tree, texel-matched map") << " | "
           << r->text("from") << "–" << r->text("to") << " m | " << r->text("pixels") << " | " << fixed(r->number("mae"), 4) << " | "
           << fixed(r->number("too_light"), 4) << " | " << fixed(r->number("too_dark"), 4) << " | " << fixed(r->number("mean_texel_cm"), 2)
           << " cm |\n";
    }
    md << "\n";
    for (const Record* r : run.select("forest_map_layers")) {
        md << "* " << r->text("scene") << " (" << r->text("view") << "), map " << r->text("map") << "²:";
        for (int c = 0; r->has("texel" + std::to_string(c) + "_cm"); ++c)
            md << " layer " << c << " texel " << fixed(r->number("texel" + std::to_string(c) + "_cm"), 2) << " cm"
               << (r->number("split" + std::to_string(c)) > 0 ? " to " + fixed(r->number("split" + std::to_string(c)), 1) + " m" : "")
               << (r->has("texel" + std::to_string(c + 1) + "_cm") ? "," : "");
        md << "\n";
    }
    for (const Record* r : run.select("forest_v_error_vs_tree_texel_matched"))
        md << "* the single tree with its fitted map at " << r->text("tree_map") << "² (texel " << fixed(r->number("tree_texel_cm"), 2)
           << " cm, the forest's near receivers read " << fixed(r->number("forest_near_texel_cm"), 2) << " cm): forest ÷ tree, near "
           << "the camera, foliage ×" << fixed(r->number("foliage"), 2) << ", shadowed receivers ×" << fixed(r->number("shadowed_receiver"), 2)
           << " (`forest_v_error_receiver_vs_tree_texel_matched`)\n";
    md << "\n";
}

void writeMemoryAndFrame(std::ostream& md, const ToolRun& run) {
    md << "| instances | geometry bytes | per-instance bytes | map bytes |\n|---|---|---|---|\n";
    for (const Record* r : run.select("forest_memory"))
        md << "| " << r->text("instances") << " | " << r->text("geometry_bytes") << " | " << r->text("instance_bytes") << " | "
           << r->text("map_bytes") << " |\n";
    md << "\n* `forest_geometry_bytes_growth_100x_instances` = "
       << fixed(field(run, "forest_geometry_bytes_growth_100x_instances"), 3) << "\n\n";
    md << "| config | light pass ms | depth pass ms | main pass ms | frame ms |\n|---|---|---|---|---|\n";
    for (const Record* r : run.select("forest_frame"))
        md << "| " << r->text("config") << " | " << fmt(r->number("light_pass_ms")) << " | " << fmt(r->number("depth_pass_ms"))
           << " | " << fmt(r->number("main_pass_ms")) << " | " << fmt(r->number("frame_ms")) << " |\n";
    md << "\n* `forest_frame_vs_cascaded_shadowmap_frame` (against 3×3 PCF) = "
       << fixed(field(run, "forest_frame_vs_cascaded_shadowmap_frame"), 3) << "; against one tap: "
       << fixed(field(run, "forest_frame_vs_cascaded_shadowmap_frame_one_tap"), 3) << "\n\n";
}

// The foliage V error by distance ring on the forest seen toward its edge, LOD off and on, beside the
// same tree alone near the camera (canopy_forest_rings, docs/forest.md "The light at every distance").
void writeForestRings(std::ostream& md, const ToolRun& run) {
    if (run.records.empty()) return;
    md << "**V by distance, the forest seen toward its edge** (`" << run.command
       << "`, ctest/bench/forest_rings.cpp): the camera above and outside the forest's edge looking in; per ring of distance "
          "from the camera, the foliage MAE of V against the exact ray cast and the mean V of both. Goal (issue 24): every "
          "ring's MAE within 1.5× the lone tree's + 0.01, its mean V within 0.02 of the exact, LOD on.";
    // The renderer's per-asset self-shadow maps (docs/forest.md "Self-shadow maps"): the forest's trees' own shadow.
    for (const Record* r : run.select("forest_rings_scene"))
        md << " Self-shadow maps " << r->text("self_maps") << " (" << r->text("self_buckets") << " azimuth buckets of "
           << r->text("self_size") << "² per asset).";
    md << "\n\n| LOD | ring (m) | foliage px | MAE | mean V | mean exact |\n|---|---|---|---|---|---|\n";
    for (const Record* r : run.select("forest_ring")) {
        const bool empty = !(r->number("pixels") > 0);  // no foliage at that distance on this view
        const auto cell = [&](const char* key) { return empty ? std::string("—") : fixed(r->number(key), 4); };
        md << "| " << r->text("lod") << " | " << r->text("from") << "–" << r->text("to") << " | " << r->text("pixels") << " | "
           << cell("mae") << " | " << cell("mean_v") << " | " << cell("mean_exact") << " |\n";
    }
    for (const Record* r : run.select("forest_ring_tree"))
        md << "| " << r->text("lod") << " | lone tree | " << r->text("pixels") << " | " << fixed(r->number("mae"), 4) << " | "
           << fixed(r->number("mean_v"), 4) << " | " << fixed(r->number("mean_exact"), 4) << " |\n";
    md << "\n";
    for (const Record* r : run.select("forest_ring_goal"))
        md << "* LOD " << r->text("lod") << ": worst ring MAE ÷ (1.5 × lone tree + 0.01) = " << fixed(r->number("worst_mae_ratio"), 2)
           << " (≤ 1 meets it); worst |mean V − mean exact| = " << fixed(r->number("worst_mean_gap"), 4) << " (goal ≤ 0.02)\n";
    md << "\n";
}

void writeLightPassTime(std::ostream& md, ReportInput& in) {
    const ToolRun& run = in.m.forestTime;
    md << "`" << run.command << "` — the instanced light pass alone, a fixed camera standing in the forest; a larger "
          "count adds trees further out.\n\n";
    md << "| instances | light pass ms | record CPU ms | drawn per cascade |\n|---|---|---|---|\n";
    std::ofstream dat(in.dataDir / "forest_time.dat");
    dat << "# instances light_pass_ms\n";
    for (const Record* r : run.select("forest_time")) {
        md << "| " << r->text("instances") << " | " << fmt(r->number("light_pass_ms")) << " | " << fmt(r->number("record_ms"))
           << " | " << r->text("drawn") << " |\n";
        dat << r->text("instances") << " " << datNumber(r->number("light_pass_ms")) << "\n";
    }
    dat.close();  // gnuplot reads the file next
    md << "\n";
    for (const Record* r : run.select("forest_growth"))
        md << "* " << r->text("instances") << " → " << r->text("to") << " instances: ×" << fixed(r->number("ratio"), 2) << " ("
           << fixed(r->number("ratio_min"), 2) << "-" << fixed(r->number("ratio_max"), 2) << ", " << r->text("ratio_pairs")
           << " pairs)\n";
    md << "\n";
    const std::string plot = in.plotter.plot(
        "forest_time", "set logscale xy\nset xlabel 'instances'\nset ylabel 'light pass, GPU ms'\nset key off\n"
                       "set title 'Instanced light pass against the instance count (fixed camera)'\nplot " +
                           in.plotter.data("forest_time") + " using 1:2 with linespoints pt 7\n");
    if (!plot.empty()) md << "![forest light pass time](" << plot << ")\n\n";
}

// Light-pass time at the largest count over the smallest: the paired span (forest_growth_span, the
// same repetitions) when the tool printed it, else the ratio of the two medians.
Paired lightPassGrowth(const ToolRun& run, double* from, double* to) {
    const std::vector<const Record*> rows = run.select("forest_time");
    if (rows.size() < 2) return {};
    *from = rows.front()->number("instances");
    *to = rows.back()->number("instances");
    for (const Record* span : run.select("forest_growth_span")) return pairedOf(*span, "ratio");
    Paired p;
    p.value = rows.back()->number("light_pass_ms") / rows.front()->number("light_pass_ms");
    return p;
}

}  // namespace

void writeForestSection(std::ostream& md, ReportInput& in) {
    const ToolRun& run = in.m.forestFigures;
    md << "## Forests: instances, cascades, V against the ray cast\n\n";
    md << "`" << run.command << "` (ctest/bench/forest_figures.cpp, docs/forest.md): the embedded forest of `canopy render "
          "--forest K` (three procedural tree assets, each instanced, on a ground) and the single default tree, through the "
          "sample renderer. **V** is the transmittance the frame applied to the direct light (`--aov`), against the exact ray "
          "cast from each pixel's position towards the light (product of the leaf transparencies crossed, wood opaque). "
          "*Shadowed receivers*: ground pixels where the cast or the frame loses light (V < 0.99) — the open ground, where "
          "both are 1, would favour the lone tree. *Near the camera*: within 15 m of a ground-level camera standing among "
          "the trees. Goal: the forest within 1.5× of the single tree near the camera.\n\n";
    writeVErrorTable(md, run);
    writeReceiverRings(md, run);
    writeForestRings(md, in.m.forestRings);
    md << "**Geometry against the instance count** (the renderer's and Canopy's resources for the same assets, less the "
          "per-instance records and the maps), and **the frame** against a cascaded shadow map with the same cascades and map "
          "size (an alpha-tested depth-only caster pass per cascade, culled per cascade, one set of PCF taps):\n\n";
    writeMemoryAndFrame(md, run);
    writeLightPassTime(md, in);
}

// forest_gltf_bytes_per_instance: canopy_forest_gltf_memory's peak RSS of `canopy render` on the
// two .glb files, the growth per extra instance.
Headline gltfBytesPerInstance(const ToolRun& run, const Goal& (*goalOf)(const char*)) {
    Headline h{"forest_gltf_bytes_per_instance", &goalOf("forest_gltf_bytes_per_instance"), field(run, "forest_gltf_bytes_per_instance")};
    std::string counts, within;
    for (const Record* r : run.select("forest_gltf_memory"))
        counts += (counts.empty() ? "" : " → ") + r->text("instances") + " (" + mib(r->number("peak_rss_kb") * 1024.0) + " MiB)";
    for (const Record* r : run.select("forest_gltf_memory_bound")) within = r->text("within") == "1" ? "within" : "beyond";
    h.measuredOn = "canopy_forest_gltf_memory: peak RSS of canopy render, one 20-leaf tree through EXT_mesh_gpu_instancing, the "
                   "camera looking away from it, the cascades reaching 40 m, " +
                   counts + "; " + within + " the total goal (× 1.2 of the smaller + 100 B per extra instance)";
    return h;
}

std::vector<Headline> forestHeadlines(const Measurements& m, const Goal& (*goalOf)(const char*)) {
    const ToolRun& run = m.forestFigures;
    Headline foliage{"forest_v_error_foliage_vs_tree_near", &goalOf("forest_v_error_foliage_vs_tree_near")};
    Headline receivers{"forest_v_error_receiver_vs_tree_near", &goalOf("forest_v_error_receiver_vs_tree_near")};
    if (const Record* r = ratioOf(run, "ground")) {
        foliage.value = r->number("foliage");
        receivers.value = r->number("shadowed_receiver");
    }
    foliage.measuredOn = "canopy_forest_figures: foliage MAE of V, forest pixels within 15 m of a ground camera ÷ the single tree's";
    receivers.measuredOn = "canopy_forest_figures: shadowed-receiver MAE of V, the same views";
    Headline bytes{"forest_geometry_bytes_growth_100x_instances", &goalOf("forest_geometry_bytes_growth_100x_instances"),
                   field(run, "forest_geometry_bytes_growth_100x_instances"), "",
                   "canopy_forest_figures: renderer + Canopy bytes less per-instance data and maps, 100× the instances"};
    Headline frame{"forest_frame_vs_cascaded_shadowmap_frame", &goalOf("forest_frame_vs_cascaded_shadowmap_frame"),
                   std::nan(""), "", "canopy_forest_figures: forest frame, 3 cascades, against 3×3-PCF cascaded shadow map"};
    frame.setPaired(pairedField(run, "forest_frame_vs_cascaded_shadowmap_frame"));
    double from = 0, to = 0;
    Headline time{"forest_light_pass_growth_100x_instances", &goalOf("forest_light_pass_growth_100x_instances")};
    time.setPaired(lightPassGrowth(m.forestTime, &from, &to));
    time.measuredOn = "canopy_bench_forest: light-pass GPU time, " + integer(from) + " → " + integer(to) + " instances, fixed camera";
    // At equal texels (no goal): what the forest itself does to the receivers' estimate (docs/forest.md).
    Headline matched{"forest_v_error_receiver_vs_tree_texel_matched", nullptr, std::nan(""), "n/a", "", "docs/forest.md"};
    for (const Record* r : run.select("forest_v_error_vs_tree_texel_matched")) {
        matched.value = r->number("shadowed_receiver");
        matched.text = fixed(matched.value, 3);
        matched.measuredOn = "canopy_forest_figures: as the line above, the single tree's map at " + r->text("tree_map") +
                             "² so that its texel is the forest's near receivers' (" + fixed(r->number("forest_near_texel_cm"), 2) +
                             " cm); no goal";
    }
    return {foliage, receivers, matched, bytes, frame, time, gltfBytesPerInstance(m.forestGltfMemory, goalOf)};
}

}  // namespace canopy::report
