# The `understory` program, in four layers (each a static library, so the
# dependencies are what CMake links, and tests link the layer they test):
#   http/      understory_http      libmicrohttpd glue: request parsing, the route
#                                   table's checks, replies (gzip, ETag, CORS)
#   service/   understory_service   scenes, maps, recipes, renders, cache, store,
#                                   metrics: no HTTP
#   platform/  understory_platform  off-screen GL contexts (EGL device, EGL
#                                   surfaceless, OSMesa) + the renderer
#   api/       understory_api       the REST API: route table and handlers
#                                   (http + service)
#   commands/  the executable: serve, generate, render, bench, recipe
# Nothing in http/ knows the API; nothing in service/ knows HTTP.

add_library(understory_http STATIC http/http_server.c http/http_reply.c http/http_route.c
            http/http_parse.c)
target_include_directories(understory_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/http)
target_link_libraries(understory_http PUBLIC PkgConfig::MHD PRIVATE understory_gen PkgConfig::CJSON
                      OpenSSL::Crypto ZLIB::ZLIB)

add_library(understory_platform STATIC platform/headless.c platform/egl.c platform/egl_device.c
            platform/egl_surfaceless.c platform/osmesa.c)
target_include_directories(understory_platform PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/platform)
target_link_libraries(understory_platform PUBLIC understory_render understory_gen
                      PRIVATE PkgConfig::EGL ${CMAKE_DL_LIBS})

file(GLOB SVC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/service/*.c)
add_library(understory_service STATIC ${SVC_SOURCES})
target_include_directories(understory_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/service)
target_link_libraries(understory_service PUBLIC understory_gen understory_render
                      PRIVATE understory_platform Threads::Threads)
# Redis store backend (store_redis.c): compiled in when hiredis is found;
# without it `--store redis://...` reports that the build lacks Redis support.
if(HIREDIS_FOUND)
  target_link_libraries(understory_service PRIVATE PkgConfig::HIREDIS)
  target_compile_definitions(understory_service PRIVATE UNDERSTORY_HAVE_HIREDIS=1)
endif()

set(API_EMBED)
understory_embed(API_EMBED srv_openapi_json ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json)
file(GLOB API_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/api/*.c)
add_library(understory_api STATIC ${API_SOURCES} ${API_EMBED})
target_include_directories(understory_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/api)
target_link_libraries(understory_api PUBLIC understory_http understory_service
                      PRIVATE understory_platform PkgConfig::CJSON)

file(GLOB CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.c)
add_executable(understory ${CMD_SOURCES})
target_link_libraries(understory PRIVATE understory_api understory_service understory_platform
                      understory_http understory_gen understory_render Threads::Threads)
# Paths the server falls back to when not given --web-root / --vendor-root.
target_compile_definitions(understory PRIVATE UNDERSTORY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
