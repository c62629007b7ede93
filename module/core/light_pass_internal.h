// Internal: the light pass object, foliage meshes and the cascade fitting they share.
//   light_pass.cpp      the pass: map, pipelines (one per mesh vertex format), its public calls
//   light_frame.cpp     recordLightPassFrame: validation, per-cascade culling, the instance ring, draws
//   light_cascades.cpp  CPU math: light basis, texel-snapped windows, cascade spheres, instance boxes
//   foliage_mesh.cpp    meshes from CPU arrays (packed, uploaded) or host buffers (read in place)
#pragma once

#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include "context_internal.h"

namespace canopy {

// What a light-pass pipeline depends on besides the pass: the formats of the seven per-vertex streams
// and the four specialisations (three per mesh, the wind per mesh and frame).
struct MeshVertexFormat {
    VkFormat position = VK_FORMAT_R32G32B32_SFLOAT;
    VkFormat texcoord = VK_FORMAT_R32G32_SFLOAT;
    VkFormat maskLayer = VK_FORMAT_R32_UINT;
    VkFormat opacity = VK_FORMAT_R32_SFLOAT;
    VkFormat windPivot = VK_FORMAT_R32G32B32A32_SFLOAT;
    VkFormat windWeights = VK_FORMAT_R32G32B32A32_SFLOAT;
    VkFormat leafCentre = VK_FORMAT_R32G32B32_SFLOAT;
    bool alphaMasks = false;      // kSpecUseAlphaMask
    bool countWeighting = false;  // kSpecCountWeighting
    bool wind = false;            // kSpecWind: the mesh has wind streams and the frame has wind
    bool leafGrowth = false;      // kSpecLeafGrowth: the leaf-centre stream is read (level of detail)
    bool operator==(const MeshVertexFormat&) const = default;
};

// LightMapFit::Foliage: a conservative outline of a mesh's leaves in object space. Over a
// kOutlineGrid^2 grid of columns across y and z (spanning the mesh bounds), the least and greatest x
// of the foliage vertices in each column. Every vertex lies in the box [xMin, xMax] x cell of its
// column, and an affine map of a box peaks along any axis at one of its corners, so the column
// boxes bound every projection of the placed foliage: its extent along any axis is theirs, at most
// one cell (1/64 of the bounds across the column axis) wider than the vertices' own. 32 KiB.
inline constexpr uint32_t kOutlineGrid = 64;
struct FoliageOutline {
    double origin[3] = {}, cell[3] = {};  // grid origin and cell size (y, z are used)
    float xMin[kOutlineGrid * kOutlineGrid];
    float xMax[kOutlineGrid * kOutlineGrid];
};

struct FoliageMesh {
    Context* context = nullptr;
    GeometrySource source = GeometrySource::CpuArrays;
    GeometryBuffers buffers;   // CpuArrays: packed vertices, indices, masks. HostBuffers: masks only.
    HostGeometryDesc host{};   // HostBuffers: the host's streams
    MeshVertexFormat format;     // format.wind is false here: it is set per frame (drawFormat)
    bool hasWind = false;        // wind streams: GeometryDesc::wind, or the host's windPivot/windWeights
    // CpuArrays with wind: the largest displacement per unit of strength over the vertices drawn
    // (wind::displacementBound at strength 1; the bound is linear in the strength): the bounds grow
    // by windReach * wind::peakStrength. Host buffers' bounds already enclose every pose (0 here).
    float windReach = 0.f;
    uint32_t indexCount = 0;
    VkIndexType indexType = VK_INDEX_TYPE_UINT32;
    float boundsMin[3]{}, boundsMax[3]{};  // object space
    float maskCutoff = 0.5f;
    // CpuArrays: the outline (LightMapFit::Foliage) and the mean of 1 - transparency over the leaves
    // (the weight a stencil-counted leaf stands for). HostBuffers: no outline (the fit uses the
    // bounds); the mean opacity is 1 without an opacity stream and unknown with one.
    FoliageOutline* outline = nullptr;
    float meanOpacity = 1.f;
    bool meanOpacityKnown = true;
    // Level of detail: CpuArrays with leafGrowth: each vertex's leaf centre (device) and its staging,
    // copied by the first record that draws the mesh. leafRadius bounds |vertex - leaf centre|.
    Buffer leafCentres, leafCentreStaging;
    bool leafCentresUploaded = false;
    float leafRadius = 0.f;
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;  // alpha masks, set 0 (identical to the pass's)
    VkDescriptorPool descriptorPool = VK_NULL_HANDLE;
    VkDescriptorSet descriptorSet = VK_NULL_HANDLE;
};

// The pipeline key of a draw of `mesh` in a frame with (or without) wind.
MeshVertexFormat drawFormat(const FoliageMesh* mesh, const WindDesc* wind) noexcept;
// The mesh's object-space bounds under `wind` (null: at rest): grown by windReach * peak strength.
void meshBounds(const FoliageMesh* mesh, const WindDesc* wind, float lo[3], float hi[3]) noexcept;
// How far `wind` may move any vertex of the mesh along any axis (0 at rest): windReach * peak strength.
float windGrowth(const FoliageMesh* mesh, const WindDesc* wind) noexcept;

// `owner` names the mesh in messages and memory entries ("foliage_mesh").
Result createFoliageMeshNamed(Context* context, const FoliageMeshDesc& desc, const char* owner, FoliageMesh** outMesh) noexcept;
Result queryFoliageMeshMemoryNamed(Context* context, const FoliageMeshDesc& desc, const char* owner,
                                   MemoryReport* report) noexcept;
// The vertex input state of a light-pass pipeline for `format`: 8 bindings (4 per-vertex streams,
// the instance rows, the 2 wind streams, the leaf centres), strides dynamic. `bindings` has
// kLightPassVertexBindings entries, `attributes` kLightPassAttributes.
inline constexpr uint32_t kLightPassAttributes = 10;
void lightPassVertexInput(const MeshVertexFormat& format, VkVertexInputBindingDescription* bindings,
                          VkVertexInputAttributeDescription* attributes) noexcept;
// The first record drawing a CpuArrays mesh copies its staging (geometry, masks, leaf centres).
void recordFoliageMeshUpload(const Context* context, VkCommandBuffer cmd, FoliageMesh* mesh) noexcept;
// Binds the mesh's seven vertex streams (absent host attributes, absent wind and absent leaf centres
// read `defaults` with stride 0) and the instance stream, and its index buffer.
void bindMeshStreams(const Context* context, VkCommandBuffer cmd, const FoliageMesh* mesh, VkBuffer defaults,
                     VkBuffer instances, VkDeviceSize instanceOffset, VkDeviceSize instanceStride) noexcept;

// ---- light_cascades.cpp ----
struct LightBasis {
    glm::dvec3 x, y, z;  // z = the light direction (unit), x, y from it alone
};
LightBasis lightBasis(const glm::dvec3& direction) noexcept;
// The light-space box (in the basis) of a world box, from its 8 corners.
struct LightBox {
    glm::dvec3 lo{INFINITY}, hi{-INFINITY};
    // Level of detail: how far a vertex may move per unit of leaf growth above 1 (the mesh's
    // leafRadius times a bound on the instance's scale).
    double growthMargin = 0.0;
    void add(const LightBox& other) {
        lo = glm::min(lo, other.lo);
        hi = glm::max(hi, other.hi);
    }
    bool empty() const { return !(lo.x <= hi.x); }
    LightBox grown(double growth) const {
        LightBox b = *this;
        const double margin = growth > 1.0 ? (growth - 1.0) * growthMargin : 0.0;
        b.lo -= glm::dvec3(margin);
        b.hi += glm::dvec3(margin);
        return b;
    }
};
// A LightBox kept per CPU instance between the checks of a record and its culling (a forest has
// millions): single precision, 28 bytes instead of 56, rounded outwards so that it still encloses
// the instance (culling may keep an instance a double box would drop, never the reverse).
struct StoredLightBox {
    glm::vec3 lo, hi;
    float growthMargin;
    static StoredLightBox of(const LightBox& box) noexcept;
    LightBox box() const noexcept;
};
static_assert(sizeof(StoredLightBox) == 28);
LightBox lightBoxOfWorldBox(const LightBasis& basis, const double lo[3], const double hi[3]) noexcept;
// The light-space box of an object box placed by a 3x4 row-major object -> world transform.
LightBox lightBoxOfInstance(const LightBasis& basis, const float boundsMin[3], const float boundsMax[3],
                            const float transform[12]) noexcept;
// The light-space box of the outline's column boxes, each grown by `grow` on every side (the wind's
// reach: the outline is of the rest pose), placed by a 3x4 row-major transform (null: the
// identity): the Foliage fit of one instance.
LightBox lightBoxOfOutline(const LightBasis& basis, const FoliageOutline& outline, const float* transform, double grow) noexcept;
// A texel-snapped window: texel sizes, origin (whole texels), depth range.
struct LightWindow {
    double texelX = 1, texelY = 1, originX = 0, originY = 0, zNear = 0, zFar = 1;
    bool overlaps(const LightBox& box, uint32_t width, uint32_t height) const {
        return box.hi.x >= originX && box.lo.x <= originX + texelX * width && box.hi.y >= originY &&
               box.lo.y <= originY + texelY * height;
    }
};
// The window holding [loX, loX + spanX] x [loY, loY + spanY] with a texel of margin, snapped.
LightWindow snappedWindow(double loX, double loY, double spanX, double spanY, uint32_t width, uint32_t height) noexcept;
// Depth range fitted tightly (small margin) to [loZ, hiZ]; an empty range gives [0, 1].
void fitDepth(LightWindow* window, double loZ, double hiZ) noexcept;
// World -> light clip of `window` in double (column-major); false when a float entry is not finite.
bool windowMatrix(const LightBasis& basis, const LightWindow& window, uint32_t width, uint32_t height, double out[16]) noexcept;
// The single-tree fit (setLight): the window over a light-space box. `largest` guards flat boxes.
LightWindow fitWindowToBox(const LightBox& box, uint32_t width, uint32_t height) noexcept;
// Cascade c (0-based, of `count`) covers the frustum part [near, split c]: its bounding sphere's
// centre (world) and radius, and the split distance.
struct CascadeSphere {
    glm::dvec3 centre;
    double radius = 0, split = 0;
};
void cascadeSpheres(const CascadeCamera& camera, uint32_t count, CascadeSphere* out) noexcept;
// Why recordLightPassFrame refuses `camera` (the field and the rule, for a message), or null.
const char* cascadeCameraProblem(const CascadeCamera& camera) noexcept;
// Split `cascade` of `count` (CascadeCamera's rule) for a camera cascadeCameraProblem accepts.
double cascadeSplit(const CascadeCamera& camera, uint32_t count, uint32_t cascade) noexcept;
double quantiseTexelSize(double size) noexcept;
// Spot (layer 0) or point (faces 0..5) layer: the column-major projection of light-relative positions
// (light at the origin; x, y in [-1, 1] across the layer, w > 0 in front).
void localLayerProjection(LightType type, const LightBasis& basis, uint32_t layer, double nearDistance, double range,
                          double tanOuterCone, double out[16]) noexcept;

// ---- self_shadow.cpp: per-asset self-shadow maps (InstancedLightPassDesc::selfShadowBuckets) ----
// What a slot was last drawn for: its layers are drawn again when the mesh or the light's y changes.
struct SelfShadowSlot {
    const FoliageMesh* mesh = nullptr;
    double lightY = 0.0;
    bool drawn = false;
    float centre[3]{}, radius = 0.f, halfHeight = 0.f, countScale = 1.f;
};
struct SelfShadowMaps {
    uint32_t buckets = 0, slots = 0;   // buckets 0: the pass has none
    Image map, countMap;               // slots x buckets layers each (countMap: stencil encodings)
    VkImageView arrayView = VK_NULL_HANDLE, countArrayView = VK_NULL_HANDLE;  // of every layer (shading)
    uint32_t size = 0;                 // of each layer, square
    VkImageView* layerViews = nullptr; // slots x buckets 2D views of map (attachments), then as many of countMap
    ImageState state{};                // where both images are now
    SelfShadowSlot slot[kMaxSelfShadowAssets];
    double lightY = 0.0;               // this frame's (checkFrame)
    uint64_t layersDrawn = 0;
};
// The column-major object -> light clip matrix of bucket k (glsl/canopy_self_shadow.glsl's
// canopySelfShadowMatrix, in double): the crown cylinder (centre, radius, half height) seen along the
// direction of y `lightY` and azimuth 2 pi k / K, x, y in [-1, 1] across it, z in [0, 1] through it.
void selfShadowMatrix(const float centre[3], double radius, double halfHeight, double lightY, uint32_t k, uint32_t buckets,
                      uint32_t size, double out[16]) noexcept;
struct LightPass;
Result checkSelfShadowDesc(const Context* context, const InstancedLightPassDesc& desc) noexcept;
void addSelfShadowEntries(const Context* context, const InstancedLightPassDesc& desc, VkFormat colour, VkFormat stencil,
                          MemoryReport* report) noexcept;
Result createSelfShadowMaps(LightPass* pass, const InstancedLightPassDesc& desc) noexcept;
void destroySelfShadowMaps(LightPass* pass) noexcept;
// The frame's self-shadow fields: the light's y and every draw's slot (one mesh per slot).
Result checkSelfShadowFrame(const LightPass* pass, const LightPassFrame& frame, const glm::dvec3& direction, const char* caller) noexcept;
void setSelfShadowLight(LightPass* pass, const LightPassFrame& frame, const glm::dvec3& direction) noexcept;
// The pipelines the slots' meshes are drawn with (at rest), ahead of the record.
Result prepareSelfShadowPipelines(LightPass* pass, const LightPassFrame& frame) noexcept;
// Draws the slots whose mesh or light changed, then leaves both images in `consumer` (a keepMap
// frame: `redraw` false, only the move).
void recordSelfShadowMaps(LightPass* pass, VkCommandBuffer cmd, const LightPassFrame& frame, const ImageState& consumer,
                          bool redraw) noexcept;
void selfShadowInfo(const LightPass* pass, LightCascadesInfo* info) noexcept;

// ---- the pass ----
inline constexpr uint32_t kMaxLightPassPipelines = 16;
uint32_t lightLayerCount(LightType type, uint32_t cascadeCount) noexcept;

struct LightPass {
    Context* context = nullptr;
    Image lightMap;                            // colourFormat, one layer per cascade
    VkImageView arrayView = VK_NULL_HANDLE;    // 2D_ARRAY view of every layer
    VkImageView layerViews[kMaxLightLayers]{};    // 2D view per layer (attachments; [0] is lightMapInfo's view)
    // The encoding (LightMapEncoding, canopy_layouts.h): the map's format and, for the stencil
    // encodings, the count image (stencilFormat, one layer per cascade, views of its stencil aspect).
    LightMapEncoding encoding = LightMapEncoding::Rgba32f;
    VkFormat colourFormat = VK_FORMAT_R32G32B32A32_SFLOAT;
    VkFormat stencilFormat = VK_FORMAT_UNDEFINED;
    Image countMap;
    VkImageView countArrayView = VK_NULL_HANDLE;
    VkImageView countLayerViews[kMaxLightLayers]{};
    float countScale = 1.f;                    // W = stored count x countScale (LightMapInfo::countScale)
    LightMapFit fit = LightMapFit::Bounds;     // what a frame without a camera is fitted to
    VkSampler lightMapSampler = VK_NULL_HANDLE;
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    VkPipelineLayout pipelineLayout = VK_NULL_HANDLE;
    VkShaderModule vertexModule = VK_NULL_HANDLE, fragmentModule = VK_NULL_HANDLE;
    struct PipelineEntry {
        MeshVertexFormat format;
        VkPipeline pipeline = VK_NULL_HANDLE;
    } pipelines[kMaxLightPassPipelines];
    uint32_t pipelineCount = 0;
    VkPipeline initPipeline = VK_NULL_HANDLE;  // the map-initialising draw (kSpecLightMapInitDraw)
    VkQueryPool queryPool = VK_NULL_HANDLE;
    Buffer defaults;                           // kDefaultsBytes: identity instance, absent-attribute values
    Buffer ring;                               // per-instance rows: framesInFlight x cascades x maxInstances x 48
    StoredLightBox* instanceBoxes = nullptr;   // maxInstances: this frame's CPU instances in the light basis
    uint32_t cascadeCount = 1, maxInstances = 0, framesInFlight = 1, ringSlot = 0;  // cascadeCount: the layers (lightLayerCount)
    float blendBand = 0.1f;
    LightType lightType = LightType::Directional;

    ImageState mapState{};     // where the light map is now (UNDEFINED until the first record)
    bool timingRecorded = false;
    bool initByDraw = false;   // LightMapInit resolved: initPipeline exists and the load op is DONT_CARE
    uint64_t rasterCount = 0;

    // The last fitted frame (matrices valid right after recordLightPassFrame / fitLightPassFrame).
    LightCascade cascades[kMaxLightLayers]{};
    // What CPU instances are folded with, in double: directional: the layer's world -> light clip;
    // spot, point: the translation by -position (the rows become light-relative).
    double worldToLight[kMaxLightLayers][16]{};
    LightWindow windows[kMaxLightLayers]{};
    // Spot, point: each layer's projection of light-relative positions (the push matrix), the
    // light as the shading block gives it (position, resolved near, range, cones).
    float localProjection[kMaxLightLayers][16]{};
    LightDesc localLight{};
    LightBasis basis{};
    bool fitWithCamera = false;                // cull against the windows (without a camera the one window holds all)
    float lightDirection[3] = {0.f, -1.f, 0.f};

    bool lastRecordWind = false;               // some draw of the last record was posed (LightPassFeatures::wind)
    SelfShadowMaps self;                       // InstancedLightPassDesc::selfShadowBuckets

};

// The states of a map (the cascades', the self-shadow maps) and its count image inside the renderings.
inline constexpr ImageState kColourAttachment{VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                                       VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT};
inline constexpr ImageState kStencilAttachment{
    VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
    VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT};

// light_pass.cpp: the pipeline drawing meshes of `format` (created on first use).
Result lightPassPipeline(LightPass* pass, const MeshVertexFormat& format, VkPipeline* out) noexcept;
// Begins the rendering into layer `layer` (initialising it as the pass's LightMapInit says; the
// initialising draw needs a mask descriptor set bound, so `canDrawInit` false falls back to the
// load-op clear) and sets viewport and scissor; endMapRendering closes it.
void beginMapRendering(LightPass* pass, VkCommandBuffer cmd, uint32_t layer, bool canDrawInit) noexcept;
// The same into any colour view (and count view, stencil encodings) of `extent`.
void beginRenderingInto(LightPass* pass, VkCommandBuffer cmd, VkImageView colour, VkImageView count, VkExtent2D extent,
                        bool canDrawInit) noexcept;
// light_frame.cpp: the push constants of one draw with host (world-space or object-space) rows.
void pushHostRowsMatrix(const LightPass* pass, VkCommandBuffer cmd, const float* matrix, float maskCutoff) noexcept;
// light_pass.cpp: the image helpers the self-shadow maps share with the cascades' map.
Result createLayeredImage(const Context* context, VkFormat format, VkExtent2D extent, uint32_t layers, VkImageUsageFlags usage,
                          VkImageAspectFlags aspect, const char* name, Image* image, VkImageView* arrayView,
                          VkImageView* layerViews) noexcept;
VkImageAspectFlags countBarrierAspect(VkFormat stencilFormat) noexcept;
extern const VkImageUsageFlags kLightMapUsage, kCountMapUsage;
void endMapRendering(LightPass* pass, VkCommandBuffer cmd) noexcept;
// Moves the map from `colourFrom` to `colourTo` and the count image (stencil encodings) from
// `stencilFrom` to `stencilTo` (the access of a `from` state is what must be made available).
void mapBarriers(const LightPass* pass, VkCommandBuffer cmd, const ImageState& colourFrom, const ImageState& stencilFrom,
                 const ImageState& colourTo, const ImageState& stencilTo) noexcept;
// The stencil-counting encodings (the count is the stencil, not the colour target's A).
bool countsWithStencil(LightMapEncoding encoding) noexcept;
// light_frame.cpp: validates `frame` and fits its cascades into pass->cascades without recording.
Result fitLightPassFrame(LightPass* pass, const LightPassFrame& frame, const char* caller) noexcept;
// light_frame.cpp: the whole record (fit, pipelines, uploads, renderings, consumer barrier).
Result recordFrame(LightPass* pass, VkCommandBuffer cmd, const LightPassFrame& frame, const char* caller) noexcept;

}  // namespace canopy
