# lod_bench_smoke: canopy_bench_lod with tiny configurations under validation; checks the FORM of its
# output lines (never a timing value) and that bad LOD thresholds are refused by name.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)
function(run_and_check label)
  cmake_parse_arguments(ARG "" "" "COMMAND;EXPECT" ${ARGN})
  canopy_smoke_run(${ARG_COMMAND})  # returns from here when no device exists
  foreach(pattern IN LISTS ARG_EXPECT)
    if(NOT out MATCHES "${pattern}")
      message(FATAL_ERROR "${label}: no output line matches '${pattern}'\n${err}")
    endif()
  endforeach()
endfunction()

set(num "[0-9]+\\.[0-9]+")
run_and_check(canopy_bench_lod
  COMMAND ${BENCH} --instances 40 --leaves 200 --map 64 --reps 2 --warmup 1 --spacing 8 --size 320x180
  EXPECT "device: "
         "lod_time instances=40 map=64 cascades=3 off_ms=${num} on_ms=${num} speedup=${num}\n"
         "lod_main_time size=320x180 drawn=[1-9][0-9]* off_ms=${num} on_ms=${num} speedup=${num}\n"
         "lod_frame_time off_ms=${num} on_ms=${num} speedup=${num}\n"
         "lod_forest_speedup: ${num} \\(${num}-${num}, 2 pairs\\)\n"
         "lod_leaves cascade=2 off=[0-9]+ on=[0-9]+ ratio=${num}\n"
         "lod_shading_leaves off=[0-9]+ on=[0-9]+ ratio=${num}\n")
# The pictures through the sample renderer: one tree at 10, 30 and 100 m, LOD off and on, both covering
# pixels, and the files written.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
run_and_check(canopy_bench_lod_images
  COMMAND ${BENCH} --images ${WORK_DIR} --leaves 200 --map 64 --size 160x90
  EXPECT "lod_image distance=10 leaves=[0-9]+ growth=${num} leaf_px=${num} covered_off=[1-9][0-9]* covered_on=[1-9][0-9]* "
         "lod_image distance=100 ")
foreach(png lod_10m_off lod_10m_on lod_100m_diff)
  if(NOT EXISTS ${WORK_DIR}/${png}.png)
    message(FATAL_ERROR "canopy_bench_lod --images wrote no ${png}.png")
  endif()
endforeach()
run_and_check(canopy_bench_lod_errors
  COMMAND ${BENCH} --errors --instances 40 --leaves 200 --map 64 --spacing 8 --bin-trees 1
  EXPECT "lod_error bin=10-30 trees=1 points_off=[0-9]+ points_on=[0-9]+ off_mae=${num} on_mae=${num} delta=-?${num} leaves_on=[0-9]+\n")
foreach(bad "--lod-lowest-px;9" "--lod-full-px;nan")
  execute_process(COMMAND ${BENCH} ${bad} RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  if(rc EQUAL 0 OR NOT err MATCHES "Pixels|--lod")
    message(FATAL_ERROR "canopy_bench_lod ${bad} was not refused by name: rc ${rc}, '${err}'")
  endif()
endforeach()
