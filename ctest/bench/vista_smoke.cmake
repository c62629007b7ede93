# vista_smoke: canopy_forest_vista tiny (9 and 90 trees, 100 leaves, 160x90, one repetition) under
# validation; checks the FORM of its lines (never a timing) and that bad options are refused by name.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)
canopy_smoke_refused("--trees" ${TOOL} --trees 0)
canopy_smoke_refused("--size" ${TOOL} --size 4x4)
canopy_smoke_refused("--impostors" ${TOOL} --impostors nan)
canopy_smoke_refused("--speedup" ${TOOL} --speedup sometimes)
canopy_smoke_refused("--inner-cascades-reach" ${TOOL} --inner-cascades-reach -2)
canopy_smoke_run(${TOOL} --trees 9 --leaves 100 --size 160x90 --reps 1 --outside 5 --height 10 --look-in 30 --map 64 --impostor-cell 8)
set(row "light_ms=${num} depth_ms=${num} main_pass_ms=${num} frame_ms=${num} cpu_ms=${num}\n")
canopy_smoke_expect(canopy_forest_vista
    "vista_frame trees=9 config=lod_far_tier ${row}"
    "vista_frame trees=90 config=lod_far_tier ${row}"
    "vista_frame trees=9 config=full_detail ${row}"
    "vista_growth trees=9 to=90 ratio=${num} ratio_min=${num} ratio_max=${num} ratio_pairs=1 forest_vista_frame_growth_10x_trees: ${paired}\n"
    "vista_speedup trees=9 ratio=${num} ratio_min=${num} ratio_max=${num} ratio_pairs=1 lod_vista_speedup: ${paired}\n")
# The fly-over (--fly): its rows' form.
canopy_smoke_refused("--fly" ${TOOL} --fly -1)
canopy_smoke_run(${TOOL} --fly 1 --fly-trees 9 --leaves 100 --size 160x90 --outside 5 --height 10 --look-in 30 --map 64 --impostor-cell 8)
canopy_smoke_expect(canopy_forest_vista
    "vista_motion trees=9 frames=1 from=0 to=20 pixels=[0-9]+ change=${num} exact_change=${num} ratio=${num}\n"
    "vista_motion trees=9 frames=1 from=120 to=inf pixels=[0-9]+ change=${num} exact_change=${num} ratio=${num}\n"
    "vista_motion_far_rings trees=9 frames=1 worst_ratio=${num}\n"
    "vista_light trees=9 frames=2 from=0 to=20 pixels=[0-9]+ mae=${num} mean_v=${num} mean_exact=${num}\n"
    "vista_light trees=9 frames=2 from=120 to=inf pixels=[0-9]+ mae=${num} mean_v=${num} mean_exact=${num}\n")
