# understory_render: the renderer (no window, no context).
file(GLOB UR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(understory_render STATIC ${UR_SOURCES})
target_include_directories(understory_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(understory_render PUBLIC understory_gen)
