#!/usr/bin/env python3
"""tests/hostile/crashpoint.py - crash-point injection against the store,
as SQLite tests its journal (libcrashpoint.so, tests/hostile/crashpoint.c).

  crashpoint.py dir      [--shim libcrashpoint.so]   kill at every N (then torn writes)
  crashpoint.py dir --sample                         the first half of the N only (CI)
  crashpoint.py assets   [--shim libcrashpoint.so]   the same (and the full disk) for asset files and packs
  crashpoint.py enospc   [--shim libcrashpoint.so]   the full disk only
  crashpoint.py redis                                Redis SIGSTOPped / SIGKILLed mid-upload

dir: the server runs with the dir store and the shim, which SIGKILLs it at
the Nth counted file-system call (write/fsync/close/rename/unlink/mkdir
under the data directory, counted once the ready file exists) while a
client uploads maps and recipes one after another. For N = 1, 2, ... until
a run completes with no crash: the server is restarted without the shim on
the same data directory and
  - every acknowledged upload (200/201 received) is intact: GET by id gives
    identical bytes (recipes: the canonical JSON a clean server gives);
  - every file in the store directory, before and after the restart, is
    either a temporary (.tmp.*, never served; none left after the restart)
    or an object whose name is the SHA-256 of its content (no partial file
    under a final name); unacknowledged uploads are absent or whole;
  - GET /v1/maps and /v1/recipes list only intact objects;
  - uploading everything again works.
Then the same with torn writes (half the bytes written, then SIGKILL) at
every write.

assets: the dir sweep (kill, then torn writes) and the ENOSPC test with
the asset-pack workload: a texture (PNG), a model (OBJ) and the pack that
names both, uploaded in that order; acknowledged files and packs survive
(GET by id gives the same bytes, the pack's canonical JSON), no partial
file under assets/files or assets/packs, /v1/assets/files and
/v1/assets/packs list only intact objects.

enospc: writes (then fsyncs) fail with ENOSPC: the upload answers 507 with
a JSON error that names no server path, nothing is left in the store, the
server goes on answering, and uploads work once the disk has room again.

redis: a private redis-server (AOF, appendfsync always, free port) behind
--store redis://; an uploader keeps uploading maps while Redis is stopped
(SIGSTOP) then resumed, then killed (SIGKILL) and restarted: every answer
is 200/201 or 503 store_unavailable, every 503 comes within the store
timeout (HOSTILE_STORE_TIMEOUT, 7 s: docs/deploy.md's 1 s connect + 3 s I/O
bound plus slack), and every acknowledged upload is intact at the end.

Exit status 0 when every check passed, 77 when a needed tool is missing.
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

sys.dont_write_bytecode = True   # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "lib"))
import hostile as H  # noqa: E402

FAILS = []


def fail(msg):
    FAILS.append(msg)
    print("FAIL: " + msg, flush=True)


def ok(msg):
    print("ok   " + msg, flush=True)


# ---------------------------------------------------------------- uploads

def workload():
    """(kind, body) in upload order: maps and recipes interleaved."""
    items = []
    for i in range(2):
        items.append(("map", H.png(24 + i, 20, seed=100 + i)))
        items.append(("recipe", b"{\"foliage\": {\"tree\": {\"limit\": %d}}}" % (7 + i)))
    return items


OBJ_TRUNK = b"""# a trunk of quads, as Blender writes it
mtllib t.mtl
o Trunk
v -0.3 -0.3 -0.4
v 0.3 -0.3 -0.4
v 0.3 0.3 -0.4
v -0.3 0.3 -0.4
v -0.1 -0.1 6.5
v 0.1 -0.1 6.5
v 0.1 0.1 6.5
v -0.1 0.1 6.5
vt 0 0
vt 1 0
vt 1 8
vt 0 8
usemtl Bark
f 1/1 2/2 6/3 5/4
f 2/1 3/2 7/3 6/4
f 3/1 4/2 8/3 7/4
f 4/1 1/2 5/3 8/4
f 5/1 6/2 7/3 8/4
"""


def workload_assets():
    """An asset pack's uploads in order: its texture, its model, the pack."""
    tex = H.png(48, 40, seed=300)
    pack = ('{"textures":{"bark":"%s"},"models":{"tree":{"file":"%s","up":"z","scale":1.0}}}' % (
        H.sha256_hex(tex), H.sha256_hex(OBJ_TRUNK))).encode()
    return [("file-png", tex), ("file-obj", OBJ_TRUNK), ("pack", pack)]


# kind -> (upload path, Content-Type or None, GET prefix, list path, list key)
KINDS = {
    "map": ("/v1/maps", None, "/v1/maps/", "/v1/maps", "maps"),
    "recipe": ("/v1/recipes", None, "/v1/recipes/", "/v1/recipes", "recipes"),
    "file-png": ("/v1/assets/files", "image/png", "/v1/assets/files/", "/v1/assets/files", "files"),
    "file-obj": ("/v1/assets/files", "model/obj", "/v1/assets/files/", "/v1/assets/files", "files"),
    "pack": ("/v1/assets/packs", None, "/v1/assets/packs/", "/v1/assets/packs", "packs"),
}


def upload(port, kind, body, timeout=15.0, src=None):
    path, ctype = KINDS[kind][0], KINDS[kind][1]
    headers = [("Content-Type", ctype)] if ctype else []
    ex = H.exchange(port, [H.request("POST", path, headers, body)], read_timeout=timeout, src=src)
    return ex.first, ex


def object_path(kind, oid):
    return KINDS[kind][2] + oid


def reference(bin, tmp, items):
    """Ids and stored bytes from a clean server (no shim)."""
    srv = H.Server(bin, tmp, name="reference", args=["--render-backend", "none", "--threads", "2"])
    why = srv.start()
    if why:
        raise SystemExit("reference server: " + why)
    out = []
    try:
        for kind, body in items:
            r, ex = upload(srv.port, kind, body)
            if r is None or r.status != 201:
                raise SystemExit("reference upload of a %s: %s" % (kind, ex.summary()))
            import json
            oid = json.loads(r.body)["id"]
            g, gex = H.get(srv.port, object_path(kind, oid))
            if g is None or g.status != 200:
                raise SystemExit("reference GET: %s" % gex.summary())
            out.append((kind, body, oid, g.body))
    finally:
        srv.stop()
    return out


def store_files(data):
    """{relative path: bytes} of every file under the data directory."""
    out = {}
    for root, _, files in os.walk(data):
        for f in files:
            p = os.path.join(root, f)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, data)] = fh.read()
    return out


def check_files(files, label, allow_tmp):
    """Every file is a temporary (if allowed) or an object named by its hash."""
    bad = []
    for rel, content in sorted(files.items()):
        name = os.path.basename(rel)
        d = os.path.dirname(rel)
        if name.startswith(".tmp."):
            if not allow_tmp:
                bad.append("%s: temporary file left after the restart" % rel)
            continue
        m = re.match(r"^([0-9a-f]{64})(?:\.(png|json))?$", name)
        if not m or (d, m.group(2)) not in (("maps", "png"), ("recipes", "json"), ("assets/files", None),
                                            ("assets/packs", "json")):
            bad.append("%s: unexpected file in the store" % rel)
            continue
        if H.sha256_hex(content) != m.group(1):
            bad.append("%s: PARTIAL or damaged object under its final name (%d bytes)" % (rel, len(content)))
    for b in bad:
        fail("%s: %s" % (label, b))
    return not bad


def verify(bin, tmp, data, ref, acked, label, runs):
    srv = H.Server(bin, tmp, name="verify", data=data, args=["--render-backend", "none", "--threads", "2"])
    srv.runs = runs
    why = srv.start()
    if why:
        fail("%s: restart after the crash: %s" % (label, why))
        return
    try:
        good = True
        for kind, body, oid, stored in ref:
            g, gex = H.get(srv.port, object_path(kind, oid))
            if oid in acked:
                if g is None or g.status != 200 or g.body != stored:
                    fail("%s: acknowledged %s %s lost or damaged after the restart: %s" % (
                        label, kind, oid[:12], gex.summary()))
                    good = False
            elif g is not None and g.status == 200 and g.body != stored:
                fail("%s: unacknowledged %s %s served damaged" % (label, kind, oid[:12]))
                good = False
            elif g is None or g.status not in (200, 404):
                fail("%s: GET unacknowledged %s: %s" % (label, kind, gex.summary()))
                good = False
        import json
        lists = sorted({(KINDS[k][3], KINDS[k][4]) for k, _, _, _ in ref})
        for lpath, what in lists:
            g, gex = H.get(srv.port, lpath)
            try:
                ids = [o["id"] for o in json.loads(g.body)[what] if o["id"] != "default"]
            except Exception:
                fail("%s: GET %s: %s" % (label, lpath, gex.summary()))
                good = False
                continue
            known = {oid: stored for k, _, oid, stored in ref if KINDS[k][3] == lpath}
            for oid in ids:
                if oid not in known:
                    fail("%s: %s lists an unknown id %s" % (label, lpath, oid[:12]))
                    good = False
        good &= check_files(store_files(data), label + " (after the restart)", allow_tmp=False)
        for kind, body, oid, stored in ref:
            r, ex = upload(srv.port, kind, body)
            if r is None or r.status not in (200, 201):
                fail("%s: upload again after the restart: %s" % (label, ex.summary()))
                good = False
        rep = srv.sanitizer_report()
        if rep:
            fail("%s: sanitizer report:\n%s" % (label, rep))
        return good
    finally:
        srv.stop()


def sweep(bin, shim, tmp, ref, torn, max_n, sample=False):
    """Crash at N = 1, 2, ... until a run completes without a crash.
    sample: only the first half of the counted calls (the first map's and
    the first recipe's uploads: every kind of call of both), then a run
    without a crash; the full sweep also crashes the second map and recipe."""
    mode = "torn write" if torn else "kill before the call"
    points = 0
    n = 0
    last = None
    if sample:
        total = count_calls(bin, shim, tmp, ref, torn)
        last = (total + 1) // 2
        print("%s: sampled sweep, N = 1..%d of %d counted calls" % (mode, last, total), flush=True)
    while True:
        n += 1
        if last is not None and n > last:
            n = 10 ** 9   # the run that completes
        if n > max_n and n != 10 ** 9:
            fail("%s: still crashing at N = %d (more counted calls than expected?)" % (mode, n))
            return
        base = os.path.join(tmp, "%s-%d" % ("torn" if torn else "kill", n))
        os.makedirs(base)
        data = os.path.realpath(os.path.join(base, "data"))
        log = os.path.join(base, "calls.log")
        srv = H.Server(bin, base, name="crash", data=data, preload=shim,
                       args=["--render-backend", "none", "--threads", "2"])
        ready = os.path.join(base, "crash-ready-1")
        srv.env = {"CRASHPOINT_DIR": data, "CRASHPOINT_ARM": ready, "CRASHPOINT_AT": str(n),
                   "CRASHPOINT_LOG": log, "CRASHPOINT_TORN": "1" if torn else "0",
                   "CRASHPOINT_CALLS": "write" if torn else "write,fsync,close,rename,unlink,mkdir"}
        why = srv.start()
        if why:
            fail("%s N=%d: server with the shim did not start: %s" % (mode, n, why))
            return
        acked = set()
        died = False
        for kind, body, oid, stored in ref:
            r, ex = upload(srv.port, kind, body)
            if r is not None and r.status in (200, 201):
                acked.add(oid)
                continue
            if srv.wait_exit(10) is not None:
                died = True
                break
            fail("%s N=%d: upload of a %s failed but the server lives: %s" % (mode, n, kind, ex.summary()))
            break
        if not died:
            srv.stop()
            calls = open(log).read().splitlines() if os.path.exists(log) else []
            ok("%s: no crash at N = %s: %d crash points tested (%d counted calls in a full run)" % (
                mode, "(none)" if n == 10 ** 9 else n, points, len(calls)))
            if len(calls) == 0:
                fail("%s: the shim counted no call: is it loaded (LD_PRELOAD)?" % mode)
            return
        if srv.rc != -signal.SIGKILL:
            fail("%s N=%d: the server exited with %s, not SIGKILL" % (mode, n, srv.rc))
        points += 1
        calls = open(log).read().splitlines() if os.path.exists(log) else []
        what = calls[-1] if calls else "?"
        label = "%s N=%d (%s)" % (mode, n, re.sub(r"^\d+ ", "", what).replace(data, "DATA"))
        check_files(store_files(data), label + " (as the crash left it)", allow_tmp=True)
        good = verify(bin, base, data, ref, acked, label, 1)
        if good:
            print("ok   %s: %d acknowledged, intact" % (label, len(acked)), flush=True)
        if not os.environ.get("HOSTILE_KEEP"):
            shutil.rmtree(base, ignore_errors=True)


def count_calls(bin, shim, tmp, ref, torn):
    """The counted calls of the whole workload (a run with the shim, no crash)."""
    base = os.path.join(tmp, "count-%s" % ("torn" if torn else "kill"))
    os.makedirs(base)
    data = os.path.realpath(os.path.join(base, "data"))
    log = os.path.join(base, "calls.log")
    srv = H.Server(bin, base, name="count", data=data, preload=shim,
                   args=["--render-backend", "none", "--threads", "2"])
    srv.env = {"CRASHPOINT_DIR": data, "CRASHPOINT_ARM": os.path.join(base, "count-ready-1"),
               "CRASHPOINT_AT": str(10 ** 9), "CRASHPOINT_LOG": log, "CRASHPOINT_TORN": "0",
               "CRASHPOINT_CALLS": "write" if torn else "write,fsync,close,rename,unlink,mkdir"}
    why = srv.start()
    if why:
        fail("counting run: the server did not start: %s" % why)
        return 0
    for kind, body, oid, stored in ref:
        upload(srv.port, kind, body)
    srv.stop()
    n = len(open(log).read().splitlines()) if os.path.exists(log) else 0
    if not os.environ.get("HOSTILE_KEEP"):
        shutil.rmtree(base, ignore_errors=True)
    return n


# ---------------------------------------------------------------- ENOSPC

def server_path_in(msg, paths):
    if msg is None:
        return None
    for p in paths:
        if p and p in msg:
            return p
    m = re.search(r"(/[A-Za-z0-9._-]+){2,}", msg)
    return m.group(0) if m else None


def enospc(bin, shim, tmp, ref):
    for fail_calls in ("write", "fsync"):
        base = os.path.join(tmp, "enospc-" + fail_calls)
        os.makedirs(base)
        data = os.path.realpath(os.path.join(base, "data"))
        switch = os.path.join(base, "disk-full")
        open(switch, "w").close()
        srv = H.Server(bin, base, name="enospc", data=data, preload=shim,
                       args=["--render-backend", "none", "--threads", "2"])
        srv.env = {"CRASHPOINT_DIR": data, "CRASHPOINT_ARM": os.path.join(base, "enospc-ready-1"),
                   "CRASHPOINT_ENOSPC": switch, "CRASHPOINT_FAIL": fail_calls}
        why = srv.start()
        if why:
            fail("ENOSPC (%s): server did not start: %s" % (fail_calls, why))
            continue
        try:
            label = "full disk (%s fails with ENOSPC)" % fail_calls
            for kind, body, oid, stored in ref[:2]:
                r, ex = upload(srv.port, kind, body)
                if r is None:
                    fail("%s: %s upload: no answer: %s" % (label, kind, ex.summary()))
                    continue
                probs = []
                if r.status != 507:
                    probs.append("status %d, want 507" % r.status)
                probs += H.error_problems(r) + H.cors_problems(r)
                leak = server_path_in(H.error_message(r), [data, base, tmp, os.path.dirname(tmp)])
                if leak:
                    probs.append("the message reveals a server path (%s): %r" % (leak, H.error_message(r)))
                left = {k: v for k, v in store_files(data).items()}
                if left:
                    probs.append("files left in the store: %s" % sorted(left)[:4])
                ok_h, _, why_h = H.probe_healthz(srv.port)
                if not ok_h:
                    probs.append("/healthz afterwards: %s" % why_h)
                if probs:
                    fail("%s: %s upload: %s" % (label, kind, "; ".join(probs)))
                else:
                    ok("%s: %s upload answered 507, no path, nothing left" % (label, kind))
            os.unlink(switch)
            for kind, body, oid, stored in ref[:2]:
                r, ex = upload(srv.port, kind, body)
                if r is None or r.status != 201:
                    fail("%s: once the disk has room, the %s upload: %s" % (label, kind, ex.summary()))
                    continue
                g, gex = H.get(srv.port, object_path(kind, oid))
                if g is None or g.body != stored:
                    fail("%s: the %s stored after the full disk is damaged" % (label, kind))
                else:
                    ok("%s: the %s uploads once the disk has room" % (label, kind))
        finally:
            srv.stop()
            rep = srv.sanitizer_report()
            if rep:
                fail("ENOSPC: sanitizer report:\n%s" % rep)


# ---------------------------------------------------------------- Redis

class Redis:
    def __init__(self, tmp):
        self.dir = os.path.join(tmp, "redis")
        os.makedirs(self.dir, exist_ok=True)
        self.port = H.free_port()
        self.proc = None

    def start(self):
        self.proc = subprocess.Popen(
            ["redis-server", "--port", str(self.port), "--bind", "127.0.0.1", "--save", "",
             "--appendonly", "yes", "--appendfsync", "always", "--dir", self.dir,
             "--logfile", os.path.join(self.dir, "redis.log")],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for _ in range(200):
            r = subprocess.run(["redis-cli", "-p", str(self.port), "ping"], capture_output=True, text=True)
            if "PONG" in r.stdout:
                return True
            time.sleep(0.05)
        return False

    def signal(self, sig):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(sig)

    def kill(self):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGCONT)
            self.proc.kill()
            self.proc.wait()


def redis_test(bin, tmp, timeout_s):
    for tool in ("redis-server", "redis-cli"):
        if not shutil.which(tool):
            print("SKIP: %s not installed (scripts/packages.txt lists it)" % tool)
            return 77
    rd = Redis(tmp)
    if not rd.start():
        fail("redis-server did not start")
        return 1
    srv = H.Server(bin, tmp, name="redis-store", store_args=True,
                   args=["--render-backend", "none", "--threads", "4", "--store",
                         "redis://127.0.0.1:%d" % rd.port])
    why = srv.start()
    if why:
        rd.kill()
        if "no Redis support" in why:
            print("SKIP: this build has no Redis support")
            return 77
        fail("server with the Redis store: " + why)
        return 1
    results = []          # (t_start, t_end, status or None, oid, body, code)
    stop = threading.Event()

    def uploader():
        i = 0
        while not stop.is_set():
            body = H.png(10 + i % 50, 10 + i // 50, seed=1000 + i)
            i += 1
            t0 = time.monotonic()
            r, ex = upload(srv.port, "map", body, timeout=timeout_s + 10)
            t1 = time.monotonic()
            code = None
            if r is not None and r.status >= 400:
                import json
                try:
                    code = json.loads(r.body)["error"]["code"]
                except Exception:
                    code = "(not a JSON error)"
            results.append((t0, t1, r.status if r else None, H.sha256_hex(body), body, code))
            time.sleep(0.05)

    th = threading.Thread(target=uploader, daemon=True)
    t_begin = time.monotonic()
    th.start()
    events = []
    try:
        time.sleep(1.5)
        events.append(("SIGSTOP", time.monotonic()))
        rd.signal(signal.SIGSTOP)
        time.sleep(timeout_s + 3)
        events.append(("SIGCONT", time.monotonic()))
        rd.signal(signal.SIGCONT)
        time.sleep(3)
        events.append(("SIGKILL", time.monotonic()))
        rd.proc.kill()
        rd.proc.wait()
        time.sleep(2)
        events.append(("restart", time.monotonic()))
        if not rd.start():
            fail("redis-server did not restart")
        time.sleep(4)
    finally:
        stop.set()
        th.join(timeout_s + 20)
    # figures and checks
    acked = [x for x in results if x[2] in (200, 201)]
    refused = [x for x in results if x[2] == 503]
    other = [x for x in results if x[2] not in (200, 201, 503)]
    print("redis: %d uploads: %d acknowledged, %d answered 503, %d other" % (
        len(results), len(acked), len(refused), len(other)))
    for ev, t in events:
        print("  %-8s at %.1f s" % (ev, t - t_begin))
    for x in other:
        fail("redis: upload answered %s (%s) at %.1f s, want 200/201 or 503" % (x[2], x[5], x[0] - t_begin))
    for x in refused:
        if x[5] != "store_unavailable":
            fail("redis: 503 with code %r, want store_unavailable" % x[5])
        if x[1] - x[0] > timeout_s:
            fail("redis: 503 after %.1f s (want within the store timeout, %.0f s)" % (x[1] - x[0], timeout_s))
    slow = max([x[1] - x[0] for x in refused] or [0])
    if refused:
        ok("redis: slowest 503 came after %.2f s" % slow)
    else:
        fail("redis: no upload was refused while Redis was stopped or dead (did the test run?)")
    # an upload that began and ended while Redis was stopped cannot have been stored
    t_stop, t_cont = events[0][1], events[1][1]
    for x in results:
        if t_stop + 0.1 < x[0] and x[1] < t_cont and x[2] in (200, 201):
            fail("redis: an upload acknowledged while Redis was stopped (%.1f-%.1f s)" % (
                x[0] - t_begin, x[1] - t_begin))
    # everything acknowledged is intact (through the server, after the restart)
    lost = 0
    for x in acked:
        g, gex = H.get(srv.port, "/v1/maps/" + x[3], timeout=timeout_s + 5)
        if g is None or g.status != 200 or g.body != x[4]:
            lost += 1
            if lost <= 5:
                fail("redis: acknowledged map %s lost or damaged: %s" % (x[3][:12], gex.summary()))
    if lost:
        fail("redis: %d of %d acknowledged uploads lost" % (lost, len(acked)))
    else:
        ok("redis: all %d acknowledged uploads intact after SIGSTOP, SIGKILL and restart" % len(acked))
    srv.stop()
    rd.kill()
    rep = srv.sanitizer_report()
    if rep:
        fail("redis: sanitizer report:\n%s" % rep)
    return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["dir", "enospc", "redis", "assets"])
    ap.add_argument("--shim", default=os.environ.get("CRASHPOINT_SHIM"))
    ap.add_argument("--max-n", type=int, default=400)
    ap.add_argument("--sample", action="store_true",
                    help="dir: crash only within the first half of the counted calls (CI); the full sweep "
                         "is hostile.crash_dir_full")
    a = ap.parse_args()
    bin = H.bin_from_env()
    tmp = os.path.realpath(H.make_tmp("understory-crash."))
    if a.what == "redis":
        rc = redis_test(bin, tmp, float(os.environ.get("HOSTILE_STORE_TIMEOUT", "7")))
        if rc == 77:
            return 77
    else:
        if not a.shim or not os.path.exists(a.shim):
            print("SKIP: no crash-point shim (--shim or CRASHPOINT_SHIM)")
            return 77
        rc = 0
        shim = os.path.realpath(a.shim)
        ref = reference(bin, tmp, workload_assets() if a.what == "assets" else workload())
        if a.what in ("dir", "assets"):
            sweep(bin, shim, tmp, ref, torn=False, max_n=a.max_n, sample=a.sample)
            sweep(bin, shim, tmp, ref, torn=True, max_n=a.max_n, sample=a.sample)
        if a.what in ("enospc", "assets"):
            enospc(bin, shim, tmp, ref)
    print("%s: %d failure(s)" % (a.what, len(FAILS)))
    return 1 if FAILS or rc else 0


if __name__ == "__main__":
    sys.exit(main())
