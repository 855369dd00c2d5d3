# Viewer tier (label `viewer`): understory-viewer under Xvfb against the real
# server. Tolerances and figures: docs/viewer.md.
if(NOT TARGET understory-viewer)
  message(STATUS "tests/viewer: understory-viewer is not built, viewer tests skipped")
  return()
endif()
find_program(BASH_PROGRAM bash REQUIRED)
find_program(XVFB_RUN xvfb-run)

add_executable(imgcmp imgcmp.c)
target_link_libraries(imgcmp PRIVATE understory_gen m)
set_target_properties(imgcmp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

# Unit tests of the window-free parts (manifest, URLs, options, camera).
add_executable(test_viewer_core test_viewer_core.c)
target_include_directories(test_viewer_core PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit)
target_link_libraries(test_viewer_core PRIVATE understory_viewer_core m)
set_target_properties(test_viewer_core PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME viewer.core COMMAND test_viewer_core)
set_tests_properties(viewer.core PROPERTIES LABELS viewer TIMEOUT 60)

set(VIEWER_ENV UNDERSTORY_BIN=$<TARGET_FILE:understory> VIEWER_BIN=$<TARGET_FILE:understory-viewer>
    IMGCMP=$<TARGET_FILE:imgcmp>)
if(TARGET asset_tool)
  list(APPEND VIEWER_ENV ASSET_TOOL=$<TARGET_FILE:asset_tool>)
endif()
# Cases that need no display.
foreach(case help)
  add_test(NAME viewer.${case}
           COMMAND ${BASH_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.sh ${case})
  set_tests_properties(viewer.${case} PROPERTIES LABELS viewer TIMEOUT 60 ENVIRONMENT "${VIEWER_ENV}")
endforeach()
# Cases under Xvfb.
if(XVFB_RUN)
  foreach(case no_display unreachable server_error screenshot_matches_server bad_blobs custom
               hanging recovers
               keys assets world)
    add_test(NAME viewer.${case}
             COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x720x24"
                     ${BASH_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.sh ${case})
    # RESOURCE_LOCK: `xvfb-run -a` picks a display number by lock files, which
    # races when two start at once under ctest -j; one Xvfb test at a time.
    # TIMEOUT: an upper bound for loaded sanitizer runs; each viewer run in the
    # script has its own, shorter limit.
    set_tests_properties(viewer.${case} PROPERTIES LABELS viewer TIMEOUT 300
                         ENVIRONMENT "${VIEWER_ENV}" RESOURCE_LOCK xvfb)
  endforeach()
else()
  message(STATUS "tests/viewer: xvfb-run not found, window tests skipped")
endif()
