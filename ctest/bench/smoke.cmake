# bench_light_smoke: runs canopy_bench_light and canopy_lighting_error with tiny configurations
# under validation and checks the FORM of their output lines (never a timing value).
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)

set(num "[0-9]+\\.[0-9]+")
set(paired "${num} \\(${num}-${num}, [1-9][0-9]* pairs\\)")
canopy_smoke_check(canopy_bench_light
  COMMAND ${BENCH} --leaves 300 --sizes 64,128 --reps 2 --warmup 1 --variants
  EXPECT "device: "
         "tree leaves=300 triangles=600 map=64 light_pass_ms=${num} depth_pass_ms=${num} floor_pass_ms=${num} light_pass_vs_depth_pass: ${paired} light_pass_vs_floor: ${paired}\n"
         "tree leaves=300 triangles=600 map=128 light_pass_ms=${num} depth_pass_ms=${num} floor_pass_ms=${num} light_pass_vs_depth_pass: ${paired} light_pass_vs_floor: ${paired}\n"
         "variant leaves=300 map=128 name=rgba16f_min_add ms=${num} vs_depth_pass=${num}\n"
         "fragments leaves=300 map=64 rasterised=[1-9][0-9]* depth_pass_passed=[1-9][0-9]* ratio=${num}\n")
canopy_smoke_check(canopy_bench_light_masks
  COMMAND ${BENCH} --leaves 200 --sizes 64 --reps 1 --warmup 0 --masks
  EXPECT "tree leaves=200 triangles=400 map=64 light_pass_ms=${num} depth_pass_ms=${num} floor_pass_ms=${num} light_pass_vs_depth_pass: ${paired} light_pass_vs_floor: ${paired}\n")
canopy_smoke_check(canopy_bench_light_init_clear
  COMMAND ${BENCH} --leaves 100 --sizes 64 --reps 1 --warmup 0 --init clear
  EXPECT "tree leaves=100 triangles=200 map=64 light_pass_ms=${num} depth_pass_ms=${num} floor_pass_ms=${num} light_pass_vs_depth_pass: ${paired} light_pass_vs_floor: ${paired}\n")
canopy_smoke_check(canopy_bench_light_encodings
  COMMAND ${BENCH} --leaves 200 --sizes 64 --reps 2 --warmup 1 --encodings rgba32f,rgba16f,unorm16,stencil,stencil16 --fit foliage
  EXPECT "tree leaves=200 triangles=400 map=64 light_pass_ms=${num} depth_pass_ms=${num} floor_pass_ms=${num} light_pass_vs_depth_pass: ${paired} light_pass_vs_floor: ${paired}\n"
         "encoding leaves=200 map=64 name=rgba16f light_pass_ms=${num} vs_depth_pass=${num} vs_first=${num}\n"
         "encoding leaves=200 map=64 name=stencil light_pass_ms=${num} vs_depth_pass=${num} vs_first=${num}\n"
         "encoding leaves=200 map=64 name=stencil16 light_pass_ms=${num} vs_depth_pass=${num} vs_first=${num}\n")
canopy_smoke_check(canopy_lighting_error_encodings
  COMMAND ${ERROR_TOOL} --leaves 200 --sizes 64 --points-per-leaf 0 --wood-points 50 --reps 1 --encoding stencil --mixed-transparency
  EXPECT "encoding=stencil fit=foliage transparency=mixed"
         "crown=ball map=64 light_pass_ms=${num} model=stepped ")
canopy_smoke_check(canopy_bench_light_growth
  COMMAND ${BENCH} --growth --leaves 100,1000 --sizes 64 --reps 2 --warmup 1
  EXPECT "growth_time leaves=100 map=64 light_pass_ms=${num}\n"
         "growth_time leaves=1000 map=64 light_pass_ms=${num}\n"
         "growth leaves=100 to=1000 map=64 ratio=${num} ratio_min=${num} ratio_max=${num} ratio_pairs=2\n")
canopy_smoke_check(canopy_lighting_error
  COMMAND ${ERROR_TOOL} --leaves 300 --sizes 64,128 --points-per-leaf 1 --wood-points 200 --reps 1
  EXPECT "samples=600 "
         "map=64 receivers=ground points=4096 shadowed=[0-9]+ visibility_mae=${num} visibility_rms=${num} visibility_p95=${num} exact_mean=${num}\n"
         "map=128 receivers=wood points=200 shadowed=[0-9]+ visibility_mae=${num} visibility_rms=${num} visibility_p95=${num} exact_mean=${num}\n"
         "map=64 light_pass_ms=${num} model=eq4 leaves_mae=${num} leaves_rms=${num} leaves_p95=${num} light_mae=${num} light_rms=${num} light_p95=${num}\n"
         "map=128 light_pass_ms=${num} model=transmittance leaves_mae=${num} leaves_rms=${num} leaves_p95=${num} light_mae=${num} light_rms=${num} light_p95=${num}\n"
         "map=128 light_pass_ms=${num} model=stepped leaves_mae=${num} leaves_rms=${num} leaves_p95=${num} light_mae=${num} light_rms=${num} light_p95=${num}\n"
         "map=64 receiver_set=wood model=stepped points=200 visibility_mae=${num} visibility_rms=${num} visibility_p95=${num}\n"
         "crown=ball ray_exact model=stepped set=leaves light_mae=${num} light_rms=${num} light_p95=${num}\n")
canopy_smoke_check(canopy_lighting_error_crowns
  COMMAND ${ERROR_TOOL} --crowns flat,tall --fit foliage --leaves 200 --sizes 64 --points-per-leaf 0 --wood-points 50 --reps 1
  EXPECT "crown=flat map=64 light_pass_ms=${num} model=stepped "
         "crown=tall map=64 receivers=ground points=4096 "
         "crown=tall ray_exact model=transmittance set=wood light_mae=${num} ")
# Bad input is refused with a message naming the argument.
canopy_smoke_refused(--encodings ${BENCH} --encodings rgb8)
canopy_smoke_refused(--crowns ${ERROR_TOOL} --crowns round)
canopy_smoke_refused(--sizes ${BENCH} --sizes 3)
