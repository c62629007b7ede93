# forest_bench_smoke: canopy_bench_forest with tiny configurations under validation; checks the FORM
# of its output lines (never a timing value) and that bad input is refused by name.
function(run_and_check label)
  cmake_parse_arguments(ARG "" "" "COMMAND;EXPECT" ${ARGN})
  execute_process(COMMAND ${ARG_COMMAND} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}")
  if(out MATCHES "CANOPY_NO_DEVICE")
    message("CANOPY_NO_DEVICE")
    return()
  endif()
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${label} exited with ${rc}\n${err}")
  endif()
  foreach(pattern IN LISTS ARG_EXPECT)
    if(NOT out MATCHES "${pattern}")
      message(FATAL_ERROR "${label}: no output line matches '${pattern}'\n${err}")
    endif()
  endforeach()
endfunction()

set(num "[0-9]+\\.[0-9]+")
run_and_check(canopy_bench_forest
  COMMAND ${BENCH} --instances 4,16 --leaves 100 --map 64 --reps 2 --warmup 1
  EXPECT "device: "
         "forest_time instances=4 map=64 cascades=3 light_pass_ms=${num} record_ms=${num} drawn=[0-9]+/[0-9]+/[0-9]+\n"
         "forest_time instances=16 map=64 cascades=3 light_pass_ms=${num} record_ms=${num} drawn=[0-9]+/[0-9]+/[0-9]+\n"
         "forest_growth instances=4 to=16 ratio=${num}\n"
         "forest_memory instances=16 geometry_bytes=[1-9][0-9]* instance_bytes=[1-9][0-9]* map_bytes=[1-9][0-9]*\n"
         "forest_geometry_bytes_growth instances=4 to=16 ratio=1.000\n")
run_and_check(canopy_bench_forest_crowns
  COMMAND ${BENCH} --crowns --instances 9 --leaves 200 --map 64 --crown-trees 2
  EXPECT "crowns trees=9 points=[1-9][0-9]* map=64 alone_mae=${num} own_mae=${num} forest_mae=${num} forest_vs_own=${num} exact_mean_own=${num} exact_mean_forest=${num} receivers_mae=${num}\n"
         "crowns_depth trees=9 own_leaves_mae=${num} own_leaves_bias=-?${num} forest_leaves_mae=${num} forest_leaves_bias=-?${num} own_p95=${num} forest_p95=${num}\n")
execute_process(COMMAND ${BENCH} --map 3 RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT err MATCHES "--map")
  message(FATAL_ERROR "canopy_bench_forest --map 3 was not refused by name: rc ${rc}, '${err}'")
endif()
