# Build-time helpers; never installed.
add_executable(bin2c bin2c.c)
set_target_properties(bin2c PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
# mkmap: the project's deterministic default scene-map generator
# (assets/default-map.png; docs/default-map.md). Run by hand:
#   build/tools/mkmap assets/default-map.png
add_executable(mkmap mkmap.c)
target_link_libraries(mkmap PRIVATE PNG::PNG m)
set_target_properties(mkmap PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
# mkconstants: the shared constants (assets/constants.json) as the C header
# uc_constants.h (made at build time, see ../CMakeLists.txt) and the page's
# web/js/constants.js (committed; docs/rendering.md, "Shared constants").
add_executable(mkconstants mkconstants.c)
target_link_libraries(mkconstants PRIVATE PkgConfig::CJSON m)
set_target_properties(mkconstants PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
