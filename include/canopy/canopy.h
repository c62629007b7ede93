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
//     pipelines, foliage meshes, the instance ring) and destroys it in destroy*. The host must not
//     destroy an object while a command buffer that references it is pending (wait for its fence
//     first). Buffers the host hands over (HostGeometryDesc, FoliageDraw::transformBuffer) stay the
//     host's: Canopy reads them in place and never copies them; keep them alive the same way.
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
// Thread safety (stated per call below, in the words VMA uses)
//   * A Context and every object made from it (FoliageMesh, LightPass; Bake in canopy/bake.h) form one
//     group that is EXTERNALLY SYNCHRONIZED: the host makes sure no two calls on the group run at the
//     same time (one thread at a time, or its own lock). Canopy keeps no global state, so two Contexts
//     may be used from two threads without any lock.
//   * Calls that only read (lightCascadesInfo, lightPassFeatures, lightPassRasterCount,
//     foliageMeshIndexCount, resultString, runtimeVersion) may run beside each other, never beside
//     a create, record or destroy on the same group.
//   * resultString and runtimeVersion are thread-safe: they may be called from any thread at any time.
//   * The command buffers Canopy records into follow Vulkan's rule: the host synchronizes its own
//     VkCommandBuffer and its pool; Canopy records nothing outside the call that was given it.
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
// Limits. Every check of Canopy's and of its tools (the runner's option ranges) uses these; a
// device limit below them wins, and the refusal names it.
// ---------------------------------------------------------------------------------------------
inline constexpr uint32_t kMinBakeResolution = 16;    // BakeDesc::resolution, N texels per cube face
inline constexpr uint32_t kMaxBakeResolution = 4096;
inline constexpr uint32_t kMaxBakeFaceSize = 8192;    // N x supersample (and the device's image/framebuffer limits)
inline constexpr uint32_t kMaxAlphaMaskSize = 4096;   // an alpha mask's width and height
inline constexpr uint32_t kMinLightMapSize = 8;       // a light map's width and height (and maxImageDimension2D)
inline constexpr uint32_t kMaxLightMapSize = 8192;
inline constexpr float kMaxSpotConeDegrees = 80.f;    // LightDesc::outerConeDegrees (one perspective layer)
// (The bake's size rule, bakeSizeSupported, is in canopy/bake.h beside the bake.)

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
// Thread safety: createContext is thread-safe (it touches only `desc`'s device, which the host must
// not destroy meanwhile). destroyContext is externally synchronized with every call on the context's
// group; destroy every object made from the context first.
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
    // The part of totalBytes each unit of InstancedLightPassDesc::maxInstances adds (the per-instance
    // ring: 48 bytes x cascades x frames in flight). 0 for reports without per-instance data.
    VkDeviceSize bytesPerInstance = 0;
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
inline constexpr uint32_t kNoSelfShadow = 0xFFFFFFFFu;  // FoliageDraw::selfShadowSlot: no self-shadow maps

// Where a pass's geometry lives: CPU arrays copied at create time, or the host's own VkBuffers read in
// place at every record (HostGeometryDesc below).
enum class GeometrySource : uint32_t { CpuArrays = 0, HostBuffers = 1 };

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
    // Optional, light pass only: 8 floats per vertex, canopy_layouts.h's WindVertex (pivot xyz, flutter
    // weight; trunk reach, branch reach, branch phase, leaf phase), from canopy::scene::computeWindWeights.
    // With it the light pass poses the vertices with glsl/canopy_wind.glsl when a frame has wind.
    const float* wind = nullptr;
};

// ---- Geometry in the host's own VkBuffers (GeometrySource::HostBuffers: foliage meshes, the bake) ----
// Host buffers and the barrier the host records. Canopy reads them as vertex attributes and indices
// (buffers created with VK_BUFFER_USAGE_VERTEX_BUFFER_BIT / INDEX_BUFFER_BIT). After writing them and
// BEFORE recordLightPassFrame or recordBake (same command buffer, or a submission ordered before it) the host records
//     srcStage/srcAccess: its writes (e.g. COMPUTE_SHADER + SHADER_STORAGE_WRITE, or COPY + TRANSFER_WRITE)
//     dstStage: VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT | VK_PIPELINE_STAGE_2_INDEX_INPUT_BIT
//     dstAccess: VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_2_INDEX_READ_BIT
// (a VkMemoryBarrier2 or VkBufferMemoryBarrier2). Before writing them again (the next frame's
// deformation), an execution dependency from VERTEX_ATTRIBUTE_INPUT | INDEX_INPUT to its write stage
// (write-after-read: no access mask needed). The same holds for FoliageDraw::transformBuffer.
struct HostVertexAttribute {
    VkBuffer buffer = VK_NULL_HANDLE;   // VK_NULL_HANDLE: attribute absent (its default is used)
    VkDeviceSize offset = 0;            // of vertex 0
    uint32_t stride = 0;                // bytes between vertices (> 0, <= maxVertexInputBindingStride)
    VkFormat format = VK_FORMAT_UNDEFINED;
};
// Accepted formats (any other is refused by name):
//   position   R32G32B32_SFLOAT, R32G32B32A32_SFLOAT, R16G16B16A16_SFLOAT              (required)
//   texcoord   R32G32_SFLOAT, R16G16_SFLOAT, R16G16_UNORM                               (absent: (0, 0))
//   maskLayer  R32_UINT, R16_UINT, R8_UINT; value kNoMask (32-bit) = no mask            (absent: no mask)
//   opacity    R32_SFLOAT, R16_SFLOAT, R8_UNORM: 1 - leaf transparency, the count weight (absent: 1, opaque)
//   leafId     R32_UINT, R16_UINT: the 1-based leaf id, 0 = occluder         (bake: required; the light pass does not read it)
//   windPivot, windWeights  R32G32B32A32_SFLOAT, R16G16B16A16_SFLOAT: canopy_layouts.h's WindVertex halves
//              (light pass, optional, both or neither: the pass poses the vertices with glsl/canopy_wind.glsl
//              when a frame has wind; a host that deforms its buffers itself leaves them absent)
//   leafCentre as position: the centre of the vertex's leaf, object space (light pass, optional; absent:
//              leaves cannot grow)
struct HostGeometryDesc {
    HostVertexAttribute position, texcoord, maskLayer, opacity;
    HostVertexAttribute leafId;
    HostVertexAttribute windPivot, windWeights;
    // Level of detail (docs/lod.md): with leafCentre, draws may grow leaves about their centres
    // (FoliageDraw::leafGrowth); leafRadius (> 0) bounds every vertex's distance from its leaf centre,
    // so culling and the depth fit can allow for grown leaves.
    HostVertexAttribute leafCentre;
    float leafRadius = 0.f;
    uint32_t leafCount = 0;                  // bake: leaf ids run 1..leafCount
    VkBuffer indexBuffer = VK_NULL_HANDLE;   // triangle list (light pass: foliage only, every triangle is drawn)
    VkDeviceSize indexOffset = 0;
    VkIndexType indexType = VK_INDEX_TYPE_UINT32;   // UINT16 or UINT32
    uint32_t indexCount = 0;
    // Object-space box enclosing EVERY pose the host will draw, the wind's included (culling, the
    // light-map fit and the bake's framing use it; Canopy cannot read the buffers on the CPU).
    float boundsMin[3] = {0.f, 0.f, 0.f}, boundsMax[3] = {0.f, 0.f, 0.f};
};

// Alpha masks of the leaf textures, resampled by the caller to one size, one layer per texture.
struct AlphaMaskDesc {
    const uint8_t* alpha = nullptr;  // width*height*layers bytes, layer-major; null = no masks
    uint32_t width = 0, height = 0, layers = 0;
    float cutoff = 0.5f;             // texels with alpha < cutoff are discarded (MASK; BLEND treated alike)
};


// =============================================================================================
// THE LIGHT PASS: foliage meshes (one per tree asset), instances per frame, one LightPassFrame per
// record. This is the one way to drive Canopy's runtime pass (paper sect. 3.2-3.3); a single tree
// is one mesh drawn once (canopy/single_tree.h is a helper written over these public calls only).
// The offline bake (sect. 3.1) is in canopy/bake.h, the diagnostics in canopy/diagnostics.h, Eq. 3
// on the CPU in canopy/ambient.h: an engine that ships baked assets needs none of them.
// =============================================================================================

// How a record (recordLightPassFrame) sets every texel to the empty value before the leaves are drawn.
//   Auto:        Draw on a CPU device (VK_PHYSICAL_DEVICE_TYPE_CPU) for the 8- and 16-byte texels,
//                LoadOpClear elsewhere (and for Rg16UnormStencil's 4-byte texels, which lavapipe fills fast).
//   LoadOpClear: the attachment's load-op clear (GPUs clear without touching every texel).
//   Draw:        one triangle over the whole map, no blending, then the leaves. On lavapipe a clear of
//                a 16-byte texel costs one memcpy call per texel; the draw writes vectors and is
//                ~1.5x faster (docs/lighting.md, "Initialising the map").
enum class LightMapInit : uint32_t { Auto = 0, LoadOpClear = 1, Draw = 2 };

// What a frame without a camera fits the light projection to (x, y window and depth range).
//   Bounds:  the corners of the foliage's axis-aligned bounding box. They project up to ~1.7x wider
//            than the foliage per axis (docs/lighting.md), so texels and the depth range are coarser
//            than needed.
//   Foliage (the single-tree helper's default): a conservative outline of the foliage's vertices (per column of a 64 x 64 grid across
//            the bounds, the least and greatest x; 32 KiB in each CpuArrays FoliageMesh, built at its
//            creation in object space, 4096 column boxes projected per fit): the map spans the
//            foliage itself, at most one grid cell wider.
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
//                 count N, clamped at 255; W = N * LightCascadesInfo::countScale (the foliage's mean opacity,
//                 exact when all leaves share one transparency). 9 bytes; the shader reads two images.
//   Rg16UnormStencil: the same with R16G16_UNORM depths (to 1/65535 of the fitted range). 5 bytes.
// Which to choose (docs/lighting.md, "Encodings", measured on lavapipe): Rg16UnormStencil's pass costs
// 0.65-0.81x Rgba32f's and adds no measurable error with one leaf transparency (~0.005 at the leaves,
// ~0.01-0.015 at the ground with mixed ones, below the map's own error); the sample renderer uses it by
// default. The module's default stays Rgba32f, because a stencil encoding changes what the host binds:
//   * a second view: LightCascadesInfo::countArrayView (single_tree.h: LightMapInfo::countView) as a usampler2D
//     (usampler2DArray) beside the map, read by the *Stencil fetch forms -- a host binding only `view`
//     would read an RG image whose alpha is 1, a wrong count without any error;
//   * a sampled stencil format (S8_UINT, else D24_UNORM_S8_UINT or D32_SFLOAT_S8_UINT as a sampled
//     depth/stencil attachment): createInstancedLightPass (and the single-tree helper) return Unsupported naming
//     the encoding and the formats where the device has none; the host then falls back to Rgba32f
//     (as the sample renderer does for its default) or refuses;
//   * the gain was measured on a CPU rasteriser; on a GPU the load-op clear and bandwidth differ.
// So opt in by setting `encoding` where the shaders bind the count view.
enum class LightMapEncoding : uint32_t { Rgba32f = 0, Rgba16f = 1, Rgba16Unorm = 2, Rg32fStencil = 3, Rg16UnormStencil = 4 };

// ---- Wind (glsl/canopy_wind.glsl; the CPU twin and the per-frame block: canopy/wind.h; docs/wind.md) ----
// The wind of one frame. The vertices of meshes with wind data (GeometryDesc::wind, or the host's
// windPivot/windWeights streams) are posed in the light pass's vertex stage by the same include the host's
// shaders use. The strength is clamped to [0, kWindMaxStrength] (canopy_layouts.h): any strength gives a
// bounded pose; 0 is the rest pose, bit for bit.
struct WindDesc {
    double time = 0.0;                     // seconds; any finite value (phases are reduced in double on the CPU)
    float direction[3] = {1.f, 0.f, 0.f};  // the way the wind blows, world space (its vertical part is ignored)
    float strength = 0.f;                  // >= 0; 1 = a strong breeze
    float gust = 0.f;                      // [0, 1]: the strength varies between strength and strength * (1 + gust)
};


// ---- Foliage mesh: geometry given once per tree asset, in OBJECT space ----
// Two sources. CpuArrays: a GeometryDesc in object space, copied into Canopy's packed vertex buffer
// (canopy_layouts.h, PackedVertex; triangles whose vertices are not leaves are dropped) and uploaded
// by the first record that draws the mesh. HostBuffers: the host's own VkBuffers (e.g. deformed by
// its wind or skinning pass every frame), read in place by Canopy's vertex stage, never copied; the
// barrier the host records is stated above HostVertexAttribute.

struct FoliageMeshDesc {
    GeometrySource source = GeometrySource::CpuArrays;
    GeometryDesc arrays;        // CpuArrays: object space
    HostGeometryDesc buffers;   // HostBuffers
    AlphaMaskDesc masks;        // copied for both sources
    // Count weighting (the A channel sums 1 - transparency) is compiled in only where a leaf is
    // translucent (docs/features.md); true forces the weighted variant even when every leaf is opaque.
    // (CpuArrays: weighting is compiled in when some leaf is translucent; HostBuffers: when an
    // opacity attribute is given.)
    bool forceCountWeighting = false;
    // Level of detail (docs/lod.md): draws of this mesh may grow their leaves (FoliageDraw::leafGrowth).
    // CpuArrays: Canopy keeps each vertex's leaf centre (the mean of the vertices with its leaf id),
    // 12 bytes per vertex ("foliage_mesh.leaf_centres"). HostBuffers: needs buffers.leafCentre.
    bool leafGrowth = false;
};

struct FoliageMesh;
// Memory entries "foliage_mesh.vertices", ".indices", ".alpha_masks", ".staging" (and with leafGrowth,
// ".leaf_centres", ".leaf_centre_staging"): the bytes of one asset, the same whatever the number of
// instances drawn (HostBuffers: only the masks).
// Thread safety: query*, create* and destroy* of meshes are externally synchronized with the other
// calls on `context`'s group (they allocate from the context). A mesh is read by every record that
// draws it, so destroying it must wait for those command buffers (the host's fences), as above.
Result queryFoliageMeshMemory(Context* context, const FoliageMeshDesc& desc, MemoryReport* outReport) noexcept;
Result createFoliageMesh(Context* context, const FoliageMeshDesc& desc, FoliageMesh** outMesh) noexcept;
// The indices a draw of the whole mesh reads (CpuArrays: after dropping non-foliage triangles).
// FoliageDraw::indexCount may name a prefix of them (level of detail).
uint32_t foliageMeshIndexCount(const FoliageMesh* mesh) noexcept;
// The mesh must outlive every pending command buffer that draws it.
void destroyFoliageMesh(FoliageMesh* mesh) noexcept;

// ---- Lights ----
// A pass is made for one type (InstancedLightPassDesc::lightType); every frame's light must be of it.
//   Directional: the sun. Orthographic layers: `cascadeCount` cascades following a camera, or one map
//                fitted to everything drawn.
//   Spot:        a light at `position` shining along `direction` in a cone of half angle
//                `outerConeDegrees` (0 < angle <= kMaxSpotConeDegrees; wider: use a point light). One
//                perspective layer whose square window holds the cone: layer x, y in [-1, 1] of
//                worldToLight span tan(outerCone) either side of the axis, the basis (right, up) being
//                the directional light's for the same direction.
//   Point:       a light at `position` shining every way. Six layers, the faces of a cube map in
//                Vulkan's order and orientation (+X, -X, +Y, -Y, +Z, -Z; spec "Cube Map Face
//                Selection": texel (x, y) of face f looks along the direction whose sc, tc are
//                2 (x + 0.5) / S - 1, 2 (y + 0.5) / S - 1), all rendered by one recordLightPassFrame.
// Spot and point maps hold depth as the linear DISTANCE from the light normalised to the light's
// [nearDistance, range]:  Z = (|p - position| - near) / (range - near).  Why not the projective z of
// a perspective shadow map: (1) the self-shadowing model reads the depth fraction (Zx - Zn) / (Zf - Zn)
// as the share of the crown's leaves in front, which assumes depth proportional to distance along the
// ray; projective z is a hyperbola in distance (z' = (1 - near / z) range / (range - near)), which bends
// the fraction towards the front of the crown, the more the nearer the light; (2) the six faces of a
// point light measure projective z along six axes, so one leaf would store different depths on the two
// sides of a face edge, while its distance is the same from every face; (3) the same number comes out of
// the shading side from the world position alone, with no per-face matrix. The cost is one length per
// leaf fragment (the light-relative position is interpolated, perspective-correct). Leaf parts nearer
// than nearDistance or beyond range are not in the map (a receiver beyond range reads "no foliage").
enum class LightType : uint32_t { Directional = 0, Spot = 1, Point = 2 };
struct LightDesc {
    LightType type = LightType::Directional;
    float direction[3] = {0.f, -1.f, 0.f};  // Directional, Spot: the way the light travels; finite, non-zero (normalised)
    float position[3] = {0.f, 0.f, 0.f};    // Spot, Point: world position (finite)
    float range = 0.f;                      // Spot, Point: farthest distance in the map; finite, > nearDistance
    // Spot, Point: nearest distance in the map, >= 0; 0 = range x 1e-4. The perspective layers clip there.
    float nearDistance = 0.f;
    float outerConeDegrees = 45.f;          // Spot: the half angle the map covers, (0, kMaxSpotConeDegrees]
    // Spot: the half angle inside which the light is at full strength (shading only, canopy_lights.glsl's
    // cone falloff; the map ignores it), [0, outerConeDegrees].
    float innerConeDegrees = 35.f;
};

// ---- Instances, per frame ----
// One mesh drawn `instanceCount` times. Transforms: 12 floats per instance, the object -> world affine
// as its three rows [m00 m01 m02 tx | m10 m11 m12 ty | m20 m21 m22 tz] (row-major 3x4).
//   * `transforms` (CPU array, records of `transformStride` bytes holding the 12 floats at offset 0:
//     48 = packed; a host's own larger instance records are read in place): copied at record time
//     into Canopy's per-frame ring (capacity InstancedLightPassDesc::maxInstances per record, summed
//     over the draws), culled per cascade instance by instance against the mesh bounds;
//   * or `transformBuffer` (host VkBuffer, VERTEX_BUFFER usage, records of `transformStride` bytes
//     holding the 12 floats at offset 0, read as instance-rate vertex attributes; see the barrier
//     above): never copied, culled per cascade as one box (`worldBoundsMin/Max`, which must enclose
//     every instance of the draw).
// Negative scales (mirrors) and flattened (zero-scale) instances are drawn as given; a transform
// with a non-finite entry, or placing the mesh beyond 1e18 units, is refused naming draw and instance.
struct FoliageDetail {
    uint32_t indexCount = 0;       // as FoliageDraw::indexCount
    float countWeightScale = 1.f;  // as FoliageDraw::countWeightScale
    float leafGrowth = 1.f;        // as FoliageDraw::leafGrowth
};
struct FoliageDraw {
    const FoliageMesh* mesh = nullptr;
    uint32_t instanceCount = 0;
    const float* transforms = nullptr;
    VkBuffer transformBuffer = VK_NULL_HANDLE;
    VkDeviceSize transformOffset = 0;
    uint32_t transformStride = 48;
    float worldBoundsMin[3] = {0.f, 0.f, 0.f}, worldBoundsMax[3] = {0.f, 0.f, 0.f};  // transformBuffer only
    // 0: every index of the mesh. Otherwise a prefix of foliageMeshIndexCount (a multiple of 3): the
    // level-of-detail hook (group instances of one detail level into one draw).
    uint32_t indexCount = 0;
    // Level of detail (docs/lod.md; canopy/lod.h computes all three from a leaf order). The kept
    // leaves carry the dropped ones: countWeightScale (finite, >= 0) multiplies every drawn leaf's
    // opacity in the count channel; leafGrowth (finite, in (0, 1000]) scales every drawn leaf about
    // its centre, as the host grows it for shading (a mesh made with leafGrowth; culling and the
    // depth fit allow for it). 1 and 1 draw
    // the leaves as given, bit for bit.
    float countWeightScale = 1.f;
    float leafGrowth = 1.f;
    // Optional: cascadeCount entries, a level of detail per cascade layer (the light map may draw a
    // coarser level where its texels are larger), each replacing indexCount / countWeightScale /
    // leafGrowth above in that layer. Null: the fields above in every layer.
    const FoliageDetail* cascadeDetail = nullptr;
    // Self-shadow maps (InstancedLightPassDesc::selfShadowBuckets > 0): the asset slot whose maps this
    // draw's mesh is drawn into, < selfShadowAssets, or kNoSelfShadow. Draws naming one slot must
    // share one mesh. The maps draw the whole mesh once, at rest, in object space (never the
    // draw's level of detail, transforms or wind). A pass without self-shadow maps ignores it.
    uint32_t selfShadowSlot = kNoSelfShadow;
};

// The camera the cascades follow. Cascade c covers the view frustum from nearDistance to split c
// (nested: a point in cascade c is also in cascade c + 1, so shading can blend between them), fitted
// as the bounding sphere of that frustum part: its size depends only on the projection, so turning
// the camera never changes the texel size, and its window origin snaps to whole texels, so moving
// the camera never moves the texel grid (no shimmer). Splits: lambda * logarithmic + (1 - lambda) *
// uniform between nearDistance and shadowDistance, or, with innerCascadesReach, the cascades before
// the last split so between nearDistance and that reach and the last alone reaching shadowDistance
// (cascadeSplitDistance below gives every split).
struct CascadeCamera {
    float position[3] = {0.f, 0.f, 0.f};
    float forward[3] = {0.f, 0.f, -1.f};  // view direction (normalised; the spheres do not depend on roll)
    float tanHalfFovY = 0.5f;             // perspective: tan(vertical fov / 2), > 0
    float aspect = 1.f;                   // width / height, > 0
    float nearDistance = 0.1f;            // > 0
    float shadowDistance = 100.f;         // how far the last cascade reaches; > nearDistance
    float splitLambda = 0.75f;            // [0, 1]
    // Where the cascades before the last end (view distance), so that their texels follow the view
    // and not how far the scene reaches: 0 (default) splits all of them between nearDistance and
    // shadowDistance as above; else nearDistance < innerCascadesReach <= shadowDistance, and with n
    // cascades the first n - 1 take the rule above with n - 1 cascades and this as the far distance
    // (cascade n - 2 reaches it exactly), cascade n - 1 reaches shadowDistance. Why: a host whose
    // far distance follows the scene (a bigger forest, a farther horizon) otherwise moves every split
    // out with it, and each inner cascade's texel grows and holds more casters. Ignored with one cascade.
    float innerCascadesReach = 0.f;
};

// The view distance cascade `cascade` (< count) of `count` reaches under `camera`'s split rule (the
// CascadeCamera comment above; LightCascadeInfo::splitDistance of a recorded frame). Pure: no pass
// needed. A camera that recordLightPassFrame would refuse, a count of 0 or a cascade >= count give 0.
float cascadeSplitDistance(const CascadeCamera& camera, uint32_t count, uint32_t cascade) noexcept;

inline constexpr uint32_t kMaxCascades = 4;
// Self-shadow maps (docs/forest.md "Self-shadow maps"): per asset slot, K maps of the asset alone in
// its object space, one per light azimuth bucket; shading (glsl/canopy_self_shadow.glsl) takes a
// tree's own shadow from them and the other trees' from the cascades.
inline constexpr uint32_t kMaxSelfShadowBuckets = 256;
inline constexpr uint32_t kMaxSelfShadowAssets = 16;
inline constexpr float kSelfShadowFromLight = 2.f;  // LightPassFrame::selfShadowLightY: light.direction's own y
// Layers of a pass's map: the cascades of a directional light, a spot's one perspective layer, a point's six faces.
inline constexpr uint32_t kMaxLightLayers = 6;

struct InstancedLightPassDesc {
    uint32_t width = 1024, height = 1024;  // of each cascade layer, 8..maxImageDimension2D
    uint32_t cascadeCount = 3;             // 1..kMaxCascades: layers of one 2D-array map
    uint32_t maxInstances = 1024;          // CPU-array instances per record (host-buffer draws do not count)
    uint32_t framesInFlight = 2;           // records that may be pending on the GPU at once, 1..8
    // The light's type (canopy.h "Lights"). It sets the layers: Directional cascadeCount, Spot 1, Point 6
    // (cascadeCount is then ignored).
    LightType lightType = LightType::Directional;
    LightMapInit init = LightMapInit::Auto;
    float cascadeBlendBand = 0.1f;         // fraction of a cascade's half window over which shading blends into the next, [0, 0.5]
    // LightMapFit above, for frames without a camera (one map over everything drawn): Foliage fits
    // each instance whose transform Canopy sees (CPU arrays) by its mesh's outline (CpuArrays meshes;
    // ~4096 column boxes per instance and record on the CPU), the others by their boxes. Frames with
    // a camera fit each cascade to its frustum sphere whatever this says. Bounds by default here: the
    // outline's cost grows with the instances of a record (the single-tree pass has one).
    LightMapFit fit = LightMapFit::Bounds;
    // LightMapEncoding above. Every layer has the same encoding; the stencil encodings have a
    // stencil count image with one layer per cascade. Their countScale is the mean opacity of the
    // leaves the frame draws (per mesh, weighted by its drawn indices x instances; exact when all
    // share one transparency), so a host-buffer mesh with an opacity stream (which Canopy cannot
    // read) is refused by them. Default Rgba32f for the reasons above LightMapEncoding (the stencil
    // encodings need countArrayView bound and a sampled stencil format).
    LightMapEncoding encoding = LightMapEncoding::Rgba32f;
    // Self-shadow maps (Directional only): selfShadowBuckets K azimuth buckets (0 = none, else
    // 1..kMaxSelfShadowBuckets) for each of selfShadowAssets slots (1..kMaxSelfShadowAssets), each map
    // selfShadowMapSize^2 (8..maxImageDimension2D) in the pass's encoding: one 2D-array image of
    // slots x K layers ("light_pass.self_shadow_maps", and "light_pass.self_shadow_counts" for the
    // stencil encodings): slots x K x size^2 x (16 B Rgba32f, 8 B Rgba16*, 5 B Rg16UnormStencil, 9 B
    // Rg32fStencil). Layer slot x K + k is the slot's mesh alone, through the identity, along the
    // object-space direction of bucket k (canopySelfShadowMatrix in glsl/canopy_self_shadow.glsl): the
    // light's y in the assets' frames (LightPassFrame::selfShadowLightY) and azimuth 2 pi k / K. A slot
    // is drawn again only when its mesh or that y changes (a fixed sun: once).
    uint32_t selfShadowBuckets = 0;
    uint32_t selfShadowAssets = 0;
    uint32_t selfShadowMapSize = 512;
};

// Everything that changes per frame: the light, the camera, the instances, where the map goes next.
struct LightPassFrame {
    LightDesc light;
    // The camera the cascades follow. Null: one map fitted to the bounds of every instance drawn
    // (a single tree: one mesh, one identity instance; the pass must have cascadeCount 1).
    const CascadeCamera* camera = nullptr;
    const FoliageDraw* draws = nullptr;
    uint32_t drawCount = 0;
    // Null: no wind (every mesh at rest, no wind code in the pipelines). Meshes without wind data are
    // drawn at rest either way. CPU-array meshes' bounds grow by the largest displacement the wind
    // reaches (wind::peakStrength), so the fit does not change with the gusts.
    const WindDesc* wind = nullptr;
    ImageState consumer{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                        VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
    // A static light over static foliage: true when nothing the map depends on (light, camera, draws,
    // wind, the meshes' contents) changed since the last record that rasterised it. The record then
    // draws nothing and writes no timestamps, only moves the map from its last consumer state to
    // `consumer` (contents kept; the other fields are not read and lightCascadesInfo keeps the last
    // fit). Refused (InvalidArgument) before the pass has rasterised once.
    bool keepMap = false;
    // Self-shadow maps: the y of the unit light direction in the assets' object frames, in [-1, 1]
    // (for instances that turn about their object y axis it is the same for all). kSelfShadowFromLight:
    // light.direction's own y (normalised), right for assets that stand upright in world space.
    float selfShadowLightY = kSelfShadowFromLight;
};

// The per-cascade (per-layer) data shading needs, laid out as canopy_layouts.h's CascadeShading
// (glsl/canopy_cascades.glsl, glsl/canopy_lights.glsl; std140 and std430 alike: four column-major
// mat4, then vec4s): copy it into your uniform or storage buffer as is. For every light type.
struct CascadeShadingBlock {
    float worldToLight[kMaxCascades][16];  // world -> light clip of each layer (unused layers: zero; spot: [0]; point: none)
    float selection[4];                    // x = cascade count, y = blend band, z = window margin (clip units), w = LightType
    float decode[4];                       // x = countScale, y = the LightMapEncoding value, z = w = 0
    float local[4];                        // Spot, Point: xyz = the light's position, w = its nearDistance (resolved)
    float localRange[4];                   // Spot, Point: x = 1 / (range - near), y = range, z = cos(outer cone), w = cos(inner cone)
};
// The self-shadow maps' shading data, laid out as canopy_layouts.h's SelfShadowShading (std140 and
// std430 alike): copy it into a uniform or storage buffer as is.
struct SelfShadowShadingBlock {
    float params[4];                         // x = buckets K (0: none), y = the light's y in the assets' frames, z = slots
    float asset[2 * kMaxSelfShadowAssets][4];  // per slot: centre xyz, radius; half height, countScale, encoding, 1 = drawn
};
struct LightCascade {
    float worldToLight[16];     // column-major; x, y in [-1, 1] span the layer, z in [0, 1] (tight to what it drew)
    // The same matrix before rounding to float (what the pass folds CPU instances with). Far from
    // the origin, shade camera-relative: round worldToLightPrecise * translate(cameraPosition) to float.
    double worldToLightPrecise[16];
    float splitDistance;        // view distance the cascade reaches (camera mode); 0 without a camera
    float texelSize;            // world units per texel (x)
    uint32_t instancesDrawn;    // after culling (CPU-array instances counted one by one; a host-buffer draw as its instanceCount)
    uint32_t drawsRecorded;     // instanced draw calls recorded into this layer
};
struct LightCascadesInfo {
    VkImage image;              // 2D array in `format` (RGBA32F by default), one layer per cascade
    VkImageView arrayView;      // bind as sampler2DArray (glsl/canopy_cascades.glsl)
    VkSampler sampler;          // nearest, clamp to edge
    VkImageLayout layout;       // the consumer layout of the last record
    VkExtent2D extent;
    uint32_t cascadeCount;
    LightMapEncoding encoding;
    VkFormat format;
    float countScale;           // W = stored count x countScale: 1 (Rgba32f, Rgba16f), 255 (Rgba16Unorm), the mean opacity (stencil encodings) (also shading.decode[0]); per record for the stencil encodings
    // Stencil encodings: the count image (one layer per cascade, same layout as `image`) and a 2D-array
    // view of its stencil aspect (bind as a usampler2DArray with `sampler`); VK_NULL_HANDLE otherwise.
    VkImage countImage;
    VkImageView countArrayView;
    VkFormat countFormat;
    // A 2D view of each layer (the first cascadeCount), to bind one layer as a sampler2D (a single
    // map's only layer, a spot light's); stencil encodings: the same of the count image's stencil aspect.
    VkImageView layerViews[kMaxLightLayers];
    VkImageView countLayerViews[kMaxLightLayers];
    LightCascade cascades[kMaxLightLayers];  // the first cascadeCount (a point light: its six faces)
    CascadeShadingBlock shading;
    float lightDirection[3];
    // Self-shadow maps (InstancedLightPassDesc::selfShadowBuckets > 0; VK_NULL_HANDLE otherwise): the
    // slots x K layers as a sampler2DArray (with `sampler`; the same layout as `image`), the stencil
    // encodings' counts as a usampler2DArray, the block shading reads (canopy_layouts.h's
    // SelfShadowShading), and how many layers were drawn so far (a fixed sun: slots x K, once).
    VkImage selfShadowImage, selfShadowCountImage;  // slots x K layers, selfShadowMapSize^2; the counts: countFormat
    VkImageView selfShadowArrayView;
    VkImageView selfShadowCountArrayView;
    SelfShadowShadingBlock selfShadow;
    uint64_t selfShadowLayersDrawn;
};

// Memory: "light_pass.light_map" (all layers), "light_pass.self_shadow_maps" / "_counts" (selfShadowBuckets > 0),
// "light_pass.instance_ring" (host-visible:
// maxInstances x cascadeCount x framesInFlight x 48 bytes; MemoryReport::bytesPerInstance says how
// much one instance of capacity adds), "light_pass.vertex_defaults". Geometry is the meshes' own.
// A light pass: one light map (its layers), the pipelines and the per-frame instance ring.
struct LightPass;
// Thread safety: every call taking a LightPass* (records, fits, prepareLightPassMesh, destroy) is externally
// synchronized on that pass AND its context's group; the reads (lightCascadesInfo, the counters) may
// run beside each other. Ownership: the pass owns its map, pipelines and instance ring; the meshes
// and host buffers a frame names stay their owners' and must outlive the command buffer recorded.
Result queryInstancedLightPassMemory(Context* context, const InstancedLightPassDesc& desc, MemoryReport* outReport) noexcept;
Result createInstancedLightPass(Context* context, const InstancedLightPassDesc& desc, LightPass** outPass) noexcept;
// Records, outside any render pass: the upload of meshes drawn for the first time (CpuArrays), then
// per cascade one rendering into its layer (initialised empty as LightMapInit says) with one instanced
// draw per FoliageDraw that survives culling, then leaves the whole map in frame.consumer. Each call
// takes the next slot of the transform ring: at most framesInFlight calls may be pending at once.
// A mesh with a vertex-format tuple the pass has not drawn before gets its pipeline created here (a
// few ms; prepareLightPassMesh does it ahead). Validates the whole frame before recording anything:
// on a refusal nothing is recorded. Uses Canopy's own pipeline/descriptor/push state (undefined after).
Result recordLightPassFrame(LightPass* pass, VkCommandBuffer commandBuffer, const LightPassFrame& frame) noexcept;
// Creates the pipeline `mesh` needs in `pass` now instead of at its first record.
Result prepareLightPassMesh(LightPass* pass, const FoliageMesh* mesh) noexcept;
// Validates `frame` and fits its cascades as recordLightPassFrame would, recording nothing: the
// matrices shading needs are known before the record (e.g. to fill the host's uniform buffer first).
// The next record fits the frame it is given again. Same refusals and messages as the record.
Result fitLightPassFrame(LightPass* pass, const LightPassFrame& frame) noexcept;
// The map and the cascades of the last recordLightPassFrame or fitLightPassFrame (matrices are valid
// right after the call).
LightCascadesInfo lightCascadesInfo(const LightPass* pass) noexcept;

// The timing, counters and variant of a pass (single_tree.h forwards its own to these).
// GPU time of the last completed record in ns (timestamps around its renderings).
Result readLightPassTiming(const LightPass* pass, double* outNs) noexcept;
// How many records rasterised the map.
uint64_t lightPassRasterCount(const LightPass* pass) noexcept;
// Which variants the pass compiled: for the meshes it has drawn or prepared (prepareLightPassMesh), the init and the last record's wind.
struct LightPassFeatures {
    bool countWeighting;  // some pipeline fetches the opacity attribute (a mesh with a translucent leaf, or forced)
    bool alphaMasks;      // some pipeline has the alpha-mask fetch compiled in (a mesh with a mask layer)
    bool initByDraw;      // the map is initialised by a full-map draw (LightMapInit resolved)
    bool wind;            // the last record posed the foliage (kSpecWind: wind data and a wind set)
};
LightPassFeatures lightPassFeatures(const LightPass* pass) noexcept;
// Thread safety: externally synchronized with every record of `pass`. Wait for the fence of every
// command buffer that used the pass first.
void destroyLightPass(LightPass* pass) noexcept;

}  // namespace canopy
