# understory-viewer: the native viewer (GLFW window, OpenGL ES 3.0 context,
# the shared renderer, libcurl for the server). docs/viewer.md.
#   understory_viewer_core  everything but the window (HTTP, manifest, scene,
#                           camera, options): also linked by tests/viewer
#   understory-viewer       main.c: window, input, loop
# While the renderer or the library's serialisation are not written yet the
# viewer cannot link: skip it then, saying why (VIEWER_DEV_STUBS=file.c
# supplies missing symbols for development builds).
set(VW_NEEDS "render:ur_renderer_draw_rgba" "gen:ug_manifest_json" "gen:ug_scene_generate")
set(VW_MISSING)
foreach(need ${VW_NEEDS})
  string(REPLACE ":" ";" parts ${need})
  list(GET parts 0 dir)
  list(GET parts 1 sym)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${dir}/*.c)
  set(found FALSE)
  foreach(src ${srcs})
    file(STRINGS ${src} hit REGEX "^([a-z].*[ *])?${sym}\\(")
    if(hit)
      set(found TRUE)
    endif()
  endforeach()
  if(NOT found)
    list(APPEND VW_MISSING ${sym})
  endif()
endforeach()
if(VW_MISSING AND NOT VIEWER_DEV_STUBS)
  message(STATUS "viewer: not built yet, missing ${VW_MISSING}")
  return()
endif()
add_library(understory_viewer_core STATIC
  vw_http.c vw_manifest.c vw_scene.c vw_camera.c vw_options.c vw_loader.c)
target_include_directories(understory_viewer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(understory_viewer_core PUBLIC understory_render understory_gen
                      PkgConfig::CURL PkgConfig::CJSON Threads::Threads m)
if(VIEWER_DEV_STUBS)  # development only: link before the libraries exist
  target_sources(understory_viewer_core PRIVATE ${VIEWER_DEV_STUBS})
endif()

add_executable(understory-viewer main.c)
target_link_libraries(understory-viewer PRIVATE understory_viewer_core PkgConfig::GLFW3 m)
