# Golden tier: fixed inputs -> known SHA-256 digests of every output array.
#   golden.digests      this build's library (whatever flags, sanitizers) vs digests.txt
#   golden.determinism  gcc and clang at -O0/-O2/-O3 (+ native, + ASan/UBSan) vs digests.txt
# Regenerate digests.txt only for an intended output change (and bump
# UG_GENERATOR_VERSION):  build/tests/golden_driver > tests/golden/digests.txt
add_executable(golden_driver golden_driver.c)
target_link_libraries(golden_driver PRIVATE understory_gen OpenSSL::Crypto)
set_target_properties(golden_driver PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

add_test(NAME golden.digests
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_digests.sh $<TARGET_FILE:golden_driver>
                 ${CMAKE_CURRENT_SOURCE_DIR}/digests.txt)
# World tiles (gen/ug_world.h): build/tests/golden_driver 2 --world > tests/golden/world_digests.txt
# (bump UG_WORLD_VERSION when tiles change on purpose).
add_test(NAME golden.world_digests
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_digests.sh $<TARGET_FILE:golden_driver>
                 ${CMAKE_CURRENT_SOURCE_DIR}/world_digests.txt --world)
add_test(NAME golden.determinism
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/determinism.sh ${CMAKE_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR}/gen/embed_ug_embedded_default_map.c
                 ${CMAKE_CURRENT_SOURCE_DIR}/digests.txt ${CMAKE_CURRENT_BINARY_DIR}/determinism
                 ${CMAKE_CURRENT_SOURCE_DIR}/world_digests.txt ${CMAKE_BINARY_DIR}/generated)
set_tests_properties(golden.digests golden.world_digests PROPERTIES LABELS golden TIMEOUT 120)
# It builds its own copies (incl. an ASan one), so the sanitizer pass of CI skips it (label "once").
set_tests_properties(golden.determinism PROPERTIES LABELS "golden;once" TIMEOUT 600)

# `understory bench`: the CLI contract (golden label, fast), and the figures
# themselves (bench label: median/min/max of the full default scene; reports,
# asserts nothing about speed).
add_test(NAME golden.bench_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/bench_cli.sh $<TARGET_FILE:understory>)
set_tests_properties(golden.bench_cli PROPERTIES LABELS golden TIMEOUT 120)
add_test(NAME bench.generate COMMAND understory bench --runs 50)
add_test(NAME bench.generate_warm_heap COMMAND understory bench --runs 50 --warm-heap)
set_tests_properties(bench.generate bench.generate_warm_heap PROPERTIES LABELS bench TIMEOUT 300)

# World tiles' figures (tests/bench/bench_world.c): time per level-0 tile beside
# a scene in the same runs, per level-2 tile, bytes per km^2 at every level.
add_executable(bench_world ${CMAKE_SOURCE_DIR}/tests/bench/bench_world.c)
target_link_libraries(bench_world PRIVATE understory_gen)
set_target_properties(bench_world PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME bench.world COMMAND bench_world --runs 21)
add_test(NAME bench.world_warm_heap COMMAND bench_world --runs 21 --warm-heap)
set_tests_properties(bench.world bench.world_warm_heap PROPERTIES LABELS bench TIMEOUT 600)

# The noise functions' cost per sample (tests/bench/bench_noise.c: gen's
# private noise.h, so not in `understory bench`): median / min of the runs.
add_executable(bench_noise ${CMAKE_SOURCE_DIR}/tests/bench/bench_noise.c)
target_link_libraries(bench_noise PRIVATE understory_gen)
set_target_properties(bench_noise PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_test(NAME bench.noise COMMAND bench_noise --runs 9)
set_tests_properties(bench.noise PROPERTIES LABELS bench TIMEOUT 300)
