// The "The picture against a path tracer" section of report.md (canopy_picture, docs/picture.md):
// per scene and class, the relative MAE of luminance, the bias (mean luminance ÷ the reference's) and
// the mean FLIP of Canopy's and the baseline's picture against the path-traced reference, complete
// and (where run with --splits) sky only / sun only, beside each frame's GPU time; the reference's
// own noise on the same classes.
#include <string>
#include <utility>
#include <vector>

#include "report_sections.h"

namespace canopy::report {

namespace {

// The four classes the issue names, as canopy_picture prints them; the tool's other two (the dark
// leaves, the crown's shadow) are in its raw output and docs/picture.md.
const std::pair<const char*, const char*> kClasses[] = {
    {"foliage", "foliage"}, {"wood", "wood"}, {"ground_under_crown", "ground under the crown"}, {"open_ground", "open ground"}};

const Record* find(const ToolRun& run, const std::string& kind, const std::string& shading, const std::string& terms,
                   const std::string& cls) {
    for (const Record* r : run.select(kind))
        if ((shading.empty() || r->text("shading") == shading) && (terms.empty() || r->text("terms") == terms) && r->text("class") == cls)
            return r;
    return nullptr;
}

double numberOf(const Record* r, const char* key) { return r ? r->number(key) : std::nan(""); }

// "rel MAE / bias / FLIP" of one shading on one class; "—" for a class with no pixel in the picture.
std::string cell(const ToolRun& run, const std::string& shading, const std::string& terms, const char* cls) {
    const Record* error = find(run, "picture_error", shading, terms, cls);
    if (!error || error->number("pixels") == 0) return "—";
    const Record* flip = find(run, "picture_flip", shading, terms, cls);
    return fixed(error->number("rel_mae"), 3) + " / " + fixed(error->number("mean_ratio"), 2) + " / " +
           fixed(numberOf(flip, "mean_flip"), 3);
}

const char* termsLabel(const std::string& terms) {
    return terms == "ambient" ? "ambient only vs the sky alone" : terms == "direct" ? "direct only vs the sun alone" : "complete vs sun + sky";
}

// canopy_picture --peers: each peer's V in the baseline's shading (its frame column: the peer's light
// pass + its lookup at every covered pixel), then the ray cast's V in the same shading.
void writePeerRows(std::ostream& md, const ToolRun& run) {
    std::vector<std::pair<std::string, std::string>> rows;  // shading, label
    for (const Record* frame : run.select("picture_peer_frame"))
        rows.push_back({frame->text("shading"), "baseline, V of `" + frame->text("shading").substr(5) + "`"});
    if (!rows.empty()) rows.push_back({"exact_v", "baseline, V exact (ray cast)"});
    for (const auto& [shading, label] : rows)
        for (const char* terms : {"complete", "direct"}) {
            if (!find(run, "picture_error", shading, terms, "foliage")) continue;
            std::string ms = "—";
            for (const Record* frame : run.select("picture_peer_frame"))
                if (frame->text("shading") == shading) ms = fmt(frame->number("frame_ms"));
            md << "| " << label << " | " << termsLabel(terms) << " | " << ms << " |";
            for (const auto& [key, unusedLabel] : kClasses) md << " " << cell(run, shading, terms, key) << " |";
            md << "\n";
        }
}

void writeScene(std::ostream& md, const std::string& scene, const ToolRun& run) {
    const std::vector<const Record*> head = run.select("picture");
    md << "### picture: " << scene << "\n\n`" << run.command << "`";
    if (!run.ok() || head.empty()) {
        md << "\n\nNot measured (the tool failed or found no device; see the Commands table).\n\n";
        return;
    }
    const Record& h = *head.front();
    md << " — " << h.text("leaves") << " leaves, " << h.text("image") << ", " << h.text("spp") << " samples per pixel, "
       << h.text("matched") << " of " << h.text("pixels") << " covered pixels compared (first hit within 2 cm of the AOV's P), "
       << "path tracing " << fmt(h.number("reference_s")) << " s.\n\n";
    md << "| shading | terms | frame GPU (ms) |";
    for (const auto& [key, label] : kClasses) md << " " << label << " |";
    md << "\n|---|---|---|---|---|---|---|\n";
    for (const Record* frame : run.select("picture_frame")) {
        const std::string shading = frame->text("shading"), terms = frame->text("terms");
        md << "| " << (shading == "canopy" ? "Canopy" : "baseline") << " | " << termsLabel(terms) << " | " << fmt(frame->number("gpu_ms"))
           << " |";
        for (const auto& [key, label] : kClasses) md << " " << cell(run, shading, terms, key) << " |";
        md << "\n";
    }
    writePeerRows(md, run);
    md << "| the reference's own noise | its two halves | — |";
    for (const auto& [key, label] : kClasses) {
        const Record* noise = find(run, "picture_noise", "", "", key);
        const Record* flip = find(run, "picture_flip", "reference_halves", "complete", key);
        md << " " << (noise && noise->number("pixels") > 0 ? fixed(noise->number("reference_noise"), 3) + " / — / " + fixed(numberOf(flip, "mean_flip"), 3) : "—")
           << " |";
    }
    md << "\n\n";
}

}  // namespace

void writePictureSection(std::ostream& md, ReportInput& in) {
    md << "## The picture against a path tracer\n\n";
    md << "The colour `canopy render` writes against the light that really arrives through the same scene: a CPU path "
          "tracer (ctest/reference/path_tracer.h) with the renderer's camera through each pixel centre, the sun of the "
          "renderer's light colour, a uniform sky of its ambient radiance, Lambert ground and bark, leaves as thin "
          "two-sided surfaces with diffuse reflection C and diffuse transmission t C (t = the leaf transparency, 0.3 "
          "unless the file says), C the base colour factor × texture × COLOR_0, alpha masks as holes, full multiple "
          "scattering. Each cell is **relative MAE of luminance / mean luminance ÷ the reference's (the bias) / mean "
          "FLIP** (NVIDIA's LDR-FLIP on copies tone-mapped as the PNG is) over the class's pixels. Ambient only is "
          "compared with the sky pass alone, direct only with the sun pass alone. The last row is the reference's own "
          "error: half the relative MAE between its two independent halves, and the FLIP between them (each half has "
          "half the samples, so that FLIP is more than the whole reference's). Frame GPU time: the median of 5 frames "
          "of one renderer, indicative only (the Whole frame section has the paired timings).\n\n";
    md << "The report's runs are small (the default tree at 160×120 and 32 samples per pixel with the splits, the "
          "other scenes at 120×90 and 16, complete only; `--quick`: the default tree at 48×36 and 4), so that the "
          "section adds about a minute on 2 cores; at these sample counts the noise row is a sizeable part of each "
          "relative MAE and FLIP. docs/picture.md has the large figures and the command that makes them.\n\n";
    md << "The peers' rows (`--peers`, docs/picture.md \"The peers' shading\") are the baseline's shading with each "
          "canopy_peers method's V in place of its depth map's: per pixel the baseline's ambient plus its unshadowed sun "
          "(albedo × light colour × max(n·l, 0)) × the peer's V, looked up at the AOV's position from the peer's own light "
          "pass (Canopy's light projection, the baseline's shadow-map size, the wood's shadow from one shared occluder "
          "map). Their frame column is the peer's light pass + its lookup at every covered pixel (GPU, median of 5; no "
          "main pass, no occluder map): not a frame time like the renderers' rows. Their sky-only row would be the "
          "baseline's. The exact row puts the ray cast's V in the same shading: the error left there is the "
          "baseline's shading, not its shadowing.\n\n";
    for (size_t i = 0; i < in.m.pictures.size() && i < in.sweep.pictures.size(); ++i)
        writeScene(md, in.sweep.pictures[i].first, in.m.pictures[i]);
}

}  // namespace canopy::report
