# understory-viewer: the native viewer (GLFW window, OpenGL ES 3.0 context,
# the shared renderer, libcurl for the server). docs/viewer.md.
#   understory_viewer_core  everything but the window (HTTP, manifest, scene,
#                           camera, options): also linked by tests/viewer
#   understory-viewer       main.c: window, input, loop; vw_world_main.c: the --world loop
add_library(understory_viewer_core STATIC
  vw_http.c vw_manifest.c vw_scene.c vw_camera.c vw_options.c vw_loader.c vw_assets.c vw_world.c)
target_include_directories(understory_viewer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(understory_viewer_core PUBLIC understory_render understory_gen
                      PkgConfig::CURL PkgConfig::CJSON Threads::Threads m)

add_executable(understory-viewer main.c vw_world_main.c)
target_link_libraries(understory-viewer PRIVATE understory_viewer_core PkgConfig::GLFW3 m)
