# understory_render: the renderer (no window, no context) and its assets
# (generated textures and models, the GLSL ES 3.00 shaders of shaders/) and
# asset packs (ur_pack: the JSON document; ur_image/ur_jpeg: texture files;
# ur_asset_cache, ur_assetset: decoded packs, shared and bounded).
file(GLOB UR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
set(UR_EMBED)
foreach(sh terrain.vert terrain.frag foliage.vert foliage.frag)
  string(REPLACE "." "_" sym "ur_shader_${sh}")
  understory_embed(UR_EMBED ${sym} ${CMAKE_SOURCE_DIR}/shaders/${sh})
endforeach()
add_library(understory_render STATIC ${UR_SOURCES} ${UR_EMBED})
target_include_directories(understory_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# GL headers only (types and enums): every GL function is loaded at run time
# through the caller's getproc, so the library links no GL library.
target_include_directories(understory_render PRIVATE ${GLESV2_INCLUDE_DIRS})
target_link_libraries(understory_render PUBLIC understory_gen PNG::PNG PkgConfig::JPEG PkgConfig::CJSON
                      Threads::Threads m)
