# HTTP tier (label http): black-box tests of `understory serve` with curl,
# each script starting its own server (tests/lib/server.sh) on a free
# loopback port with a temporary data directory.
# Bench (label bench, not run in CI's sanitizer pass): tests/bench/http_bench.sh.
find_program(BASH_PROGRAM bash REQUIRED)

# The cache module on its own (no HTTP): LRU, byte budget, single flight.
add_executable(test_srv_cache test_srv_cache.c ${CMAKE_SOURCE_DIR}/server/service/cache.c)
target_include_directories(test_srv_cache PRIVATE ${CMAKE_SOURCE_DIR}/server/service)
target_link_libraries(test_srv_cache PRIVATE Threads::Threads m)
set_target_properties(test_srv_cache PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME http.cache COMMAND test_srv_cache)
set_tests_properties(http.cache PROPERTIES LABELS http TIMEOUT 60)

# Scene generation admission on its own (no HTTP): the generation pool's
# queue and memory admission, the cost and scratch formulas of docs/api.md.
add_executable(test_svc_gen test_svc_gen.c ${CMAKE_SOURCE_DIR}/server/service/gen_pool.c
               ${CMAKE_SOURCE_DIR}/server/service/cost.c)
target_include_directories(test_svc_gen PRIVATE ${CMAKE_SOURCE_DIR}/server/service)
target_link_libraries(test_svc_gen PRIVATE understory_gen understory_render Threads::Threads m)
set_target_properties(test_svc_gen PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME http.generation COMMAND test_svc_gen)
set_tests_properties(http.generation PROPERTIES LABELS http TIMEOUT 60)

# The service's scenes on their own (no HTTP): blocking and non-blocking
# acquisition through one generation pool, queue full, cost ceiling.
add_executable(test_svc_scene test_svc_scene.c)
target_link_libraries(test_svc_scene PRIVATE understory_service Threads::Threads)
set_target_properties(test_svc_scene PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME http.scenes COMMAND test_svc_scene)
set_tests_properties(http.scenes PROPERTIES LABELS http TIMEOUT 300)

# The HTTP layer on its own: a throw-away route table on a real daemon.
add_executable(test_http_table test_http_table.c)
target_link_libraries(test_http_table PRIVATE understory_http PkgConfig::CURL Threads::Threads)
set_target_properties(test_http_table PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME http.table COMMAND test_http_table)
set_tests_properties(http.table PROPERTIES LABELS http TIMEOUT 60)

# The asset-pack tests' helper (textures to upload, the red-bark check of
# renders): tests/http/assets.sh, tests/web, tests/viewer, tests/hostile.
add_executable(asset_tool asset_tool.c)
target_link_libraries(asset_tool PRIVATE understory_gen PkgConfig::JPEG m)
set_target_properties(asset_tool PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

# The route table against server/openapi.json and docs/api.md, and the
# OpenAPI document through Redocly's recommended rules (npm @redocly/cli).
add_executable(dump_routes dump_routes.c)
target_link_libraries(dump_routes PRIVATE understory_api understory_platform)
set_target_properties(dump_routes PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
find_program(PYTHON3_FOR_DOCS python3)
if(PYTHON3_FOR_DOCS)
  add_test(NAME http.routes_doc COMMAND ${PYTHON3_FOR_DOCS} ${CMAKE_CURRENT_SOURCE_DIR}/routes_doc.py
           $<TARGET_FILE:dump_routes> $<TARGET_FILE:understory> ${CMAKE_SOURCE_DIR})
  set_tests_properties(http.routes_doc PROPERTIES LABELS http TIMEOUT 60)
endif()
if(EXISTS ${CMAKE_SOURCE_DIR}/node_modules/@redocly/cli)
  add_test(NAME http.openapi_lint COMMAND ${BASH_PROGRAM} -c
           "cd '${CMAKE_SOURCE_DIR}' && node_modules/.bin/redocly lint --format=stylish server/openapi.json")
  set_tests_properties(http.openapi_lint PROPERTIES LABELS http TIMEOUT 120
                       FAIL_REGULAR_EXPRESSION "[1-9][0-9]* error")
endif()

find_program(CURL_PROGRAM curl)
find_program(PYTHON3_PROGRAM python3)
if(NOT CURL_PROGRAM OR NOT PYTHON3_PROGRAM)
  message(WARNING "curl or python3 missing: the http tier is not run")
  return()
endif()
foreach(t api badinput durability concurrency render assets assets_render assets_walkthrough worlds)
  add_test(NAME http.${t} COMMAND ${BASH_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh)
  set_tests_properties(http.${t} PROPERTIES LABELS http TIMEOUT 240 SKIP_RETURN_CODE 77
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;ASSET_TOOL=$<TARGET_FILE:asset_tool>")
endforeach()
# seven server starts and about 190 checks: 200 s on the loaded 2-core machine
set_tests_properties(http.assets PROPERTIES TIMEOUT 600)
# Asset packs through render.png: the first render with a new pack (warm and
# cold cache) and a repeated one, 1280x720 (figures, never asserted).
add_test(NAME bench.assets COMMAND ${BASH_PROGRAM} ${CMAKE_SOURCE_DIR}/tests/bench/assets_bench.sh)
set_tests_properties(bench.assets PROPERTIES LABELS bench TIMEOUT 900 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
  ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>;ASSET_TOOL=$<TARGET_FILE:asset_tool>")
# World tiles through the server: time per new level-0 / level-2 tile beside a
# new scene, bytes per km^2 per level (docs/generation.md, "Performance of worlds").
add_test(NAME bench.world_http COMMAND ${BASH_PROGRAM} ${CMAKE_SOURCE_DIR}/tests/bench/world_http_bench.sh)
set_tests_properties(bench.world_http PROPERTIES LABELS bench TIMEOUT 600 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
  ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>")
if(EXISTS ${CMAKE_SOURCE_DIR}/tests/bench/http_bench.sh)
  add_test(NAME bench.http COMMAND ${BASH_PROGRAM} ${CMAKE_SOURCE_DIR}/tests/bench/http_bench.sh)
  set_tests_properties(bench.http PROPERTIES LABELS bench TIMEOUT 600 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
    ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>")
endif()
