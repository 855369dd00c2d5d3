# Unit tests of the generation library: one executable per test_*.c.
file(GLOB UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(src ${UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/gen ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE understory_gen m)
  target_compile_definitions(${name} PRIVATE UNDERSTORY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME unit.${name} COMMAND ${name})
  set_tests_properties(unit.${name} PROPERTIES LABELS unit TIMEOUT 300)
endforeach()

# The shared constants (tools/mkconstants.c, assets/constants.json): the
# committed web/js/constants.js is up to date, and the check can fail.
add_test(NAME unit.constants_js
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/constants_check.sh $<TARGET_FILE:mkconstants>
                 ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/constants)
set_tests_properties(unit.constants_js PROPERTIES LABELS unit TIMEOUT 60)
