#!/usr/bin/env python3
"""tests/hostile/run_cases.py - runs the hostile-client cases of
tests/hostile/cases.py against real servers (raw sockets, no curl).

  UNDERSTORY_BIN=build/bin/understory python3 tests/hostile/run_cases.py
      [--only REGEX] [--group G] [--skip-items 1,2] [--list] [--json FILE] [-v]

Each case: its bytes are sent on a fresh connection, every response is
parsed, the checks listed in cases.py are applied, then /healthz is probed
on a new connection. A server that dies is reported and restarted. At the
end every server is stopped with SIGTERM: exit status 0 and no sanitizer
report in its log are checks too. Exit status: 0 when every case passed.

Environment: HOSTILE_TIMEOUT (read timeout per case, 5 s), HOSTILE_PROBE_TIMEOUT
(5 s), HOSTILE_SKIP_ITEMS (same as --skip-items).
"""
import argparse
import json
import os
import re
import sys
import time

sys.dont_write_bytecode = True   # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "lib"))
sys.path.insert(0, HERE)

import hostile as H  # noqa: E402
import cases as C  # noqa: E402

TIMEOUT = float(os.environ.get("HOSTILE_TIMEOUT", "5"))
PROBE_TIMEOUT = float(os.environ.get("HOSTILE_PROBE_TIMEOUT", "5"))


class Ctx:
    """What a case's send/check functions may use."""

    def __init__(self, srv):
        self.srv = srv
        self.port = srv.port
        self._etags = {}

    def fetch(self, method, path, headers=()):
        ex = H.exchange(self.port, [H.request(method, path, list(headers))], head_first=(method == "HEAD"),
                        read_timeout=TIMEOUT)
        return ex.first, ex

    def etag(self, path, headers=()):
        key = (path, tuple(headers))
        if key not in self._etags:
            r, ex = self.fetch("GET", path, headers)
            self._etags[key] = (r.header("etag") if r else None) or "\"no-etag-for-%s\"" % path
        return self._etags[key]


def data_files(srv):
    out = set()
    for root, _, files in os.walk(srv.data):
        for f in files:
            p = os.path.join(root, f)
            try:
                out.add((os.path.relpath(p, srv.data), os.path.getsize(p)))
            except OSError:
                pass
    return out


class Profiles:
    def __init__(self, bin, tmp):
        self.bin, self.tmp = bin, tmp
        self.servers = {}
        self.failed = {}

    def get(self, name):
        if name in self.failed:
            return None, self.failed[name]
        srv = self.servers.get(name)
        if srv and srv.alive():
            return srv, None
        if srv is None:
            spec = C.PROFILES[name]
            ptmp = os.path.join(self.tmp, name)
            os.makedirs(ptmp, exist_ok=True)
            for rel, text in spec.get("files", {}).items():
                p = os.path.join(ptmp, rel)
                os.makedirs(os.path.dirname(p), exist_ok=True)
                with open(p, "w") as f:
                    f.write(text)
            for rel in spec.get("fifos", []):
                p = os.path.join(ptmp, rel)
                os.makedirs(os.path.dirname(p), exist_ok=True)
                os.mkfifo(p)
            for rel in spec.get("dirs", []):
                os.makedirs(os.path.join(ptmp, rel), exist_ok=True)
            args = [a.replace("{tmp}", ptmp) for a in spec["args"]]
            srv = H.Server(self.bin, ptmp, name=name, args=args, env=spec.get("env"))
            self.servers[name] = srv
        why = srv.start()
        if why:
            self.failed[name] = "server profile '%s' (%s) did not start: %s" % (name, " ".join(srv.args), why)
            return None, self.failed[name]
        return srv, None

    def stop_all(self):
        problems = []
        for name, srv in self.servers.items():
            if srv.proc is None or name in self.failed:
                continue
            rc = srv.stop()
            if rc != 0:
                problems.append("server '%s' exited with status %s at SIGTERM" % (name, rc))
        for name, srv in self.servers.items():
            rep = srv.sanitizer_report()
            if rep:
                problems.append("server '%s' log has a sanitizer report:\n%s" % (name, rep))
        return problems


def evaluate(c, ex, srv, ctx):
    p = []
    want = c["status"]
    if ex.connect_error:
        return ["connect failed: %s" % ex.connect_error]
    if ex.problem:
        p.append("response stream: %s" % ex.problem)
    if isinstance(want, tuple):
        # where RFC 9112 leaves the server a choice (an answer before the close, or none)
        if not ex.finals and None in want:
            want = None
        elif ex.finals and ex.finals[0].status in want:
            want = ex.finals[0].status
        else:
            return p + ["got %s, want one of %s" % (ex.summary(), list(want))]
    if want is None:
        if ex.finals:
            p.append("got %s, want no answer" % ex.summary())
        if not ex.closed:
            p.append("the connection is still open after %.1f s" % ex.t_total)
        elif c.get("within") is not None and ex.t_total > c["within"] + 0.05:
            p.append("closed after %.1f s, want within %.1f s" % (ex.t_total, c["within"]))
        return p
    if not ex.finals:
        return p + ["no response (%s) in %.1f s, want %d" % (ex.summary(), ex.t_total, want)]
    r = ex.first
    if r.status != want:
        p.append("status %d, want %d" % (r.status, want))
    if len(ex.finals) != c["responses"]:
        p.append("%d responses (%s), want %d" % (len(ex.finals), ex.summary(), c["responses"]))
    if c.get("statuses") and [x.status for x in ex.finals] != c["statuses"]:
        p.append("statuses %s, want %s" % ([x.status for x in ex.finals], c["statuses"]))
    if ex.rest:
        p.append("%d bytes after the last response: %r" % (len(ex.rest), ex.rest[:80]))
    if "interim" in c and [x.status for x in ex.interims] != c["interim"]:
        p.append("interim responses %s, want %s" % ([x.status for x in ex.interims], c["interim"]))
    if c.get("mhd"):
        # libmicrohttpd answers this one itself, before the server sees the
        # request (docs/api.md, "Answers libmicrohttpd writes itself"): its
        # own page, no CORS, no JSON, the connection closed
        if r.header("access-control-allow-origin") is not None or b"<html>" not in r.body:
            p.append("answered by the server itself, not by libmicrohttpd: update the case and docs/api.md "
                     "(Content-Type %r, body %r)" % (r.header("content-type"), r.body[:80]))
        if not ex.closed:
            p.append("the connection is still open after libmicrohttpd's answer")
        if c.get("check"):
            p += c["check"](ctx, ex)
        return p
    for i, x in enumerate(ex.finals):
        for q in H.cors_problems(x):
            p.append(("response %d: " % (i + 1) if i else "") + q)
    if r.status >= 400 and not c.get("head"):
        p += H.error_problems(r, c.get("code"))
        if c.get("message"):
            m = H.error_message(r) or ""
            if not re.search(c["message"], m):
                p.append("error message %r does not match /%s/" % (m, c["message"]))
    elif r.status >= 400 and c.get("head"):
        ct = r.header("content-type") or ""
        if not ct.startswith("application/json"):
            p.append("Content-Type %r, want application/json" % ct)
    if c.get("close"):
        if (r.header("connection") or "").lower() != "close":
            p.append("no 'Connection: close' (got %r)" % r.header("connection"))
        if not ex.closed:
            p.append("the server kept the connection open")
    for name, rx in (c.get("headers") or {}).items():
        v = r.header(name)
        if v is None or not re.search(rx, v):
            p.append("header %s is %r, want /%s/" % (name, v, rx))
    for name in c.get("absent", []):
        if r.header(name) is not None:
            p.append("unexpected header %s: %r" % (name, r.header(name)))
    if c.get("body") == "empty":
        if r.body:
            p.append("body of %d bytes, want none" % len(r.body))
    elif c.get("body") and not re.search(c["body"], r.body):
        p.append("body %r does not match" % r.body[:120])
    if c.get("within") is not None and (ex.t_first is None or ex.t_first > c["within"]):
        p.append("answered after %.2f s, want within %.1f s" % (ex.t_first or ex.t_total, c["within"]))
    if c.get("check"):
        p += c["check"](ctx, ex)
    return p


def run_case(c, profiles, log_marks):
    srv, why = profiles.get(c["profile"])
    if srv is None:
        return [why]
    ctx = Ctx(srv)
    if c.get("log"):
        # startup cases: the log, shortly after start (the check runs once)
        time.sleep(0.3)
        if not re.search(c["log"], srv.log_text()):
            return ["the server's start-up log does not match /%s/:\n%s" % (c["log"], srv.log_text()[-500:])]
        return []
    st = c["status"]
    before = data_files(srv) if (st is None or isinstance(st, tuple) or st >= 400) else None
    send = c["send"](ctx) if callable(c["send"]) else c["send"]
    ex = H.exchange(srv.port, send, head_first=bool(c.get("head")), read_timeout=c.get("timeout", TIMEOUT),
                    shut_wr=bool(c.get("shut_wr")))
    p = evaluate(c, ex, srv, ctx)
    if not srv.alive():
        p.append("the server DIED (status %s); log tail:\n%s" % (srv.proc.returncode if srv.proc else "?",
                                                                  srv.log_text()[-1500:]))
        srv.kill()
        return p
    ok, dt, why = H.probe_healthz(srv.port, PROBE_TIMEOUT)
    if not ok:
        p.append("/healthz afterwards: %s (%.1f s)" % (why, dt))
    if before is not None:
        new = data_files(srv) - before
        if new:
            p.append("files appeared in the data directory: %s" % sorted(new)[:5])
    if c.get("smuggle"):
        log_marks.append((c, srv))
        if c["smuggle"] in srv.log_text():
            p.append("the smuggled request '/%s' reached the server (its log)" % c["smuggle"])
    return p


def mhd_doc_problems():
    """docs/api.md, "Answers libmicrohttpd writes itself": one row per mhd
    label the cases use, with the cases' status, and no other row."""
    path = os.path.join(HERE, "..", "..", "docs", "api.md")
    try:
        text = open(path, encoding="utf-8").read()
    except OSError as e:
        return ["docs/api.md: %s" % e]
    m = re.search(r"^## Answers libmicrohttpd writes itself\n(.*?)^## ", text, re.S | re.M)
    if not m:
        return ["docs/api.md has no section 'Answers libmicrohttpd writes itself'"]
    rows = {}
    for mo in re.finditer(r"^\| ([^|]+?) \| ([^|]+?) \|", m.group(1), re.M):
        if mo.group(1) not in ("request", "---"):
            st = mo.group(2).strip()
            rows[mo.group(1).strip()] = None if st.startswith("none") else int(st)
    used = {}
    for c in C.CASES:
        if c.get("mhd"):
            used.setdefault(c["mhd"], set()).add(c["status"])
    p = []
    for label, sts in sorted(used.items()):
        if label not in rows:
            p.append("docs/api.md does not list '%s' (cases answered by libmicrohttpd)" % label)
        elif sts != {rows[label]}:
            p.append("docs/api.md gives %s for '%s', the cases %s" % (rows[label], label, sorted(sts, key=str)))
    for label in sorted(set(rows) - set(used)):
        p.append("docs/api.md lists '%s' among libmicrohttpd's answers, but no case does" % label)
    return p


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", help="regex on case names")
    ap.add_argument("--group")
    ap.add_argument("--skip-items", default=os.environ.get("HOSTILE_SKIP_ITEMS", ""))
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--json")
    ap.add_argument("-v", "--verbose", action="store_true")
    a = ap.parse_args()
    skip = {int(x) for x in a.skip_items.split(",") if x.strip()}
    cases = [c for c in C.CASES if (not a.only or re.search(a.only, c["name"]))
             and (not a.group or c["group"] == a.group) and c["item"] not in skip]
    groups = []
    for c in C.CASES:
        if c["group"] not in groups:
            groups.append(c["group"])
    if a.list:
        for c in cases:
            print("%3d %-11s %-10s item %-4s %s -> %s" % (c["id"], c["group"], c["profile"], c["item"], c["name"],
                                                         c["status"]))
        for g in groups:
            print("%-12s %d" % (g, sum(1 for c in cases if c["group"] == g)))
        print("total %d" % len(cases))
        return 0
    tmp = H.make_tmp()
    profiles = Profiles(H.bin_from_env(), tmp)
    results = []
    log_marks = []
    t0 = time.monotonic()
    # group the cases by profile (each server started once), keep the order otherwise
    order = []
    for prof in C.PROFILES:
        # those that wait for the service's start last: the other cases run meanwhile
        order += sorted((c for c in cases if c["profile"] == prof), key=lambda c: bool(c.get("after_start")))
    try:
        for c in order:
            t = time.monotonic()
            p = run_case(c, profiles, log_marks)
            dt = time.monotonic() - t
            results.append((c, p, dt))
            tag = "[%s #%d%s]" % (c["group"], c["id"], " item %d" % c["item"] if c["item"] else "")
            if p:
                print("FAIL %s %s\n     - %s" % (tag, c["name"], "\n     - ".join(p)), flush=True)
            elif a.verbose:
                print("ok   %s %s (%.2f s)" % (tag, c["name"], dt), flush=True)
        # smuggled requests logged late
        for c, srv in log_marks:
            if c["smuggle"] in srv.log_text():
                for i, (rc, p, dt) in enumerate(results):
                    if rc is c and not any("smuggled" in x for x in p):
                        p.append("the smuggled request '/%s' reached the server (its log, later)" % c["smuggle"])
                        print("FAIL [%s #%d] %s\n     - smuggled request logged later" % (c["group"], c["id"],
                                                                                        c["name"]))
        final = profiles.stop_all()
        if not a.only and not a.group:
            final += mhd_doc_problems()
    finally:
        for srv in profiles.servers.values():
            srv.kill()
    # summary
    print("\n%-12s %6s %6s %6s" % ("group", "cases", "pass", "fail"))
    for g in groups:
        rs = [(c, p) for c, p, _ in results if c["group"] == g]
        if rs:
            print("%-12s %6d %6d %6d" % (g, len(rs), sum(1 for _, p in rs if not p), sum(1 for _, p in rs if p)))
    nfail = sum(1 for _, p, _ in results if p)
    print("%-12s %6d %6d %6d   (%.0f s)" % ("total", len(results), len(results) - nfail, nfail,
                                            time.monotonic() - t0))
    by_item = {}
    for c, p, _ in results:
        if p:
            by_item.setdefault(c["item"], []).append(c)
    if by_item:
        print("\nfailures by issue-12 item:")
        for item in sorted(by_item, key=lambda x: (x is None, x or 0)):
            print("  item %-4s %3d: %s" % (item if item else "-", len(by_item[item]),
                                            ", ".join("#%d" % c["id"] for c in by_item[item])))
    for q in final:
        print("FAIL " + q)
    if a.json:
        with open(a.json, "w") as f:
            json.dump([{"id": c["id"], "group": c["group"], "item": c["item"], "profile": c["profile"],
                        "name": c["name"], "status": c["status"], "problems": p, "seconds": round(dt, 3)}
                       for c, p, dt in results], f, indent=1)
    if nfail == 0 and not final:
        print("all %d cases passed" % len(results))
        return 0
    return 1


if __name__ == "__main__":
    sys.exit(main())
