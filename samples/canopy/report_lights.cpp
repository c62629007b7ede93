// The "Lights" section of report.md (issue 15, docs/lights.md) and its headlines: canopy_lights_figures
// (V against the exact ray cast per light type on the default tree and the embedded forest, each
// light type's pass against a depth-only shadow map of the same type, the frame against the number of
// lights) and canopy_light_flicker (the moving sun's flicker of V against the exact's, and the acne of
// the lit leaves, with the renderer's default light-map lookup, without and with temporal V). Every
// number is a line those tools printed.
#include "report_sections.h"

namespace canopy::report {

namespace {

const char* lightLabel(const std::string& light) {
    if (light == "directional") return "sun (directional)";
    if (light == "spot_below") return "spot from below-side, 30°";
    if (light == "point_inside") return "point inside the crown";
    if (light == "point_outside") return "point outside the crown";
    return "?";
}

void writeVErrors(std::ostream& md, const ToolRun& run) {
    md << "**V against the exact ray cast**, one frame per scene with the four lights (V0..V3 of `--aov`), each light's V "
          "against the ray cast from every pixel's P towards it (product of the leaf transparencies crossed, wood opaque; a "
          "spot's pixels outside its cone left out). *Mean exact*: the foliage's mean V of the ray cast (a constant V would "
          "score 1 − that or that). The spot aims at the crown from below-side, so it has no receiver in its cone. The wood is "
          "not in the spot and point maps (nor in the sun's, without `--occluder-shadows`): where the trunk shadows the "
          "ground from a point light, the receivers' error shows it.\n\n";
    md << "| scene | light | foliage px | foliage MAE | mean exact | receiver px | receiver MAE | shadowed receiver px | "
          "shadowed receiver MAE |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const char* scene : {"tree", "forest"})
        for (const Record* r : run.select("lights_v_error")) {
            if (r->text("scene") != scene) continue;
            const bool receivers = r->number("receiver_pixels") > 0;
            md << "| " << (std::string(scene) == "tree" ? "default tree" : "forest") << " | " << lightLabel(r->text("light")) << " | "
               << r->text("foliage_pixels") << " | " << fixed(r->number("foliage_mae"), 4) << " | "
               << fixed(r->number("foliage_mean_exact"), 3) << " | " << r->text("receiver_pixels") << " | "
               << (receivers ? fixed(r->number("receiver_mae"), 4) : "—") << " | " << r->text("shadowed_receiver_pixels") << " | "
               << (receivers ? fixed(r->number("shadowed_receiver_mae"), 4) : "—") << " |\n";
        }
    md << "\n";
    for (const Record* r : run.select("lights_view"))
        md << "* " << r->text("scene") << ": crown centre (" << r->text("crown_centre") << "), radius " << r->text("crown_radius")
           << "; camera (" << r->text("camera") << ") → (" << r->text("target") << ")\n";
    md << "\n";
}

const char* shadowMapLabel(const std::string& type) {
    if (type == "spot") return "spot shadow map (one perspective depth pass, Canopy's window)";
    if (type == "point") return "cube shadow map (six 90° faces, one submission)";
    return "orthographic depth pass (Canopy's fitted matrix)";
}

void writeCosts(std::ostream& md, const std::vector<const ToolRun*>& runs) {
    md << "**Each light type's pass against a depth-only shadow map of the same type**: Canopy's instanced pass made for "
          "that type (one identity instance of the default tree) against a host depth pass over the same vertex stream and "
          "map size (D32, LESS + write; no fragment stage on the opaque tree, the alpha test with masks), GPU timestamps "
          "around each, interleaved; the ratio is the median of the per-repetition ratios.\n\n";
    md << "| light | against | layers | map | leaf masks | Canopy pass ms | depth pass ms | Canopy ÷ depth |\n"
          "|---|---|---|---|---|---|---|---|\n";
    for (const ToolRun* run : runs)
        for (const Record* r : run->select("light_cost"))
            md << "| " << r->text("type") << " | " << shadowMapLabel(r->text("type")) << " | " << r->text("layers") << " | "
               << r->text("map") << "² | " << (r->text("masks") == "none" ? "none (opaque leaves)" : "synthetic ellipse, alpha-tested")
               << " | " << fmt(r->number("light_pass_ms")) << " | " << fmt(r->number("depth_pass_ms")) << " | **"
               << fixed(r->number("light_pass_vs_depth_pass"), 3) << "** |\n";
    md << "\n";
}

void writeFrames(std::ostream& md, const ToolRun& run) {
    md << "**The frame against the number of lights** (the sample renderer, default tree: every light's Canopy pass and "
          "map, then the main pass summing them). Mixed lights: light 0 the sun, then spot and point lights alternating "
          "(d = directional, s = spot, p = point). All counts timed in every repetition; the ratio to one light is paired.\n\n";
    md << "| lights | kinds | size | map | light passes ms | main pass ms | frame ms | ÷ one light |\n|---|---|---|---|---|---|---|---|\n";
    for (const Record* r : run.select("lights_frame"))
        md << "| " << r->text("lights") << " | " << r->text("kinds") << " | " << r->text("size") << " | " << r->text("map") << "² | "
           << fmt(r->number("light_pass_ms")) << " | " << fmt(r->number("main_pass_ms")) << " | " << fmt(r->number("frame_ms"))
           << " | " << fixed(r->number("frame_vs_one_light"), 2) << " |\n";
    md << "\n";
}

const Record* firstOf(const ToolRun& run, const std::string& kind) {
    const std::vector<const Record*> rows = run.select(kind);
    return rows.empty() ? nullptr : rows.front();
}

// "off", or temporal V's weight and the frames rendered before the measured ones.
std::string temporalLabel(const Record& flicker) {
    if (!flicker.has("temporal") || flicker.text("temporal") == "off") return "off";
    return "weight " + flicker.text("temporal") + ", after " + flicker.text("warm_up") + " frames";
}

void writeFlicker(std::ostream& md, const std::vector<const ToolRun*>& runs) {
    md << "**The moving sun** (issue 15 item 3; `canopy_light_flicker`, the renderer's default light-map lookup): the "
          "default tree, the camera fixed, the sun turning about the vertical each frame. *Flicker*: the mean |ΔV| per frame "
          "of the foliage pixels, against the same measure on the exact ray cast at the same pixels. *Acne*: of the foliage "
          "pixels whose exact V is 1 (nothing between them and the light), the share with V < 0.9. *Self-shadowed*: the "
          "foliage pixels whose exact V is below 1, their mean V and the ray cast's (what a bias against acne would cost). "
          "*Temporal V* (`--temporal`, RenderSettings::temporalV, off by default): V blended with its history reprojected "
          "from the last frame, measured after frames that give every measured frame a history.\n\n";
    md << "| view | lookup | frames | step | V flicker | exact flicker | flicker ÷ exact | acne | self-shadowed mean V (exact) | "
          "foliage MAE | temporal V |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const ToolRun* run : runs) {
        const Record *f = firstOf(*run, "flicker"), *a = firstOf(*run, "acne"), *s = firstOf(*run, "self_shadow"),
                     *e = firstOf(*run, "foliage");
        if (!f || !a || !s || !e) continue;
        md << "| " << f->text("view") << " | " << f->text("lookup") << " | " << f->text("frames") << " | " << f->text("step_deg")
           << "° | " << fixed(f->number("v_flicker"), 4) << " | " << fixed(f->number("exact_flicker"), 4) << " | **"
           << fixed(f->number("foliage_flicker_vs_exact"), 2) << "** | " << fixed(100.0 * a->number("acne_fraction"), 2) << " % | "
           << fixed(s->number("mean_v"), 3) << " (" << fixed(s->number("mean_exact"), 3) << ") | " << fixed(e->number("mae"), 4)
           << " | " << temporalLabel(*f) << " |\n";
    }
    md << "\n";
}

}  // namespace

void writeLightsSection(std::ostream& md, ReportInput& in) {
    const Measurements& m = in.m;
    md << "## Lights: sun, spot and point\n\n";
    md << "`" << m.lightsFigures.command << "`, `" << m.lightsMasks.command << "` (ctest/bench/lights_figures.cpp) and `"
       << m.flicker.command << "`, `" << m.flickerCloseUp.command << "`, `" << m.flickerTemporal.command << "`, `"
       << m.flickerTemporalCloseUp.command << "` (ctest/bench/light_flicker.cpp); docs/lights.md explains the light types and these "
       << "figures.\n\n";
    if (!m.lightsFigures.ok()) md << "canopy_lights_figures did not finish (see the Commands table).\n\n";
    writeVErrors(md, m.lightsFigures);
    writeCosts(md, {&m.lightsFigures, &m.lightsMasks});
    writeFrames(md, m.lightsFigures);
    writeFlicker(md, {&m.flicker, &m.flickerCloseUp, &m.flickerTemporal, &m.flickerTemporalCloseUp});
}

// The flicker and acne headlines come from the temporal V runs (the renderer's answer to the moving
// sun for a frame sequence; RenderSettings::temporalV is off by default, as `canopy render` makes one
// frame), and say so; the runs without it stay rows of the table.
std::vector<Headline> lightsHeadlines(const Measurements& m, const Goal& flicker, const Goal& acne) {
    Headline f{"foliage_flicker_vs_exact", &flicker};
    if (const Record* r = firstOf(m.flickerTemporal, "flicker")) {
        f.value = r->number("foliage_flicker_vs_exact");
        f.measuredOn = "canopy_light_flicker --temporal (temporal V, " + temporalLabel(*r) + "; off by default), default tree, the " +
                       "sun turning " + r->text("step_deg") + "° a frame, " + r->text("frames") + " frames, lookup " + r->text("lookup");
        if (const Record* plain = firstOf(m.flicker, "flicker"))
            f.measuredOn += "; without temporal V " + fixed(plain->number("foliage_flicker_vs_exact"), 2);
    }
    Headline a{"foliage_acne_lit_pixels_percent", &acne};
    if (const Record* r = firstOf(m.flickerTemporalCloseUp, "acne")) {
        a.value = 100.0 * r->number("acne_fraction");
        a.measuredOn = "canopy_light_flicker --close-up --temporal: of " + r->text("lit_pixels") +
                       " exactly lit foliage pixels, % with V < 0.9";
    }
    std::vector<Headline> out{f, a};
    // The types' costs: findings without a goal (docs/lights.md says why), from the alpha-tested run.
    for (const char* name : {"spot_pass_vs_spot_shadow_map", "point_pass_vs_cube_shadow_map"}) {
        Headline h{name, nullptr, std::nan(""), "n/a", "", "docs/lights.md"};
        for (const Record& r : m.lightsMasks.records)
            if (r.has(name)) {
                h.setPaired(pairedOf(r, name));
                // Appended, not `" " + h.spreadText()`: const char* + std::string makes GCC 12 at -O3 warn
                // -Wrestrict inside libstdc++'s insert, a false positive (GCC bug 105329).
                h.text = fixed(h.value, 3);
                if (h.hasSpread()) (h.text += ' ') += h.spreadText();
            }
        for (const Record* r : m.lightsMasks.select("light_cost"))
            if (r->text("type") == (std::string(name).rfind("spot", 0) == 0 ? "spot" : "point"))
                h.measuredOn = "canopy_lights_figures --masks: default tree (" + r->text("leaves") + " leaves), map " + r->text("map") +
                               "², both passes alpha-tested; no goal";
        out.push_back(h);
    }
    return out;
}

}  // namespace canopy::report
