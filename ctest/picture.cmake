# The picture against a path tracer (issue 23, docs/picture.md): the reference path tracer of
# ctest/reference/path_tracer.h against analytic answers (CPU only, no device).
canopy_add_test(NAME test_path_tracer SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_path_tracer.cpp LIBS canopy_reference)
