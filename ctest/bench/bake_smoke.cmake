# bake_smoke: canopy_bake_error with a tiny configuration; checks the form of its lines only.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)
canopy_smoke_run(${TOOL} --leaves 200 --sizes 32,64 --supersample-at 32 --reference 256 --reps 1)
canopy_smoke_expect(canopy_bake_error
    "reference leaves=200 face=256 "
    "bake N=32 s=1 face=32 area_l1=${num} ambient_l1=${num} raster_ms=${num} count_ms=${num} copy_ms=${num} count_vs_copy=${num} count_vs_copy_min=${num} count_vs_copy_max=${num} count_vs_copy_pairs=[1-9][0-9]* wall_ms=${num}\n"
    "bake N=32 s=2 face=64 "
    "bake N=64 s=1 face=64 "
    "normalisation paper mean=${num} p10=${num} p50=${num} p90=${num}\n"
    "bake_count_vs_copy: ${num} \\(${num}-${num}, [1-9][0-9]* pairs\\)\n")
canopy_smoke_refused(--sizes ${TOOL} --sizes 3)
# --growth: the paired decades (one bake per leaf count, all timed in every repetition).
canopy_smoke_run(${TOOL} --growth 100,1000 --sizes 32 --reps 2)
canopy_smoke_expect(canopy_bake_error
    "growth_bake leaves=100 face=32 gpu_ms=${num} wall_ms=${num} bytes=[0-9]+\n"
    "growth_bake leaves=1000 face=32 gpu_ms=${num} wall_ms=${num} bytes=[0-9]+\n"
    "growth leaves=100 to=1000 face=32 ratio=${num} ratio_min=${num} ratio_max=${num} ratio_pairs=2\n")
canopy_smoke_refused(--growth ${TOOL} --growth 100)
