# light_flicker_smoke: canopy_light_flicker tiny, under validation; checks the FORM of its lines and
# that the exact transmittance itself changes under the turning light (else the ratio means nothing),
# never a timing.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)
canopy_smoke_run(${TOOL} --leaves 300 --width 64 --height 48 --frames 3 --light-map-size 128 --step 1)
canopy_smoke_expect(canopy_light_flicker
    "flicker lighting=canopy model=[a-z]+ view=default frames=3 step_deg=1 map=128 pixels=[0-9]+ v_flicker=${num} exact_flicker=${num} foliage_flicker_vs_exact=${num} lookup=nearest temporal=off warm_up=0 orbit_deg=0\n"
    "acne lighting=canopy model=[a-z]+ view=default lit_pixels=[0-9]+ dark_pixels=[0-9]+ acne_fraction=${num}\n"
    "self_shadow lighting=canopy model=[a-z]+ view=default shadowed_pixels=[0-9]+ mean_exact=${num} mean_v=${num} mae=${num}\n"
    "foliage lighting=canopy model=[a-z]+ view=default pixels=[0-9]+ mae=${num}\n"
    "picture lighting=canopy model=[a-z]+ view=default mean_abs_255=${num} jumps_over_32_pct=${num}\n")
string(REGEX MATCH "exact_flicker=(${num})" m "${out}")
if(NOT CMAKE_MATCH_1 GREATER 0)
  message(FATAL_ERROR "the exact transmittance did not change under the turning light: ${m}")
endif()
# The smooth lookup (scene_main.frag kLightFilter 2) must shimmer less than the nearest texel with
# no more acne (its acne rule): measured 0.052 vs 0.078, acne equal, on this tiny scene.
string(REGEX MATCH "v_flicker=(${num})" m "${out}")
set(nearest_flicker ${CMAKE_MATCH_1})
string(REGEX MATCH "acne_fraction=(${num})" m "${out}")
set(nearest_acne ${CMAKE_MATCH_1})
execute_process(COMMAND ${TOOL} --leaves 300 --width 64 --height 48 --frames 3 --light-map-size 128 --step 1 --lookup smooth
                RESULT_VARIABLE rc OUTPUT_VARIABLE smooth ERROR_VARIABLE err)
message("${smooth}")
string(REGEX MATCH "v_flicker=(${num})[^\n]* lookup=smooth" m "${smooth}")
if(NOT rc EQUAL 0 OR NOT m OR NOT CMAKE_MATCH_1 LESS nearest_flicker)
  message(FATAL_ERROR "the smooth lookup did not shimmer less than the nearest (${nearest_flicker}): ${m} ${err}")
endif()
string(REGEX MATCH "acne_fraction=(${num})" m "${smooth}")
if(CMAKE_MATCH_1 GREATER nearest_acne)
  message(FATAL_ERROR "the smooth lookup has more acne than the nearest (${nearest_acne}): ${m}")
endif()
# --frames 1: no frame pair.
canopy_smoke_refused(--frames ${TOOL} --frames 1)
