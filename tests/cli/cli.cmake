# CLI tests of `understory generate` and `understory recipe` (label cli).
# Included from tests/cli/CMakeLists.txt (when the "cli" tier is listed in
# tests/CMakeLists.txt) and from tests/fuzz/CMakeLists.txt (always picked up),
# registered once.
include_guard(GLOBAL)
if(TARGET understory)
  foreach(t generate recipe)
    add_test(NAME cli.${t}
             COMMAND sh ${CMAKE_SOURCE_DIR}/tests/cli/${t}.sh)
    set_tests_properties(cli.${t} PROPERTIES LABELS cli TIMEOUT 120
      ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;UNDERSTORY_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  endforeach()
endif()
# The committed default map is byte-identical to what tools/mkmap makes
# (unit.test_defaultmap checks the same in-process, with the pixels).
if(TARGET mkmap)
  add_test(NAME cli.mkmap_check
           COMMAND mkmap --check ${CMAKE_SOURCE_DIR}/assets/default-map.png)
  set_tests_properties(cli.mkmap_check PROPERTIES LABELS cli TIMEOUT 60)
endif()
