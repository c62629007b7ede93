# canopy::files (canopy/atomic_file.h): a file appears whole or not at all, on success and on every
# failure path (writer refuses, writer throws, destination is a folder, outputs never committed).
canopy_add_test(NAME test_atomic_file SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_atomic_file.cpp LIBS canopy::files)
