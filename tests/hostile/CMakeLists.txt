# Hostile tier (label hostile): the server attacked as a hostile client would,
# over raw sockets (Python 3 standard library), each script starting its own
# servers on free loopback ports (tests/hostile/README.md).
#   hostile.client     the case table (cases.py) run by run_cases.py
#   hostile.slowloris  slow clients: /healthz must keep answering (functional)
#   hostile.crash_dir  crash-point injection: SIGKILL at the N-th file call of
#                      an upload (libcrashpoint.so), then restart and check:
#                      the first half of the N (hostile.crash_dir_full: every N)
#   hostile.crash_assets  the same sweep (sampled) and the full disk for asset files and packs
#   hostile.crash_enospc  the full disk: 507, no server path in the message
#   hostile.crash_redis   Redis SIGSTOPped / SIGKILLed under uploads
# The load harnesses print figures and are labelled bench (the normal and the
# sanitizer runs exclude them) and stress: ctest -L stress -V.
#   bench.hostile_slowloris  2200 trickling connections, /healthz p50/p99
#   bench.hostile_saturate   the heavy recipe, 12 concurrent seeds
#   bench.hostile_rss        VmRSS/VmHWM through 4096x4096 renders and heavy scenes
find_program(HOSTILE_PYTHON3 NAMES python3)
if(NOT HOSTILE_PYTHON3)
  message(WARNING "python3 missing: the hostile tier is not run")
  return()
endif()

# The crash-point shim: a plain shared library for LD_PRELOAD, never
# instrumented (it is loaded into release and sanitizer servers alike).
add_library(crashpoint SHARED crashpoint.c)
target_compile_options(crashpoint PRIVATE -fno-sanitize=all -U_FORTIFY_SOURCE)
target_link_options(crashpoint PRIVATE -fno-sanitize=all)
target_link_libraries(crashpoint PRIVATE ${CMAKE_DL_LIBS})
set_target_properties(crashpoint PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

set(HOSTILE_ENV "UNDERSTORY_BIN=$<TARGET_FILE:understory>"
    "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")
set(H ${CMAKE_CURRENT_SOURCE_DIR})

add_test(NAME hostile.client COMMAND ${HOSTILE_PYTHON3} ${H}/run_cases.py)
add_test(NAME hostile.slowloris COMMAND ${HOSTILE_PYTHON3} ${H}/slowloris.py --functional)
add_test(NAME hostile.crash_dir
         COMMAND ${HOSTILE_PYTHON3} ${H}/crashpoint.py dir --sample --shim $<TARGET_FILE:crashpoint>)
add_test(NAME hostile.crash_dir_full COMMAND ${HOSTILE_PYTHON3} ${H}/crashpoint.py dir --shim $<TARGET_FILE:crashpoint>)
add_test(NAME hostile.crash_assets
         COMMAND ${HOSTILE_PYTHON3} ${H}/crashpoint.py assets --sample --shim $<TARGET_FILE:crashpoint>)
add_test(NAME hostile.crash_enospc
         COMMAND ${HOSTILE_PYTHON3} ${H}/crashpoint.py enospc --shim $<TARGET_FILE:crashpoint>)
add_test(NAME hostile.crash_redis COMMAND ${HOSTILE_PYTHON3} ${H}/crashpoint.py redis)
set_tests_properties(hostile.client PROPERTIES TIMEOUT 1200)
set_tests_properties(hostile.slowloris hostile.crash_enospc hostile.crash_redis PROPERTIES TIMEOUT 300)
set_tests_properties(hostile.crash_dir hostile.crash_assets PROPERTIES TIMEOUT 1200)
set_tests_properties(hostile.client hostile.slowloris hostile.crash_dir hostile.crash_assets hostile.crash_enospc
                     hostile.crash_redis
                     PROPERTIES LABELS hostile SKIP_RETURN_CODE 77 ENVIRONMENT "${HOSTILE_ENV}")
# The sweep restarts the server twice per crash point (about 70 starts for
# every N): CI runs the first half of the N (the first map's and recipe's
# uploads: every kind of call of both), once (label "once": the sanitizer
# pass skips it; a SIGKILLed process has no error path left to check); the
# whole sweep is hostile.crash_dir_full, with the load harnesses (ctest -L
# stress). The full-disk and Redis tests, which do exercise error paths, run
# in both passes.
set_tests_properties(hostile.crash_dir hostile.crash_assets PROPERTIES LABELS "hostile;once")
set_tests_properties(hostile.crash_dir_full PROPERTIES LABELS "bench;stress;once" TIMEOUT 1800 SKIP_RETURN_CODE 77
                     ENVIRONMENT "${HOSTILE_ENV}")

add_test(NAME bench.hostile_slowloris COMMAND ${HOSTILE_PYTHON3} ${H}/slowloris.py)
add_test(NAME bench.hostile_saturate COMMAND ${HOSTILE_PYTHON3} ${H}/saturate.py)
add_test(NAME bench.hostile_rss COMMAND ${HOSTILE_PYTHON3} ${H}/rss.py)
set_tests_properties(bench.hostile_slowloris bench.hostile_saturate bench.hostile_rss PROPERTIES
                     LABELS "bench;stress" TIMEOUT 1800 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
                     ENVIRONMENT "${HOSTILE_ENV}")
