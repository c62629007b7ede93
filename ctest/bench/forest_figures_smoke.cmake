# forest_figures_smoke: canopy_forest_figures --quick under validation; checks the FORM of its lines
# (never a timing value) and that the geometry bytes did not grow with the instance count.
execute_process(COMMAND ${TOOL} --quick RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}")
if(out MATCHES "CANOPY_NO_DEVICE")
  message("CANOPY_NO_DEVICE")
  return()
endif()
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "canopy_forest_figures exited with ${rc}\n${err}")
endif()
set(num "[0-9]+\\.[0-9]+")
foreach(pattern
    "forest_v_error scene=forest view=ground foliage_pixels=[1-9][0-9]* foliage_mae=${num} receiver_pixels=[1-9][0-9]* receiver_mae=${num} shadowed_receiver_pixels=[0-9]+ shadowed_receiver_mae=${num} near_foliage_pixels=[0-9]+ near_foliage_mae=${num} near_receiver_pixels=[0-9]+ near_receiver_mae=${num} near_shadowed_receiver_mae=${num} non_finite=0\n"
    "forest_v_error scene=tree view=above "
    "forest_v_error_vs_tree view=ground foliage=${num} shadowed_receiver=${num} receiver=${num}\n"
    "forest_memory instances=10 geometry_bytes=[1-9][0-9]* instance_bytes=[1-9][0-9]* map_bytes=[1-9][0-9]*\n"
    "forest_geometry_bytes_growth_100x_instances: 1.000\n"
    "forest_frame config=canopy trees=25 "
    "forest_frame config=shadowmap_pcf "
    "forest_frame_vs_cascaded_shadowmap_frame: ${num}\n")
  if(NOT out MATCHES "${pattern}")
    message(FATAL_ERROR "no output line matches '${pattern}'\n${err}")
  endif()
endforeach()
