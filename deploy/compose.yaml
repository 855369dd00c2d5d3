# deploy/compose.yaml - Understory scaled out on one Docker or Podman host:
# Redis (the shared store), three stateless replicas, nginx (load balancer
# and cache) in front on http://localhost:8080.
#
#   docker compose -f deploy/compose.yaml up --build -d
#   curl -s localhost:8080/healthz
#   curl -s --data-binary @map.png -H 'Content-Type: image/png' localhost:8080/v1/maps
#   docker compose -f deploy/compose.yaml down        (add -v to drop the volumes)
#
# The images are the public redis:7-bookworm and nginx:1.25-bookworm unless
# these variables name others; without a registry, build the stand-ins from
# Debian's packages (deploy/redis.Dockerfile, deploy/nginx.Dockerfile) and
# run podman-compose (docs/deploy.md has both sequences, as tested by
# tests/container/stack.sh):
#   UNDERSTORY_IMAGE         the server image          [understory:latest]
#   UNDERSTORY_DEBIAN_IMAGE  base of its build stages  [debian:bookworm-slim]
#   UNDERSTORY_REDIS_IMAGE   Redis                     [redis:7-bookworm]
#   UNDERSTORY_NGINX_IMAGE   nginx                     [nginx:1.25-bookworm]
#   UNDERSTORY_PUBLISH       host side of nginx's port [8080], e.g. 127.0.0.1:18080
#
# Paths are relative to this file (deploy/); the build context is the
# repository root. Configuration shared by the replicas is in the
# `x-understory` block; one replica per service so nginx balances across
# three named upstreams with their own passive health state.

name: understory

x-understory: &understory
  image: ${UNDERSTORY_IMAGE:-understory:latest}
  build:
    context: ..
    dockerfile: deploy/Dockerfile
    args:
      DEBIAN_IMAGE: ${UNDERSTORY_DEBIAN_IMAGE:-debian:bookworm-slim}
  # The image's ENTRYPOINT is `understory`; these are `serve` options.
  command:
    - serve
    - --host=0.0.0.0
    - --port=8080
    # Local data dir: only a scratch area with a Redis store (maps and
    # recipes live in Redis); kept in the container.
    - --data=/var/lib/understory
    - --store=redis://redis:6379/0
    - --threads=8
    - --cache-mb=512
    - --render-backend=auto
    - --render-threads=1
    - --web-root=/usr/share/understory/web
    - --vendor-root=/usr/share/understory/node_modules
  environment:
    # Set to require "Authorization: Bearer <token>" on uploads:
    #   UNDERSTORY_TOKEN: change-me   (then add --token=$${UNDERSTORY_TOKEN})
    # Password of a Redis that needs AUTH (read by the Redis store backend):
    UNDERSTORY_REDIS_PASSWORD: ""
  depends_on:
    redis:
      condition: service_healthy
  restart: unless-stopped
  # Nothing is written outside the data directory (a volume of the image).
  read_only: true
  # SIGTERM lets the server finish its requests (--shutdown-timeout 10 s).
  stop_signal: SIGTERM
  stop_grace_period: 15s
  # The image's HEALTHCHECK (GET /healthz) applies; nginx waits for it.
  expose:
    - "8080"
  deploy:
    resources:
      limits:
        cpus: "2"
        memory: 1g
  # To render on an NVIDIA GPU (see deploy/Dockerfile), add to a replica:
  #   environment:
  #     NVIDIA_DRIVER_CAPABILITIES: graphics,compute,utility
  #   deploy:
  #     resources:
  #       reservations:
  #         devices: [{ driver: nvidia, count: 1, capabilities: [gpu] }]
  # and change --render-backend=auto to --render-backend=egl-device.

services:
  redis:
    image: ${UNDERSTORY_REDIS_IMAGE:-redis:7-bookworm}
    # AOF persistence so uploaded maps survive a Redis restart; memory
    # capped; never evict (the store's quotas keep it within the cap, and
    # evicting an uploaded map would break content addressing).
    command:
      - redis-server
      - --appendonly
      - "yes"
      - --maxmemory
      - 2gb
      - --maxmemory-policy
      - noeviction
    volumes:
      - redis-data:/data
    read_only: true
    # Redis writes its AOF on SIGTERM before it exits.
    stop_grace_period: 15s
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  replica1:
    <<: *understory
  replica2:
    <<: *understory
  replica3:
    <<: *understory

  nginx:
    image: ${UNDERSTORY_NGINX_IMAGE:-nginx:1.25-bookworm}
    # deploy/nginx.conf is a template: the image's entrypoint substitutes
    # these variables (envsubst) into /tmp/nginx.conf, then runs nginx on it.
    command: ["nginx", "-c", "/tmp/nginx.conf", "-g", "daemon off;"]
    environment:
      NGINX_ENVSUBST_TEMPLATE_DIR: /etc/nginx/templates
      NGINX_ENVSUBST_OUTPUT_DIR: /tmp
      UNDERSTORY_PROXY_LISTEN: "8080"
      UNDERSTORY_REPLICA_1: replica1:8080
      UNDERSTORY_REPLICA_2: replica2:8080
      UNDERSTORY_REPLICA_3: replica3:8080
      NGINX_STATE_DIR: /var/cache/nginx
      NGINX_ACCESS_LOG: /dev/stdout
    volumes:
      - ./nginx.conf:/etc/nginx/templates/nginx.conf.template:ro
      - nginx-cache:/var/cache/nginx
    # The filled-in template goes to /tmp; the cache is a volume.
    read_only: true
    tmpfs:
      - /tmp
    # Unprivileged: uid 101 is the image's `nginx` user, owner of
    # /var/cache/nginx; it listens on 8080 (no root needed).
    user: "101:101"
    ports:
      - "${UNDERSTORY_PUBLISH:-8080}:8080"
    depends_on:
      replica1: { condition: service_healthy }
      replica2: { condition: service_healthy }
      replica3: { condition: service_healthy }
    healthcheck:
      test: ["CMD", "curl", "-fsS", "-o", "/dev/null", "http://127.0.0.1:8080/nginx-healthz"]
      interval: 10s
      timeout: 3s
      retries: 3
    restart: unless-stopped

volumes:
  redis-data:
  nginx-cache:
