// Canopy -- the single-tree helper: one foliage mesh in world space, drawn once (the identity
// instance), into one light map fitted to it, driven by setters (setLight, setWind, resizeLightMap)
// and recordLightPass. A convenience for tools, tests and the paper's one-tree figures, written over
// canopy.h's public frame calls only (module/core/single_tree.cpp: createFoliageMesh +
// createInstancedLightPass + fitLightPassFrame + recordLightPassFrame + lightCascadesInfo), so it
// is also a worked example of them; an engine drives those calls itself.
//
// Its handle is its own type, SingleTreeLightPass: a LightPass from createInstancedLightPass cannot
// be handed to setLight / recordLightPass, nor a SingleTreeLightPass to recordLightPassFrame (a
// compile error, where the two shared LightPass* and were told apart only at run time before).
//
// Ownership: the helper owns its mesh and its frame pass (map, pipelines, a one-instance ring) and
// destroys them in destroyLightPass. Its own handle (a few hundred bytes) comes from operator new,
// not ContextDesc::allocator (the helper sits above the context and sees only its public calls);
// everything the mesh and the pass allocate goes through the context's callbacks as usual.
// Thread safety: a SingleTreeLightPass is externally synchronized: every call on it, record and
// setters alike, one thread at a time (its Context's rule). lightMapInfo, lightPassFeatures and
// lightPassRasterCount only read and may run beside each other. setLight, setWind and resizeLightMap
// change what the NEXT record draws; resizeLightMap also destroys the old map, so the host must
// first wait for every pending command buffer that used it.
// Records in flight: the identity instance is a CPU transform, written into the frame pass's ring
// at record time, so at most kSingleTreeRecordsInFlight records may be pending on the GPU at once.
#pragma once

#include <canopy/canopy.h>

namespace canopy {

inline constexpr uint32_t kSingleTreeRecordsInFlight = 8;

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
    // Rgba32f: one view to bind, every device. Rg16UnormStencil is faster (LightMapEncoding above: it
    // needs countView bound and a sampled stencil format).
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


struct SingleTreeLightPass;
// Memory entries: the mesh's ("foliage_mesh.vertices", ...) and the frame pass's ("light_pass.light_map",
// "light_pass.vertex_defaults", "light_pass.instance_ring": kSingleTreeRecordsInFlight x 48 bytes).
Result queryLightPassMemory(Context* context, const LightPassDesc& desc, MemoryReport* outReport) noexcept;
// Creates the mesh and the pass and fits the map to the default light (DirectionalLight{}: straight
// down), so lightMapInfo's matrix is valid from here on and a record before any setLight draws that light.
Result createLightPass(Context* context, const LightPassDesc& desc, SingleTreeLightPass** outPass) noexcept;
// Fits an orthographic projection to the foliage along the light (LightPassDesc::fit) and snaps it
// to texels: the light basis depends only on the direction, the texel size only on the fit points'
// extent (rounded up to 7 significant bits, <= 1/64 wasted), and the window origin is a whole number of texels, so
// the camera never moves the grid and translating the foliage moves it by whole texels only.
// lightMapInfo's matrix is the new fit right after the call. The direction must be finite and
// non-zero (it is normalised); a refused light keeps the previous one.
Result setLight(SingleTreeLightPass* pass, const DirectionalLight& light) noexcept;
// Replaces the light map (8..maxImageDimension2D per side) and refits the projection: a new frame pass
// of that size (its pipelines made again, a few ms), the old one destroyed once the new one exists (a
// refused size keeps the old map). The host must make sure no pending command buffer still uses the
// old map (wait for its fence). The new map starts UNDEFINED; LightMapInfo's handles change.
Result resizeLightMap(SingleTreeLightPass* pass, uint32_t width, uint32_t height) noexcept;
// Records (recordLightPassFrame) the geometry upload (first call only) and the one raster pass writing
// R = min z, G = min (1 - z), A = sum of leaf opacity (1 - transparency) into the map (or, for
// Rg32fStencil, RG and the stencil count), then leaves the map -- and the count image -- in `consumer`
// (e.g. SHADER_READ_ONLY_OPTIMAL, FRAGMENT_SHADER, SHADER_SAMPLED_READ).
// The next call starts from that consumer state (the map's usage includes TRANSFER_SRC for readback).
Result recordLightPass(SingleTreeLightPass* pass, VkCommandBuffer commandBuffer, const ImageState& consumer) noexcept;
LightMapInfo lightMapInfo(const SingleTreeLightPass* pass) noexcept;
// GPU time of the last completed light pass in ns (timestamps written around the raster pass).
Result readLightPassTiming(const SingleTreeLightPass* pass, double* outNs) noexcept;

// The single-tree layer's wind (LightPassFrame::wind of the instanced API): the wind of the next
// records, copied; null = none (the rest pose, no wind code). The geometry needs GeometryDesc::wind.
// Marks the map stale (light-map reuse). InvalidArgument naming the field for a bad description.
Result setWind(SingleTreeLightPass* pass, const WindDesc* wind) noexcept;

// ---- Light-map reuse (static light, static foliage; docs/features.md) ----
// With LightPassDesc::reuseUnchangedMap, recordLightPass rasterises only when the map is stale: never recorded, or since the last record
// setLight changed the direction (the same direction again is a no-op), setWind was called,
// resizeLightMap was called, or the host called invalidateLightMap. Otherwise it records a frame
// with LightPassFrame::keepMap: no draw and no timestamps, only the layout transition to the new
// consumer state when it differs (contents kept). Call
// invalidateLightMap when the foliage moved (or when a recorded command buffer was never submitted).
void invalidateLightMap(SingleTreeLightPass* pass) noexcept;
// Without reuseUnchangedMap every record rasterises. readLightPassTiming keeps reporting the last
// raster. How many times recordLightPass recorded the raster pass (not the skipped records; the
// count carries on across resizeLightMap):
uint64_t lightPassRasterCount(const SingleTreeLightPass* pass) noexcept;
// Which variant the helper compiled (from the geometry given): lightPassFeatures of its frame pass,
// whose one mesh is prepared at creation.
LightPassFeatures lightPassFeatures(const SingleTreeLightPass* pass) noexcept;
// Thread safety: externally synchronized with every other call on `pass`.
void destroyLightPass(SingleTreeLightPass* pass) noexcept;

}  // namespace canopy
