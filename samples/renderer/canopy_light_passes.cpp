#include "canopy_light_passes.h"

#include <canopy/scene_wind.h>

#include <cmath>
#include <stdexcept>

namespace canopy::render {

namespace {

constexpr float kIdentityRows[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};

// Light 0 keeps the names of the single-light renderer ("canopy.light_pass"); light k > 0 is "canopy.light_pass_k".
std::string passName(size_t k) { return k == 0 ? std::string("canopy.light_pass") : "canopy.light_pass_" + std::to_string(k); }

LightType canopyType(LightKind kind) {
    return kind == LightKind::Spot ? LightType::Spot : kind == LightKind::Point ? LightType::Point : LightType::Directional;
}

// The Canopy light of a resolved spot or point light. The inner cone (full strength) is 0.8 of the outer.
LightDesc localLight(const SceneLight& light) {
    LightDesc d;
    d.type = canopyType(light.kind);
    for (int k = 0; k < 3; ++k) d.position[k] = light.position[k], d.direction[k] = light.direction[k];
    d.range = light.range.value_or(1.f);
    d.outerConeDegrees = light.halfAngleDegrees;
    d.innerConeDegrees = 0.8f * light.halfAngleDegrees;
    return d;
}

}  // namespace

void CanopyLightPasses::collectMessage(MessageSeverity, const char* message, void* user) {
    auto* text = static_cast<std::string*>(user);
    if (!text->empty()) *text += "; ";
    *text += message;
}

CanopyLightPasses::CanopyLightPasses(host::VulkanHost& host, const scene::Scene& scene, const std::vector<SceneLight>& lights,
                                     const RenderSettings& settings, bool translucentLeaves, bool wind, FeatureReport* report)
    : countWeighting_(translucentLeaves || settings.forceAllPaths), wind_(wind), objects_(host) {
    report->canopyContext = true;
    if (createContext(host.contextDesc(&CanopyLightPasses::collectMessage, &messages_), &context_) != Result::Success)
        throw std::runtime_error("canopy::createContext refused the device: " + messages_);
    objects_.add([context = context_] { destroyContext(context); });
    scene::CanopyGeometry geometry = scene::buildCanopyGeometry(scene, false, 256);
    if (wind_) scene::attachWind(geometry, scene, scene::computeWindWeights(scene));  // GeometryDesc::wind
    for (const SceneLight& light : lights) {
        if (light.kind == LightKind::Directional)
            createDirectional(geometry, settings, report);
        else
            createLocal(geometry, light.kind, settings, report);
    }
    place(lights);
}

CanopyLightPasses::~CanopyLightPasses() {
    for (Slot& s : passes_) destroyLightPass(s.pass);
    destroyFoliageMesh(mesh_);
}

void CanopyLightPasses::addMemory(const MemoryReport& memory, const std::string& prefix, FeatureReport* report) const {
    for (uint32_t i = 0; i < memory.count; ++i) {
        std::string name = memory.entries[i].name;
        // "light_pass.light_map" -> "canopy.light_pass_k.light_map"
        if (name.rfind("light_pass", 0) == 0) name = name.substr(std::string("light_pass").size());
        else name = "." + name;
        report->resources.push_back({prefix + name, uint64_t(memory.entries[i].bytes)});
    }
}

void CanopyLightPasses::createDirectional(const scene::CanopyGeometry& geometry, const RenderSettings& settings,
                                          FeatureReport* report) {
    LightPassDesc desc;
    desc.geometry = geometry.geometry();
    desc.masks = geometry.masks();
    desc.width = desc.height = settings.lightMapSize;
    desc.forceCountWeighting = settings.forceAllPaths;
    desc.reuseUnchangedMap = settings.reuseLightMap;
    const std::string name = passName(passes_.size());
    MemoryReport memory;
    if (queryLightPassMemory(context_, desc, &memory) == Result::Success) addMemory(memory, name, report);
    Slot slot;
    if (createLightPass(context_, desc, &slot.pass) != Result::Success)
        throw std::runtime_error("canopy::createLightPass failed: " + messages_);
    passes_.push_back(slot);
    const LightPassFeatures chosen = lightPassFeatures(slot.pass);
    report->pipelines.push_back({name, {{"use_alpha_mask", chosen.alphaMasks ? 1 : 0},
                                        {"count_weighting", chosen.countWeighting ? 1 : 0},
                                        {"wind", wind_ ? 1 : 0}}});
    // The map-initialising draw exists only where Canopy chose it (CPU devices, LightMapInit).
    if (chosen.initByDraw && !report->hasPipeline("canopy.light_map_init"))
        report->pipelines.push_back({"canopy.light_map_init", {{"init_by_draw", 1}}});
}

void CanopyLightPasses::createLocal(const scene::CanopyGeometry& geometry, LightKind kind, const RenderSettings& settings,
                                    FeatureReport* report) {
    if (!mesh_) {
        FoliageMeshDesc meshDesc;
        meshDesc.arrays = geometry.geometry();
        meshDesc.masks = geometry.masks();
        meshDesc.forceCountWeighting = settings.forceAllPaths;
        MemoryReport memory;
        if (queryFoliageMeshMemory(context_, meshDesc, &memory) == Result::Success) addMemory(memory, "canopy", report);
        if (createFoliageMesh(context_, meshDesc, &mesh_) != Result::Success)
            throw std::runtime_error("canopy::createFoliageMesh failed: " + messages_);
    }
    InstancedLightPassDesc desc;
    desc.width = desc.height = settings.lightMapSize;
    desc.lightType = canopyType(kind);
    desc.cascadeCount = 1;
    desc.maxInstances = 1;
    desc.framesInFlight = 1;  // VulkanHost::submitAndWait: one frame in flight
    const std::string name = passName(passes_.size());
    MemoryReport memory;
    if (queryInstancedLightPassMemory(context_, desc, &memory) == Result::Success) addMemory(memory, name, report);
    Slot slot;
    slot.kind = kind;
    if (createInstancedLightPass(context_, desc, &slot.pass) != Result::Success)
        throw std::runtime_error(std::string("canopy::createInstancedLightPass (") + lightKindName(kind) + ") failed: " + messages_);
    passes_.push_back(slot);
    if (prepareLightPassMesh(slot.pass, mesh_) != Result::Success)
        throw std::runtime_error("canopy::prepareLightPassMesh failed: " + messages_);
    report->pipelines.push_back({name, {{"use_alpha_mask", geometry.masks().alpha ? 1 : 0},
                                        {"count_weighting", countWeighting_ ? 1 : 0},
                                        {"wind", wind_ ? 1 : 0},
                                        {"light_type", int(desc.lightType)}}});
}

void CanopyLightPasses::place(const std::vector<SceneLight>& lights) {
    for (size_t k = 0; k < passes_.size(); ++k) {
        Slot& slot = passes_[k];
        const SceneLight& light = lights[k];
        if (slot.kind != LightKind::Directional) {
            slot.frameLight = localLight(light);
            continue;
        }
        DirectionalLight sun;
        for (int i = 0; i < 3; ++i) sun.direction[i] = light.direction[i];
        if (canopy::setLight(slot.pass, sun) != Result::Success) throw std::runtime_error("canopy::setLight failed: " + messages_);
    }
}

ImageState CanopyLightPasses::consumer() {
    ImageState consumer;
    consumer.layout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
    consumer.stage = VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT;
    consumer.access = VK_ACCESS_2_SHADER_SAMPLED_READ_BIT;
    return consumer;
}

void CanopyLightPasses::record(VkCommandBuffer cmd) {
    for (Slot& slot : passes_) {
        Result r;
        if (slot.kind == LightKind::Directional) {
            // Rasterised every frame unless reuseLightMap (LightPassDesc::reuseUnchangedMap): then once.
            r = recordLightPass(slot.pass, cmd, consumer());
        } else {
            FoliageDraw draw;
            draw.mesh = mesh_;
            draw.instanceCount = 1;
            draw.transforms = kIdentityRows;
            LightPassFrame frame;
            frame.light = slot.frameLight;
            frame.draws = &draw;
            frame.drawCount = 1;
            frame.consumer = consumer();
            frame.wind = wind_ ? &windDesc_ : nullptr;
            r = recordLightPassFrame(slot.pass, cmd, frame);
        }
        if (r != Result::Success)
            throw std::runtime_error(std::string("canopy light pass (") + lightKindName(slot.kind) + ") failed (" +
                                     resultString(r) + "): " + messages_);
    }
}

void CanopyLightPasses::setWind(const WindDesc& wind) {
    windDesc_ = wind;
    for (const Slot& slot : passes_)
        if (slot.kind == LightKind::Directional && canopy::setWind(slot.pass, &wind) != Result::Success)
            throw std::runtime_error("canopy::setWind failed: " + messages_);
}

VkDescriptorImageInfo CanopyLightPasses::binding(uint32_t k) const {
    const LightCascadesInfo info = lightCascadesInfo(passes_[k].pass);
    return {info.sampler, info.arrayView, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
}

LightPassOutcome CanopyLightPasses::outcome(uint64_t frames) const {
    LightPassOutcome o;
    o.created = !passes_.empty();
    o.countWeighting = o.created && (passes_.front().kind == LightKind::Directional
                                         ? lightPassFeatures(passes_.front().pass).countWeighting
                                         : countWeighting_);
    for (const Slot& s : passes_) o.rasters += lightPassRasterCount(s.pass);
    o.frames = frames;
    return o;
}

}  // namespace canopy::render
