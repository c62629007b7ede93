# canopy_smoke_run(<tool> <args...>): for the smoke scripts of the measurement tools (-P scripts).
# Runs the tool, prints its stdout, ends the calling script when no Vulkan device exists (the test
# then shows as skipped: SKIP_REGULAR_EXPRESSION CANOPY_NO_DEVICE) and fails on a non-zero exit.
# Leaves stdout in `out`, stderr in `err`, `num` as the pattern of a printed decimal number and
# `paired` as that of a paired figure with its spread, "1.210 (1.170-1.300, 7 pairs)" (bench::pairedText).
macro(canopy_smoke_run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}")
  if(out MATCHES "CANOPY_NO_DEVICE")
    message("CANOPY_NO_DEVICE")
    return()
  endif()
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${ARGV0} ${ARGV1} exited with ${rc}\n${err}")
  endif()
  set(num "[0-9]+\\.[0-9]+")
  set(paired "${num} \\(${num}-${num}, [1-9][0-9]* pairs\\)")
endmacro()

# canopy_smoke_expect(<label> <pattern...>): fails unless every pattern matches somewhere in `out`.
function(canopy_smoke_expect label)
  foreach(pattern IN LISTS ARGN)
    if(NOT out MATCHES "${pattern}")
      message(FATAL_ERROR "${label}: no output line matches '${pattern}'\n${err}")
    endif()
  endforeach()
endfunction()

# canopy_smoke_check(<label> COMMAND <tool> <args...> EXPECT <pattern...>): canopy_smoke_run, then
# canopy_smoke_expect. A function, so that without a device it ends only this check (each check
# then prints CANOPY_NO_DEVICE) and the script goes on to its bad-input checks.
function(canopy_smoke_check label)
  cmake_parse_arguments(SMOKE "" "" "COMMAND;EXPECT" ${ARGN})
  canopy_smoke_run(${SMOKE_COMMAND})
  canopy_smoke_expect(${label} ${SMOKE_EXPECT})
endfunction()

# canopy_smoke_refused(<name> <tool> <bad args...>): fails unless the tool exits non-zero with an
# error message that matches <name> (the argument or file it refuses).
function(canopy_smoke_refused name tool)
  execute_process(COMMAND ${tool} ${ARGN} RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  if(rc EQUAL 0 OR NOT err MATCHES "${name}")
    get_filename_component(tool_name "${tool}" NAME)
    string(REPLACE ";" " " bad_args "${ARGN}")
    message(FATAL_ERROR "${tool_name} ${bad_args} was not refused by name: rc ${rc}, '${err}'")
  endif()
endfunction()
