# deploy/redis.Dockerfile - Redis 7 from Debian's redis-server package, a
# stand-in for the public redis:7-bookworm image where no registry is
# reachable (docs/deploy.md). Same interface as far as deploy/compose.yaml
# and deploy/k8s/redis.yaml use it: `redis-server` and `redis-cli` on the
# PATH, arguments alone ("--appendonly yes") run redis-server, working
# directory and volume /data, user redis = uid/gid 999, port 6379, and no
# protected mode (the public image turns it off too: the store is reached
# over the container network, without a password unless one is set).
# Build (context: deploy/):
#   podman build --format docker --build-arg DEBIAN_IMAGE=localhost/understory-debian:bookworm \
#       -f deploy/redis.Dockerfile -t localhost/understory-redis:7 deploy
ARG DEBIAN_IMAGE=debian:bookworm-slim
FROM ${DEBIAN_IMAGE}
# policy-rc.d (unless the base has one): package scripts start no service
# during the build.
# The user first, with the public image's ids, so the package keeps it.
RUN groupadd --system --gid 999 redis \
 && useradd --system --uid 999 --gid redis --home-dir /data --shell /usr/sbin/nologin redis \
 && rc_policy=/usr/sbin/policy-rc.d && if [ -e $rc_policy ]; then rc_policy=; else \
        printf '#!/bin/sh\nexit 101\n' > $rc_policy && chmod 0755 $rc_policy; fi \
 && apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends redis-server \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log $rc_policy \
 && install -d -o redis -g redis -m 0750 /data \
 && printf '%s\n' '#!/bin/sh' \
        '# Arguments that are options (or a .conf file) are given to redis-server;' \
        '# without a configuration file, protected mode is off as in the public image.' \
        'set -e' \
        'case $1 in -*|*.conf) set -- redis-server "$@" ;; esac' \
        'if [ "$1" = redis-server ] || [ "$1" = /usr/bin/redis-server ]; then' \
        '    case " $* " in *" --protected-mode "*) ;; *) set -- "$@" --protected-mode no ;; esac' \
        'fi' \
        'exec "$@"' > /usr/local/bin/redis-entrypoint \
 && chmod 0755 /usr/local/bin/redis-entrypoint
USER redis:redis
WORKDIR /data
VOLUME ["/data"]
EXPOSE 6379
HEALTHCHECK --interval=5s --timeout=3s --retries=10 CMD ["redis-cli", "ping"]
ENTRYPOINT ["/usr/local/bin/redis-entrypoint"]
CMD ["redis-server"]
