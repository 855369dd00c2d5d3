# Fuzz tier (label fuzz).
#
#   understory_fuzz_target(NAME SOURCE [SOURCES file...] [INCLUDES dir...] [LIBS lib...]
#                          [CORPUS dir] [DICT file] [SECONDS n])
#
# defines, for a source with LLVMFuzzerTestOneInput():
#   - NAME_replay (always): runs every file of the corpus through the target
#     once; ctest fuzz.NAME.replay. So the corpus is tested in every build,
#     including the sanitizer build.
#   - NAME (only with -DUNDERSTORY_FUZZ=ON and clang): a libFuzzer binary built
#     with -fsanitize=fuzzer,address,undefined; ctest fuzz.NAME runs it for
#     SECONDS (default 20) from the committed corpus (new inputs go to a copy
#     in the build tree, crashes to build/tests/fuzz/NAME-crash-*).
# LIBS default to understory_gen (in the libFuzzer build, an instrumented copy
# of the PNG/recipe/serialisation sources, understory_gen_fuzz). SOURCES are
# the project's .c files under test, compiled into both executables (so they
# are instrumented in the libFuzzer one); INCLUDES their include directories.
# CORPUS defaults to corpus/NAME without the "fuzz_" prefix.
# The server can add its own target the same way, e.g.
#   understory_fuzz_target(fuzz_query ${CMAKE_SOURCE_DIR}/server/fuzz_query.c
#                          LIBS srv_query_lib CORPUS ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/query)
set(UNDERSTORY_FUZZ_LIBFUZZER OFF)
if(UNDERSTORY_FUZZ)
  if(CMAKE_C_COMPILER_ID MATCHES "Clang")
    set(UNDERSTORY_FUZZ_LIBFUZZER ON)
  else()
    message(WARNING "UNDERSTORY_FUZZ needs clang (-fsanitize=fuzzer); building corpus replay drivers only")
  endif()
endif()

set(UNDERSTORY_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
if(UNDERSTORY_FUZZ_LIBFUZZER)
  # The decoders under test, instrumented for coverage (the normal library is
  # not built with -fsanitize=fuzzer-no-link).
  add_library(understory_gen_fuzz STATIC
    ${CMAKE_SOURCE_DIR}/gen/png.c ${CMAKE_SOURCE_DIR}/gen/recipe.c
    ${CMAKE_SOURCE_DIR}/gen/recipe_default.c ${CMAKE_SOURCE_DIR}/gen/serialize.c
    ${CMAKE_SOURCE_DIR}/gen/parse.c ${CMAKE_SOURCE_DIR}/gen/err.c)
  target_include_directories(understory_gen_fuzz PUBLIC ${CMAKE_SOURCE_DIR}/gen ${CMAKE_BINARY_DIR}/generated)
  add_dependencies(understory_gen_fuzz understory_constants)   # uc_constants.h
  target_compile_options(understory_gen_fuzz PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                         -fno-omit-frame-pointer)
  target_link_libraries(understory_gen_fuzz PUBLIC PNG::PNG ZLIB::ZLIB OpenSSL::Crypto
                        PkgConfig::CJSON m)
endif()

function(understory_fuzz_target name src)
  cmake_parse_arguments(F "" "CORPUS;DICT;SECONDS" "LIBS;SOURCES;INCLUDES" ${ARGN})
  string(REGEX REPLACE "^fuzz_" "" short ${name})
  if(NOT F_CORPUS)
    set(F_CORPUS ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/${short})
  endif()
  if(NOT F_SECONDS)
    set(F_SECONDS 20)
  endif()
  set(libs ${F_LIBS})
  if(NOT libs)
    set(libs understory_gen)
  endif()

  add_executable(${name}_replay ${src} ${F_SOURCES} ${CMAKE_SOURCE_DIR}/tests/fuzz/replay.c)
  target_include_directories(${name}_replay PRIVATE ${CMAKE_SOURCE_DIR}/gen ${CMAKE_BINARY_DIR}/generated
                             ${F_INCLUDES})
  add_dependencies(${name}_replay understory_constants)   # uc_constants.h
  target_link_libraries(${name}_replay PRIVATE ${libs})
  set_target_properties(${name}_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME fuzz.${name}.replay COMMAND ${name}_replay ${F_CORPUS})
  set_tests_properties(fuzz.${name}.replay PROPERTIES LABELS fuzz TIMEOUT 120)

  if(UNDERSTORY_FUZZ_LIBFUZZER)
    set(flibs ${F_LIBS})
    if(NOT flibs)
      set(flibs understory_gen_fuzz)
    endif()
    add_executable(${name} ${src} ${F_SOURCES})
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/gen ${CMAKE_BINARY_DIR}/generated
                               ${F_INCLUDES})
    add_dependencies(${name} understory_constants)   # uc_constants.h
    target_compile_options(${name} PRIVATE ${UNDERSTORY_FUZZ_FLAGS})
    target_link_options(${name} PRIVATE ${UNDERSTORY_FUZZ_FLAGS})
    target_link_libraries(${name} PRIVATE ${flibs})
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    set(work ${CMAKE_CURRENT_BINARY_DIR}/${name}-corpus)
    file(MAKE_DIRECTORY ${work})
    set(dict)
    if(F_DICT)
      set(dict -dict=${F_DICT})
    endif()
    add_test(NAME fuzz.${name}
             COMMAND ${name} -max_total_time=${F_SECONDS} -timeout=10 -rss_limit_mb=2048
                     -malloc_limit_mb=256 -print_final_stats=1
                     -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/${name}- ${dict}
                     ${work} ${F_CORPUS})
    set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT ${F_SECONDS}0)
  endif()
endfunction()

understory_fuzz_target(fuzz_png ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_png.c)
understory_fuzz_target(fuzz_recipe ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_recipe.c
                       DICT ${CMAKE_CURRENT_SOURCE_DIR}/recipe.dict)

# The viewer's decoders of server answers: the manifest, blob URLs, JSON
# error bodies (vw_http.c for vw_http_error_message; libcurl only linked).
understory_fuzz_target(fuzz_manifest ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_manifest.c
                       SOURCES ${CMAKE_SOURCE_DIR}/viewer/vw_manifest.c
                               ${CMAKE_SOURCE_DIR}/viewer/vw_http.c
                       INCLUDES ${CMAKE_SOURCE_DIR}/viewer
                       LIBS understory_gen PkgConfig::CJSON PkgConfig::CURL m
                       DICT ${CMAKE_CURRENT_SOURCE_DIR}/manifest.dict SECONDS 15)
# OBJ models (render/ur_models.c: the parser and the generated models only):
# asset pack uploads and what the viewer fetches.
understory_fuzz_target(fuzz_obj ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_obj.c
                       SOURCES ${CMAKE_SOURCE_DIR}/render/ur_models.c
                       INCLUDES ${CMAKE_SOURCE_DIR}/render
                       LIBS m DICT ${CMAKE_CURRENT_SOURCE_DIR}/obj.dict SECONDS 15)
# JPEG textures of asset packs (render/ur_jpeg.c, ur_image.c; libjpeg-turbo
# and the PNG decoder of gen/ linked, not instrumented).
understory_fuzz_target(fuzz_jpeg ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_jpeg.c
                       SOURCES ${CMAKE_SOURCE_DIR}/render/ur_jpeg.c ${CMAKE_SOURCE_DIR}/render/ur_image.c
                       INCLUDES ${CMAKE_SOURCE_DIR}/render
                       LIBS understory_gen PkgConfig::JPEG m
                       DICT ${CMAKE_CURRENT_SOURCE_DIR}/jpeg.dict SECONDS 20)
# Asset pack documents (render/ur_pack.c; cJSON and gen's SHA-256 linked).
understory_fuzz_target(fuzz_pack ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_pack.c
                       SOURCES ${CMAKE_SOURCE_DIR}/render/ur_pack.c
                       INCLUDES ${CMAKE_SOURCE_DIR}/render
                       LIBS understory_gen PkgConfig::CJSON m
                       DICT ${CMAKE_CURRENT_SOURCE_DIR}/pack.dict SECONDS 15)
# Textures fetched by the viewer or read by --textures DIR go through
# ug_png_decode, the same decoder as scene maps: fuzz_png covers them (the
# regression inputs of the former texture decoder are in corpus/png/).
# The server's request parsing (server/http/http_parse.c: request target,
# path segments, percent-decoding, query, If-None-Match, Accept-Encoding) and
# the value parsers the API uses (gen/parse.c: seed, integers, floats,
# vectors), with the route matcher (server/http/http_route.c).
understory_fuzz_target(fuzz_request ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_request.c
                       SOURCES ${CMAKE_SOURCE_DIR}/server/http/http_parse.c
                               ${CMAKE_SOURCE_DIR}/server/http/http_route.c
                               ${CMAKE_SOURCE_DIR}/server/api/world_params.c
                       INCLUDES ${CMAKE_SOURCE_DIR}/server/http ${CMAKE_SOURCE_DIR}/server/api
                       DICT ${CMAKE_CURRENT_SOURCE_DIR}/request.dict SECONDS 15)
# The --store redis://HOST:PORT[/DB] spec parser (store_redis.c compiled
# without UNDERSTORY_HAVE_HIREDIS: the parser and the stub, no hiredis; gen
# linked for ug_errf).
understory_fuzz_target(fuzz_redis_spec ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_redis_spec.c
                       SOURCES ${CMAKE_SOURCE_DIR}/server/service/store_redis.c
                       INCLUDES ${CMAKE_SOURCE_DIR}/server/service
                       LIBS understory_gen m SECONDS 15)

# The CLI tests live in tests/cli; registered from here until the "cli" tier
# is listed in tests/CMakeLists.txt (cli.cmake registers them only once).
include(${CMAKE_SOURCE_DIR}/tests/cli/cli.cmake)
