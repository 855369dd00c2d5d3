#!/usr/bin/env bash
# store_redis.sh TEST_BINARY - runs the Redis store backend's C test
# (test_store_redis.c) against a private redis-server on a free port, which
# the test stops and restarts through REDIS_STOP / REDIS_START.
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/lib.sh"
need redis-server redis-cli python3
trap deploy_cleanup EXIT
redis_start
export REDIS_PORT
# The child shells re-enter lib.sh's functions with the same $T and port.
cat > "$T/env.sh" <<ENV
T='$T'
PY='$PY'
REDIS_PORT='$REDIS_PORT'
$(declare -f free_port redis_start redis_stop)
ENV
export REDIS_STOP="bash -c '. \"$T/env.sh\" && redis_stop'"
export REDIS_START="bash -c '. \"$T/env.sh\" && redis_start'"
export REDIS_PAUSE="kill -STOP \$(cat '$T/redis/redis.pid')"
export REDIS_RESUME="kill -CONT \$(cat '$T/redis/redis.pid')"
"$1"
