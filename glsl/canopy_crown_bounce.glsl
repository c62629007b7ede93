// crown_neighbours (docs/lighting.md, "The sun from the lit neighbours"): the sun's light that the
// lit leaves beside a leaf scatter to it, which the one-dimensional stack along the leaf's light ray
// (crown_scatter) does not see. The mean field of the bake's leaf-to-leaf light
// (canopy::leafBounceField): a side's blocked share of its sky, [(1 - v_f) + t (1 - v_b)], receives the
// crown's scattered sun as it receives the leaves' sky light. The bake's ambient of the side,
// A = C (1 + t) I - C (I - L) [(1 - v_f) + t (1 - v_b)], gives that share back, so the term costs a
// few multiplies and no fetch. frame.crownNeighbours.rgb = gain d / (I - L) (the CPU's, per frame,
// samples/renderer/crown_bounce.h), frame.crownBounceSky.rgb = I.
// Needs scene_frame.glsl. Per unit of the leaf's albedo and of the sun's radiance, as the direct term.
#ifndef CANOPY_CROWN_BOUNCE_GLSL
#define CANOPY_CROWN_BOUNCE_GLSL

// `bakedAmbient`: the seen side's baked A (base colour factor C included); `baseColorFactor`: C;
// `transmission`: t per channel.
vec3 canopyNeighbourSun(vec3 bakedAmbient, vec3 baseColorFactor, vec3 transmission) {
    const vec3 share = (1.0 + transmission) * frame.crownBounceSky.rgb - bakedAmbient / max(baseColorFactor, vec3(1.0e-6));
    return max(share, vec3(0.0)) * frame.crownNeighbours.rgb;
}

#endif
