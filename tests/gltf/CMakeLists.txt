# glTF tier: the binary glTF export (render/ur_gltf.h, render/ur_bake.h,
# `understory generate --glb`).
#   gltf.writer   the writer without GL (label unit: no GL, no node)
#   gltf.export   the CLI's files: Khronos glTF-Validator, assimp, the baked
#                 texture, determinism, errors (label render: llvmpipe; node)
#   gltf.route    GET /v1/scenes/{seed}/scene.glb of a real server: the CLI's
#                 bytes, validator, assimp, manifest, ETag/304, HEAD, joins,
#                 bad input (label render: llvmpipe; node)
#   gltf.three    three.js draws the server's file in Chromium, compared with
#                 `understory render` of the same scene (label browser)
#   gltf.button   the web page's "download .glb" link (label browser)
#   bench.glb.*   size and time of the default scene's export (label bench)
find_program(NODE_EXECUTABLE NAMES node nodejs)
set(GLTF_LSAN "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")

add_executable(test_gltf_writer test_gltf_writer.c)
target_include_directories(test_gltf_writer PRIVATE ${CMAKE_SOURCE_DIR}/tests/unit ${CMAKE_SOURCE_DIR}/render)
target_link_libraries(test_gltf_writer PRIVATE understory_render understory_gen PkgConfig::CJSON m)
set_target_properties(test_gltf_writer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME gltf.writer COMMAND test_gltf_writer)
set_tests_properties(gltf.writer PROPERTIES LABELS unit TIMEOUT 300)

# One image of a GLB decoded by ur_image (PNG or JPEG) into a PNG, for the
# node tests (node has no JPEG decoder).
add_executable(glb_image glb_image.c)
target_link_libraries(glb_image PRIVATE understory_render understory_gen PkgConfig::CJSON)
set_target_properties(glb_image PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

if(NODE_EXECUTABLE)
  add_test(NAME gltf.export COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_export.mjs)
  set_tests_properties(gltf.export PROPERTIES LABELS render TIMEOUT 600 SKIP_RETURN_CODE 77
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;GLB_IMAGE=$<TARGET_FILE:glb_image>;${GLTF_LSAN}")
  add_test(NAME gltf.route COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_route.mjs)
  set_tests_properties(gltf.route PROPERTIES LABELS render TIMEOUT 600 SKIP_RETURN_CODE 77
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;${GLTF_LSAN}")
  add_test(NAME gltf.three COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_three.mjs)
  set_tests_properties(gltf.three PROPERTIES LABELS browser TIMEOUT 300 SKIP_RETURN_CODE 77
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;UNDERSTORY_GLTF_OUT=${CMAKE_CURRENT_BINARY_DIR}/three;${GLTF_LSAN}")
  add_test(NAME gltf.button COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_button.mjs)
  set_tests_properties(gltf.button PROPERTIES LABELS browser TIMEOUT 150 SKIP_RETURN_CODE 77
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>")
else()
  message(WARNING "node not found: gltf.export, gltf.three and gltf.button are not registered")
endif()

# Benchmarks (label bench): the default scene's GLB at texture 1024 and 2048,
# cached scene (bake + write), median of 7 (docs/formats.md, "Binary glTF").
foreach(tex 1024 2048)
  add_test(NAME bench.glb.${tex}
           COMMAND understory generate --seed 13 --glb ${CMAKE_CURRENT_BINARY_DIR}/bench_${tex}.glb
                   --texture ${tex} --bench 7)
  set_tests_properties(bench.glb.${tex} PROPERTIES LABELS bench TIMEOUT 600 RUN_SERIAL TRUE)
endforeach()
