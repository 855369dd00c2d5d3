#!/usr/bin/env python3
"""tests/hostile/rss.py - the server's resident memory through large renders
and heavy scenes (issue 12 item 5), read from /proc/<pid>/status.

  rss.py [--cache-mb 256] [--renders 3] [--heavy 6] [--heavy-concurrency 3]

Phases, each sampled every 0.1 s (VmRSS, and VmHWM, the peak):
  idle     after /readyz says ready
  render   --renders 4096x4096 renders of new seeds, one after another
           (skipped, and said so, when the server has no render backend)
  heavy    the heavy legal recipe (grid 2048, every octave 12) for --heavy
           new seeds, --heavy-concurrency at a time
The bound is, in this order: the gauge understory_memory_budget_bytes from
/metrics (the phase-2 budget; its parts understory_memory_*_bytes are
printed too), else UNDERSTORY_RSS_BOUND_MB, else today's docs/api.md
"Memory" formula: cache + 25 MiB + 128 KiB per connection + per generation
in progress its working set (~2 MiB at the default 256 x 256 grid, scaled
by grid area: 128 MiB at 2048 x 2048) + 16 MiB per upload in progress.
The test fails when VmHWM exceeds the bound (or the server dies); the
figures are printed either way. Extra serve options: HOSTILE_SERVE_OPTS.
"""
import argparse
import json
import os
import re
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

MiB = 1024 * 1024


def metrics(port):
    r, _ = H.get(port, "/metrics", timeout=30)
    out = {}
    if r is None or r.status != 200:
        return out
    for line in r.body.decode("utf-8", "replace").splitlines():
        m = re.match(r"^(understory_memory_[a-z_]+)(\{[^}]*\})?\s+([0-9.eE+-]+)$", line)
        if m:
            out[m.group(1) + (m.group(2) or "")] = float(m.group(3))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cache-mb", type=int, default=256)
    ap.add_argument("--renders", type=int, default=3)
    ap.add_argument("--size", type=int, default=4096)
    ap.add_argument("--heavy", type=int, default=6)
    ap.add_argument("--heavy-concurrency", type=int, default=3)
    a = ap.parse_args()
    tmp = H.make_tmp("understory-rss.")
    serve = ["--cache-mb", str(a.cache_mb)] + shlex.split(os.environ.get("HOSTILE_SERVE_OPTS", ""))
    srv = H.Server(H.bin_from_env(), tmp, name="rss", args=serve)
    why = srv.start()
    if why:
        print("FAIL: the server did not start: " + why)
        return 1
    samples = []          # (t, phase, rss_kb, hwm_kb)
    phase = ["start"]
    stop = threading.Event()

    def sampler():
        while not stop.is_set():
            rss, hwm = srv.status_kb("VmRSS"), srv.status_kb("VmHWM")
            if rss is not None:
                samples.append((time.monotonic(), phase[0], rss, hwm))
            time.sleep(0.1)

    threading.Thread(target=sampler, daemon=True).start()
    fails = []
    render_ok = False
    try:
        for _ in range(600):
            r, _ = H.get(srv.port, "/readyz", timeout=10)
            if r is not None and r.status == 200:
                try:
                    render_ok = json.loads(r.body)["render"]["available"]
                except (ValueError, KeyError, TypeError):
                    pass
                break
            time.sleep(0.1)
        time.sleep(1)
        phase[0] = "idle"
        time.sleep(2)
        # render series
        phase[0] = "render"
        if not render_ok:
            print("render: no render backend on this server (/readyz): phase skipped")
        for i in range(a.renders if render_ok else 0):
            t0 = time.monotonic()
            path = "/v1/scenes/%d/render.png?width=%d&height=%d" % (500 + i, a.size, a.size)
            ex = H.exchange(srv.port, [H.request("GET", path)], read_timeout=900)
            r = ex.first
            print("  render %dx%d seed %d: %s in %.1f s, VmRSS %d MiB, VmHWM %d MiB" % (
                a.size, a.size, 500 + i, r.status if r else ex.summary(), time.monotonic() - t0,
                (srv.status_kb("VmRSS") or 0) // 1024, (srv.status_kb("VmHWM") or 0) // 1024), flush=True)
            if r is None or r.status not in (200, 503):
                fails.append("render %d: %s" % (i, ex.summary()))
        # heavy series
        phase[0] = "heavy"
        ex = H.exchange(srv.port, [H.request("POST", "/v1/recipes", [], HEAVY.encode())], read_timeout=30)
        rid = json.loads(ex.first.body)["id"] if ex.first is not None and ex.first.status in (200, 201) else None
        if not rid:
            fails.append("heavy recipe upload: %s" % ex.summary())
        seeds = list(range(700, 700 + (a.heavy if rid else 0)))
        while seeds:
            batch, seeds = seeds[:a.heavy_concurrency], seeds[a.heavy_concurrency:]
            res = {}

            def one(sd):
                t0 = time.monotonic()
                e = H.exchange(srv.port, [H.request("GET", "/v1/scenes/%d?recipe=%s" % (sd, rid))], read_timeout=900)
                res[sd] = (e, time.monotonic() - t0)

            ths = [threading.Thread(target=one, args=(sd,)) for sd in batch]
            for t in ths:
                t.start()
            for t in ths:
                t.join()
            for sd in batch:
                e, dt = res[sd]
                print("  heavy seed %d: %s in %.1f s, VmRSS %d MiB, VmHWM %d MiB" % (
                    sd, e.first.status if e.first else e.summary(), dt, (srv.status_kb("VmRSS") or 0) // 1024,
                    (srv.status_kb("VmHWM") or 0) // 1024), flush=True)
                if e.first is None or e.first.status not in (200, 503):
                    fails.append("heavy seed %d: %s" % (sd, e.summary()))
        phase[0] = "end"
        time.sleep(1)
        mets = metrics(srv.port)
    finally:
        stop.set()
        time.sleep(0.2)
    alive = srv.alive()
    by = {}
    for t, ph, rss, hwm in samples:
        d = by.setdefault(ph, {"rss_max": 0, "rss_last": 0, "hwm": 0})
        d["rss_max"] = max(d["rss_max"], rss)
        d["rss_last"] = rss
        d["hwm"] = max(d["hwm"], hwm or 0)
    print("\nphase     VmRSS max   VmRSS at end   VmHWM (peak so far)")
    for ph in ("idle", "render", "heavy", "end"):
        if ph in by:
            d = by[ph]
            print("%-8s %8d MiB %10d MiB %12d MiB" % (ph, d["rss_max"] // 1024, d["rss_last"] // 1024,
                                                      d["hwm"] // 1024))
    peak = max((s[3] or 0) for s in samples) * 1024 if samples else 0
    budget = mets.get("understory_memory_budget_bytes")
    if budget:
        bound, src = budget, "/metrics understory_memory_budget_bytes"
        for k, v in sorted(mets.items()):
            print("  %s %.1f MiB" % (k, v / MiB))
    elif os.environ.get("UNDERSTORY_RSS_BOUND_MB"):
        bound, src = float(os.environ["UNDERSTORY_RSS_BOUND_MB"]) * MiB, "UNDERSTORY_RSS_BOUND_MB"
    else:
        gen_ws = 2 * MiB * (2048 * 2048) / (256 * 256)
        bound = a.cache_mb * MiB + 25 * MiB + 8 * 128 * 1024 + a.heavy_concurrency * gen_ws
        src = ("docs/api.md today: cache %d MiB + 25 MiB + 8 connections x 128 KiB + %d generations x %.0f MiB "
               "(no /metrics budget, no UNDERSTORY_RSS_BOUND_MB)" % (a.cache_mb, a.heavy_concurrency, gen_ws / MiB))
    print("peak VmHWM %.0f MiB; bound %.0f MiB from %s" % (peak / MiB, bound / MiB, src))
    if peak > bound:
        fails.append("peak resident memory %.0f MiB exceeds the bound %.0f MiB" % (peak / MiB, bound / MiB))
    if not alive:
        fails.append("the server died: " + srv.log_text()[-1000:])
    else:
        srv.stop()
    rep = srv.sanitizer_report()
    if rep:
        fails.append("sanitizer report:\n" + rep)
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
