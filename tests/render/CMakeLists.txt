# Render tier (label `render`): the renderer's assets and camera (unit), image
# checks of `understory render` on the machine's headless backend (llvmpipe
# in CI), and the HTTP render endpoint against the real server.
# Mesa/LLVM keep allocations for the life of the process: under ASan their
# leaks are suppressed (tests/lsan.supp; only Mesa and LLVM libraries).
find_program(BASH_PROGRAM bash REQUIRED)
set(RENDER_LSAN "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")

foreach(name test_render_assets test_render_ao test_render_camera test_render_cli test_render_lod)
  add_executable(${name} ${name}.c)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit ${CMAKE_SOURCE_DIR}/render)
  target_link_libraries(${name} PRIVATE understory_render understory_gen m)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
endforeach()

# The C side of the shared constants for tests/web/test_constants.mjs (web_constants).
add_executable(constants_dump constants_dump.c)
target_include_directories(constants_dump PRIVATE ${CMAKE_SOURCE_DIR}/render)
target_link_libraries(constants_dump PRIVATE understory_render understory_gen m)
set_target_properties(constants_dump PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

add_test(NAME render.assets COMMAND test_render_assets)
add_test(NAME render.ao COMMAND test_render_ao)
add_test(NAME render.camera COMMAND test_render_camera)
add_test(NAME render.cli COMMAND test_render_cli)
add_test(NAME render.lod COMMAND test_render_lod)
set_tests_properties(render.assets render.ao render.camera render.lod PROPERTIES LABELS render TIMEOUT 120
  ENVIRONMENT "${RENDER_LSAN}")
set_tests_properties(render.cli PROPERTIES LABELS render TIMEOUT 300
  ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;${RENDER_LSAN}")

# Asset packs (render/ur_image, ur_models' parser, ur_pack, ur_asset_cache,
# ur_assetset): unit tests without GL, then the renderer drawing a pack in
# its own EGL context (surfaceless Mesa: llvmpipe here).
foreach(name test_assets_image test_assets_obj test_assets_pack test_assets_set test_render_pack)
  add_executable(${name} ${name}.c)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit ${CMAKE_SOURCE_DIR}/render)
  target_link_libraries(${name} PRIVATE understory_render understory_gen m)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
endforeach()
target_link_libraries(test_render_pack PRIVATE PkgConfig::EGL)
add_test(NAME render.asset_image COMMAND test_assets_image)
add_test(NAME render.asset_obj COMMAND test_assets_obj)
add_test(NAME render.asset_pack COMMAND test_assets_pack)
add_test(NAME render.asset_set COMMAND test_assets_set)
add_test(NAME render.pack_draw COMMAND test_render_pack)
set_tests_properties(render.asset_image render.asset_obj render.asset_pack render.asset_set render.pack_draw
  PROPERTIES LABELS render TIMEOUT 300 ENVIRONMENT "${RENDER_LSAN}")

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
# The same cached-scene render with ambient occlusion on and off, in process
# and through render.png (curl total against the server's X-Render-Ms):
# where the HTTP path's time goes (docs/rendering.md, "Benchmarks").
if(CURL_PROGRAM AND PYTHON3_PROGRAM)
  add_test(NAME bench.render_http COMMAND ${BASH_PROGRAM} ${CMAKE_SOURCE_DIR}/tests/bench/render_http.sh)
  set_tests_properties(bench.render_http PROPERTIES LABELS bench TIMEOUT 900 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>")
endif()

# Benchmark (label bench): the first frame with a new asset pack (decode,
# mips, upload, draw) and the repeated frame, 1280x720 (docs/assets.md).
add_executable(bench_pack bench_pack.c)
target_include_directories(bench_pack PRIVATE ${CMAKE_SOURCE_DIR}/render)
target_link_libraries(bench_pack PRIVATE understory_render understory_gen PkgConfig::EGL m)
set_target_properties(bench_pack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME bench.pack COMMAND bench_pack 7 1024)
set_tests_properties(bench.pack PROPERTIES LABELS bench TIMEOUT 600 RUN_SERIAL TRUE
  ENVIRONMENT "${RENDER_LSAN}")

# World tiles in the renderer (render/ur_world.h): the tile selection and
# LOD lines (pure), the skirts against every measured gap between levels,
# and world frames on the headless EGL backend (sky above, ground below, no
# sky through cracks where levels meet, continuity across a tile edge, tile
# 10^6 like tile 0).
add_executable(test_render_world test_render_world.c)
target_include_directories(test_render_world PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit ${CMAKE_SOURCE_DIR}/render
                           ${CMAKE_SOURCE_DIR}/server/platform)
target_link_libraries(test_render_world PRIVATE understory_platform understory_render understory_gen m)
set_target_properties(test_render_world PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME render.world COMMAND test_render_world)
set_tests_properties(render.world PROPERTIES LABELS render TIMEOUT 300
  ENVIRONMENT "${RENDER_LSAN};UNDERSTORY_WORLD_OUT=${CMAKE_CURRENT_BINARY_DIR}")
