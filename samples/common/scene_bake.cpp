#include "scene_bake.h"

#include <canopy/canopy.h>

#include <chrono>
#include <memory>

namespace canopy::render {

namespace {

void collect(MessageSeverity, const char* message, void* user) {
    auto* text = static_cast<std::string*>(user);
    if (!text->empty()) *text += "; ";
    *text += message;
}

struct ContextDeleter {
    void operator()(Context* c) const { destroyContext(c); }
};

}  // namespace

bool bakeSceneInPlace(host::VulkanHost& host, scene::Scene& scene, const SceneBakeSettings& settings,
                      SceneBakeStats* stats, std::string* error, scene::SceneBakeResult* result) {
    std::string localError;
    if (!error) error = &localError;
    const auto start = std::chrono::steady_clock::now();
    std::string messages;
    const auto withMessages = [&](const std::string& what) { return messages.empty() ? what : what + ": " + messages; };
    Context* raw = nullptr;
    if (Result r = createContext(host.contextDesc(collect, &messages), &raw); r != Result::Success) {
        *error = withMessages(std::string("canopy::createContext (") + resultString(r) + ")");
        return false;
    }
    const std::unique_ptr<Context, ContextDeleter> context(raw);
    const scene::SubmitAndWait submit = [&host](const std::function<void(VkCommandBuffer)>& record, std::string* why) {
        const VkResult vr = host.submitAndWait(record);
        if (vr != VK_SUCCESS) *why = "vkQueueSubmit / wait: VkResult " + std::to_string(vr);
        return vr == VK_SUCCESS;
    };
    scene::SceneBakeResult local;
    if (!result) result = &local;
    if (scene::bakeScene(context.get(), submit, scene, settings, result, error) != Result::Success) {
        *error = withMessages(*error);
        return false;
    }
    if (stats) {
        stats->leaves = result->leafCount;
        stats->faceSize = result->framing.faceSize;
        stats->rasterMs = result->rasterNs * 1e-6;
        stats->countMs = result->countNs * 1e-6;
        stats->wallMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    }
    return true;
}

}  // namespace canopy::render
