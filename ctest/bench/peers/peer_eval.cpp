// PeerEvaluator: peers_eval.comp over the sample points (errors) or over many lookups (shading time).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "peer_gpu.h"
#include "peer_vk.h"
#include "peers_eval_comp.h"

namespace canopy::peers {

namespace {

struct EvalPush {
    float lightRows[3][4];
    float woodRows[3][4];
    float params[4];
    uint32_t counts[4];
};
static_assert(sizeof(EvalPush) == 128, "push constants fit the guaranteed 128 bytes");

void rowsOf(const float m[16], float rows[3][4]) {
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) rows[r][c] = m[4 * c + r];  // column-major -> rows
}

constexpr uint32_t kImageBindings = 4;  // layered, depth, canopy, wood

}  // namespace

struct PeerEvaluator::Impl {
    host::VulkanHost& host;
    uint32_t pointCount;
    uint32_t maxInvocations;
    float sceneAlpha = 0.3f;
    host::HostBuffer points, results;
    LayeredImage placeholderColour, placeholderArray;
    SetAndLayout compute;  // bindings: 0 points, 1 results, 2.. the kImageBindings maps
    std::vector<std::pair<uint64_t, VkPipeline>> pipelines;  // key: technique, parameter, wood
    TimestampPair stamps;

    Impl(host::VulkanHost& h, uint32_t count, uint32_t maxInv) : host(h), pointCount(count), maxInvocations(maxInv), stamps(h) {}
    ~Impl();
    void createLayout();
    void createPlaceholders();
    VkPipeline pipeline(const MethodSpec& m, bool wood);
    void bind(const MethodSpec& m, const PeerPasses& passes);
    bool run(const MethodSpec& m, const PeerPasses& passes, bool wood, uint32_t invocations, double* ns);
};

PeerEvaluator::Impl::~Impl() {
    const VkDevice d = host.device();
    for (auto& [key, p] : pipelines) vkDestroyPipeline(d, p, nullptr);
    peers::destroy(d, compute);
    peers::destroy(host, placeholderColour);
    peers::destroy(host, placeholderArray);
    host.destroy(points);
    host.destroy(results);
}

void PeerEvaluator::Impl::createLayout() {
    std::vector<VkDescriptorSetLayoutBinding> bindings = {
        {0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr},
        {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr}};
    for (uint32_t b = 0; b < kImageBindings; ++b)
        bindings.push_back({2 + b, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr});
    compute = createSetAndLayout(host.device(), bindings, VK_SHADER_STAGE_COMPUTE_BIT, sizeof(EvalPush));
    writeBuffer(host.device(), compute.set, 0, points.buffer);
    writeBuffer(host.device(), compute.set, 1, results.buffer);
}

// 1x1 images for the bindings a method does not read (a binding must still hold a valid image).
void PeerEvaluator::Impl::createPlaceholders() {
    const VkImageUsageFlags usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    placeholderColour = createLayeredImage(host, VK_FORMAT_R32G32B32A32_SFLOAT, 1, 1, 1, usage);
    placeholderArray = createLayeredImage(host, VK_FORMAT_R16G16B16A16_SFLOAT, 1, 1, 1, usage);
    host.submitAndWait([&](VkCommandBuffer cmd) {
        for (const LayeredImage* image : {&placeholderColour, &placeholderArray}) {
            layerBarrier(cmd, *image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, 0,
                         VK_PIPELINE_STAGE_2_CLEAR_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
            const VkClearColorValue one{{1.f, 1.f, 1.f, 0.f}};
            const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
            vkCmdClearColorImage(cmd, image->image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &one, 1, &range);
            layerBarrier(cmd, *image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                         VK_PIPELINE_STAGE_2_CLEAR_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                         VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
        }
    });
}

VkPipeline PeerEvaluator::Impl::pipeline(const MethodSpec& m, bool wood) {
    const uint64_t key = (uint64_t(m.technique) << 40) | (uint64_t(m.parameter) << 8) | (wood ? 1u : 0u);
    for (auto& [k, p] : pipelines)
        if (k == key) return p;
    const VkDevice d = host.device();
    const uint32_t specData[3] = {uint32_t(m.technique), m.parameter, wood ? VK_TRUE : VK_FALSE};
    const VkSpecializationMapEntry entries[3] = {{0, 0, 4}, {1, 4, 4}, {2, 8, 4}};
    const VkSpecializationInfo spec{3, entries, sizeof specData, specData};
    VkShaderModule module = shaderModule(d, peers_eval_comp, sizeof peers_eval_comp);
    VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    ci.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    ci.stage.module = module;
    ci.stage.pName = "main";
    ci.stage.pSpecializationInfo = &spec;
    ci.layout = compute.layout;
    VkPipeline p = VK_NULL_HANDLE;
    const VkResult vr = vkCreateComputePipelines(d, VK_NULL_HANDLE, 1, &ci, nullptr, &p);
    vkDestroyShaderModule(d, module, nullptr);
    if (vr != VK_SUCCESS) throw std::runtime_error(std::string("canopy_peers: evaluation pipeline for ") + m.name + " failed");
    pipelines.push_back({key, p});
    return p;
}

// Points the image bindings at the method's maps (placeholders where it has none). Between
// submissions only: every run waits for its fence.
void PeerEvaluator::Impl::bind(const MethodSpec& m, const PeerPasses& passes) {
    const MethodImages images = passes.images(m);
    const VkImageView wood = passes.woodView();
    const VkImageView views[kImageBindings] = {images.layered ? images.layered : placeholderArray.arrayView,
                                               images.depth ? images.depth : placeholderColour.layerViews[0],
                                               images.canopy ? images.canopy : placeholderColour.layerViews[0],
                                               wood ? wood : placeholderColour.layerViews[0]};
    for (uint32_t b = 0; b < kImageBindings; ++b) writeImage(host.device(), compute.set, 2 + b, passes.sampler(), views[b]);
}

bool PeerEvaluator::Impl::run(const MethodSpec& m, const PeerPasses& passes, bool wood, uint32_t invocations, double* ns) {
    if (invocations > maxInvocations || pointCount == 0) return false;
    const VkPipeline p = pipeline(m, wood);
    bind(m, passes);
    EvalPush push{};
    rowsOf(passes.worldToLight(), push.lightRows);
    rowsOf(passes.worldToWood(), push.woodRows);
    const LookupParams lp = passes.lookupParams();
    push.params[0] = lp.depthBias;
    push.params[1] = lp.woodBias;
    // The technique's own parameter: the deep opacity maps' layer size, the moment maps' overestimation.
    const bool interpolatedMoments = m.technique == Technique::Moments && m.parameter != 0;
    push.params[2] = m.technique == Technique::Moments ? (interpolatedMoments ? lp.momentOverestimation : 0.f) : lp.deepLayerSize;
    push.params[3] = sceneAlpha;
    push.counts[0] = pointCount;
    push.counts[1] = invocations;
    const VkResult vr = host.submitAndWait([&](VkCommandBuffer cmd) {
        stamps.begin(cmd);
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p);
        vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, compute.layout, 0, 1, &compute.set, 0, nullptr);
        vkCmdPushConstants(cmd, compute.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof push, &push);
        vkCmdDispatch(cmd, (invocations + 63) / 64, 1, 1);
        stamps.end(cmd);
        host::memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                            VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT);
    });
    if (vr != VK_SUCCESS) return false;
    if (ns) *ns = stamps.nanoseconds();
    return true;
}

PeerEvaluator::PeerEvaluator(host::VulkanHost& host, const std::vector<SamplePoint>& points, uint32_t maxInvocations,
                             double sceneAlpha)
    : impl_(std::make_unique<Impl>(host, uint32_t(points.size()), std::max<uint32_t>(maxInvocations, uint32_t(points.size())))) {
    Impl& s = *impl_;
    s.sceneAlpha = float(sceneAlpha);
    s.points = host.createBuffer(std::max<size_t>(points.size(), 1) * 32, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    s.results = host.createBuffer(size_t(s.maxInvocations) * 4 + 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    float* dst = static_cast<float*>(s.points.mapped);
    for (size_t i = 0; i < points.size(); ++i) {
        const float v[8] = {float(points[i].position.x), float(points[i].position.y), float(points[i].position.z),
                            float(points[i].alpha), float(uint32_t(points[i].kind)), float(points[i].normal.x),
                            float(points[i].normal.y), float(points[i].normal.z)};
        std::memcpy(dst + 8 * i, v, sizeof v);
    }
    s.createLayout();
    s.createPlaceholders();
}

PeerEvaluator::~PeerEvaluator() = default;

bool PeerEvaluator::evaluate(const MethodSpec& m, const PeerPasses& passes, bool applyWood, std::vector<float>* out) {
    if (!impl_->run(m, passes, applyWood, impl_->pointCount, nullptr)) return false;
    const float* r = static_cast<const float*>(impl_->results.mapped);
    out->assign(r, r + impl_->pointCount);
    return true;
}

double PeerEvaluator::timeShading(const MethodSpec& m, const PeerPasses& passes, uint32_t invocations) {
    double ns = -1.0;
    return impl_->run(m, passes, /*wood*/ false, invocations, &ns) ? ns : -1.0;
}

bool TemporalWindow::frame(PeerPasses& passes, PeerEvaluator& evaluator, const MethodSpec& method, uint32_t frame,
                           bool applyWood, std::vector<float>* out) {
    std::vector<float> values;
    passes.setFrame(frame);
    if (passes.render(method) < 0 || !evaluator.evaluate(method, passes, applyWood, &values)) return false;
    frames_.push_back(std::move(values));
    const size_t window = std::max<uint32_t>(method.parameter, 1);
    if (frames_.size() > window) frames_.erase(frames_.begin());
    out->assign(frames_.back().size(), 0.f);
    for (const std::vector<float>& f : frames_)
        for (size_t i = 0; i < f.size(); ++i) (*out)[i] += f[i] / float(frames_.size());
    return true;
}

}  // namespace canopy::peers
