#include "frame_plan.h"

#include <algorithm>

#include <nlohmann/json.hpp>

namespace canopy::render {

const FeatureDecision* FeatureReport::find(const std::string& name) const {
    for (const FeatureDecision& f : features)
        if (f.name == name) return &f;
    return nullptr;
}

bool FeatureReport::hasPipeline(const std::string& name) const {
    for (const PipelineUse& p : pipelines)
        if (p.name == name) return true;
    return false;
}

uint64_t FeatureReport::totalBytes() const {
    uint64_t sum = 0;
    for (const ResourceUse& r : resources) sum += r.bytes;
    return sum;
}

FramePlan planFrame(const scene::Scene& scene, const PackedScene& packed, const RenderSettings& s) {
    FramePlan plan;
    plan.canopyLighting = s.lighting == Lighting::Canopy;
    plan.directTerm = s.terms == Terms::Direct || s.terms == Terms::Complete;
    for (const Draw& d : packed.draws) (d.isLeaf() ? plan.leafDraws : plan.surfaceDraws) = true;
    plan.physicalLeaf = plan.canopyLighting && s.leafModel == LeafModel::Physical;
    bool transmits = false;
    for (const scene::Leaf& leaf : scene.leaves) transmits |= !(leaf.transparency <= 0.f);
    // The physical lamina passes nothing straight: the light map counts whole leaves.
    plan.translucentLeaves = transmits && !plan.physicalLeaf;
    plan.leafTransmission = !plan.physicalLeaf || transmits;
    plan.canopyFoliage = plan.canopyLighting && plan.leafDraws && scene.hasFoliage();
    // The light pass exists only for foliage whose shadows some pixel reads (direct term).
    plan.lightPass = plan.canopyFoliage && plan.directTerm;
    plan.bakedAmbient = plan.canopyLighting && scene.hasBakedAmbient() && plan.leafDraws;
    plan.onePipeline = !plan.canopyLighting || s.forceAllPaths;
    plan.depthPass = !plan.canopyLighting || (s.occluderShadows && !packed.casters.empty());
    for (const Draw& d : packed.draws) plan.normalMaps |= d.normalTexture >= 0;
    plan.normalMaps = plan.normalMaps && s.terms != Terms::None;
    for (const Draw& d : packed.draws) plan.vertexColors |= d.vertexColors;
    plan.vertexStride = plan.vertexColors ? kColoredVertexStride
                        : plan.normalMaps ? kNormalMappedVertexStride
                        : plan.bakedAmbient ? kBakedVertexStride
                                            : kUnbakedVertexStride;
    plan.cascades = s.cascades > 0 ? std::min(s.cascades, kMaxShadowCascades) : scene.instanceSets.empty() ? 1u : 3u;
    const std::vector<SceneLight> lights = createdLights(s);
    plan.lightCount = uint32_t(lights.size());
    for (const SceneLight& light : lights) {
        plan.spotLights |= light.kind == LightType::Spot;
        plan.pointLights |= light.kind == LightType::Point;
    }
    plan.wind = s.wind && scene.hasFoliage();
    plan.temporalV = s.temporalV && plan.canopyLighting && plan.directTerm;
    // The scattered terms read the count on the point's own texel ray: the nearest lookup, of one map or
    // of the cascades (each layer holds the whole ray's count).
    const bool oneRayLookup = s.lightLookup == LightLookup::Nearest;
    plan.crownScatter = plan.physicalLeaf && s.crownScatter && plan.lightPass && oneRayLookup;
    // The receivers' terms spread over the part of a receiver's sky a crown's sphere covers: the one crown,
    // or in a forest (instanced assets) the crown the sun's light-map ray from the receiver meets, so there
    // they need the sun's map on the nearest texel (scene_main.frag, receiverCrownSphere).
    plan.instancedAssets = !scene.instanceSets.empty();
    plan.crownTransmission = plan.physicalLeaf && s.crownTransmission && plan.lightPass && plan.surfaceDraws && transmits && oneRayLookup;
    const bool ambientTerm = s.terms == Terms::Ambient || s.terms == Terms::Complete;
    plan.skyOcclusion = plan.physicalLeaf && s.skyOcclusion && plan.canopyFoliage && plan.surfaceDraws && ambientTerm &&
                        (!plan.instancedAssets || (plan.lightPass && oneRayLookup));
    plan.crownNeighbours = plan.physicalLeaf && s.crownNeighbours && plan.lightPass && plan.bakedAmbient &&
                           scene.leafBounce.valid && scene.instanceSets.empty();
    plan.neighbourSunLists = plan.crownNeighbours && scene.leafBounce.network != nullptr && !lights.empty() &&
                             lights.front().kind == LightType::Directional;
    plan.selfMaps = s.selfShadowMaps && plan.lightPass && plan.cascades > 1 && !scene.instanceSets.empty() && !lights.empty() &&
                    lights.front().kind == LightType::Directional;
    return plan;
}

namespace {

FeatureDecision decideSelfShadowing(const FramePlan& p, const RenderSettings& s) {
    return {"self_shadowing", p.lightPass,
            !p.canopyLighting  ? "baseline lighting: foliage shadows come from the depth shadow map"
            : !p.canopyFoliage ? "the scene has no foliage: no Canopy pass, no Canopy allocation, no Context"
            : !p.directTerm    ? "no direct term is shown (terms = " + std::string(termsName(s.terms)) + "): no light pass"
                               : "foliage lit by " + std::to_string(p.lightCount) + " light(s): one light pass and map per light"};
}

FeatureDecision decideReceiverShadows(const FramePlan& p) {
    return {"receiver_shadows", p.lightPass && p.surfaceDraws,
            !p.lightPass      ? "no light map this frame: receivers are lit without foliage shadows"
            : !p.surfaceDraws ? "the scene has no receivers or occluders: no receiver pipeline, receiver path not compiled"
                              : "receivers/occluders present: their own pipeline reads the light map's visibility"};
}

FeatureDecision decideBackSideTerm(const FramePlan& p, const LightPassOutcome& o) {
    return {"back_side_term", o.countWeighting,
            !o.created            ? "no light pass"
            : p.physicalLeaf      ? "the physical leaf's lamina passes nothing straight (only its holes do): the light map counts "
                                    "whole leaves, the opacity fetch is compiled out"
            : p.translucentLeaves ? "some leaf has transparency > 0: the light map's count is opacity-weighted"
            : o.countWeighting    ? "forced on (forceAllPaths) although every leaf is opaque"
                                  : "every leaf is opaque (alpha = 0): Eq. 3's back term and the count weight are constant; "
                                    "the opacity fetch is compiled out"};
}

FeatureDecision decideBakedAmbient(const FramePlan& p) {
    return {"baked_ambient", p.bakedAmbient,
            p.bakedAmbient      ? "every foliage primitive carries baked ambient (Eq. 3): two vertex attributes fetched"
            : !p.canopyLighting ? "baseline lighting: constant ambient"
            : !p.canopyFoliage  ? "no foliage"
                                : "no baked ambient on the leaves: constant ambient, 32-byte vertices, no ambient fetch"};
}

FeatureDecision decideLightMapReuse(const RenderSettings& s, const LightPassOutcome& o) {
    return {"light_map_reuse", o.created && s.reuseLightMap,
            !o.created        ? "no light pass"
            : s.reuseLightMap ? "static light and foliage: the light map is rasterised once and reused (" +
                                    std::to_string(o.rasters) + " raster(s) for " + std::to_string(o.frames) + " frame(s))"
                              : "re-rasterised every frame (RenderSettings::reuseLightMap off: a moving light)"};
}

FeatureDecision decideLocalLights(const FramePlan& p, LightType kind) {
    const bool some = kind == LightType::Spot ? p.spotLights : p.pointLights;
    const std::string name = lightTypeName(kind);
    const std::string map = kind == LightType::Spot ? "one perspective light map" : "six cube-face light maps";
    return {name + "_lights", some,
            some ? "a " + name + " light: its pass renders " + map + "; the " + name + " lookup is compiled into the main pipelines"
                 : "no " + name + " light: no " + name + " light pass, and the main pipelines carry no " + name + " code"};
}

FeatureDecision decideWind(const FramePlan& p, const RenderSettings& s) {
    return {"wind", p.wind,
            p.wind   ? std::string("the tree is posed by glsl/canopy_wind.glsl in the main pass and in Canopy's light pass") +
                         (p.depthPass ? "; the depth shadow map is drawn at rest" : "")
            : s.wind ? "no foliage: nothing to pose"
                     : "no wind (canopy render without --wind): no wind weights, no wind code in any pipeline"};
}

FeatureDecision decideNormalMaps(const FramePlan& p, const RenderSettings& s) {
    return {"normal_maps", p.normalMaps,
            p.normalMaps             ? "some material has a tangent-space normal map: tangents and normal-map uvs per vertex (80 B), "
                                       "the normal map sampled in the main pass"
            : s.terms == Terms::None ? "no lighting term is shown: normal maps are not read"
                                     : "no material has a (decoded) normal map: no tangents uploaded, no normal-map code"};
}

FeatureDecision decideVertexColors(const FramePlan& p) {
    return {"vertex_colors", p.vertexColors,
            p.vertexColors ? "some primitive has COLOR_0: it multiplies the base colour (rgb the albedo, alpha the coverage) of "
                             "every class; 88-byte vertices, white in the draws without it (vertex_colors = 1)"
                           : "no primitive has COLOR_0 of its own (a COLOR_0 Canopy's bake wrote is its display copy of the "
                             "ambient, no albedo): white, no colour fetch"};
}

FeatureDecision decideOccluderDepthMap(const FramePlan& p) {
    return {"occluder_depth_map", p.canopyLighting && p.depthPass,
            !p.canopyLighting ? "baseline: the depth shadow map is the baseline's shadow"
            : p.depthPass     ? "occluderShadows: the occluders' depth map is rendered"
                              : "occluderShadows off (or no occluder): a 1x1 stand-in instead of the shadow map"};
}

FeatureDecision decideLevelOfDetail(const FramePlan& p, const RenderSettings& s) {
    const std::string fullDetail = p.lodSetsAtFullDetail > 0 ? "; " + std::to_string(p.lodSetsAtFullDetail) +
                                                                   " asset(s) with foliage over several primitives at full detail"
                                                             : "";
    return {"level_of_detail", p.lod,
            !s.lod           ? "off (RenderSettings::lod, --lod on): every leaf of every instance"
            : p.lodAssets == 0 ? "on, but no tree asset is drawn instanced with its foliage in one primitive: full detail" + fullDetail
                             : "on: " + std::to_string(p.lodAssets) + " tree asset(s) drop leaves by their projected size, " +
                                   (s.lodLightFullDetail ? "in shading (the light pass draws every leaf)" : "in the light pass and in shading") +
                                   fullDetail};
}

FeatureDecision decideStencilCounts(const LightPassOutcome& o) {
    const std::string name = lightMapEncodingName(o.encoding);
    return {"stencil_counts", o.created && isStencilEncoding(o.encoding),
            !o.created                    ? "no light pass"
            : !o.encodingFallback.empty() ? "light maps in rgba32f: " + o.encodingFallback
            : isStencilEncoding(o.encoding)
                ? "light maps in " + name + ": depths in the map, each texel's leaf count in a stencil image the main pipelines "
                                            "read as a second view (stencil_counts = 1)"
                : "light maps in " + name + ": the count in the map's alpha channel, one view per light"};
}

FeatureDecision decideTemporalV(const FramePlan& p, const RenderSettings& s) {
    return {"temporal_v", p.temporalV,
            p.temporalV          ? "each light's V is blended with its history reprojected from the last frame (weight "
                                   "temporalAlpha, rejected beyond temporalRejectPixels pixel footprints): history "
                                   "attachments, temporal_v = 1"
            : !s.temporalV       ? "off (RenderSettings::temporalV): V of this frame alone, no history attachments"
            : !p.canopyLighting  ? "baseline lighting: the depth shadow map's V is not blended"
                                 : "no direct term is shown: no V to blend"};
}

FeatureDecision decideLeafModel(const FramePlan& p) {
    return {"physical_leaf", p.physicalLeaf,
            !p.canopyLighting ? "baseline lighting: Lambert leaves"
            : p.physicalLeaf  ? std::string("one physical leaf behind every term: reflectance C, diffuse transmittance t C, holes "
                                            "straight (leaf_model = 1); ") +
                                   (p.leafTransmission ? "some leaf transmits" : "every leaf has t = 0: the transmitted terms "
                                                                                 "are compiled out (leaf_transmission = 0)")
                              : "the paper's leaf (RenderSettings::leafModel = Paper, --leaf-model paper): Eq. 6 and the light "
                                "map's straight leaf transparency"};
}

// The physical leaf's scattered-light terms (docs/lighting.md, "The light the leaves scatter").
std::vector<FeatureDecision> decideCrownTerms(const FramePlan& p, const RenderSettings& s) {
    const std::string off = !p.physicalLeaf ? "not the physical leaf" : "";
    return {{"crown_scatter", p.crownScatter,
             p.crownScatter     ? "leaves get the sun's light other leaves scattered, from the light map's counts (crown_scatter = 1)"
             : !off.empty()     ? off
             : !s.crownScatter  ? "off (RenderSettings::crownScatter)"
             : !p.lightPass     ? "no light pass: no counts to scatter along"
                                : "a filtered lookup: the term needs the nearest texel's ray"},
            {"crown_transmission", p.crownTransmission,
             p.crownTransmission     ? "receivers get the sun's light transmitted diffusely through the crown (crown_transmission = 1)"
             : !off.empty()          ? off
             : !s.crownTransmission  ? "off (RenderSettings::crownTransmission)"
             : !p.lightPass          ? "no light pass"
             : !p.surfaceDraws       ? "no receivers under the foliage: the ground term is compiled out"
             : s.lightLookup == LightLookup::Nearest
                 ? "every leaf has t = 0: nothing passes the lamina, the ground term is compiled out"
                 : "a filtered lookup: the term needs the nearest texel's ray"},
            {"sky_occlusion", p.skyOcclusion,
             p.skyOcclusion      ? "receivers' sky is hidden by the crown above them (one sphere of foliage, or in a forest the crown on the sun's ray; sky_occlusion = 1)"
             : !off.empty()      ? off
             : !s.skyOcclusion   ? "off (RenderSettings::skyOcclusion)"
             : !p.canopyFoliage || !p.surfaceDraws ? "no foliage over receivers: compiled out"
                                 : "no ambient term shown, or a forest without the sun's map read on the nearest texel: compiled out"},
            {"crown_neighbours", p.crownNeighbours,
             p.neighbourSunLists    ? "leaves get the sun's light their neighbours scatter, per leaf side over the bake's neighbour lists (crown_neighbours = 2)"
             : p.crownNeighbours    ? "leaves get the sun's light their lit neighbours scatter (the bake's mean field, crown_neighbours = 1)"
             : !off.empty()         ? off
             : !s.crownNeighbours   ? "off (RenderSettings::crownNeighbours)"
             : !p.lightPass         ? "no light pass: no sun on the leaves"
                                    : "no leaf-to-leaf bake of one crown (SceneBakeSettings::leafBounce, no instanced assets)"}};
}

}  // namespace

std::vector<FeatureDecision> FramePlan::features(const RenderSettings& s, const LightPassOutcome& outcome) const {
    std::vector<FeatureDecision> all = {decideSelfShadowing(*this, s),
            decideReceiverShadows(*this),
            decideBackSideTerm(*this, outcome),
            {"environment_map", false,
             "constant ambient colour: canopy render takes no --env, so no environment cubemap is made (canopy bake --env only)"},
            decideBakedAmbient(*this),
            decideLightMapReuse(s, outcome),
            decideOccluderDepthMap(*this),
            decideWind(*this, s),
            decideLevelOfDetail(*this, s),
            decideNormalMaps(*this, s),
            decideVertexColors(*this),
            decideLocalLights(*this, LightType::Spot),
            decideLocalLights(*this, LightType::Point),
            decideStencilCounts(outcome),
            decideTemporalV(*this, s),
            decideLeafModel(*this)};
    for (FeatureDecision& d : decideCrownTerms(*this, s)) all.push_back(std::move(d));
    return all;
}

namespace {

using Json = nlohmann::ordered_json;  // keys in the order written, as the runner's other JSON files

Json pipelineJson(const PipelineUse& p) {
    Json constants = Json::object();
    for (const auto& [name, value] : p.specConstants) constants[name] = value;
    return Json{{"name", p.name}, {"spec_constants", std::move(constants)}};
}

// The lod entries are JSON texts (scene_renderer.cpp lodJson: numbers, true/false, quoted strings);
// one that does not parse is kept as a string rather than thrown on.
Json lodValue(const std::string& text) {
    Json value = Json::parse(text, nullptr, /*allow_exceptions*/ false);
    return value.is_discarded() ? Json(text) : value;
}

}  // namespace

std::string featuresJson(const FeatureReport& report) {
    Json features = Json::object();
    for (const FeatureDecision& f : report.features) features[f.name] = Json{{"enabled", f.enabled}, {"reason", f.reason}};
    Json lod = Json::object();
    for (const auto& [name, text] : report.lod) lod[name] = lodValue(text);
    Json resources = Json::array();
    for (const ResourceUse& r : report.resources) resources.push_back(Json{{"name", r.name}, {"bytes", r.bytes}});
    Json pipelines = Json::array();
    for (const PipelineUse& p : report.pipelines) pipelines.push_back(pipelineJson(p));
    const Json json{{"features", std::move(features)},
                    {"canopy_context", report.canopyContext},
                    {"light_pass_rasters", report.lightPassRasters},
                    {"lod", std::move(lod)},
                    {"resources", std::move(resources)},
                    {"total_bytes", report.totalBytes()},
                    {"pipelines", std::move(pipelines)}};
    // Names from a glTF file may not be UTF-8: replaced, never thrown on.
    return json.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace canopy::render
