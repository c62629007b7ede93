# Script mode: cmake -DVOLK_HEADER=... -DOUTPUT=... -P GenerateVolkTable.cmake
# Writes a function body that fills every member of volk's VolkDeviceTable through a caller-provided
# vkGetDeviceProcAddr. Canopy does not link volk.c: its globals would clash with a host's own volk or
# with the loader's exported symbols, and volk's table loader goes through a global proc-addr.
file(READ "${VOLK_HEADER}" text)
string(FIND "${text}" "struct VolkDeviceTable\n{" start)
if(start EQUAL -1)
  message(FATAL_ERROR "VolkDeviceTable not found in ${VOLK_HEADER}")
endif()
string(SUBSTRING "${text}" ${start} -1 text)
string(FIND "${text}" "\n};" stop)
string(SUBSTRING "${text}" 0 ${stop} text)
string(REPLACE "\n" ";" lines "${text}")
set(out "// Generated from ${VOLK_HEADER} by GenerateVolkTable.cmake\n")
foreach(line IN LISTS lines)
  string(STRIP "${line}" line)
  if(line MATCHES "^#")
    string(APPEND out "${line}\n")
  elseif(line MATCHES "^PFN_([A-Za-z0-9_]+) ([A-Za-z0-9_]+)$")
    string(APPEND out "table->${CMAKE_MATCH_2} = reinterpret_cast<PFN_${CMAKE_MATCH_1}>(getDeviceProcAddr(device, \"${CMAKE_MATCH_2}\"));\n")
  endif()
endforeach()
file(WRITE "${OUTPUT}.tmp" "${out}")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different "${OUTPUT}.tmp" "${OUTPUT}")
