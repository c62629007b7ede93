# peers_smoke: canopy_peers on a small configuration under validation. Checks the form of every
# line, that each method's light error against the exact ray cast stays within a loose bound (a
# method whose maps or lookup were broken, e.g. all lit or all dark, lands far above it: the foliage
# points' exact mean transmittance is ~0.23), and that bad input is refused by name.
include(${CMAKE_CURRENT_LIST_DIR}/../smoke_run.cmake)
canopy_smoke_run(${PEERS} --sizes 64,128 --reps 1 --warmup 0 --points-per-leaf 1 --wood-points 200 --shade-lookups 4096
                 --flicker-frames 3)
canopy_smoke_expect(canopy_peers
  "peers_scene scene=default leaves=4000 triangles=8000 wood_triangles=[1-9][0-9]* masks=0 foliage_points=8000 receiver_points=4296 "
  "peers_wood scene=default map=128 occluder_map_ms=${num} floor_foliage_mae=${num} floor_receiver_mae=${num}\n")
# Loose error bounds per method at map 128 (measured: 0.06-0.13 foliage, 0.03-0.07 receivers; the
# moment shadow maps 0.17 foliage, whose lower bound leaks light inside dense crowns; Eq. 4 is not a
# transmittance and only gets an upper bound of its own).
foreach(entry canopy_stepped:0.2:0.1 canopy_transmittance:0.2:0.1 canopy_eq4:1.0:0.2 shadow_map_pcf:0.2:0.12 opacity_shadow_maps_8:0.2:0.1
              opacity_shadow_maps_16:0.2:0.1 deep_opacity_maps_3:0.2:0.1 fourier_opacity_maps_7:0.2:0.1
              moment_shadow_maps_4:0.25:0.1 moment_shadow_maps_4_interp:0.25:0.1 hashed_shadow_map:0.2:0.12 hashed_shadow_map_temporal:0.2:0.12)
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 method)
  list(GET parts 1 foliage_bound)
  list(GET parts 2 receiver_bound)
  foreach(map 64 128)
    if(NOT out MATCHES "peer scene=default map=${map} method=${method} passes=[0-9]+ targets=[0-9]+ bytes_per_texel=[0-9]+ light_pass_ms=${num} shading_ms=${num} foliage_mae=${num} foliage_rms=${num} foliage_p95=${num} receiver_mae=${num} receiver_rms=${num} receiver_p95=${num} flicker=${num} exact_flicker=${num}\n")
      message(FATAL_ERROR "canopy_peers: no row of the expected form for ${method} at map ${map}")
    endif()
  endforeach()
  string(REGEX MATCH "map=128 method=${method} [^\n]* foliage_mae=(${num}) [^\n]* receiver_mae=(${num})" row "${out}")
  if(CMAKE_MATCH_1 GREATER ${foliage_bound} OR CMAKE_MATCH_2 GREATER ${receiver_bound})
    message(FATAL_ERROR "canopy_peers: ${method} at map 128: foliage MAE ${CMAKE_MATCH_1} (bound ${foliage_bound}), "
                        "receiver MAE ${CMAKE_MATCH_2} (bound ${receiver_bound}) against the exact ray cast")
  endif()
endforeach()
if(out MATCHES "nan|NaN|inf")
  message(FATAL_ERROR "canopy_peers printed NaN/inf")
endif()

# Bad input is refused, naming the problem.
foreach(case "--methods;no_such_method@unknown method 'no_such_method'"
             "--methods;shadow_map_pcf@no Canopy method selected"
             "--scene;/no/such/tree.gltf@/no/such/tree.gltf: no such file"
             "--sizes;3@--sizes: 3 is outside"
             "--moment-overestimation;1.5@--moment-overestimation: '1.5' is not a number in 0..1")
  string(REPLACE "@" ";" parts "${case}")
  list(GET parts 0 flag)
  list(GET parts 1 value)
  list(GET parts 2 expect)
  execute_process(COMMAND ${PEERS} --sizes 64 --reps 1 --flicker-frames 0 --shade-lookups 64 ${flag} ${value}
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(rc EQUAL 0 OR NOT err MATCHES "${expect}")
    message(FATAL_ERROR "canopy_peers ${flag} ${value} was not refused by name: rc ${rc}, '${err}'")
  endif()
endforeach()
