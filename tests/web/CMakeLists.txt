# Browser tests of the web page (web/) in Debian's Chromium, headless with
# SwiftShader WebGL2, driven by playwright-core against the real server.
# Label `browser` (the sanitizer CI run excludes it); the benchmark has label
# `bench`. Needs node and `npm ci` (scripts/bootstrap.sh runs it); a test
# exits 77 (skipped) when Chromium or node_modules are missing.
find_program(NODE_EXECUTABLE NAMES node nodejs)
if(NOT NODE_EXECUTABLE)
  message(WARNING "node not found: browser tests (tests/web) are not registered")
  return()
endif()

# The page's pure modules (OBJ, mips, manifest, camera, camera rule, ambient
# occlusion) under node: no browser; the camera rule and the occlusion grid
# against the C renderer's (tests/render helpers).
add_test(NAME web_modules COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_modules.mjs)
set_tests_properties(web_modules PROPERTIES
  LABELS web
  ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;UNDERSTORY_LOD_BIN=$<TARGET_FILE:test_render_lod>;UNDERSTORY_CAMERA_BIN=$<TARGET_FILE:test_render_camera>;UNDERSTORY_AO_BIN=$<TARGET_FILE:test_render_ao>"
  TIMEOUT 60)

# The shared constants: the page's values (web/js/constants.js and the modules
# that use it) against the C code's (tests/render/constants_dump.c).
add_test(NAME web_constants COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_constants.mjs)
set_tests_properties(web_constants PROPERTIES
  LABELS web
  ENVIRONMENT "CONSTANTS_DUMP=$<TARGET_FILE:constants_dump>"
  TIMEOUT 60)

set(web_cases load seed view upload recipe errors)
foreach(c ${web_cases})
  add_test(NAME web_${c}
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_page.mjs ${c})
  set_tests_properties(web_${c} PROPERTIES
    LABELS browser
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>"
    SKIP_RETURN_CODE 77
    TIMEOUT 150)
endforeach()

add_test(NAME web_compare COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_compare.mjs)
set_tests_properties(web_compare PROPERTIES
  LABELS browser
  ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;UNDERSTORY_WEB_OUT=${CMAKE_CURRENT_BINARY_DIR}/compare"
  SKIP_RETURN_CODE 77
  TIMEOUT 180)

# Asset packs on the page (tests/lib/make_pack.sh's pack): the page against
# render.png with the same pack, and the panel's control with the permalink.
foreach(c compare control)
  add_test(NAME web_packs_${c} COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_packs.mjs ${c})
  set_tests_properties(web_packs_${c} PROPERTIES
    LABELS browser
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;ASSET_TOOL=$<TARGET_FILE:asset_tool>;UNDERSTORY_WEB_OUT=${CMAKE_CURRENT_BINARY_DIR}/packs"
    SKIP_RETURN_CODE 77
    TIMEOUT 240)
endforeach()

add_test(NAME web_bench COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench.mjs)
set_tests_properties(web_bench PROPERTIES
  LABELS "bench;browser"
  ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>"
  SKIP_RETURN_CODE 77
  RUN_SERIAL TRUE
  TIMEOUT 300)

# World mode (docs/web.md, "World mode"): walking 100 m with every frame
# drawn, within the tile budget and bounded memory; keys and mouse; tile
# 10^6, aborted requests and released tiles. The pure modules (selection,
# LOD lines, ground, walk camera, streamer) against the C code in node.
foreach(c walk input far)
  add_test(NAME web_world_${c}
           COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_world.mjs ${c})
  set_tests_properties(web_world_${c} PROPERTIES
    LABELS browser
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>"
    SKIP_RETURN_CODE 77
    TIMEOUT 300)
endforeach()
add_test(NAME web_world_bench COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_world.mjs bench)
set_tests_properties(web_world_bench PROPERTIES
  LABELS "bench;browser"
  ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>"
  SKIP_RETURN_CODE 77
  RUN_SERIAL TRUE
  TIMEOUT 400)
add_test(NAME web_world_modules COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_world_modules.mjs)
set_tests_properties(web_world_modules PROPERTIES
  LABELS web
  ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;UNDERSTORY_WORLD_BIN=$<TARGET_FILE:test_render_world>"
  TIMEOUT 120)
