# bench_frame_smoke: canopy_bench_frame on a tiny configuration, checking the FORM of its output.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)
canopy_smoke_run(${BENCH} --sizes 96x64,64x48 --reps 2 --frames 1 --leaves 300 --light-map-size 64
                        --shadow-map-size 64 --variants)
canopy_smoke_expect(canopy_bench_frame
    "device: "
    "scene: default tree leaves=300 triangles=[0-9]+ light_map=64 shadow_map=64 reps=2 frames=1\n"
    "size=96x64 config=canopy light_pass_ms=${num} depth_pass_ms=${num} main_pass_ms=${num} frame_ms=${num}\n"
    "size=96x64 config=shadowmap light_pass_ms=${num} depth_pass_ms=${num} main_pass_ms=${num} frame_ms=${num}\n"
    "size=96x64 lit_frame_vs_shadowmap_frame: ${paired} shading_lookup_vs_shadow_lookup: ${paired}\n"
    "size=64x48 lit_frame_vs_shadowmap_frame: ${paired} shading_lookup_vs_shadow_lookup: ${paired}\n"
    "size=64x48 lit_frame_occluder_map_vs_shadowmap_frame: ${paired}\n")
# --growth: every leaf count in each repetition, the decades paired.
canopy_smoke_run(${BENCH} --growth 200,400 --sizes 64x48 --reps 2 --frames 1 --light-map-size 64 --shadow-map-size 64)
canopy_smoke_expect(canopy_bench_frame_growth
    "growth_frame leaves=200 size=64x48 frame_ms=${num} main_pass_ms=${num}\n"
    "growth_frame leaves=400 size=64x48 frame_ms=${num} main_pass_ms=${num}\n"
    "growth leaves=200 to=400 size=64x48 ratio=${num} ratio_min=${num} ratio_max=${num} ratio_pairs=2\n")
canopy_smoke_refused(--growth ${BENCH} --growth 1000)
canopy_smoke_refused(--sizes ${BENCH} --sizes 3x3)
