# Render tier (label `render`): the renderer's assets and camera (unit), image
# checks of `understory render` on the machine's headless backend (llvmpipe
# in CI), and the HTTP render endpoint against the real server.
# Mesa/LLVM keep allocations for the life of the process: under ASan their
# leaks are suppressed (tests/lsan.supp; only Mesa and LLVM libraries).
find_program(BASH_PROGRAM bash REQUIRED)
set(RENDER_LSAN "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")

foreach(name test_render_assets test_render_camera test_render_cli test_render_lod)
  add_executable(${name} ${name}.c)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit ${CMAKE_SOURCE_DIR}/render)
  target_link_libraries(${name} PRIVATE understory_render understory_gen m)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
endforeach()

add_test(NAME render.assets COMMAND test_render_assets)
add_test(NAME render.camera COMMAND test_render_camera)
add_test(NAME render.cli COMMAND test_render_cli)
add_test(NAME render.lod COMMAND test_render_lod)
set_tests_properties(render.assets render.camera render.lod PROPERTIES LABELS render TIMEOUT 120
  ENVIRONMENT "${RENDER_LSAN}")
set_tests_properties(render.cli PROPERTIES LABELS render TIMEOUT 300
  ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;${RENDER_LSAN}")

find_program(CURL_PROGRAM curl)
find_program(PYTHON3_PROGRAM python3)
if(CURL_PROGRAM AND PYTHON3_PROGRAM AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/endpoint.sh)
  add_test(NAME render.endpoint COMMAND ${BASH_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/endpoint.sh)
  set_tests_properties(render.endpoint PROPERTIES LABELS render TIMEOUT 300
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;${RENDER_LSAN}")
  add_test(NAME render.world_endpoint COMMAND ${BASH_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/world_endpoint.sh)
  set_tests_properties(render.world_endpoint PROPERTIES LABELS render TIMEOUT 400 SKIP_RETURN_CODE 77
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;${RENDER_LSAN}")
endif()

# Benchmark (label bench, not in CI's sanitizer pass): median/min/max of the
# render path at 1280x720 (docs/rendering.md).
add_test(NAME bench.render COMMAND understory render --seed 13 --bench 7)
set_tests_properties(bench.render PROPERTIES LABELS bench TIMEOUT 600 RUN_SERIAL TRUE)

# World tiles in the renderer (render/ur_world.h): the tile selection and
# LOD lines (pure), and world frames on the headless EGL backend (sky above,
# ground below, no cracks between levels while the same frames without
# skirts show them, continuity across a tile edge, tile 10^6 like tile 0).
add_executable(test_render_world test_render_world.c)
target_include_directories(test_render_world PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit ${CMAKE_SOURCE_DIR}/render
                           ${CMAKE_SOURCE_DIR}/server/platform)
target_link_libraries(test_render_world PRIVATE understory_platform understory_render understory_gen m)
set_target_properties(test_render_world PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME render.world COMMAND test_render_world)
set_tests_properties(render.world PROPERTIES LABELS render TIMEOUT 300
  ENVIRONMENT "${RENDER_LSAN};UNDERSTORY_WORLD_OUT=${CMAKE_CURRENT_BINARY_DIR}")
