# forest_bench_smoke: canopy_bench_forest with tiny configurations under validation; checks the FORM
# of its output lines (never a timing value) and that bad input is refused by name.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)

set(num "[0-9]+\\.[0-9]+")
canopy_smoke_check(canopy_bench_forest
  COMMAND ${BENCH} --instances 4,16,64 --leaves 100 --map 64 --reps 2 --warmup 1
  EXPECT "device: "
         "forest_time instances=4 map=64 cascades=3 light_pass_ms=${num} record_ms=${num} drawn=[0-9]+/[0-9]+/[0-9]+\n"
         "forest_time instances=16 map=64 cascades=3 light_pass_ms=${num} record_ms=${num} drawn=[0-9]+/[0-9]+/[0-9]+\n"
         "forest_growth instances=4 to=16 ratio=${num} ratio_min=${num} ratio_max=${num} ratio_pairs=2\n"
         "forest_growth_span instances=4 to=64 ratio=${num} ratio_min=${num} ratio_max=${num} ratio_pairs=2\n"
         "forest_memory instances=16 geometry_bytes=[1-9][0-9]* instance_bytes=[1-9][0-9]* map_bytes=[1-9][0-9]*\n"
         "forest_geometry_bytes_growth instances=4 to=64 ratio=1.000\n")
canopy_smoke_check(canopy_bench_forest_crowns
  COMMAND ${BENCH} --crowns --instances 9 --leaves 200 --map 64 --crown-trees 2
  EXPECT "crowns trees=9 points=[1-9][0-9]* map=64 alone_mae=${num} own_mae=${num} forest_mae=${num} forest_vs_own=${num} exact_mean_own=${num} exact_mean_forest=${num} receivers_mae=${num}\n"
         "crowns_depth trees=9 own_leaves_mae=${num} own_leaves_bias=-?${num} forest_leaves_mae=${num} forest_leaves_bias=-?${num} own_p95=${num} forest_p95=${num}\n")
canopy_smoke_refused(--map ${BENCH} --map 3)
