#!/usr/bin/env python3
"""tests/hostile/slowloris.py - slow clients against `understory serve`
(issue 12 item 3), measuring /healthz throughout.

  slowloris.py                 the harness (figures, asserts nothing about time):
                               1100 trickling connections spread over
                               127.0.0.2-127.0.0.201 plus 1100 from 127.0.0.250,
                               one header line every 5 s for 60 s
  slowloris.py --functional    the short check the normal run includes:
                               300 spread over 100 addresses + 300 from one, a
                               server with --max-connections 256, 15 s; every
                               /healthz probe must be answered (200 within the
                               probe timeout, 10 s) and the server must live

Each trickling connection sends a request line, then one header line per
interval, and never ends its head. One the server closes is opened again
(an attacker does that), from the same address. /healthz is probed from
127.0.0.1 (an address no trickler uses) every 0.2 s on a new connection;
the figures are p50/p90/p99/max of its latency before and during the
attack, the probes that got no answer within the probe timeout (counted at
the timeout in the percentiles), the connections the server accepted or
closed, and the server's peak open file descriptors (/proc/PID/fd), i.e.
what `ulimit -n` it needs.

Options (all have defaults): --spread N --addresses N --single N
--interval S --duration S --probe-timeout S --nofile N; extra serve options
in HOSTILE_SERVE_OPTS (e.g. "--max-connections 4096").
"""
import argparse
import errno
import os
import selectors
import shlex
import socket
import sys
import threading
import time

sys.dont_write_bytecode = True   # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "lib"))
import hostile as H  # noqa: E402


class Trickler:
    """Many connections that each send one header line per interval."""

    def __init__(self, port, sources, interval, reconnect=True):
        self.port = port
        self.interval = interval
        self.reconnect = reconnect
        self.sel = selectors.DefaultSelector()
        self.conns = {}                 # sock -> state
        self.sources = sources          # list of source addresses, one per connection
        self.stats = {"connects": 0, "connected": 0, "closed_by_server": 0, "answers": 0, "connect_errors": 0,
                      "lines": 0, "open": 0, "peak_open": 0}
        self.answers = {}
        self.pending = []               # (time, source) to (re)connect
        self.stop = threading.Event()

    def _open(self, src, now):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setblocking(False)
        try:
            s.bind((src, 0))
            rc = s.connect_ex(("127.0.0.1", self.port))
        except OSError:
            s.close()
            self.stats["connect_errors"] += 1
            self.pending.append((now + 1.0, src))
            return
        if rc not in (0, errno.EINPROGRESS):
            s.close()
            self.stats["connect_errors"] += 1
            self.pending.append((now + 1.0, src))
            return
        self.stats["connects"] += 1
        st = {"src": src, "connected": False, "next": now, "n": 0, "t_open": now}
        self.conns[s] = st
        self.sel.register(s, selectors.EVENT_READ | selectors.EVENT_WRITE, st)

    def _drop(self, s, by_server):
        st = self.conns.pop(s, None)
        try:
            self.sel.unregister(s)
        except (KeyError, ValueError):
            pass
        s.close()
        if st and st["connected"]:
            self.stats["open"] -= 1
        if by_server:
            self.stats["closed_by_server"] += 1
        if st and self.reconnect and not self.stop.is_set():
            self.pending.append((time.monotonic() + 0.5, st["src"]))

    def run(self, ramp_per_s=2000):
        t0 = time.monotonic()
        for i, src in enumerate(self.sources):
            self.pending.append((t0 + i / ramp_per_s, src))
        while not self.stop.is_set():
            now = time.monotonic()
            if self.pending:
                due = [p for p in self.pending if p[0] <= now]
                if due:
                    self.pending = [p for p in self.pending if p[0] > now]
                    for _, src in due:
                        self._open(src, now)
            for key, ev in self.sel.select(0.02):
                s, st = key.fileobj, key.data
                if ev & selectors.EVENT_WRITE and not st["connected"]:
                    err = s.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR)
                    if err:
                        self.stats["connect_errors"] += 1
                        self._drop(s, False)
                        continue
                    st["connected"] = True
                    self.stats["connected"] += 1
                    self.stats["open"] += 1
                    self.stats["peak_open"] = max(self.stats["peak_open"], self.stats["open"])
                    self.sel.modify(s, selectors.EVENT_READ, st)
                    # spread the lines of all connections over the interval
                    st["next"] = now + (hash(s.fileno()) % 1000) / 1000.0 * self.interval
                    try:
                        s.send(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n")
                    except OSError:
                        self._drop(s, True)
                    continue
                if ev & selectors.EVENT_READ:
                    try:
                        d = s.recv(4096)
                    except OSError:
                        d = b""
                    if d:
                        code = d[9:12].decode("latin-1", "replace") if d.startswith(b"HTTP/") else "?"
                        self.answers[code] = self.answers.get(code, 0) + 1
                        self.stats["answers"] += 1
                    else:
                        self._drop(s, True)
            now = time.monotonic()
            for s, st in list(self.conns.items()):
                if st["connected"] and now >= st["next"]:
                    st["n"] += 1
                    st["next"] = now + self.interval
                    try:
                        s.send(b"X-Slow-%d: %s\r\n" % (st["n"], b"y" * 20))
                        self.stats["lines"] += 1
                    except OSError:
                        self._drop(s, True)
        for s in list(self.conns):
            self._drop(s, False)


def fd_count(pid):
    try:
        return len(os.listdir("/proc/%d/fd" % pid))
    except OSError:
        return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--functional", action="store_true")
    ap.add_argument("--spread", type=int)
    ap.add_argument("--addresses", type=int)
    ap.add_argument("--single", type=int)
    ap.add_argument("--interval", type=float)
    ap.add_argument("--duration", type=float)
    ap.add_argument("--probe-timeout", type=float)
    ap.add_argument("--nofile", type=int, default=8192)
    a = ap.parse_args()
    if a.functional:
        d = dict(spread=300, addresses=100, single=300, interval=2.0, duration=15.0, probe_timeout=10.0)
        serve = ["--max-connections", "256"]
    else:
        d = dict(spread=1100, addresses=200, single=1100, interval=5.0, duration=60.0, probe_timeout=5.0)
        serve = []
    for k, v in d.items():
        if getattr(a, k) is None:
            setattr(a, k, v)
    serve += shlex.split(os.environ.get("HOSTILE_SERVE_OPTS", ""))
    need = a.spread + a.single + 64
    have = H.raise_nofile(max(a.nofile, need))
    if have < need:
        print("SKIP: RLIMIT_NOFILE is %d, the harness needs %d (ulimit -n)" % (have, need))
        return 77
    sources = ["127.0.0.%d" % (2 + i % a.addresses) for i in range(a.spread)] + ["127.0.0.250"] * a.single
    tmp = H.make_tmp("understory-slowloris.")
    srv = H.Server(H.bin_from_env(), tmp, name="slowloris", nofile=a.nofile,
                   args=["--render-backend", "none", "--threads", "4"] + serve)
    why = srv.start()
    if why:
        print("FAIL: the server did not start: " + why)
        return 1
    print("server: %s, serve options: %s, RLIMIT_NOFILE %d" % (srv.url, " ".join(srv.args), a.nofile))
    print("attack: %d connections over %d addresses (127.0.0.2-127.0.0.%d) + %d from 127.0.0.250, "
          "a header line every %.1f s, for %.0f s" % (a.spread, a.addresses, 1 + a.addresses, a.single,
                                                       a.interval, a.duration))
    fds = []

    def probe():
        n = fd_count(srv.pid)
        if n is not None:
            fds.append(n)
        return H.probe_healthz(srv.port, a.probe_timeout, src="127.0.0.1")

    prober = H.OpenLoopProber(probe, 0.2).start()
    time.sleep(3)
    t_attack = time.monotonic()
    tr = Trickler(srv.port, sources, a.interval)
    tth = threading.Thread(target=tr.run, daemon=True)
    tth.start()
    rc = 0
    try:
        while time.monotonic() - t_attack < a.duration:
            time.sleep(1)
            if not srv.alive():
                break
            el = time.monotonic() - t_attack
            recent = prober.between(time.monotonic() - 5 - a.probe_timeout, time.monotonic() - a.probe_timeout)
            if int(el) % 10 == 0:
                print("  t=%3.0f s: %d connected now, %d connects completed, %d closed by the server, "
                      "probes of %.0f-%.0f s ago: %d/%d answered" % (
                          el, tr.stats["open"], tr.stats["connected"], tr.stats["closed_by_server"],
                          a.probe_timeout, a.probe_timeout + 5, sum(1 for p in recent if p[1]), len(recent)),
                      flush=True)
    finally:
        tr.stop.set()
        tth.join(30)
        t_end = time.monotonic()
        time.sleep(2)
        prober.stop(a.probe_timeout + 5)
    before = prober.between(0, t_attack)
    during = prober.between(t_attack, t_end)
    after = prober.between(t_end, time.monotonic())
    print("/healthz, a probe every 0.2 s from 127.0.0.1, each on its own connection (timeout %.0f s):" %
          a.probe_timeout)
    for label, smp in (("before", before), ("during", during), ("after", after)):
        print("  " + H.latency_line(label, smp))
    print("tricklers: %s; answers to them: %s" % (tr.stats, tr.answers or "none"))
    print("server open file descriptors: peak %s (RLIMIT_NOFILE %d)" % (max(fds) if fds else "?", a.nofile))
    alive = srv.alive()
    # recovery: the first 200 once the tricklers are gone (up to 30 s)
    ok_after, why_after, t_rec = False, "dead", time.monotonic()
    while alive and time.monotonic() - t_rec < 30:
        ok_after, _, why_after = H.probe_healthz(srv.port, a.probe_timeout)
        if ok_after:
            break
    if alive:
        print("recovery: /healthz %s %.1f s after the tricklers left" % (
            "answered" if ok_after else "still unanswered", time.monotonic() - t_end))
    code = srv.stop() if alive else srv.rc
    rep = srv.sanitizer_report()
    if not alive:
        print("FAIL: the server died: %s" % srv.log_text()[-1500:])
        rc = 1
    elif not ok_after:
        print("FAIL: /healthz after the attack: %s" % why_after)
        rc = 1
    if rep:
        print("FAIL: sanitizer report:\n" + rep)
        rc = 1
    if a.functional:
        bad = [p for p in during if not p[1]]
        if bad:
            print("FAIL: %d of %d /healthz probes during the attack got no 200 within %.0f s" % (
                len(bad), len(during), a.probe_timeout))
            rc = 1
        if alive and code != 0:
            print("FAIL: exit status %s at SIGTERM" % code)
            rc = 1
        if rc == 0:
            print("ok: /healthz answered every probe during the attack")
    return rc


if __name__ == "__main__":
    sys.exit(main())
