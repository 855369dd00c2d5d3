# Deploy tier (label `deploy`): the Redis store backend against a real
# redis-server, and the scale-out test (redis + three replicas + nginx from
# deploy/nginx.conf). The scripts skip (exit 77) when a tool is missing.
find_program(BASH_PROGRAM bash REQUIRED)

if(HIREDIS_FOUND)
  # The store modules linked straight into their test (no HTTP server).
  set(svc ${CMAKE_SOURCE_DIR}/server/service)
  add_executable(test_store_redis test_store_redis.c ${svc}/store_redis.c ${svc}/store.c
                 ${svc}/store_dir.c ${svc}/fs.c)
  target_include_directories(test_store_redis PRIVATE ${svc} ${CMAKE_SOURCE_DIR}/gen)
  target_compile_definitions(test_store_redis PRIVATE UNDERSTORY_HAVE_HIREDIS=1)
  target_link_libraries(test_store_redis PRIVATE understory_gen PkgConfig::HIREDIS Threads::Threads m)
  set_target_properties(test_store_redis PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME deploy.store_redis
           COMMAND ${BASH_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/store_redis.sh $<TARGET_FILE:test_store_redis>)
  set_tests_properties(deploy.store_redis PROPERTIES LABELS deploy TIMEOUT 120 SKIP_RETURN_CODE 77)
endif()

# Static checks of deploy/compose.yaml, deploy/k8s/*.yaml, the Dockerfile and
# the systemd unit (python3-yaml); option names checked against the binary.
find_program(DEPLOY_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT DEPLOY_PYTHON3)
  find_program(DEPLOY_PYTHON3 python3)
endif()
if(DEPLOY_PYTHON3)
  add_test(NAME deploy.manifests
           COMMAND ${DEPLOY_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/manifests.py ${CMAKE_SOURCE_DIR} $<TARGET_FILE:understory>)
  set_tests_properties(deploy.manifests PROPERTIES LABELS deploy TIMEOUT 60)
endif()

# Kubernetes manifests against the API schemas of the Kubernetes version they
# target (npm kubernetes-models, offline), unknown fields rejected.
find_program(DEPLOY_NODE NAMES node nodejs)
if(DEPLOY_NODE)
  add_test(NAME deploy.k8s_schema
           COMMAND ${DEPLOY_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/k8s_schema.mjs ${CMAKE_SOURCE_DIR})
  set_tests_properties(deploy.k8s_schema PROPERTIES LABELS deploy TIMEOUT 60)
else()
  message(WARNING "node not found: deploy.k8s_schema is not registered")
endif()

# Scale-out on loopback: redis-server + three replicas + nginx from
# deploy/nginx.conf (placeholders substituted), failover, Redis outage; the
# checks themselves are tests/deploy/checks.sh, shared with the container tier.
add_test(NAME deploy.scaleout
         COMMAND ${BASH_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/scaleout.sh $<TARGET_FILE:understory>)
set_tests_properties(deploy.scaleout PROPERTIES LABELS deploy TIMEOUT 240 SKIP_RETURN_CODE 77
                     ENVIRONMENT "UNDERSTORY_BIN=$<TARGET_FILE:understory>")

# Benchmark (label `bench`, reports figures, asserts nothing): requests/s of
# a blob + render mix through nginx with 1, 2 and 3 replicas, cache hit ratio.
add_test(NAME bench.deploy_scaleout
         COMMAND ${BASH_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/bench.sh $<TARGET_FILE:understory>)
set_tests_properties(bench.deploy_scaleout PROPERTIES LABELS bench TIMEOUT 900 SKIP_RETURN_CODE 77)
