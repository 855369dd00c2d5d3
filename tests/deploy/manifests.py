#!/usr/bin/env python3
"""manifests.py - static checks of the deployment files in deploy/.

Parses deploy/compose.yaml and every deploy/k8s/*.yaml (python3-yaml) and
checks the fields the running system depends on: probe paths and ports,
resources, image, replica counts and HPA bounds, ConfigMap references and
$(VAR) expansions, label selectors, Service ports, the nginx template's
placeholders being set wherever it is used; that the Dockerfile's runtime
stage installs the Debian package of every library the built program links
(objdump, ldd, dpkg -S), or computes that list in its build stage; that
every stage of the three Dockerfiles starts FROM ${DEBIAN_IMAGE}; that
compose's images are variables defaulting to the public images, its roots
read-only; and that every `understory serve` option written in
compose, Kubernetes, the Dockerfile and the systemd unit is one the built
program accepts (its --help).

Usage: manifests.py SOURCE_DIR [UNDERSTORY_BIN]
Exit status 0 when every check passes, 1 otherwise (each failure printed).
The schema validation of the Kubernetes objects is k8s_schema.mjs; the images
are built and run by the container tier (tests/container).
"""
import os
import re
import subprocess
import sys

import yaml

SRC = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "../.."))
BIN = sys.argv[2] if len(sys.argv) > 2 else os.environ.get("UNDERSTORY_BIN", "")
DEPLOY = os.path.join(SRC, "deploy")
failures = []
passed = 0


def check(cond, what):
    global passed
    if cond:
        passed += 1
    else:
        failures.append(what)
        print("FAIL: " + what)
    return cond


def load_all(path):
    with open(path) as f:
        return [d for d in yaml.safe_load_all(f) if d is not None]


# ---- options the server accepts ---------------------------------------------
def serve_options():
    if not BIN or not os.access(BIN, os.X_OK):
        print("note: no UNDERSTORY_BIN: option names are not checked against --help")
        return None
    out = subprocess.run([BIN, "serve", "--help"], capture_output=True, text=True, timeout=30)
    opts = set(re.findall(r"^\s+(--[a-z][a-z0-9-]*)", out.stdout + out.stderr, re.M))
    check("--store" in opts and "--port" in opts, "understory serve --help lists its options")
    return opts


OPTS = serve_options()


def check_serve_args(args, where):
    """args: list of strings after `serve` (either --opt=value or --opt value)."""
    if OPTS is None:
        return
    for a in args:
        if a.startswith("--"):
            name = a.split("=", 1)[0]
            check(name in OPTS, "%s: `%s` is not an option of understory serve" % (where, name))


# ---- the nginx template -------------------------------------------------------
with open(os.path.join(DEPLOY, "nginx.conf")) as f:
    nginx_conf = f.read()
nginx_body = "\n".join(l for l in nginx_conf.splitlines() if not l.lstrip().startswith("#"))
PLACEHOLDERS = sorted(set(re.findall(r"\$\{([A-Z][A-Z0-9_]*)\}", nginx_body)))
check({"UNDERSTORY_PROXY_LISTEN", "UNDERSTORY_REPLICA_1", "NGINX_STATE_DIR"} <= set(PLACEHOLDERS),
      "nginx.conf placeholders found: %s" % PLACEHOLDERS)
check("client_max_body_size 16m;" in nginx_body, "nginx.conf: client_max_body_size 16m (the server's map limit)")
check(re.search(r"proxy_cache_key\s+\"\$request_uri", nginx_body) is not None,
      "nginx.conf: cache key is the full request URI (with the query)")
check("X-Cache-Status $upstream_cache_status" in nginx_body, "nginx.conf: X-Cache-Status header")
check(re.search(r"proxy_next_upstream\s+error\s+timeout", nginx_body) is not None, "nginx.conf: failover")
check(re.search(r"max_fails=\d+\s+fail_timeout=\d+s", nginx_body) is not None, "nginx.conf: passive health")


# ---- compose.yaml -------------------------------------------------------------
compose = load_all(os.path.join(DEPLOY, "compose.yaml"))[0]
svcs = compose.get("services", {})
check({"redis", "replica1", "replica2", "replica3", "nginx"} <= set(svcs),
      "compose: services redis, replica1..3, nginx (got %s)" % sorted(svcs))
for name in ("replica1", "replica2", "replica3"):
    s = svcs.get(name, {})
    b = s.get("build", {})
    ctx = os.path.normpath(os.path.join(DEPLOY, b.get("context", "")))
    check(os.path.isfile(os.path.join(ctx, b.get("dockerfile", "-"))),
          "compose %s: build context + dockerfile exist" % name)
    check(bool(s.get("image")), "compose %s: image" % name)
    cmd = s.get("command", [])
    check(cmd[:1] == ["serve"], "compose %s: command starts with serve" % name)
    check_serve_args(cmd[1:], "compose " + name)
    check("--host=0.0.0.0" in cmd and "--port=8080" in cmd, "compose %s: listens on 0.0.0.0:8080" % name)
    store = [a for a in cmd if a.startswith("--store=")]
    check(store and re.match(r"--store=redis://redis:6379(/\d+)?$", store[0]) is not None,
          "compose %s: --store points at the redis service" % name)
    check(s.get("depends_on", {}).get("redis", {}).get("condition") == "service_healthy",
          "compose %s: waits for a healthy redis" % name)
    check(s.get("stop_grace_period") is not None, "compose %s: stop_grace_period" % name)
check("healthcheck" in svcs.get("redis", {}), "compose redis: healthcheck")
# Images selectable without editing the file, the public ones by default.
for name, var, default in (("replica1", "UNDERSTORY_IMAGE", "understory:latest"),
                           ("redis", "UNDERSTORY_REDIS_IMAGE", "redis:7-bookworm"),
                           ("nginx", "UNDERSTORY_NGINX_IMAGE", "nginx:1.25-bookworm")):
    check(svcs.get(name, {}).get("image") == "${%s:-%s}" % (var, default),
          "compose %s: image ${%s:-%s}" % (name, var, default))
for name in ("replica1", "replica2", "replica3", "redis", "nginx"):
    check(svcs.get(name, {}).get("read_only") is True, "compose %s: read-only root filesystem" % name)
ng = svcs.get("nginx", {})
env = ng.get("environment", {})
for p in PLACEHOLDERS:
    check(p in env, "compose nginx: placeholder %s set" % p)
for i in (1, 2, 3):
    check(env.get("UNDERSTORY_REPLICA_%d" % i) == "replica%d:8080" % i,
          "compose nginx: UNDERSTORY_REPLICA_%d = replica%d:8080" % (i, i))
mounts = ng.get("volumes", [])
check(any(m.split(":")[0] == "./nginx.conf" and m.split(":")[1].startswith("/etc/nginx/templates/") for m in mounts),
      "compose nginx: deploy/nginx.conf mounted as a template")
listen = str(env.get("UNDERSTORY_PROXY_LISTEN", ""))
check(any(str(p).endswith(":" + listen) for p in ng.get("ports", [])), "compose nginx: published port = listen port")
check(ng.get("command", [])[:1] == ["nginx"], "compose nginx: command is nginx (so the entrypoint runs envsubst)")


# ---- Kubernetes -------------------------------------------------------------
K8S = os.path.join(DEPLOY, "k8s")
docs = []
for fn in sorted(os.listdir(K8S)):
    if fn.endswith(".yaml"):
        for d in load_all(os.path.join(K8S, fn)):
            d["_file"] = fn
            docs.append(d)


def find(kind, name=None):
    r = [d for d in docs if d.get("kind") == kind and (name is None or d["metadata"]["name"] == name)]
    return r


def matches(selector, labels):
    return bool(selector) and all(labels.get(k) == v for k, v in selector.items())


kust = find("Kustomization")
check(len(kust) == 1, "k8s: one kustomization.yaml")
if kust:
    res = kust[0].get("resources", [])
    files = sorted(fn for fn in os.listdir(K8S) if fn.endswith(".yaml") and fn != "kustomization.yaml")
    check(sorted(res) == files, "k8s kustomization lists every manifest (%s vs %s)" % (res, files))

cms = {d["metadata"]["name"]: d for d in find("ConfigMap")}
deps = find("Deployment", "understory")
check(len(deps) == 1, "k8s: Deployment understory")
dep = deps[0] if deps else {"spec": {"template": {"metadata": {}, "spec": {"containers": [{}]}}}}
spec = dep["spec"]
pod = spec["template"]
podlabels = pod["metadata"].get("labels", {})
check(matches(spec.get("selector", {}).get("matchLabels"), podlabels), "k8s Deployment: selector matches the pod labels")
c = pod["spec"]["containers"][0]
check(bool(c.get("image")), "k8s Deployment: image")
ports = {p.get("name"): p.get("containerPort") for p in c.get("ports", [])}
check(ports.get("http") == 8080, "k8s Deployment: containerPort 8080 named http")
args = c.get("args", [])
check(args[:1] == ["serve"], "k8s Deployment: args start with serve")
check_serve_args(args[1:], "k8s Deployment")
check("--port=8080" in args and "--host=0.0.0.0" in args, "k8s Deployment: serves on 0.0.0.0:8080")


def probe_ok(p, path):
    if not p or "httpGet" not in p:
        return False
    port = p["httpGet"].get("port")
    return p["httpGet"].get("path") == path and (port == 8080 or ports.get(port) == 8080)


check(probe_ok(c.get("livenessProbe"), "/healthz"), "k8s Deployment: livenessProbe GET /healthz on 8080")
check(probe_ok(c.get("readinessProbe"), "/readyz"), "k8s Deployment: readinessProbe GET /readyz on 8080")
res = c.get("resources", {})
for k in ("requests", "limits"):
    check({"cpu", "memory"} <= set(res.get(k, {})), "k8s Deployment: resources.%s cpu + memory" % k)
# $(VAR) in args must be defined by envFrom ConfigMaps or env.
defined = {e["name"] for e in c.get("env", [])}
for ef in c.get("envFrom", []):
    ref = ef.get("configMapRef", {}).get("name")
    if ref:
        check(ref in cms, "k8s Deployment: envFrom ConfigMap %s exists" % ref)
        defined |= set(cms.get(ref, {}).get("data", {}))
for a in args:
    for v in re.findall(r"\$\(([A-Za-z_][A-Za-z0-9_]*)\)", a):
        check(v in defined, "k8s Deployment: $(%s) in args is defined" % v)
check(any("configMapRef" in ef for ef in c.get("envFrom", [])), "k8s Deployment: configuration from a ConfigMap")
# Graceful shutdown: preStop sleep + server drain fit in the grace period.
pre = c.get("lifecycle", {}).get("preStop", {})
check(bool(pre), "k8s Deployment: preStop hook")
sleep = 0
cmd = pre.get("exec", {}).get("command", [])
if cmd[:1] == ["sleep"]:
    sleep = int(cmd[1])
elif "sleep" in pre:
    sleep = int(pre["sleep"].get("seconds", 0))
cmdata = cms.get("understory-config", {}).get("data", {})
drain = int(cmdata.get("UNDERSTORY_SHUTDOWN_TIMEOUT", 10))
grace = pod["spec"].get("terminationGracePeriodSeconds", 30)
check(grace > sleep + drain, "k8s Deployment: terminationGracePeriodSeconds %s > preStop %s + drain %s" % (grace, sleep, drain))
sc = pod["spec"].get("securityContext", {})
check(sc.get("runAsNonRoot") is True and sc.get("runAsUser") == 10001,
      "k8s Deployment: runs as the image's non-root user 10001")

# Service -> pods, named port.
svc = find("Service", "understory")
check(len(svc) == 1, "k8s: Service understory")
if svc:
    s = svc[0]["spec"]
    check(matches(s.get("selector"), podlabels), "k8s Service: selector matches the pods")
    tp = s["ports"][0].get("targetPort")
    check(tp == 8080 or ports.get(tp) == 8080, "k8s Service: targetPort is the container's 8080")

# HPA -> Deployment.
hpa = find("HorizontalPodAutoscaler")
check(len(hpa) == 1, "k8s: one HorizontalPodAutoscaler")
if hpa:
    h = hpa[0]
    check(h["apiVersion"] == "autoscaling/v2", "k8s HPA: autoscaling/v2")
    ref = h["spec"]["scaleTargetRef"]
    check(ref.get("kind") == "Deployment" and ref.get("name") == "understory", "k8s HPA: targets Deployment understory")
    lo, hi = h["spec"].get("minReplicas", 1), h["spec"]["maxReplicas"]
    check(1 <= lo <= hi, "k8s HPA: 1 <= minReplicas <= maxReplicas")
    check(lo <= spec.get("replicas", 1) <= hi, "k8s Deployment replicas within the HPA bounds")
    m = [x for x in h["spec"].get("metrics", []) if x.get("type") == "Resource"]
    check(bool(m) and m[0]["resource"]["name"] == "cpu" and "cpu" in res.get("requests", {}),
          "k8s HPA: CPU utilisation target with a CPU request to measure it against")
    for pdb in find("PodDisruptionBudget"):
        check(matches(pdb["spec"]["selector"]["matchLabels"], podlabels), "k8s PDB: selector matches the pods")
        check(pdb["spec"].get("minAvailable", 0) < lo, "k8s PDB: minAvailable below minReplicas (drains can proceed)")

# Redis: StatefulSet + Service the ConfigMap's store spec points at.
sts = find("StatefulSet", "redis")
check(len(sts) == 1, "k8s: Redis StatefulSet")
store = cmdata.get("UNDERSTORY_STORE", "")
m = re.match(r"redis://([^:/]+):(\d+)(/\d+)?$", store)
check(m is not None, "k8s ConfigMap: UNDERSTORY_STORE is redis://HOST:PORT[/DB] (%r)" % store)
if sts and m:
    st = sts[0]["spec"]
    rsvc = find("Service", st.get("serviceName"))
    check(len(rsvc) == 1, "k8s Redis: its serviceName Service exists")
    check(m.group(1) == st.get("serviceName"), "k8s ConfigMap: store host is the Redis Service")
    if rsvc:
        check(matches(rsvc[0]["spec"]["selector"], st["template"]["metadata"]["labels"]), "k8s Redis Service selects the pod")
        check(int(m.group(2)) in [p["port"] for p in rsvc[0]["spec"]["ports"]], "k8s Redis Service port = store port")
    check(bool(st.get("volumeClaimTemplates")), "k8s Redis: persistent volume claim")
    rc = st["template"]["spec"]["containers"][0]
    check("readinessProbe" in rc and "resources" in rc, "k8s Redis: probes and resources")

# Proxy: the nginx template's placeholders are all set, upstreams -> Service.
for d in find("Deployment", "understory-proxy"):
    pc = d["spec"]["template"]["spec"]["containers"][0]
    penv = {e["name"]: e.get("value") for e in pc.get("env", [])}
    for p in PLACEHOLDERS:
        check(p in penv, "k8s proxy: placeholder %s set" % p)
    svcport = svc[0]["spec"]["ports"][0]["port"] if svc else None
    for i in (1, 2, 3):
        check(penv.get("UNDERSTORY_REPLICA_%d" % i) == "understory:%s" % svcport,
              "k8s proxy: UNDERSTORY_REPLICA_%d is the Service" % i)

# ---- Dockerfile and systemd unit (text) -------------------------------------
with open(os.path.join(DEPLOY, "Dockerfile")) as f:
    dockerfile = f.read()
check(len(re.findall(r"^FROM ", dockerfile, re.M)) >= 2, "Dockerfile: multi-stage")
check("bookworm" in dockerfile, "Dockerfile: Debian 12 bookworm")
check(re.search(r"^USER (?!root)", dockerfile, re.M) is not None, "Dockerfile: non-root USER")
check(re.search(r"^HEALTHCHECK .*\n?.*/healthz", dockerfile, re.M) is not None, "Dockerfile: HEALTHCHECK on /healthz")
for pkg in ("libegl-mesa0", "libgl1-mesa-dri", "libgles2"):
    check(pkg in dockerfile, "Dockerfile: runtime has %s" % pkg)
cmdm = re.search(r'^CMD \[(.*?)\]', dockerfile, re.M | re.S)
if check(cmdm is not None, "Dockerfile: CMD"):
    cargs = re.findall(r'"([^"]*)"', cmdm.group(1))
    check(cargs[:1] == ["serve"], "Dockerfile: CMD runs serve")
    check_serve_args(cargs[1:], "Dockerfile CMD")
# Every stage of every image starts FROM the one base image argument, so
# they build from a local Debian as well as from a registry's.
for fn in ("Dockerfile", "redis.Dockerfile", "nginx.Dockerfile"):
    with open(os.path.join(DEPLOY, fn)) as f:
        text = f.read()
    froms = re.findall(r"^FROM\s+(\S+)", text, re.M)
    check(bool(froms) and all(x == "${DEBIAN_IMAGE}" for x in froms),
          "%s: every stage FROM ${DEBIAN_IMAGE} (got %s)" % (fn, froms))
    check(re.search(r"^ARG DEBIAN_IMAGE=debian:bookworm-slim$", text, re.M) is not None,
          "%s: ARG DEBIAN_IMAGE defaults to the public debian:bookworm-slim" % fn)
    check("HEALTHCHECK" in text or fn == "nginx.Dockerfile", "%s: HEALTHCHECK" % fn)
check("nodejs npm" in dockerfile, "Dockerfile: Node from Debian's nodejs and npm packages")
# The runtime stage installs the package of every library the built program
# needs directly (ELF NEEDED), found with ldd + dpkg -S on this Debian 12 --
# unless the build stage computes that list itself (objdump NEEDED + dpkg -S
# into runtime-packages), which the container tier checks for real (ldd
# inside the image).
runtime = dockerfile.split("FROM ${DEBIAN_IMAGE}\n")[-1]
computed = "runtime-packages" in runtime and re.search(r"objdump -p .*NEEDED", dockerfile) is not None
if computed:
    check("$(cat /tmp/runtime-packages)" in runtime, "Dockerfile: runtime stage installs the computed runtime-packages")
if BIN and os.access(BIN, os.X_OK) and not computed:
    try:
        needed = re.findall(r"NEEDED\s+(\S+)", subprocess.run(["objdump", "-p", BIN], capture_output=True,
                                                                text=True, timeout=30).stdout)
        ldd = dict(re.findall(r"^\s*(\S+) => (\S+)", subprocess.run(["ldd", BIN], capture_output=True,
                                                                       text=True, timeout=30).stdout, re.M))
        for lib in needed:
            path = ldd.get(lib)
            if not path:
                continue
            real = os.path.realpath(path)
            pkgs = set()
            for cand in (real, real.replace("/usr/lib/", "/lib/", 1)):
                out = subprocess.run(["dpkg", "-S", cand], capture_output=True, text=True).stdout
                pkgs |= {l.split(":")[0] for l in out.splitlines() if l}
            if not pkgs or pkgs & {"libc6", "libgcc-s1"}:
                continue
            check(any(re.search(r"(^|\s)" + re.escape(p) + r"(\s|$)", runtime, re.M) for p in pkgs),
                  "Dockerfile runtime stage installs %s (for %s)" % ("/".join(sorted(pkgs)), lib))
    except (OSError, subprocess.SubprocessError) as e:
        print("note: runtime library check skipped: %s" % e)
with open(os.path.join(DEPLOY, "systemd", "understory.service")) as f:
    unit = f.read()
for key in ("DynamicUser=yes", "StateDirectory=understory", "ProtectSystem=strict", "Restart=on-failure"):
    check(re.search(r"^" + re.escape(key) + r"$", unit, re.M) is not None, "systemd unit: %s" % key)
exec_m = re.search(r"^ExecStart=(.*?)(?<!\\)$", unit, re.M | re.S)
if check(exec_m is not None, "systemd unit: ExecStart"):
    words = exec_m.group(1).replace("\\\n", " ").split()
    check(words[1:2] == ["serve"], "systemd unit: ExecStart runs serve")
    check_serve_args(words[2:], "systemd ExecStart")

print("%d passed, %d failed" % (passed, len(failures)))
sys.exit(1 if failures else 0)
