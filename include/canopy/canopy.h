// Canopy — real-time foliage lighting from depth maps (Gumbau et al. 2008).
//
// THE CONTRACT. Read this header first; it is all a host engine needs.
//
// Ownership
//   * The host owns the VkInstance, VkPhysicalDevice, VkDevice, queues, command pools, command
//     buffers and submission. Canopy never begins, ends or submits a command buffer; every
//     record* call appends commands to a command buffer the host has begun, OUTSIDE any render
//     pass or dynamic rendering scope. After each record* call the bound pipeline, descriptor
//     sets, push constants and dynamic state of that command buffer are undefined.
//   * Canopy owns what it creates (ID cube, depth, counters, light map, geometry buffers, staging,
//     pipelines) and destroys it in destroy*. The host must not destroy an object while a
//     command buffer that references it is pending (wait for its fence first).
//   * Device functions are loaded through the host's vkGetDeviceProcAddr into a volk device
//     table; Canopy does not link the Vulkan loader and calls no global Vulkan symbol.
//
// Images crossing the boundary
//   * Every image the host passes in comes with its current layout/stage/access (ImageState
//     `current`) and the state Canopy must leave it in (`final`). Canopy-owned images the host
//     reads (the light map) are left in the state the host asks for in the record call.
//
// Errors
//   * No exception crosses the API. Every fallible call returns a Result; resultString() names
//     it, and the message callback of ContextDesc receives a sentence naming the missing feature,
//     format, function or bad argument.
//
// Threading
//   * A Context and the objects made from it are externally synchronised: one thread at a time.
#pragma once

#include <vulkan/vulkan_core.h>

#include <cstddef>
#include <cstdint>

#define CANOPY_VERSION_MAJOR 0
#define CANOPY_VERSION_MINOR 1
#define CANOPY_VERSION_PATCH 0
#define CANOPY_MAKE_VERSION(major, minor, patch) (((major) << 22) | ((minor) << 12) | (patch))
#define CANOPY_VERSION CANOPY_MAKE_VERSION(CANOPY_VERSION_MAJOR, CANOPY_VERSION_MINOR, CANOPY_VERSION_PATCH)

namespace canopy {

// ---------------------------------------------------------------------------------------------
// Results, messages, version
// ---------------------------------------------------------------------------------------------
enum class Result : int32_t {
    Success = 0,
    InvalidArgument,     // a description field is out of range or inconsistent
    Unsupported,         // the device lacks a feature, format, limit or API version Canopy needs
    MissingFunction,     // a required Vulkan entry point could not be loaded
    OutOfHostMemory,     // a host allocation (VkAllocationCallbacks or operator new) failed
    OutOfDeviceMemory,   // vkAllocateMemory failed or no memory type fits
    NotReady,            // results were asked for before the recorded work was submitted/finished
    VulkanError,         // any other VkResult failure (the message names the call)
};
const char* resultString(Result result) noexcept;

enum class MessageSeverity : uint32_t { Info, Warning, Error };
using MessageCallback = void (*)(MessageSeverity severity, const char* message, void* userData);

struct Version {
    uint32_t major, minor, patch;
};
// The version of the library linked in (compare with the CANOPY_VERSION_* macros compiled in).
Version runtimeVersion() noexcept;

// ---------------------------------------------------------------------------------------------
// Context
// ---------------------------------------------------------------------------------------------
struct ContextDesc {
    VkInstance instance = VK_NULL_HANDLE;
    VkPhysicalDevice physicalDevice = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    uint32_t queueFamilyIndex = 0;                       // the family Canopy's commands are recorded for
    PFN_vkGetInstanceProcAddr getInstanceProcAddr = nullptr;  // required
    PFN_vkGetDeviceProcAddr getDeviceProcAddr = nullptr;      // required
    const VkAllocationCallbacks* allocator = nullptr;   // optional; used for every Vulkan object and host allocation Canopy makes
    VkPipelineCache pipelineCache = VK_NULL_HANDLE;     // optional
    // Optional: the feature chain the host enabled on `device` (VkPhysicalDeviceFeatures2 with
    // VkPhysicalDeviceVulkan12Features / VkPhysicalDeviceVulkan13Features in pNext). When given,
    // Canopy checks the features it needs are *enabled*; when null it checks they are supported and
    // trusts the host to have enabled them (dynamicRendering, synchronization2).
    const VkPhysicalDeviceFeatures2* enabledFeatures = nullptr;
    MessageCallback messageCallback = nullptr;          // optional; receives every refusal reason
    void* messageUserData = nullptr;
};

struct Context;
// Checks the device (API 1.3, dynamicRendering, synchronization2, RGBA32F colour-attachment blend
// and sampling, R32_UINT colour attachment and storage, D32 depth attachment, compute on the
// queue family, storage-buffer atomics, limits) and loads every function Canopy calls. Refuses
// with Unsupported / MissingFunction and a message naming what is missing.
Result createContext(const ContextDesc& desc, Context** outContext) noexcept;
void destroyContext(Context* context) noexcept;

// ---------------------------------------------------------------------------------------------
// Memory, queryable before creation, split by resource
// ---------------------------------------------------------------------------------------------
struct ResourceMemory {
    const char* name;     // e.g. "bake.id_cube", "light_pass.light_map"
    VkDeviceSize bytes;   // device memory Canopy will allocate for it (size from vkGet*MemoryRequirements)
    bool hostVisible;     // staging / readback memory
};
struct MemoryReport {
    static constexpr uint32_t kMaxEntries = 16;
    ResourceMemory entries[kMaxEntries];
    uint32_t count = 0;
    VkDeviceSize totalBytes = 0;
};

// Host images passed in state where they are now and where Canopy must leave them.
struct ImageState {
    VkImageLayout layout = VK_IMAGE_LAYOUT_UNDEFINED;
    VkPipelineStageFlags2 stage = VK_PIPELINE_STAGE_2_NONE;
    VkAccessFlags2 access = VK_ACCESS_2_NONE;
};

// ---------------------------------------------------------------------------------------------
// Geometry handed to Canopy (CPU arrays, copied at create time; the host may free them after)
// ---------------------------------------------------------------------------------------------
inline constexpr uint32_t kNoMask = 0xFFFFFFFFu;

struct GeometryDesc {
    const float* positions = nullptr;        // 3 floats per vertex, world space
    const float* texcoords = nullptr;        // 2 floats per vertex; may be null when no masks
    const uint32_t* leafIds = nullptr;       // per vertex: 1-based leaf id; 0 = occluder (bake) / not foliage
    const uint32_t* maskLayers = nullptr;    // per vertex: alpha-mask layer or kNoMask; may be null
    uint32_t vertexCount = 0;
    const uint32_t* indices = nullptr;       // triangle list
    uint32_t indexCount = 0;
    uint32_t leafCount = 0;                  // leaf ids run 1..leafCount
    const float* leafTransparency = nullptr; // per leaf (index id-1), alpha in [0,1]; null = all opaque
};

// Alpha masks of the leaf textures, resampled by the caller to one size, one layer per texture.
struct AlphaMaskDesc {
    const uint8_t* alpha = nullptr;  // width*height*layers bytes, layer-major; null = no masks
    uint32_t width = 0, height = 0, layers = 0;
    float cutoff = 0.5f;             // texels with alpha < cutoff are discarded (MASK; BLEND treated alike)
};

// ---------------------------------------------------------------------------------------------
// Bake (paper sect. 3.1): unique-ID cube raster + compute count of visible pixels per leaf side
// ---------------------------------------------------------------------------------------------
struct BakeDesc {
    GeometryDesc geometry;           // leaves (leafIds > 0) and occluders (leafIds == 0)
    AlphaMaskDesc masks;
    uint32_t resolution = 256;       // N per cube face, 16..4096
    uint32_t supersample = 1;        // s: faces are rasterised at N*s (counts are at N*s pixels)
};

// The six orthographic views frame the bounding cube of the bake set. Face f is the view from
// OUTSIDE the cube through its face on axis f, looking inwards: rays travel along -axis_f, so the
// "+X" view (face 0) sees the surfaces whose normal has a positive x component. Each view is a
// right-handed camera (right x up = axis_f, the direction towards the viewer):
//   face 0 +X: right = -Z, up = +Y        face 1 -X: right = +Z, up = +Y
//   face 2 +Y: right = +X, up = -Z        face 3 -Y: right = +X, up = +Z
//   face 4 +Z: right = +X, up = +Y        face 5 -Z: right = -X, up = +Y
// Pixel (x, y) of a face (row 0 at the top, i.e. towards +up) has its centre at
//   center + right * h * ((2x + 1) / S - 1) + up * h * (1 - (2y + 1) / S),    S = faceSize.
// Front faces are glTF's: counter-clockwise as seen by the viewer.
struct BakeFraming {
    float center[3];   // centre of the bounding cube of the bake set
    float halfExtent;  // half the cube edge (scene units); each face spans [-h, h]^2
    float texelArea;   // area of one counted pixel in scene units^2: (2h / (N*s))^2
    uint32_t faceSize; // pixels per face side, N*s
};

struct Bake;
Result queryBakeMemory(Context* context, const BakeDesc& desc, MemoryReport* outReport) noexcept;
Result createBake(Context* context, const BakeDesc& desc, Bake** outBake) noexcept;
// Records: geometry upload (first call only), six orthographic ID views (+X,-X,+Y,-Y,+Z,-Z), the
// count compute pass, and the copy of the counts into Canopy's readback buffer, with timestamps.
Result recordBake(Bake* bake, VkCommandBuffer commandBuffer) noexcept;
// After the host's submission of recordBake has completed: 2 counts per leaf, [front, back] for
// leaf id 1 first. Exact integers. NotReady when never recorded or the GPU has not finished.
Result readBakeCounts(const Bake* bake, uint32_t* outFrontBack, size_t count) noexcept;
// GPU time of the raster (six views) and count passes of the last completed recordBake, in ns.
Result readBakeTimings(const Bake* bake, double* outRasterNs, double* outCountNs) noexcept;
BakeFraming bakeFraming(const Bake* bake) noexcept;
void destroyBake(Bake* bake) noexcept;

// Diagnostics (ID readback, a copy-bandwidth probe, what was allocated) are in canopy/diagnostics.h:
// tools and tests use them; an engine does not need them.

// Eq. 3 (CPU, double precision) -- see canopy/ambient.h.

// ---------------------------------------------------------------------------------------------
// Runtime light-space pass (paper sect. 3.2-3.3)
// ---------------------------------------------------------------------------------------------
// How recordLightPass sets every texel to the empty value before the leaves are drawn.
//   Auto:        Draw on a CPU device (VK_PHYSICAL_DEVICE_TYPE_CPU) for the 8- and 16-byte texels,
//                LoadOpClear elsewhere (and for Rg16UnormStencil's 4-byte texels, which lavapipe fills fast).
//   LoadOpClear: the attachment's load-op clear (GPUs clear without touching every texel).
//   Draw:        one triangle over the whole map, no blending, then the leaves. On lavapipe a clear of
//                a 16-byte texel costs one memcpy call per texel; the draw writes vectors and is
//                ~1.5x faster (docs/lighting.md, "Initialising the map").
enum class LightMapInit : uint32_t { Auto = 0, LoadOpClear = 1, Draw = 2 };

// What setLight fits the light projection to (x, y window and depth range).
//   Bounds:  the corners of the foliage's axis-aligned bounding box. They project up to ~1.7x wider
//            than the foliage per axis (docs/lighting.md), so texels and the depth range are coarser
//            than needed.
//   Foliage (the default): a conservative outline of the foliage's vertices (per column of a 64 x 64 grid across
//            the bounds, the least and greatest x; 32 KiB in the pass, built at create, 4096 columns
//            projected per setLight): the map spans the foliage itself, at most one grid cell wider.
enum class LightMapFit : uint32_t { Bounds = 0, Foliage = 1 };

// How the light map stores Zn, Zf and the count (canopy_layouts.h; docs/lighting.md, "Encodings").
// Every encoding is the same one raster pass with blend ops; canopy_lighting.glsl decodes each.
//   Rgba32f:      RGBA32F, R = Zn, G = 1 - Zf (blend MIN), A = W = sum of leaf opacity (ADD). 16 bytes.
//   Rgba16f:      the same in RGBA16F: depths to 2^-12 (half a half-float step near 1), the count a
//                 half-float sum (whole weights exact to 2048). 8 bytes.
//   Rgba16Unorm:  R16G16B16A16_UNORM over the fitted depth range: depths to 1/131070; A = W / 255, so the
//                 count clamps at 255 (weighted) leaves and each weight is rounded to 1/257. 8 bytes.
//   Rg32fStencil: RG32F (Zn, 1 - Zf) plus a stencil image (S8_UINT where the device samples it) that
//                 every leaf fragment increments (INCREMENT_AND_CLAMP, no depth test): the unweighted
//                 count N, clamped at 255; W = N * LightMapInfo::countScale (the foliage's mean opacity,
//                 exact when all leaves share one transparency). 9 bytes; the shader reads two images.
//   Rg16UnormStencil: the same with R16G16_UNORM depths (to 1/65535 of the fitted range). 5 bytes.
enum class LightMapEncoding : uint32_t { Rgba32f = 0, Rgba16f = 1, Rgba16Unorm = 2, Rg32fStencil = 3, Rg16UnormStencil = 4 };

struct LightPassDesc {
    GeometryDesc geometry;   // foliage only (every vertex with a leaf id > 0 is drawn)
    AlphaMaskDesc masks;
    uint32_t width = 1024, height = 1024;   // light map size; change with resizeLightMap
    // Count weighting (the A channel sums 1 - transparency) is compiled in only when some leaf is
    // translucent; with every leaf opaque the weight is the constant 1 and the opacity attribute is
    // not fetched (docs/features.md). true forces the weighted variant (tests, comparisons).
    bool forceCountWeighting = false;
    // Static light and foliage: recordLightPass reuses the map while nothing changed (see
    // invalidateLightMap). Off by default so a host timing or re-recording every frame (benchmarks)
    // keeps getting a raster per record; docs/features.md.
    bool reuseUnchangedMap = false;
    LightMapInit init = LightMapInit::Auto;
    LightMapFit fit = LightMapFit::Foliage;
    LightMapEncoding encoding = LightMapEncoding::Rgba32f;
};

struct DirectionalLight {
    float direction[3] = {0.f, -1.f, 0.f};  // direction the light travels (towards the scene)
};

// What shading needs to read the light map (bind `view` with `sampler`, layout `layout`).
struct LightMapInfo {
    VkImage image;
    VkImageView view;
    VkSampler sampler;         // nearest, clamp to edge (the map is not filterable in a meaningful way)
    VkImageLayout layout;      // layout after recordLightPass: the consumer layout asked for
    VkExtent2D extent;
    float worldToLight[16];    // column-major; world -> light clip space: x,y in [-1,1] span the map, z in [0,1]
    float lightDirection[3];
    LightMapEncoding encoding;
    VkFormat format;           // the format of `image` (R32G32B32A32_SFLOAT for Rgba32f, ...)
    // W = the stored count x countScale: 1 (Rgba32f, Rgba16f), 255 (Rgba16Unorm), the foliage's mean
    // opacity (Rg32fStencil, Rg16UnormStencil). canopy_lighting.glsl's fetch functions take it.
    float countScale;
    // Rg32fStencil, Rg16UnormStencil: the stencil image holding N and its stencil-aspect view (bind as a usampler2D with
    // `sampler`, same layout as `view`); VK_NULL_HANDLE for the other encodings.
    VkImage countImage;
    VkImageView countView;
    VkFormat countFormat;      // the stencil format chosen (S8_UINT where sampled), or UNDEFINED
};

struct LightPass;
Result queryLightPassMemory(Context* context, const LightPassDesc& desc, MemoryReport* outReport) noexcept;
Result createLightPass(Context* context, const LightPassDesc& desc, LightPass** outPass) noexcept;
// Fits an orthographic projection to the foliage along the light (LightPassDesc::fit) and snaps it
// to texels: the light basis depends only on the direction, the texel size only on the fit points'
// extent (rounded up to 7 significant bits, <= 1/64 wasted), and the window origin is a whole number of texels, so
// the camera never moves the grid and translating the foliage moves it by whole texels only.
// Must be called before the first recordLightPass (else InvalidArgument). The direction must be
// finite and non-zero (it is normalised).
Result setLight(LightPass* pass, const DirectionalLight& light) noexcept;
// Replaces the light map (8..maxImageDimension2D per side) and refits the projection. The host must
// make sure no pending command buffer still uses the old map (wait for its fence): its image and view
// are destroyed. The new map starts UNDEFINED; LightMapInfo's handles change.
Result resizeLightMap(LightPass* pass, uint32_t width, uint32_t height) noexcept;
// Records the geometry upload (first call only) and the one raster pass writing
// R = min z, G = min (1 - z), A = sum of leaf opacity (1 - transparency) into the map (or, for
// Rg32fStencil, RG and the stencil count), then leaves the map -- and the count image -- in `consumer`
// (e.g. SHADER_READ_ONLY_OPTIMAL, FRAGMENT_SHADER, SHADER_SAMPLED_READ).
// The next call starts from that consumer state (the map's usage includes TRANSFER_SRC for readback).
Result recordLightPass(LightPass* pass, VkCommandBuffer commandBuffer, const ImageState& consumer) noexcept;
LightMapInfo lightMapInfo(const LightPass* pass) noexcept;
// GPU time of the last completed light pass in ns (timestamps written around the raster pass).
Result readLightPassTiming(const LightPass* pass, double* outNs) noexcept;

// ---- Light-map reuse (static light, static foliage; docs/features.md) ----
// With LightPassDesc::reuseUnchangedMap, recordLightPass rasterises only when the map is stale: never recorded, or since the last record
// setLight changed the direction (the same direction again is a no-op), resizeLightMap was called,
// or the host called invalidateLightMap. Otherwise it records no draw and no timestamps, only the
// layout transition to the new consumer state when it differs (contents kept). Call
// invalidateLightMap when the foliage moved (or when a recorded command buffer was never submitted).
void invalidateLightMap(LightPass* pass) noexcept;
// Without reuseUnchangedMap every record rasterises. readLightPassTiming keeps reporting the last
// raster. How many times recordLightPass recorded the raster pass (not the skipped records):
uint64_t lightPassRasterCount(const LightPass* pass) noexcept;
// Which variant createLightPass chose (from the geometry given).
struct LightPassFeatures {
    bool countWeighting;  // the opacity attribute is fetched (some leaf translucent, or forced)
    bool alphaMasks;      // the alpha-mask fetch is compiled in (some vertex has a mask layer)
    bool initByDraw;      // the map is initialised by a full-map draw (LightMapInit resolved)
};
LightPassFeatures lightPassFeatures(const LightPass* pass) noexcept;
void destroyLightPass(LightPass* pass) noexcept;

}  // namespace canopy
