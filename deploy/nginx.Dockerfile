# deploy/nginx.Dockerfile - nginx from Debian's package, a stand-in for the
# public nginx:1.25-bookworm image where no registry is reachable
# (docs/deploy.md). Same interface as far as deploy/compose.yaml and
# deploy/k8s/proxy.yaml use it: `nginx` on the PATH; the entrypoint fills in
# the templates of NGINX_ENVSUBST_TEMPLATE_DIR (*.template) into
# NGINX_ENVSUBST_OUTPUT_DIR with envsubst, substituting only variables that
# are set, when the command is nginx (deploy/nginx-entrypoint.sh); user nginx
# = uid/gid 101 owning /var/cache/nginx; logs on stdout/stderr; curl for
# health checks; SIGQUIT (graceful) as the stop signal.
# Build (context: deploy/):
#   podman build --format docker --build-arg DEBIAN_IMAGE=localhost/understory-debian:bookworm \
#       -f deploy/nginx.Dockerfile -t localhost/understory-nginx:1.22 deploy
ARG DEBIAN_IMAGE=debian:bookworm-slim
FROM ${DEBIAN_IMAGE}
# policy-rc.d (unless the base has one): package scripts start no service
# during the build.
RUN groupadd --system --gid 101 nginx \
 && useradd --system --uid 101 --gid nginx --home-dir /nonexistent --no-create-home \
        --shell /usr/sbin/nologin nginx \
 && rc_policy=/usr/sbin/policy-rc.d && if [ -e $rc_policy ]; then rc_policy=; else \
        printf '#!/bin/sh\nexit 101\n' > $rc_policy && chmod 0755 $rc_policy; fi \
 && apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends nginx gettext-base curl ca-certificates \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log $rc_policy \
 && rm -f /etc/nginx/sites-enabled/default \
 && ln -sf /dev/stdout /var/log/nginx/access.log \
 && ln -sf /dev/stderr /var/log/nginx/error.log \
 && install -d -o nginx -g nginx -m 0755 /var/cache/nginx /etc/nginx/templates \
 && chown nginx:nginx /etc/nginx/conf.d
COPY nginx-entrypoint.sh /usr/local/bin/nginx-entrypoint
EXPOSE 80
STOPSIGNAL SIGQUIT
ENTRYPOINT ["/usr/local/bin/nginx-entrypoint"]
CMD ["nginx", "-g", "daemon off;"]
