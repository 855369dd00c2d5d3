# The `understory` program: serve, generate, render, bench, recipe.
# Every .c here is part of it; server/*.c modules use the srv_ prefix.
file(GLOB US_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
set(US_EMBED)
understory_embed(US_EMBED srv_openapi_json ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json)
add_executable(understory ${US_SOURCES} ${US_EMBED})
target_include_directories(understory PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(understory PRIVATE understory_gen PkgConfig::MHD PkgConfig::CJSON
                      OpenSSL::Crypto ZLIB::ZLIB Threads::Threads)
target_link_libraries(understory PRIVATE understory_render PkgConfig::EGL)
# Redis store backend (srv_store_redis.c): compiled in when hiredis is found;
# without it `--store redis://...` reports that the build lacks Redis support.
if(HIREDIS_FOUND)
  target_link_libraries(understory PRIVATE PkgConfig::HIREDIS)
  target_compile_definitions(understory PRIVATE UNDERSTORY_HAVE_HIREDIS=1)
endif()
# Paths the server falls back to when not given --web-root / --vendor-root.
target_compile_definitions(understory PRIVATE UNDERSTORY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# Headless rendering (RENDER): EGL is linked; OSMesa is dlopen'ed at run time
# only when that backend is tried (server/headless.c), hence libdl.
target_link_libraries(understory PRIVATE ${CMAKE_DL_LIBS})
