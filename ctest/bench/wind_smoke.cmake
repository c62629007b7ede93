# wind_bench_smoke: canopy_bench_wind tiny under validation; checks the FORM of its output lines
# (never a value) and that bad input is refused by name.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)
canopy_smoke_run(${BENCH} --leaves 150 --map 64 --reps 2 --frames 2 --bake-n 32 --rebake 16,32 --size 64x48)
canopy_smoke_expect(canopy_bench_wind
    "device: "
    "wind kind=light_pass leaves=150 map=64 reps=2 rest_ms=${num} wind_ms=${num} ratio=${num} same_fit=1\n"
    "light_pass_wind_vs_rest: ${paired}\n"
    "wind kind=v_error pose=rest time=0.000 class=foliage pixels=[0-9]+ mae=${num}"
    "wind kind=v_error pose=posed time=0.700 class=receiver pixels=[0-9]+ mae=${num}"
    "wind kind=v_summary strength=1 map=64 size=64x48 rest_mae=${num} posed_mae=${num} ratio=${num}\n"
    "wind_posed_v_error_vs_rest: ${num}\n"
    "wind kind=bake_error source=rest_pose n=32 frames=2 mean=${num} p95=${num}\n"
    "wind kind=bake_error source=rebake n=16 frames=2 mean=${num} p95=${num} raster_ms=${num} count_ms=${num} eq3_ms=${num} wall_ms=${num}\n"
    "wind kind=rebake_work n=32 triangles=[1-9][0-9]* views=6 texels=6144 raster_ms=${num} count_ms=${num}\n")
canopy_smoke_refused(--bogus ${BENCH} --bogus 1)
