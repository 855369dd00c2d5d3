# Tests in tiers, all under ctest. Each tier lives in its own folder.
#   unit/    one executable per test_*.c, linked with the library it tests
#   golden/  determinism: digests across builds
#   cli/     the command-line programs (generate, recipe, default map)
#   fuzz/    libFuzzer targets (clang), run for a bounded time
#   http/    black-box tests: the real server on a free loopback port + curl
#   render/  image checks of server-side renders
#   gltf/    the binary glTF export: writer, validator, assimp, three.js
#   web/     browser tests in Chromium (playwright-core)
#   viewer/  native viewer under Xvfb
#   deploy/  replicas + redis + nginx
#   hostile/ raw-socket attacks, slow clients, crash-point injection (label hostile;
#            its load harnesses are labelled bench and stress)
#   container/  the images of deploy/ built and run (Podman, podman-compose)
foreach(tier unit golden cli fuzz http render gltf web viewer deploy hostile container)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tier}/CMakeLists.txt)
    add_subdirectory(${tier})
  endif()
endforeach()
