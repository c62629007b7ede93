# bench_frame_smoke: canopy_bench_frame on a tiny configuration, checking the FORM of its output.
execute_process(COMMAND ${BENCH} --sizes 96x64,64x48 --reps 2 --frames 1 --leaves 300 --light-map-size 64
                        --shadow-map-size 64 --variants
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}")
if(out MATCHES "CANOPY_NO_DEVICE")
  return()
endif()
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "canopy_bench_frame exited with ${rc}\n${err}")
endif()
set(num "[0-9]+\\.[0-9]+")
foreach(pattern
    "device: "
    "scene: default tree leaves=300 triangles=[0-9]+ light_map=64 shadow_map=64 reps=2 frames=1\n"
    "size=96x64 config=canopy light_pass_ms=${num} depth_pass_ms=${num} main_pass_ms=${num} frame_ms=${num}\n"
    "size=96x64 config=shadowmap light_pass_ms=${num} depth_pass_ms=${num} main_pass_ms=${num} frame_ms=${num}\n"
    "size=96x64 lit_frame_vs_shadowmap_frame: ${num}\n"
    "size=64x48 lit_frame_vs_shadowmap_frame: ${num}\n"
    "size=64x48 lit_frame_occluder_map_vs_shadowmap_frame: ${num}\n")
  if(NOT out MATCHES "${pattern}")
    message(FATAL_ERROR "canopy_bench_frame: no output line matches '${pattern}'\n${err}")
  endif()
endforeach()
execute_process(COMMAND ${BENCH} --sizes 3x3 RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT err MATCHES "--sizes")
  message(FATAL_ERROR "canopy_bench_frame --sizes 3x3 was not refused by name: rc ${rc}, '${err}'")
endif()
