# Helpers of the ctest -P driver scripts that configure, build and run whole projects
# (consumer/run_consumer.cmake, features/build_core.cmake).

# canopy_require_defined(<script> <var>...): fails naming the first -D<var>=... the script was not given.
function(canopy_require_defined script)
  foreach(var IN LISTS ARGN)
    if(NOT DEFINED ${var})
      message(FATAL_ERROR "${script}: -D${var}=... is required")
    endif()
  endforeach()
endfunction()

# canopy_step(<name> <command...>): runs the command; fails with its exit code and both outputs
# unless it exits 0, else says "<name> OK". Its stdout is left in `step_output`.
function(canopy_step name)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${name} failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${name} OK")
  set(step_output "${out}" PARENT_SCOPE)
endfunction()
