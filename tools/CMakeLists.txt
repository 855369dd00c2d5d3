# Build-time helpers; never installed.
add_executable(bin2c bin2c.c)
set_target_properties(bin2c PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
