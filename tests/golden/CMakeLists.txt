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
add_test(NAME golden.determinism
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/determinism.sh ${CMAKE_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR}/gen/embed_ug_embedded_default_map.c
                 ${CMAKE_CURRENT_SOURCE_DIR}/digests.txt ${CMAKE_CURRENT_BINARY_DIR}/determinism)
set_tests_properties(golden.digests PROPERTIES LABELS golden TIMEOUT 120)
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
