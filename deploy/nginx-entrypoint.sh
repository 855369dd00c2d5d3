#!/bin/sh
# deploy/nginx-entrypoint.sh - entrypoint of deploy/nginx.Dockerfile: what the
# public nginx image's entrypoint does with templates, so deploy/compose.yaml
# and deploy/k8s/proxy.yaml work unchanged with either image. When the
# command is nginx, every NGINX_ENVSUBST_TEMPLATE_DIR/**/*.template
# (NGINX_ENVSUBST_TEMPLATE_SUFFIX) is written to NGINX_ENVSUBST_OUTPUT_DIR
# under the same relative path without the suffix, with envsubst replacing
# only ${NAME}s of variables that are set (so nginx's own $variables stay);
# NGINX_ENVSUBST_FILTER, if set, limits them to names matching that regex.
set -eu
if [ "${1:-}" = nginx ] || [ "${1:-}" = nginx-debug ]; then
    tdir=${NGINX_ENVSUBST_TEMPLATE_DIR:-/etc/nginx/templates}
    odir=${NGINX_ENVSUBST_OUTPUT_DIR:-/etc/nginx/conf.d}
    suffix=${NGINX_ENVSUBST_TEMPLATE_SUFFIX:-.template}
    filter=${NGINX_ENVSUBST_FILTER:-}
    if [ -d "$tdir" ]; then
        if [ ! -w "$odir" ]; then
            echo "nginx-entrypoint: $odir is not writable, templates of $tdir not filled in" >&2
        else
            defined=$(awk 'END { for (n in ENVIRON) if (n ~ /^[A-Za-z_][A-Za-z0-9_]*$/) print n }' < /dev/null \
                      | grep -E -- "${filter:-.}" | sed 's/.*/${&}/' | tr '\n' ' ')
            find "$tdir" -follow -type f -name "*$suffix" -print | while read -r t; do
                rel=${t#"$tdir"/}
                out=$odir/${rel%"$suffix"}
                mkdir -p "$(dirname "$out")"
                envsubst "$defined" < "$t" > "$out"
                echo "nginx-entrypoint: $t -> $out" >&2
            done
        fi
    fi
fi
exec "$@"
