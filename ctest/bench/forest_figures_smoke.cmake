# forest_figures_smoke: canopy_forest_figures --quick under validation; checks the FORM of its lines
# (never a timing value) and that the geometry bytes did not grow with the instance count.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)
canopy_smoke_run(${TOOL} --quick)
canopy_smoke_expect(canopy_forest_figures
    "forest_v_error scene=forest view=ground foliage_pixels=[1-9][0-9]* foliage_mae=${num} receiver_pixels=[1-9][0-9]* receiver_mae=${num} shadowed_receiver_pixels=[0-9]+ shadowed_receiver_mae=${num} near_foliage_pixels=[0-9]+ near_foliage_mae=${num} near_receiver_pixels=[0-9]+ near_receiver_mae=${num} near_shadowed_receiver_mae=${num} non_finite=0\n"
    "forest_v_error scene=tree view=above "
    "forest_receiver_ring scene=forest view=ground from=0 to=6 pixels=[0-9]+ mae=${num} too_light=${num} too_dark=${num} mean_texel_cm=${num}\n"
    "forest_map_layers scene=forest view=ground map=256 layers=3 split0=${num} texel0_cm=${num} split1=${num} texel1_cm=${num} split2=${num} texel2_cm=${num}\n"
    "forest_map_layers scene=tree view=ground map=256 layers=1 split0=${num} texel0_cm=${num}\n"
    "forest_v_error_vs_tree view=ground foliage=${num} shadowed_receiver=${num} receiver=${num}\n"
    "forest_v_error_vs_tree_texel_matched view=ground tree_map=[1-9][0-9]* tree_texel_cm=${num} forest_near_texel_cm=${num} foliage=${num} shadowed_receiver=${num}\n"
    "forest_memory instances=10 geometry_bytes=[1-9][0-9]* instance_bytes=[1-9][0-9]* map_bytes=[1-9][0-9]*\n"
    "forest_geometry_bytes_growth_100x_instances: 1.000\n"
    "forest_frame config=canopy trees=25 "
    "forest_frame config=shadowmap_pcf "
    "forest_frame_vs_cascaded_shadowmap_frame: ${paired}\n")

# --only bake (docs/bake.md: what one bake per tree asset loses), small: the form of its lines.
canopy_smoke_run(${TOOL} --only bake --leaves 300 --bake-face 256)
set(loss "leaves=[1-9][0-9]* loss=-?${num} median_drop=-?${num} p95_drop=-?${num} darker_10pct=${num} lighter_10pct=${num}\n")
canopy_smoke_expect(canopy_forest_figures
    "forest_bake stand=dense trees=16 spacing=3.0 leaves=[1-9][0-9]* whole_face=256 whole_texel=${num} leaf=${num} per_asset_face=[1-9][0-9]* "
    "forest_bake_loss stand=dense per_asset=matched ${loss}"
    "forest_bake_loss stand=dense per_asset=default_256 ${loss}"
    "forest_bake stand=single_tree trees=1 "
    "forest_bake_loss stand=single_tree per_asset=matched ${loss}")
