# canopy_smoke_run(<tool> <args...>): for the smoke scripts of the measurement tools (-P scripts).
# Runs the tool, prints its stdout, ends the calling script when no Vulkan device exists (the test
# then shows as skipped: SKIP_REGULAR_EXPRESSION CANOPY_NO_DEVICE) and fails on a non-zero exit.
# Leaves stdout in `out`, stderr in `err`, and `num` as the pattern of a printed decimal number.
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
endmacro()
