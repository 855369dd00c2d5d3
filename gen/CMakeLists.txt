# understory_gen: the generation library. Pure C, no GL, no HTTP, no globals.
file(GLOB UG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
set(UG_EMBED)
understory_embed(UG_EMBED ug_embedded_default_map ${CMAKE_SOURCE_DIR}/assets/default-map.png)
add_library(understory_gen STATIC ${UG_SOURCES} ${UG_EMBED})
target_include_directories(understory_gen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
add_dependencies(understory_gen understory_constants)   # uc_constants.h
target_link_libraries(understory_gen PUBLIC PNG::PNG ZLIB::ZLIB OpenSSL::Crypto PkgConfig::CJSON
                      Threads::Threads m)
