# lights_figures_smoke: canopy_lights_figures --quick under validation (1 and 4 lights in the frame
# part); checks the FORM of its lines (never a timing value) and that every light's V is close to the
# exact ray cast: a constant V (an empty or unread map gives 1, a map that shadows everything 0) has a
# foliage MAE of 1 - mean_exact or mean_exact, so the MAE must stay below 0.6 of the smaller of the two
# (measured at most 0.43, the forest's spot) and below 0.2, with no NaN or Inf in the frame.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)
canopy_smoke_run(${TOOL} --quick --counts 1,4)
set(v_line "foliage_pixels=([1-9][0-9]*) foliage_mae=(${num}) foliage_mean_exact=(${num}) receiver_pixels=[0-9]+ receiver_mae=(${num}) shadowed_receiver_pixels=[0-9]+ shadowed_receiver_mae=${num} non_finite=0\n")
foreach(scene tree forest)
  foreach(light directional spot_below point_inside point_outside)
    if(NOT out MATCHES "lights_v_error scene=${scene} light=${light} ${v_line}")
      message(FATAL_ERROR "no V line for ${scene} / ${light} of the form: lights_v_error scene=${scene} light=${light} ${v_line}")
    endif()
    set(mae ${CMAKE_MATCH_2})
    set(mean ${CMAKE_MATCH_3})
    set(receiver_mae ${CMAKE_MATCH_4})
    # bound = 0.6 x min(mean, 1 - mean), in thousandths (CMake's math is integer only)
    string(REGEX REPLACE "^0\\.([0-9][0-9][0-9]).*" "\\1" mean_k "${mean}")
    string(REGEX REPLACE "^0\\.([0-9][0-9][0-9]).*" "\\1" mae_k "${mae}")
    string(REGEX REPLACE "^0\\.([0-9][0-9][0-9]).*" "\\1" receiver_k "${receiver_mae}")
    if(NOT mean MATCHES "^0\\." OR NOT mae MATCHES "^0\\." OR NOT receiver_mae MATCHES "^0\\.")
      message(FATAL_ERROR "${scene} / ${light}: V error ${mae} or mean exact ${mean} or receiver error ${receiver_mae} not below 1")
    endif()
    math(EXPR mean_k "1${mean_k} - 1000")
    math(EXPR mae_k "1${mae_k} - 1000")
    math(EXPR receiver_k "1${receiver_k} - 1000")
    math(EXPR other_k "1000 - ${mean_k}")
    if(other_k LESS mean_k)
      set(mean_k ${other_k})
    endif()
    math(EXPR bound_k "${mean_k} * 6 / 10")
    if(bound_k LESS 20)
      message(FATAL_ERROR "${scene} / ${light}: the exact V is nearly constant (mean ${mean}): the case measures nothing")
    endif()
    if(NOT mae_k LESS bound_k OR NOT mae_k LESS 200)
      message(FATAL_ERROR "${scene} / ${light}: foliage MAE ${mae} not below 0.6 x min(mean, 1 - mean) = 0.${bound_k} and 0.2: a broken light pass")
    endif()
    if(NOT receiver_k LESS 300)
      message(FATAL_ERROR "${scene} / ${light}: receiver MAE ${receiver_mae} not below 0.3")
    endif()
  endforeach()
endforeach()
canopy_smoke_expect(canopy_lights_figures
    "lights_view scene=forest crown_centre="
    "light_cost type=directional leaves=500 map=256 layers=1 masks=none light_pass_ms=${num} depth_pass_ms=${num} light_pass_vs_depth_pass=${num}\n"
    "light_cost type=spot leaves=500 map=256 layers=1 masks=none light_pass_ms=${num} depth_pass_ms=${num} light_pass_vs_depth_pass=${num}\n"
    "light_cost type=point leaves=500 map=256 layers=6 masks=none light_pass_ms=${num} depth_pass_ms=${num} light_pass_vs_depth_pass=${num}\n"
    "\nspot_pass_vs_spot_shadow_map: ${paired}\n"
    "\npoint_pass_vs_cube_shadow_map: ${paired}\n"
    "lights_frame lights=1 kinds=d size=160x90 map=128 light_pass_ms=${num} main_pass_ms=${num} frame_ms=${num} frame_vs_one_light=1.000\n"
    "lights_frame lights=4 kinds=d\\+s\\+p\\+s size=160x90 map=128 light_pass_ms=${num} main_pass_ms=${num} frame_ms=${num} frame_vs_one_light=${num}\n")

# The alpha-tested comparison (synthetic masks on every leaf, both passes alpha-test), the cost part alone.
canopy_smoke_run(${TOOL} --quick --only cost --masks)
canopy_smoke_expect(canopy_lights_figures_masks
    "light_cost type=point leaves=500 map=256 layers=6 masks=synthetic light_pass_ms=${num} depth_pass_ms=${num} light_pass_vs_depth_pass=${num}\n")

# Bad input is refused by name.
canopy_smoke_refused(--counts ${TOOL} --counts 2,4)
canopy_smoke_refused(--counts ${TOOL} --counts 1,9)
canopy_smoke_refused(--only ${TOOL} --only everything)
