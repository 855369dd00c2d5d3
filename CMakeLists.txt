# Understory: deterministic procedural undergrowth.
#   cmake -S . -B build && cmake --build build     -> build/bin/understory, build/bin/understory-viewer
# Options:
#   UNDERSTORY_WERROR    treat warnings as errors (CI turns it on)
#   UNDERSTORY_SANITIZE  build everything with AddressSanitizer + UndefinedBehaviorSanitizer
#   UNDERSTORY_FUZZ      build libFuzzer targets (needs clang)
cmake_minimum_required(VERSION 3.20)
project(understory VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
# -O2 for RelWithDebInfo (CMake's default is -O2 -g already); keep asserts.
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g")

option(UNDERSTORY_WERROR "Treat warnings as errors" OFF)
option(UNDERSTORY_SANITIZE "Build with ASan + UBSan" OFF)
option(UNDERSTORY_FUZZ "Build libFuzzer targets (clang only)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# Determinism: no fast-math, no contraction of a*b+c into FMA (results would
# differ between machines and optimisation levels).
add_compile_options(-Wall -Wextra -Wshadow -Wconversion -ffp-contract=off -fno-fast-math
                    -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE)
if(UNDERSTORY_WERROR)
  add_compile_options(-Werror)
endif()
if(UNDERSTORY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
# libjpeg-turbo (the libjpeg API; JCS_EXT_RGBA): JPEG textures of asset packs
pkg_check_modules(JPEG REQUIRED IMPORTED_TARGET libjpeg)
# libmicrohttpd: the 1.0.1 that scripts/libmicrohttpd.sh builds into .deps/mhd
# from Debian's source package when it is there (correct HTTP framing), else
# the system's (Debian 12: 0.9.75, with the limits docs/api.md names).
option(UNDERSTORY_SYSTEM_MHD "Use the system libmicrohttpd even when .deps/mhd exists" OFF)
if(NOT UNDERSTORY_SYSTEM_MHD AND EXISTS ${CMAKE_SOURCE_DIR}/.deps/mhd/lib/pkgconfig/libmicrohttpd.pc)
  set(ENV{PKG_CONFIG_PATH} "${CMAKE_SOURCE_DIR}/.deps/mhd/lib/pkgconfig:$ENV{PKG_CONFIG_PATH}")
endif()
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)
message(STATUS "libmicrohttpd ${MHD_VERSION} (${MHD_LIBDIR})")
pkg_check_modules(CURL REQUIRED IMPORTED_TARGET libcurl)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GLESV2 REQUIRED IMPORTED_TARGET glesv2)
pkg_check_modules(GLFW3 IMPORTED_TARGET glfw3)
pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
pkg_check_modules(HIREDIS IMPORTED_TARGET hiredis)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(Embed)

add_subdirectory(tools)    # build-time helpers (bin2c, map generator)
# The shared constants (docs/rendering.md, "Shared constants"): one source,
# assets/constants.json, made into generated/uc_constants.h here (gen, render,
# viewer and server include it through understory_gen) and into the committed
# web/js/constants.js by `cmake --build build --target constants_js` (the test
# unit.constants_js fails while the committed file differs).
set(UC_JSON ${CMAKE_SOURCE_DIR}/assets/constants.json)
set(UC_HEADER ${CMAKE_BINARY_DIR}/generated/uc_constants.h)
add_custom_command(OUTPUT ${UC_HEADER}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/generated
  COMMAND mkconstants --c ${UC_HEADER} ${UC_JSON}
  DEPENDS mkconstants ${UC_JSON}
  COMMENT "Generating uc_constants.h from assets/constants.json" VERBATIM)
add_custom_target(understory_constants DEPENDS ${UC_HEADER})
add_custom_target(constants_js
  COMMAND mkconstants --js ${CMAKE_SOURCE_DIR}/web/js/constants.js ${UC_JSON}
  DEPENDS mkconstants ${UC_JSON}
  COMMENT "Writing web/js/constants.js from assets/constants.json" VERBATIM)
add_subdirectory(gen)      # generation library: pure C, no GL, no HTTP, no globals
add_subdirectory(render)   # renderer: draws into the caller's current GLES 3 context
add_subdirectory(server)   # the `understory` program: serve, generate, render, bench
if(GLFW3_FOUND AND EXISTS ${CMAKE_SOURCE_DIR}/viewer/CMakeLists.txt)
  add_subdirectory(viewer) # `understory-viewer` (GLFW)
else()
  message(WARNING "glfw3 (or viewer/) not found: understory-viewer is not built")
endif()

enable_testing()
add_subdirectory(tests)
