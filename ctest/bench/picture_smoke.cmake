# picture_smoke: canopy_picture tiny (a small tree, 48x36, 4 samples per pixel), under validation;
# checks the FORM of its lines, that the lit open ground agrees with the path tracer (the units of
# the sun and the sky: Lambert C * colour * cos + C * ambient, the one place where Canopy, the
# baseline and the truth must agree), that --exr writes its file, and that bad options are refused by
# name; FLIP per class; a small run of the Quaternius tree (textures, COLOR_0). Never a timing.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)
file(MAKE_DIRECTORY "${WORK_DIR}")
file(REMOVE "${WORK_DIR}/picture.exr")
canopy_smoke_run(${TOOL} --width 48 --height 36 --leaves 300 --spp 4 --splits --bake-resolution 64 --exr ${WORK_DIR}/picture.exr --flip
                 --peers shadow_map_pcf,hashed_shadow_map_temporal --peer-map-size 256)
if(NOT EXISTS "${WORK_DIR}/picture.exr")
  message(FATAL_ERROR "--exr ${WORK_DIR}/picture.exr was not written")
endif()
canopy_smoke_expect(canopy_picture
    "picture scene=default leaves=300 image=48x36 spp=4 depth=12 matched=[0-9]+ pixels=[0-9]+ reference_s=${num} textured=0 coloured=0\n"
    "picture_frame shading=canopy terms=complete gpu_ms=${num}\n"
    "picture_noise class=foliage pixels=[0-9]+ reference_noise=${num} mean_reference=${num}\n"
    "picture_single_scatter class=foliage sun_after_one_event=${num}\n")
foreach(shading canopy baseline)
  foreach(terms complete ambient direct)
    foreach(cls foliage foliage_dark wood ground_under_crown ground_shadowed open_ground)
      canopy_smoke_expect(canopy_picture
          "picture_error shading=${shading} terms=${terms} class=${cls} pixels=[0-9]+ rel_mae=${num} mean_ratio=${num}\n")
    endforeach()
  endforeach()
endforeach()
# --splits: where Canopy's complete error comes from (its sky part, its sun part, V made exact).
foreach(cls foliage foliage_dark wood ground_under_crown ground_shadowed open_ground)
  canopy_smoke_expect(canopy_picture
      "picture_budget class=${cls} sky_part=${num} sun_part=${num} exact_first_scatter=${num} foliage_mae_part=${num}\n")
endforeach()
# FLIP per class (ctest/flip/picture_flip.py in the venv scripts/install-deps makes), the reference's own too.
foreach(shading canopy baseline)
  foreach(terms complete ambient direct)
    canopy_smoke_expect(canopy_picture "picture_flip shading=${shading} terms=${terms} class=foliage pixels=[1-9][0-9]* mean_flip=${num}\n")
  endforeach()
endforeach()
# --peers: each peer's V in the baseline's shading, the ray cast's V too (exact_v).
canopy_smoke_expect(canopy_picture
    "picture_peer_check composed=baseline_v pixels=[1-9][0-9]* max_abs=${num} rel_mae=${num}\n"
    "picture_peers map=256 points=[1-9][0-9]* occluder_map_ms=${num} leaf=physical\n"
    "picture_peer_frame shading=peer_shadow_map_pcf light_pass_ms=${num} lookup_ms=${num} frame_ms=${num}\n"
    "picture_peer_frame shading=peer_hashed_shadow_map_temporal light_pass_ms=${num} lookup_ms=${num} frame_ms=${num}\n"
    "picture_peer_shift shading=exact_v class=foliage pixels=[1-9][0-9]* rel_diff_to_baseline=${num}\n")
foreach(shading peer_shadow_map_pcf peer_hashed_shadow_map_temporal exact_v)
  foreach(terms complete direct)
    canopy_smoke_expect(canopy_picture
        "picture_error shading=${shading} terms=${terms} class=ground_shadowed pixels=[0-9]+ rel_mae=${num} mean_ratio=${num}\n"
        "picture_flip shading=${shading} terms=${terms} class=foliage pixels=[1-9][0-9]* mean_flip=${num}\n")
  endforeach()
endforeach()
# The composition with the baseline's own V is the baseline's picture (float rounding).
string(REGEX MATCH "picture_peer_check [^\n]* rel_mae=(${num})" m "${out}")
if(NOT m OR CMAKE_MATCH_1 GREATER 0.0001)
  message(FATAL_ERROR "the baseline's own V composed is not its picture: ${m}")
endif()
canopy_smoke_refused(--peers ${TOOL} --peers shadow_map_pcf,oak)
canopy_smoke_expect(canopy_picture "picture_flip shading=reference_halves terms=complete class=open_ground pixels=[1-9][0-9]* mean_flip=${num}\n")
# Open ground, complete: within 5 % in the mean (measured 1.013 Canopy, 1.004 baseline at 4 samples).
foreach(shading canopy baseline)
  string(REGEX MATCH "shading=${shading} terms=complete class=open_ground pixels=([0-9]+) rel_mae=${num} mean_ratio=(${num})" m "${out}")
  if(CMAKE_MATCH_1 LESS 300 OR CMAKE_MATCH_2 LESS 0.95 OR CMAKE_MATCH_2 GREATER 1.05)
    message(FATAL_ERROR "${shading}'s open ground does not agree with the path tracer: ${m}")
  endif()
endforeach()
# A textured, vertex-coloured tree (ctest/data): the reference takes its textures and COLOR_0.
canopy_smoke_check(canopy_picture COMMAND ${TOOL} --scene quaternius --width 32 --height 24 --spp 2 --bake-resolution 32
    EXPECT "picture scene=quaternius leaves=[1-9][0-9]* image=32x24 spp=2 depth=12 matched=[1-9][0-9]* pixels=[0-9]+ reference_s=${num} textured=[1-9][0-9]* coloured=[1-9][0-9]*\n"
           "picture_error shading=baseline terms=complete class=foliage pixels=[1-9][0-9]* rel_mae=${num} mean_ratio=${num}\n")
canopy_smoke_refused(--spp ${TOOL} --spp 3)
canopy_smoke_refused(--scene ${TOOL} --scene oak)
canopy_smoke_refused(--flip-dir ${TOOL} --flip-dir ${WORK_DIR}/no-such-folder)
execute_process(COMMAND ${CMAKE_COMMAND} -E env CANOPY_FLIP_PYTHON=${WORK_DIR}/no-python ${TOOL} --flip
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT err MATCHES "--flip: no Python at .*no-python")
  message(FATAL_ERROR "canopy_picture --flip without its Python was not refused by name: rc ${rc}, '${err}'")
endif()
canopy_smoke_refused(--width ${TOOL} --width 2)
canopy_smoke_refused(--bogus ${TOOL} --bogus)
canopy_smoke_refused(no-such-folder ${TOOL} --exr ${WORK_DIR}/no-such-folder/picture.exr)
