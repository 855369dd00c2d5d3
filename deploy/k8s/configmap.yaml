# deploy/k8s/configmap.yaml - configuration of the replicas. The Deployment
# loads every key as an environment variable (envFrom) and passes them as
# `understory serve` options through $(VAR) in its args; change a value and
# restart the rollout (`kubectl rollout restart deployment/understory`).
apiVersion: v1
kind: ConfigMap
metadata:
  name: understory-config
  labels:
    app.kubernetes.io/name: understory
data:
  # The shared store: the Redis StatefulSet of redis.yaml (Service `redis`),
  # database 0. For a managed Redis, put its host and port here and its
  # password in the Secret `understory-redis` (key `password`). The backend
  # speaks plain TCP (no TLS): use a private endpoint or a TLS sidecar.
  UNDERSTORY_STORE: "redis://redis:6379/0"
  # HTTP worker threads and scene cache (MiB). The memory limit in
  # deployment.yaml is the cache plus ~300 MiB of working memory.
  UNDERSTORY_THREADS: "8"
  UNDERSTORY_CACHE_MB: "256"
  # Rendering: auto tries egl-device, then egl-surfaceless (Mesa llvmpipe on
  # CPU nodes), then osmesa. On NVIDIA GPU nodes use egl-device (see the
  # notes in deploy/Dockerfile and deployment.yaml).
  UNDERSTORY_RENDER_BACKEND: "auto"
  UNDERSTORY_RENDER_THREADS: "1"
  # Quotas on stored maps, enforced atomically in Redis for all replicas.
  UNDERSTORY_MAX_MAPS: "10000"
  UNDERSTORY_MAX_MAP_BYTES: "1G"
  UNDERSTORY_MAX_RECIPES: "10000"
  # Idle connection timeout and drain time on SIGTERM (seconds); the
  # Deployment's terminationGracePeriodSeconds is larger than preStop +
  # shutdown timeout.
  UNDERSTORY_CONNECTION_TIMEOUT: "30"
  UNDERSTORY_SHUTDOWN_TIMEOUT: "10"
