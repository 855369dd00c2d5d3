# The `understory` program: serve, generate, render, bench, recipe.
# Every .c here is part of it; server/*.c modules use the srv_ prefix.
file(GLOB US_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_executable(understory ${US_SOURCES})
target_include_directories(understory PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(understory PRIVATE understory_gen PkgConfig::MHD PkgConfig::CJSON
                      OpenSSL::Crypto ZLIB::ZLIB Threads::Threads)
if(TARGET understory_render)
  target_link_libraries(understory PRIVATE understory_render)
endif()
