# bake_smoke: canopy_bake_error with a tiny configuration; checks the form of its lines only.
execute_process(COMMAND ${TOOL} --leaves 200 --sizes 32,64 --supersample-at 32 --reference 256 --reps 1
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}")
if(out MATCHES "CANOPY_NO_DEVICE")
  message("CANOPY_NO_DEVICE")
  return()
endif()
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "canopy_bake_error exited with ${rc}\n${err}")
endif()
set(num "[0-9]+\\.[0-9]+")
foreach(pattern
    "reference leaves=200 face=256 "
    "bake N=32 s=1 face=32 area_l1=${num} ambient_l1=${num} raster_ms=${num} count_ms=${num} copy_ms=${num} count_vs_copy=${num} wall_ms=${num}\n"
    "bake N=32 s=2 face=64 "
    "bake N=64 s=1 face=64 "
    "normalisation paper mean=${num} p10=${num} p50=${num} p90=${num}\n"
    "bake_count_vs_copy: ${num}\n")
  if(NOT out MATCHES "${pattern}")
    message(FATAL_ERROR "canopy_bake_error: no output line matches '${pattern}'\n${err}")
  endif()
endforeach()
execute_process(COMMAND ${TOOL} --sizes 3 RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT err MATCHES "--sizes")
  message(FATAL_ERROR "canopy_bake_error --sizes 3 was not refused by name: rc ${rc}, '${err}'")
endif()
