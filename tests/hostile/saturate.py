#!/usr/bin/env python3
"""tests/hostile/saturate.py - saturated scene generation (issue 12 item 4).

  saturate.py [--concurrency 12] [--probe-period 0.2]

Uploads the heavy legal recipe (grid 2048 x 2048, every octave count at its
maximum 12: docs/recipe.md), warms one cached blob (seed 1's height.f32
with the default recipe), then asks for the manifests of 12 new seeds with
the heavy recipe at once, each on its own connection. Meanwhile /healthz
and the cached blob are fetched every 0.2 s, each on a new connection.

Printed: p50/p90/p99/max of /healthz and of the cached blob during the
generation, each heavy request's status and time, the 503s' Retry-After.
Asserted (the functional part): every heavy request gets its scene (200
and a manifest) or 503 with Retry-After and a JSON error; the cached blob
comes back byte-identical; the server lives. Timing is reported, not
asserted (the phase-2 target is p99 < 100 ms). Extra serve options:
HOSTILE_SERVE_OPTS.
"""
import argparse
import json
import os
import shlex
import sys
import threading
import time

sys.dont_write_bytecode = True   # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "lib"))
sys.path.insert(0, HERE)
import hostile as H  # noqa: E402
from cases import HEAVY  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--concurrency", type=int, default=12)
    ap.add_argument("--probe-period", type=float, default=0.2)
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--first-seed", type=int, default=1000)
    a = ap.parse_args()
    tmp = H.make_tmp("understory-saturate.")
    serve = shlex.split(os.environ.get("HOSTILE_SERVE_OPTS", ""))
    srv = H.Server(H.bin_from_env(), tmp, name="saturate", args=["--render-backend", "none"] + serve)
    why = srv.start()
    if why:
        print("FAIL: the server did not start: " + why)
        return 1
    fails = []
    try:
        ex = H.exchange(srv.port, [H.request("POST", "/v1/recipes", [], HEAVY.encode())], read_timeout=30)
        r = ex.first
        if r is None or r.status not in (200, 201):
            print("FAIL: heavy recipe upload: %s" % ex.summary())
            return 1
        rid = json.loads(r.body)["id"]
        blob = "/v1/scenes/1/height.f32"
        g, gex = H.get(srv.port, blob, timeout=60)
        if g is None or g.status != 200:
            print("FAIL: warming %s: %s" % (blob, gex.summary()))
            return 1
        blob_bytes = g.body
        print("server %s (serve options: %s); heavy recipe %s; %d concurrent new seeds" % (
            srv.url, " ".join(srv.args), rid[:12], a.concurrency))
        def blob_probe():
            t0 = time.monotonic()
            b, bex = H.get(srv.port, blob, timeout=120)
            dt = time.monotonic() - t0
            if b is None or b.status != 200 or b.body != blob_bytes:
                return False, dt, bex.summary()
            return True, dt, None

        probes = {"healthz": H.OpenLoopProber(lambda: H.probe_healthz(srv.port, 120), a.probe_period),
                  "blob": H.OpenLoopProber(blob_probe, a.probe_period)}

        heavy = [None] * a.concurrency

        def one(i):
            t0 = time.monotonic()
            path = "/v1/scenes/%d?recipe=%s" % (a.first_seed + i, rid)
            ex = H.exchange(srv.port, [H.request("GET", path)], read_timeout=a.timeout)
            heavy[i] = (time.monotonic() - t0, ex)

        for p in probes.values():
            p.start()
        time.sleep(1)
        t_start = time.monotonic()
        ths = [threading.Thread(target=one, args=(i,), daemon=True) for i in range(a.concurrency)]
        for t in ths:
            t.start()
        for t in ths:
            t.join(a.timeout + 30)
        t_end = time.monotonic()
        t_total = t_end - t_start
        for p in probes.values():
            p.stop(130)
        n200 = n503 = 0
        for i, h in enumerate(heavy):
            if h is None:
                fails.append("heavy request %d: no result" % i)
                continue
            dt, ex = h
            r = ex.first
            st = r.status if r else None
            extra = ""
            if st == 200:
                try:
                    m = json.loads(r.body)
                    if not isinstance(m, dict):
                        raise ValueError("not an object")
                    n200 += 1
                except ValueError as e:
                    fails.append("heavy request %d: 200 but the manifest is not JSON (%s)" % (i, e))
            elif st == 503:
                ra = r.header("retry-after")
                extra = " Retry-After %s" % ra
                probs = H.error_problems(r)
                if not ra or not ra.isdigit():
                    probs.append("no Retry-After (seconds)")
                if probs:
                    fails.append("heavy request %d: 503: %s" % (i, "; ".join(probs)))
                n503 += 1
            else:
                fails.append("heavy request %d: %s, want 200 or 503" % (i, ex.summary()))
            print("  seed %d: %s in %.1f s%s" % (a.first_seed + i, st, dt, extra))
        print("heavy requests: %d x 200, %d x 503, all done after %.1f s" % (n200, n503, t_total))
        print("during the generation (a probe every %.1f s, each on its own connection and thread):" %
              a.probe_period)
        for name, label in (("healthz", "/healthz"), ("blob", "cached blob")):
            during = probes[name].between(t_start, t_end)
            print("  " + H.latency_line(label, during))
            for smp in [x for x in during if not x[1]][:5]:
                fails.append("%s during the generation: %s" % (label, smp[3]))
        rss = srv.status_kb("VmHWM")
        print("server VmHWM %s MiB" % (rss // 1024 if rss else "?"))
        if not srv.alive():
            fails.append("the server died: %s" % srv.log_text()[-1000:])
    finally:
        rc = srv.stop()
        rep = srv.sanitizer_report()
        if rep:
            fails.append("sanitizer report:\n" + rep)
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
