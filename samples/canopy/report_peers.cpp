// The "Against its peers" section of report.md (canopy_peers, one run per scene of Sweep::peerScenes)
// and its two headlines. Methods are whatever canopy_peers printed (`peer ... method=NAME`), so a new
// Canopy variant in the tool is one more row here with no change to this file.
#include <algorithm>
#include <fstream>
#include <map>

#include "render_settings.h"
#include "report_sections.h"

namespace canopy::report {

namespace {

// Canopy's own rows are named canopy_*; the peers are measured against the row of the model the
// renderer shades with by default (render::RenderSettings::model).
const char* canopyRowOf(render::Model model) {
    switch (model) {
        case render::Model::Paper: return "canopy_eq4";
        case render::Model::Transmittance: return "canopy_transmittance";
        default: return "canopy_stepped";
    }
}
const std::string kCanopyReference = canopyRowOf(render::RenderSettings{}.model);

bool isCanopyRow(const std::string& method) { return method.rfind("canopy_", 0) == 0; }

double totalMs(const Record& r) { return r.number("light_pass_ms") + r.number("shading_ms"); }

std::string sceneLabel(const std::string& scene) {
    if (scene == "default") return "default tree";
    return scene;
}

// The methods in the order the tool printed them.
std::vector<std::string> methodsOf(const ToolRun& run) {
    std::vector<std::string> out;
    for (const Record* r : run.select("peer"))
        if (std::find(out.begin(), out.end(), r->text("method")) == out.end()) out.push_back(r->text("method"));
    return out;
}

const Record* rowOf(const ToolRun& run, const std::string& method, const std::string& map) {
    for (const Record* r : run.select("peer"))
        if (r->text("method") == method && r->text("map") == map) return r;
    return nullptr;
}

// Is `r` both faster (light pass + shading) and at most as wrong (foliage and receiver MAE) as `canopy`?
bool dominates(const Record& r, const Record& canopy) {
    return totalMs(r) < totalMs(canopy) && r.number("foliage_mae") <= canopy.number("foliage_mae") &&
           r.number("receiver_mae") <= canopy.number("receiver_mae");
}

std::string sceneOf(const ToolRun& run) {
    for (const Record* r : run.select("peers_scene")) return r->text("scene");
    for (const Record* r : run.select("peer")) return r->text("scene");
    return "";
}

void writeSceneTable(std::ostream& md, const ToolRun& run) {
    const std::string scene = sceneOf(run);
    md << "### " << sceneLabel(scene) << "\n\n`" << run.command << "`";
    for (const Record* s : run.select("peers_scene"))
        md << " — " << s->text("leaves") << " leaves" << (s->text("masks") == "1" ? " (alpha-masked)" : "") << ", "
           << s->text("wood_triangles") << " wood triangles; " << s->text("foliage_points") << " foliage points (exact mean "
           << fmt(s->number("exact_foliage_mean")) << "), " << s->text("receiver_points") << " receiver points (exact mean "
           << fmt(s->number("exact_receiver_mean")) << ")";
    md << ".\n\n";
    md << "| map | method | passes | bytes/texel | light pass ms | shading ms | total ms | foliage MAE | RMS | p95 "
          "| receivers MAE | RMS | p95 | flicker | × exact |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Record* r : run.select("peer"))
        md << "| " << r->text("map") << " | `" << r->text("method") << "` | " << r->text("passes") << " | "
           << r->text("bytes_per_texel") << " | " << fmt(r->number("light_pass_ms")) << " | " << fmt(r->number("shading_ms"))
           << " | " << fmt(totalMs(*r)) << " | " << fixed(r->number("foliage_mae"), 3) << " | "
           << fixed(r->number("foliage_rms"), 3) << " | " << fixed(r->number("foliage_p95"), 3) << " | "
           << fixed(r->number("receiver_mae"), 3) << " | " << fixed(r->number("receiver_rms"), 3) << " | "
           << fixed(r->number("receiver_p95"), 3) << " | " << fixed(r->number("flicker"), 4) << " | ×"
           << fmt(r->number("flicker") / r->number("exact_flicker")) << " |\n";
    md << "\n";
    for (const Record* r : run.select("peers_wood"))
        md << "* map " << r->text("map") << ": the shared occluder map (wood) took " << fmt(r->number("occluder_map_ms"))
           << " ms (in no row); alone it leaves foliage MAE " << fixed(r->number("floor_foliage_mae"), 4) << ", receivers "
           << fixed(r->number("floor_receiver_mae"), 4) << " (the floor every row shares).\n";
    for (const Record* r : run.select("peer")) {
        md << "* exact transmittance's own flicker: " << fixed(r->number("exact_flicker"), 4) << " per frame.\n";
        break;
    }
    md << "\n";
}

// data/peers_SCENE.dat: one block per method (index i), rows by map: map total_ms foliage_mae.
std::string writeParetoData(ReportInput& in, const ToolRun& run, std::vector<std::string>* methods) {
    const std::string name = "peers_" + sceneOf(run);
    *methods = methodsOf(run);
    std::ofstream dat(in.dataDir / (name + ".dat"));
    for (const std::string& method : *methods) {
        dat << "# method " << method << ": map total_ms foliage_mae\n";
        for (const Record* r : run.select("peer"))
            if (r->text("method") == method)
                dat << r->text("map") << " " << datNumber(totalMs(*r)) << " " << datNumber(r->number("foliage_mae")) << "\n";
        dat << "\n\n";
    }
    return name;
}

void writeParetoPlot(std::ostream& md, ReportInput& in) {
    std::string body = "set datafile missing 'NaN'\nset logscale xy\nset key bottom left font ',9' noenhanced\n"
                       "set xlabel 'light pass + shading, GPU ms'\nset ylabel 'foliage light MAE against the exact ray cast'\n";
    const size_t panels = in.m.peers.size();
    body += "set multiplot layout 1," + std::to_string(std::max<size_t>(panels, 1)) + "\n";
    for (const ToolRun& run : in.m.peers) {
        std::vector<std::string> methods;
        const std::string data = writeParetoData(in, run, &methods);
        if (methods.empty()) continue;
        std::string names;
        for (const std::string& m : methods) names += (names.empty() ? "" : " ") + m;
        body += "set title 'Against its peers: " + sceneLabel(sceneOf(run)) + " (labels: map size)' noenhanced\n"
                "names = '" + names + "'\n"
                // gnuplot's default colours repeat after eight lines; the twelve methods need their own.
                "colours = '#9400d3 #009e73 #56b4e9 #e69f00 #c8b400 #0072b2 #e51e10 #000000 #d55e00 #cc79a7 #707070 #8b4513'\n"
                "plot for [i=1:words(names)] " + in.plotter.data(data) +
                " index (i-1) using 2:3 with linespoints pt (i+4) lc rgb word(colours, (i-1)%12+1) title word(names, i), \\\n"
                "     for [i=1:words(names)] '' index (i-1) using 2:3:(sprintf('%d', $1)) with labels offset 0,0.8 "
                "font ',8' notitle\n";
    }
    body += "unset multiplot\n";
    const std::string plot = in.plotter.plot("peers_pareto", body);
    if (!plot.empty()) md << "![peers: foliage error against total time](" << plot << ")\n\n";
}

}  // namespace

void writePeersSection(std::ostream& md, ReportInput& in) {
    md << "## Against its peers: error against time\n\n";
    md << "`canopy_peers` (ctest/bench/peers, docs/peers.md): Canopy's own light pass read through "
          "glsl/canopy_lighting.glsl (`canopy_stepped` = the stepped model, the renderer's default; `canopy_transmittance`; "
          "`canopy_eq4` = Eq. 4 as the paper writes it) and the "
          "published techniques written here from their papers — depth shadow map with alpha-tested leaves and 3×3 PCF, "
          "opacity shadow maps (Kim & Neumann 2001; 8, 16 slices), deep opacity maps (Yuksel & Keyser 2008; 3 layers), "
          "Fourier opacity maps (Jansen & Bavoil 2010; 7 coefficients), moment shadow maps for translucent occluders "
          "(Peters et al. 2016; 4 moments; the lower bound, and between the bounds with Münstermann et al. 2018's "
          "overestimation 0.25), hashed shadow maps (Wyman & McGuire 2017; alone and as an 8-frame temporal "
          "mean) — each a real Vulkan light pass on the same foliage, "
          "light matrix, map size and leaf transparency. The error is the light transmittance against the exact ray cast "
          "(product of the leaf transparencies along the ray, alpha masks honoured, wood opaque) at the points of "
          "`canopy_lighting_error` (foliage points; receivers = ground grid + wood points). *light pass ms*: GPU time of "
          "the method's pass(es); *shading ms*: GPU time of its lookup at `--shade-lookups` points (2^20 in the full run), "
          "alone; *total* = both (the plot's x axis). *flicker*: mean |ΔV| per frame at the foliage points while the light "
          "turns 0.25° per frame about the vertical (foliage only), *× exact*: against the exact transmittance's own "
          "change. The wood's shadow comes from one shared occluder map multiplied into every row alike.\n\n";
    for (const ToolRun& run : in.m.peers) writeSceneTable(md, run);
    md << "The forest (`canopy_peers --scene forest`) is nine procedural trees from three assets, 6 m apart, flattened: "
          "every method fits one map over the whole stand, so crowns share light rays (the renderer's cascades are in the "
          "Forests section).\n\n";
    writeParetoPlot(md, in);
}

std::vector<Headline> peerHeadlines(const Measurements& m, const Sweep& sweep) {
    // Dominated: some map size of some scene where a peer is faster and at most as wrong as Canopy.
    std::vector<std::string> dominating;
    bool any = false;
    for (const ToolRun& run : m.peers)
        for (const Record* r : run.select("peer")) {
            const Record* canopy = rowOf(run, kCanopyReference, r->text("map"));
            if (!canopy) continue;
            any = true;
            const std::string method = r->text("method");
            if (!isCanopyRow(method) && dominates(*r, *canopy) &&
                std::find(dominating.begin(), dominating.end(), method) == dominating.end())
                dominating.push_back(method);
        }
    std::string list;
    for (const std::string& d : dominating) list += (list.empty() ? "" : ",") + d;
    Headline dominated{"peer_pareto_dominated_by", nullptr, std::nan(""), any ? (list.empty() ? "none" : list) : "n/a",
                       "canopy_peers, every scene and map: peers both faster (light pass + shading) and at most as wrong "
                       "(foliage and receiver MAE) as `" + kCanopyReference + "` (the renderer's default model) at the same map size"};

    // Best error per ms: the smallest foliage MAE x total ms on the default tree at the headline map
    // (the largest map measured when that one is not).
    Headline best{"peer_best_error_per_ms", nullptr, std::nan(""), "n/a", ""};
    for (const ToolRun& run : m.peers) {
        if (sceneOf(run) != "default") continue;
        std::string map = std::to_string(sweep.peerHeadlineMap);
        if (run.select("peer").empty()) break;
        if (!rowOf(run, kCanopyReference, map)) map = run.select("peer").back()->text("map");
        double bestProduct = INFINITY;
        for (const Record* r : run.select("peer")) {
            const double product = r->number("foliage_mae") * totalMs(*r);
            if (r->text("map") == map && std::isfinite(product) && product < bestProduct) {
                bestProduct = product;
                best.text = r->text("method");
            }
        }
        best.measuredOn = "canopy_peers, default tree, map " + map + ": smallest foliage MAE × (light pass + shading) ms";
    }
    return {dominated, best};
}

}  // namespace canopy::report
