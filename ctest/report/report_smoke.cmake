# report_smoke: `canopy report --quick -o OUT` (the runner runs the tools from the build's tools folder, its default),
# then checks the form of its output: exit 0, report.md with its sections, the plots (when gnuplot
# exists), every goal's headline line `name: <number>` with a PASS/MISS verdict, the peers' findings.
# Then bad input: a missing tools folder (--tools-dir), a folder missing one tool, and an -o that is a file.
file(REMOVE_RECURSE "${OUT}")
include(${CMAKE_CURRENT_LIST_DIR}/../bench/smoke_run.cmake)
canopy_smoke_run(${RUNNER} report --quick -o ${OUT})
# Timing headlines: the median of the paired repetitions with its spread; the verdict NOISE when the
# spread straddles the goal. Correctness headlines (and the figures no paired run gives yet): one value.
set(verdict "(PASS|MISS|NOISE)")
# The runner's output must match `regex`, else the test fails with `what` (and the tool's stderr).
function(expect_out regex what)
  if(NOT out MATCHES "${regex}")
    message(FATAL_ERROR "canopy report: ${what}\n${err}")
  endif()
endfunction()
# A headline with a ceiling goal: its line `name: VALUE` and its verdict line `VERDICT name
# VERDICT_VALUE (goal <= G on lavapipe)`; each missing one fails with its message (and the tool's stderr).
function(expect_ceiling_headline name value verdict_value line_message verdict_message)
  expect_out("(^|\n)${name}: ${value}\n" "${line_message}")
  expect_out("\n${verdict} ${name} ${verdict_value} \\(goal <= [0-9]+(\\.[0-9]+)? on lavapipe\\)\n" "${verdict_message}")
endfunction()
foreach(name light_pass_vs_depth_pass light_pass_vs_floor lit_frame_vs_shadowmap_frame shading_lookup_vs_shadow_lookup
             light_pass_growth_10x_leaves frame_time_growth_10x_leaves forest_frame_vs_cascaded_shadowmap_frame
             forest_light_pass_growth_100x_instances light_pass_wind_vs_rest forest_vista_frame_growth_10x_trees)
  expect_ceiling_headline(${name} "${paired}" "${paired}"
    "no paired headline line '${name}: <median> (<min>-<max>, <n> pairs)'"
    "no PASS/MISS/NOISE line with the spread for '${name}'")
endforeach()
# bake_count_vs_copy: its spread once canopy_bake_error prints one.
foreach(name bake_count_vs_copy bake_time_growth_10x_leaves forest_v_error_foliage_vs_tree_near
             forest_v_error_receiver_vs_tree_near forest_geometry_bytes_growth_100x_instances wind_posed_v_error_vs_rest foliage_flicker_vs_exact
             foliage_acne_lit_pixels_percent)
  expect_ceiling_headline(${name} "${num}( \\(${num}-${num}, [0-9]+ pairs\\))?" "${num}( \\([^)]*\\))?"
    "no numeric headline line '${name}: <number>'" "no PASS/MISS line for '${name}'")
endforeach()
# Level of detail: the speedup's goal is a floor, the error growth's a ceiling.
foreach(name lod_forest_speedup lod_vista_speedup)
  if(NOT out MATCHES "\n${name}: ${paired}\n" OR NOT out MATCHES "\n${verdict} ${name} ${paired} \\(goal >= ${num} on lavapipe\\)\n")
    message(FATAL_ERROR "canopy report: no headline and PASS/MISS/NOISE line for '${name}'\n${err}")
  endif()
endforeach()
if(NOT out MATCHES "\nlod_error_growth_beyond_30m: -?${num}\n" OR NOT out MATCHES "\n(PASS|MISS) lod_error_growth_beyond_30m -?${num} \\(goal <= ${num} on lavapipe\\)\n")
  message(FATAL_ERROR "canopy report: no headline and PASS/MISS line for 'lod_error_growth_beyond_30m'\n${err}")
endif()
# The lights' costs per type: findings without a goal, paired numbers.
foreach(name spot_pass_vs_spot_shadow_map point_pass_vs_cube_shadow_map)
  expect_out("(^|\n)${name}: ${paired}\n" "no numeric finding line '${name}: <number> (<min>-<max>, <n> pairs)'")
endforeach()
# The machine's load before and after the run.
expect_out("(^|\n)load: before [0-9.]+ [0-9.]+ [0-9.]+, after [0-9.]+ [0-9.]+ [0-9.]+\n"
           "no 'load: before L1 L5 L15, after L1 L5 L15' line")
# The peers' findings (no goal): the dominating methods (or none) and the best error per ms.
expect_out("(^|\n)peer_pareto_dominated_by: (none|[a-z0-9_]+(,[a-z0-9_]+)*)\n" "no 'peer_pareto_dominated_by: none|METHOD,...' line")
if(NOT out MATCHES "(^|\n)peer_best_error_per_ms: [a-z0-9_]+\n" OR out MATCHES "peer_best_error_per_ms: n/a")
  message(FATAL_ERROR "canopy report: no 'peer_best_error_per_ms: METHOD' line\n${err}")
endif()
if(NOT out MATCHES "(^|\n)device: [^\n]+\n")
  message(FATAL_ERROR "canopy report: no 'device:' line")
endif()
if(out MATCHES "nan|NaN|inf")
  message(FATAL_ERROR "canopy report: NaN/inf in the headline output")
endif()

if(NOT EXISTS "${OUT}/report.md")
  message(FATAL_ERROR "canopy report: ${OUT}/report.md was not written")
endif()
file(READ "${OUT}/report.md" md)
foreach(section "# Canopy measurement report" "## Machine" "## Headlines" "## Bake: error against run time"
                "## Light map: self-shadow error" "## Light pass against a depth-only shadow pass"
                "## Whole frame" "## Growth with the leaf count" "## Cube and map size"
                "## Forests: instances, cascades, V against the ray cast" "## Against its peers"
                "### default tree" "### birch" "## Foliage in the wind" "## Level of detail" "## Lights: sun, spot and point" "## The picture against a path tracer" "### picture: default" "## Commands run")
  string(FIND "${md}" "${section}" at)
  if(at LESS 0)
    message(FATAL_ERROR "canopy report: report.md has no section '${section}'")
  endif()
endforeach()
if(md MATCHES "\\| (nan|NaN|inf) ")
  message(FATAL_ERROR "canopy report: report.md prints NaN/inf")
endif()
# Table rows with numbers: at least one bake row, one light-error row per model (and the stepped receivers),
# growth rows for 1k and 10k, Canopy's peers rows.
# (table cells are printed with 3 significant digits: 123 has no decimal point)
set(cell "[0-9]+(\\.[0-9]+)?")
foreach(pattern "\n\\| 64 \\| 1 \\| 64 \\| ${cell} \\| ${cell} \\|" "\\| Eq. 4 \\(paper\\) \\| ${cell} \\|"
                "\\| transmittance \\| ${cell} \\|" "\\| stepped \\(default\\) \\| ${cell} \\|"
                "\\| ground \\| stepped \\| ${cell} \\|" "\n\\| 1k \\| ${cell} \\|" "\n\\| 10k \\| ${cell} \\|"
                "\n\\| 256 \\| `canopy_transmittance` \\| 1 \\| 16 \\| ${cell} \\| ${cell} \\| ${cell} \\| ${cell} \\|"
                "\n\\| 256 \\| `canopy_stepped` \\| 1 \\| 16 \\| ${cell} \\| ${cell} \\| ${cell} \\| ${cell} \\|"
                "\n\\| 256 \\| `deep_opacity_maps_3` \\| 2 \\| 12 \\| ${cell} \\|"
                "\n\\| forest \\| ground \\| [0-9]+ \\| ${cell} \\|" "\n\\| 10000 \\| ${cell} \\| ${cell} \\| [0-9]+/[0-9]+/[0-9]+ \\|"
                "\n\\| forest \\| point inside the crown \\| [0-9]+ \\| ${cell} \\| ${cell} \\|"
                "\n\\| point \\| cube shadow map [^|]* \\| 6 \\| 256² \\| synthetic ellipse, alpha-tested \\| ${cell} \\| ${cell} \\| \\*\\*${cell}\\*\\* \\|"
                "\n\\| on \\| 20–40 \\| [0-9]+ \\| ${cell} \\|"
                "\n\\| 8 \\| d\\+s\\+p\\+s\\+p\\+s\\+p\\+s \\| " "\n\\| close_up \\| nearest \\| 3 \\| "
                "\n\\| Canopy \\| complete vs sun \\+ sky \\| ${cell} \\| ${cell} / ${cell} / ${cell} \\|"
                "\n\\| baseline \\| direct only vs the sun alone \\| ${cell} \\| ${cell} / ${cell} / ${cell} \\|"
                "\n\\| baseline, V of `shadow_map_pcf` \\| complete vs sun \\+ sky \\| ${cell} \\| ${cell} / ${cell} / ${cell} \\|"
                "\n\\| baseline, V exact \\(ray cast\\) \\| direct only vs the sun alone \\| — \\| ${cell} / ${cell} / ${cell} \\|"
                "\n\\| the reference's own noise \\| its two halves \\| — \\| ${cell} / — / ${cell} \\|")
  if(NOT md MATCHES "${pattern}")
    message(FATAL_ERROR "canopy report: report.md has no row matching '${pattern}'")
  endif()
endforeach()
foreach(raw bake_error lighting_error bench_light bench_frame growth_light peers_default peers_birch forest_figures forest_time bench_wind
            lights_figures lights_masks light_flicker light_flicker_close_up light_flicker_temporal light_flicker_temporal_close_up
            forest_rings forest_vista picture_default)
  if(NOT EXISTS "${OUT}/raw/${raw}.txt")
    message(FATAL_ERROR "canopy report: raw output ${OUT}/raw/${raw}.txt missing")
  endif()
endforeach()
if(GNUPLOT)
  foreach(plot bake_pareto light_pareto growth sizes peers_pareto)
    if(NOT EXISTS "${OUT}/${plot}.png" AND NOT EXISTS "${OUT}/${plot}.svg")
      message(FATAL_ERROR "canopy report: plot ${plot} was not written (gnuplot at ${GNUPLOT})")
    endif()
    if(NOT md MATCHES "!\\[[^]]*\\]\\(${plot}\\.(png|svg)\\)")
      message(FATAL_ERROR "canopy report: report.md does not show ${plot}")
    endif()
  endforeach()
endif()

# Bad input is refused, naming the problem.
execute_process(COMMAND ${RUNNER} report --quick --tools-dir ${OUT}/no-such-folder -o ${OUT}/unused
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "canopy_bake_error not found at .*no-such-folder")
  message(FATAL_ERROR "canopy report with a missing tools folder was not refused by name: rc ${rc}, '${err}'")
endif()
# The tools are run from one folder (docs/report-interface.md): one holding every tool but
# canopy_bench_lod is refused naming that tool, and only it.
set(partial ${OUT}/one-tool-missing)
file(REMOVE_RECURSE ${partial})
file(MAKE_DIRECTORY ${partial})
file(GLOB tools ${TOOLS_DIR}/canopy_*)
foreach(tool IN LISTS tools)
  get_filename_component(name ${tool} NAME)
  if(NOT name STREQUAL "canopy_bench_lod")
    file(CREATE_LINK ${tool} ${partial}/${name} SYMBOLIC)
  endif()
endforeach()
execute_process(COMMAND ${RUNNER} report --quick --tools-dir ${partial} -o ${OUT}/unused
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "canopy_bench_lod not found at .*one-tool-missing" OR err MATCHES "canopy_bake_error not found")
  message(FATAL_ERROR "canopy report with canopy_bench_lod missing from its tools folder was not refused by that name: rc ${rc}, '${err}'")
endif()
execute_process(COMMAND ${RUNNER} report --quick -o ${OUT}/report.md RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "report.md exists and is not a directory")
  message(FATAL_ERROR "canopy report -o FILE was not refused by name: rc ${rc}, '${err}'")
endif()

# A named Vulkan device (--device sets CANOPY_VK_DEVICE for every tool): the timing tools alone, written
# as that device's column of timing.md beside the others measured into the same folder.
execute_process(COMMAND ${RUNNER} report --quick --timing-only --device llvmpipe -o ${OUT}/timing-run
                RESULT_VARIABLE rc OUTPUT_VARIABLE tout ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT tout MATCHES "\nlight_pass_vs_floor: ${paired}\n" OR NOT tout MATCHES "(^|\n)device: llvmpipe"
   OR tout MATCHES "foliage_flicker_vs_exact")
  message(FATAL_ERROR "canopy report --timing-only --device llvmpipe: rc ${rc}\n${tout}\n${err}")
endif()
file(READ "${OUT}/timing-run/timing.md" timing)
if(NOT timing MATCHES "\\| figure \\| llvmpipe [^|]*\\|" OR NOT timing MATCHES "\\| `light_pass_vs_floor` \\| ${paired} (PASS|MISS|NOISE) \\|")
  message(FATAL_ERROR "canopy report --timing-only: timing.md has no llvmpipe column\n${timing}")
endif()
# A device name that is not present fails, naming it and listing the devices there are.
execute_process(COMMAND ${RUNNER} report --quick --timing-only --device no-such-gpu -o ${OUT}/unused
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "CANOPY_VK_DEVICE=no-such-gpu \\(devices present: 0: ")
  message(FATAL_ERROR "canopy report --device no-such-gpu was not refused with the devices present: rc ${rc}, '${err}'")
endif()
