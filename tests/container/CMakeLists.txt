# Container tier (label `container`): the images of deploy/ built and run for
# real with Podman, no image registry needed (docs/deploy.md):
#   container.images  the Debian base image from Debian's archive
#                     (deploy/debian-base.sh, cached a week on this machine),
#                     the server, Redis and nginx images built FROM it; what
#                     they declare (fixture of the two tests below)
#   container.image   the server image run read-only as non-root: health,
#                     readiness with Mesa rendering, scene blobs identical to
#                     this build's, render.png, data volume, SIGTERM timing
#   container.stack   deploy/compose.yaml under podman-compose: the scale-out
#                     checks of tests/deploy/checks.sh through its nginx,
#                     `podman kill` under load, the stack restarted
# Each script exits 77 (skipped, with the reason) where no container engine
# runs. They share the machine's container storage: one at a time.
find_program(BASH_PROGRAM bash REQUIRED)
set(_ct ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME container.images COMMAND ${BASH_PROGRAM} ${_ct}/images.sh)
set_tests_properties(container.images PROPERTIES LABELS container TIMEOUT 2400 SKIP_RETURN_CODE 77
                     FIXTURES_SETUP container_images RESOURCE_LOCK container)
add_test(NAME container.image COMMAND ${BASH_PROGRAM} ${_ct}/image.sh $<TARGET_FILE:understory>)
set_tests_properties(container.image PROPERTIES LABELS container TIMEOUT 600 SKIP_RETURN_CODE 77
                     FIXTURES_REQUIRED container_images RESOURCE_LOCK container)
add_test(NAME container.stack COMMAND ${BASH_PROGRAM} ${_ct}/stack.sh)
set_tests_properties(container.stack PROPERTIES LABELS container TIMEOUT 900 SKIP_RETURN_CODE 77
                     FIXTURES_REQUIRED container_images RESOURCE_LOCK container)
