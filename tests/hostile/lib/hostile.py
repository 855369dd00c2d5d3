"""tests/hostile/lib/hostile.py - shared parts of the hostile-client tier
(Python 3 standard library only).

  Server        one `understory serve` on a free loopback port (--port 0 and a
                ready file), with its own data directory, log file, optional
                LD_PRELOAD, environment and file-descriptor limit.
  exchange()    one raw-socket conversation: send bytes (in parts, with
                pauses), read every response the server writes until it
                closes or goes quiet, parse them strictly.
  parse_stream  the response parser (status line, headers, body framed by
                Content-Length, chunked or close; 1xx interim answers apart).
  error_problems / cors_problems   the checks of docs/api.md "Conventions".
  probe_healthz / percentile       liveness probe and figures.
  png()/chunk() PNG writer for valid and damaged maps.

Nothing here knows a test case: the cases are data in tests/hostile/cases.py.
"""
import json
import os
import re
import resource
import select
import signal
import socket
import struct
import subprocess
import tempfile
import time
import zlib

CORS_EXPOSE = "ETag, Content-Length, Content-Encoding, Retry-After"
SANITIZER_MARKS = (b"ERROR: AddressSanitizer", b"ERROR: LeakSanitizer", b"runtime error:",
                   b"ERROR: ThreadSanitizer", b"SUMMARY: UndefinedBehaviorSanitizer")


def die(msg):
    raise SystemExit("hostile: " + msg)


# ---------------------------------------------------------------- server

class Server:
    """`understory serve` as a child process.

    bin      the executable (UNDERSTORY_BIN)
    args     more serve options (appended after --port 0 --ready-file --data)
    data     data directory (default: a fresh one under tmp)
    env      extra environment variables
    preload  a shared library for LD_PRELOAD
    nofile   RLIMIT_NOFILE soft limit for the server (raised up to the hard limit)
    """

    def __init__(self, bin, tmp, name="server", args=(), data=None, env=None, preload=None,
                 nofile=None, store_args=True):
        self.bin, self.tmp, self.name = bin, tmp, name
        self.args = list(args)
        self.data = data or os.path.join(tmp, name + "-data")
        self.env = dict(env or {})
        self.preload = preload
        self.nofile = nofile
        self.store_args = store_args
        self.proc = None
        self.url = None
        self.port = None
        self.rc = None
        self.runs = 0
        self.log_path = None

    def _preexec(self):
        if self.nofile:
            soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
            want = self.nofile if hard == resource.RLIM_INFINITY else min(self.nofile, hard)
            resource.setrlimit(resource.RLIMIT_NOFILE, (want, hard))

    def start(self, timeout=60):
        """Start and wait for the ready file. Returns None, or why it failed."""
        self.runs += 1
        ready = os.path.join(self.tmp, "%s-ready-%d" % (self.name, self.runs))
        self.log_path = os.path.join(self.tmp, "%s-%d.log" % (self.name, self.runs))
        if os.path.exists(ready):
            os.unlink(ready)
        cmd = [self.bin, "serve", "--port", "0", "--ready-file", ready]
        if self.store_args:
            cmd += ["--data", self.data]
        cmd += self.args
        env = dict(os.environ)
        env.update(self.env)
        if self.preload:
            env["LD_PRELOAD"] = self.preload
        self.rc = None
        self.log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=self.log, stderr=self.log,
                                     env=env, preexec_fn=self._preexec)
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            if os.path.exists(ready) and os.path.getsize(ready) > 0:
                self.url = open(ready).read().strip()
                self.port = int(self.url.rsplit(":", 1)[1])
                return None
            if self.proc.poll() is not None:
                self.rc = self.proc.returncode
                self.log.close()
                return "the server exited (status %s): %s" % (self.rc, self.log_text()[-600:])
            time.sleep(0.02)
        self.kill()
        return "no ready file after %d s" % timeout

    @property
    def pid(self):
        return self.proc.pid if self.proc else None

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def wait_exit(self, timeout):
        try:
            self.rc = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            return None
        self.log.close()
        return self.rc

    def stop(self, timeout=20):
        """SIGTERM, wait, then SIGKILL. Returns the exit status (negative = signal)."""
        if not self.proc:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.rc = self.proc.returncode
        self.log.close()
        self.proc = None
        return self.rc

    def kill(self):
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        if self.proc:
            self.rc = self.proc.returncode
            self.log.close()
        self.proc = None

    def log_bytes(self):
        try:
            with open(self.log_path, "rb") as f:
                return f.read()
        except (OSError, TypeError):
            return b""

    def log_text(self):
        return self.log_bytes().decode("utf-8", "replace")

    def sanitizer_report(self):
        b = self.log_bytes()
        for m in SANITIZER_MARKS:
            i = b.find(m)
            if i >= 0:
                return b[max(0, i - 200):i + 1500].decode("utf-8", "replace")
        return None

    def status_kb(self, field):
        """VmRSS, VmHWM, ... from /proc/<pid>/status, in KiB (None if gone)."""
        try:
            with open("/proc/%d/status" % self.pid) as f:
                for line in f:
                    if line.startswith(field + ":"):
                        return int(line.split()[1])
        except (OSError, TypeError):
            return None
        return None


def bin_from_env():
    b = os.environ.get("UNDERSTORY_BIN")
    if not b:
        die("set UNDERSTORY_BIN to build/bin/understory")
    return b


def make_tmp(prefix="understory-hostile."):
    """A private temporary directory, removed when the script exits (kept,
    and named, when HOSTILE_KEEP=1)."""
    import atexit
    import shutil
    d = tempfile.mkdtemp(prefix=prefix, dir=os.environ.get("TMPDIR", "/tmp"))

    def cleanup():
        if os.environ.get("HOSTILE_KEEP"):
            print("kept %s" % d)
        else:
            shutil.rmtree(d, ignore_errors=True)
    atexit.register(cleanup)
    return d


def raise_nofile(n):
    """Raise this process's own RLIMIT_NOFILE towards n; returns the soft limit."""
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    want = n if hard == resource.RLIM_INFINITY else min(n, hard)
    if want > soft:
        resource.setrlimit(resource.RLIMIT_NOFILE, (want, hard))
    return resource.getrlimit(resource.RLIMIT_NOFILE)[0]


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


# ---------------------------------------------------------------- responses

class Response:
    def __init__(self):
        self.version = ""
        self.status = 0
        self.reason = ""
        self.headers = []          # [(name lowercased str, value str)] in order
        self.body = b""
        self.raw_head = b""

    def header(self, name):
        """Last value of a header (None if absent)."""
        name = name.lower()
        v = None
        for k, val in self.headers:
            if k == name:
                v = val
        return v

    def header_all(self, name):
        name = name.lower()
        return [val for k, val in self.headers if k == name]

    def __repr__(self):
        return "<%s %d, %d header(s), %d body bytes>" % (self.version, self.status, len(self.headers),
                                                          len(self.body))


class Incomplete(Exception):
    pass


class Malformed(Exception):
    pass


def _parse_head(buf, pos):
    end = buf.find(b"\r\n\r\n", pos)
    if end < 0:
        if len(buf) - pos > 1 << 20:
            raise Malformed("response head over 1 MiB")
        raise Incomplete()
    head = buf[pos:end]
    lines = head.split(b"\r\n")
    m = re.match(rb"^(HTTP/\d\.\d) (\d{3})(?: (.*))?$", lines[0])
    if not m:
        raise Malformed("bad status line %r" % lines[0][:120])
    r = Response()
    r.version = m.group(1).decode()
    r.status = int(m.group(2))
    r.reason = (m.group(3) or b"").decode("latin-1")
    for ln in lines[1:]:
        if b":" not in ln:
            raise Malformed("bad header line %r" % ln[:120])
        k, v = ln.split(b":", 1)
        if not re.match(rb"^[!#$%&'*+.^_`|~0-9A-Za-z-]+$", k):
            raise Malformed("bad header name %r" % k[:120])
        r.headers.append((k.decode().lower(), v.strip(b" \t").decode("latin-1")))
    r.raw_head = head
    return r, end + 4


def _parse_chunked(buf, pos):
    body = bytearray()
    while True:
        eol = buf.find(b"\r\n", pos)
        if eol < 0:
            raise Incomplete()
        size_s = buf[pos:eol].split(b";", 1)[0].strip()
        if not re.match(rb"^[0-9A-Fa-f]{1,16}$", size_s):
            raise Malformed("bad chunk size %r" % size_s[:40])
        size = int(size_s, 16)
        pos = eol + 2
        if size == 0:
            # trailers, then an empty line
            while True:
                eol = buf.find(b"\r\n", pos)
                if eol < 0:
                    raise Incomplete()
                line = buf[pos:eol]
                pos = eol + 2
                if not line:
                    return bytes(body), pos
        if len(buf) < pos + size + 2:
            raise Incomplete()
        body += buf[pos:pos + size]
        if buf[pos + size:pos + size + 2] != b"\r\n":
            raise Malformed("chunk not followed by CRLF")
        pos += size + 2


def parse_stream(buf, closed, head_first=False):
    """Parse every response in buf. Returns (finals, interims, rest, problem):
    finals/interims are Response lists; rest = bytes after the last complete
    response; problem = None or a description of a malformed stream (a
    second status line inside a body, garbage, ...). head_first: the first
    request was HEAD (its final response has no body)."""
    finals, interims = [], []
    pos = 0
    problem = None
    while pos < len(buf):
        try:
            r, p = _parse_head(buf, pos)
        except Incomplete:
            if closed:
                problem = "connection closed inside a response head: %r" % buf[pos:pos + 120]
            break
        except Malformed as e:
            problem = str(e)
            break
        if 100 <= r.status < 200:
            interims.append(r)
            pos = p
            continue
        no_body = (head_first and not finals) or r.status in (204, 304)
        te = (r.header("transfer-encoding") or "").lower()
        cl = r.header_all("content-length")
        try:
            if no_body:
                r.body = b""
            elif te:
                if te != "chunked":
                    raise Malformed("response Transfer-Encoding %r" % te)
                r.body, p = _parse_chunked(buf, p)
            elif cl:
                if len(set(cl)) != 1 or not re.match(r"^\d{1,15}$", cl[0]):
                    raise Malformed("response Content-Length %r" % cl)
                n = int(cl[0])
                if len(buf) < p + n:
                    raise Incomplete()
                r.body = bytes(buf[p:p + n])
                p += n
            else:
                if not closed:
                    raise Incomplete()
                r.body = bytes(buf[p:])
                p = len(buf)
        except Incomplete:
            if closed:
                problem = "connection closed inside a response body (status %d)" % r.status
            break
        except Malformed as e:
            problem = str(e)
            break
        finals.append(r)
        pos = p
    return finals, interims, bytes(buf[pos:]), problem


class Exchange:
    """What happened on one connection."""

    def __init__(self):
        self.finals = []
        self.interims = []
        self.rest = b""
        self.problem = None
        self.closed = False          # the server closed (EOF or reset)
        self.reset = False
        self.connect_error = None
        self.send_error = None
        self.t_first = None          # seconds from connect to the first byte of an answer
        self.t_total = 0.0
        self.raw = b""

    @property
    def first(self):
        return self.finals[0] if self.finals else None

    def summary(self):
        if self.connect_error:
            return "connect failed: %s" % self.connect_error
        s = ", ".join("%d" % r.status for r in self.finals) or "no response"
        if self.interims:
            s += " (interim %s)" % ", ".join("%d" % r.status for r in self.interims)
        if self.problem:
            s += "; stream problem: %s" % self.problem
        if self.rest:
            s += "; %d unparsed bytes %r" % (len(self.rest), self.rest[:80])
        return s


def connect(port, host="127.0.0.1", src=None, timeout=5.0):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    if src:
        s.bind((src, 0))
    s.settimeout(timeout)
    s.connect((host, port))
    return s


def exchange(port, parts, head_first=False, read_timeout=5.0, linger=0.3, close_wait=2.0,
             shut_wr=False, src=None, stop_after=None):
    """Send parts (bytes to write, or a float = seconds to pause, or a
    callable(sock) run at that point) and read until the server closes, or
    until it has been quiet for `linger` seconds after a complete response
    (`read_timeout` before any), or `close_wait` after a response that said
    Connection: close. stop_after: stop reading after this many final
    responses (and linger). Never raises for network errors: they are in the
    result."""
    ex = Exchange()
    t0 = time.monotonic()
    try:
        s = connect(port, src=src, timeout=read_timeout)
    except OSError as e:
        ex.connect_error = str(e)
        return ex
    buf = bytearray()

    poller = select.poll()
    poller.register(s, select.POLLIN | select.POLLERR | select.POLLHUP)

    def pump(wait):
        """Read what is there within `wait` s; False once closed."""
        if not poller.poll(max(0.0, wait) * 1000.0):
            return True
        try:
            d = s.recv(65536)
        except ConnectionResetError:
            ex.reset = True
            ex.closed = True
            return False
        except OSError:
            ex.closed = True
            return False
        if not d:
            ex.closed = True
            return False
        if ex.t_first is None:
            ex.t_first = time.monotonic() - t0
        buf.extend(d)
        return True

    try:
        for p in parts:
            if isinstance(p, (int, float)):
                t_end = time.monotonic() + p
                while not ex.closed and time.monotonic() < t_end:
                    pump(t_end - time.monotonic())
            elif callable(p):
                p(s)
            else:
                if ex.closed:
                    break
                s.sendall(p)
        if shut_wr and not ex.closed:
            s.shutdown(socket.SHUT_WR)
    except OSError as e:
        ex.send_error = str(e)
    # read
    t_hard = time.monotonic() + read_timeout + 30
    idle_deadline = time.monotonic() + read_timeout
    while not ex.closed and time.monotonic() < t_hard:
        before = len(buf)
        pump(min(0.1, max(0.0, idle_deadline - time.monotonic())))
        finals, _, _, problem = parse_stream(bytes(buf), ex.closed, head_first)
        now = time.monotonic()
        if len(buf) != before:
            if finals and (finals[-1].header("connection") or "").lower() == "close":
                idle_deadline = now + close_wait
            elif finals:
                idle_deadline = now + linger
            else:
                idle_deadline = now + read_timeout
        if problem:
            break
        if stop_after is not None and len(finals) >= stop_after and now >= idle_deadline:
            break
        if now >= idle_deadline:
            break
    try:
        s.close()
    except OSError:
        pass
    ex.raw = bytes(buf)
    ex.finals, ex.interims, ex.rest, ex.problem = parse_stream(ex.raw, True if ex.closed else False,
                                                               head_first)
    if not ex.closed and ex.rest and not ex.problem:
        ex.problem = "incomplete response after %.1f s: %r" % (read_timeout, ex.rest[:80])
    ex.t_total = time.monotonic() - t0
    return ex


def request(method, path, headers=(), body=None, host=True, close=True, version="HTTP/1.1"):
    """Bytes of one well-formed request. headers: [(name, value)], values
    str or bytes. A body gets Content-Length unless a header names the
    framing already."""
    h = []
    if host:
        h.append((b"Host", b"127.0.0.1"))
    names = {(k if isinstance(k, bytes) else k.encode()).lower() for k, _ in headers}
    for k, v in headers:
        h.append((k if isinstance(k, bytes) else k.encode(), v if isinstance(v, bytes) else v.encode()))
    if body is not None and b"content-length" not in names and b"transfer-encoding" not in names:
        h.append((b"Content-Length", str(len(body)).encode()))
    if close and b"connection" not in names:
        h.append((b"Connection", b"close"))
    out = b"%s %s %s\r\n" % (method.encode(), path if isinstance(path, bytes) else path.encode(),
                             version.encode())
    out += b"".join(k + b": " + v + b"\r\n" for k, v in h)
    out += b"\r\n"
    if body is not None:
        out += body
    return out


def get(port, path, headers=(), method="GET", timeout=10.0):
    ex = exchange(port, [request(method, path, headers)], head_first=(method == "HEAD"),
                  read_timeout=timeout)
    return ex.first, ex


def probe_healthz(port, timeout=5.0, src=None):
    """(ok, seconds, why)."""
    t0 = time.monotonic()
    ex = exchange(port, [request("GET", "/healthz")], read_timeout=timeout, src=src, close_wait=0.05,
                  linger=0.05)
    dt = time.monotonic() - t0
    r = ex.first
    if r is None:
        return False, dt, ex.summary()
    if r.status != 200:
        return False, dt, "status %d" % r.status
    return True, dt, None


def percentile(values, p):
    if not values:
        return float("nan")
    v = sorted(values)
    k = max(0, min(len(v) - 1, int(round(p / 100.0 * len(v) + 0.5)) - 1))
    return v[k]


# ---------------------------------------------------------------- checks

def strict_json(raw):
    """Parse bytes as strict JSON (UTF-8 only, no NaN/Infinity). Returns
    (value, None) or (None, why)."""
    try:
        text = raw.decode("utf-8", "strict")
    except UnicodeDecodeError as e:
        return None, "not valid UTF-8 (%s)" % e
    for ch in text:
        if ord(ch) < 0x20 and ch not in "\t\r\n":
            return None, "raw control character U+%04X" % ord(ch)
        if 0xD800 <= ord(ch) <= 0xDFFF:
            return None, "surrogate U+%04X" % ord(ch)

    def bad_const(c):
        raise ValueError("non-standard constant %s" % c)
    try:
        v = json.loads(text, parse_constant=bad_const)
    except ValueError as e:
        return None, "not JSON (%s)" % e

    def walk(x):
        if isinstance(x, str):
            for ch in x:
                if 0xD800 <= ord(ch) <= 0xDFFF:
                    raise ValueError("lone surrogate escape U+%04X" % ord(ch))
        elif isinstance(x, list):
            for y in x:
                walk(y)
        elif isinstance(x, dict):
            for k, y in x.items():
                walk(k)
                walk(y)
    try:
        walk(v)
    except ValueError as e:
        return None, str(e)
    return v, None


def cors_problems(r):
    p = []
    if r.header("access-control-allow-origin") != "*":
        p.append("Access-Control-Allow-Origin is %r, want '*'" % r.header("access-control-allow-origin"))
    if r.header("access-control-expose-headers") != CORS_EXPOSE:
        p.append("Access-Control-Expose-Headers is %r" % r.header("access-control-expose-headers"))
    return p


def error_problems(r, code=None):
    """docs/api.md: {"error":{"status","code","message"}}, application/json,
    Cache-Control: no-store."""
    p = []
    ct = r.header("content-type") or ""
    if not ct.startswith("application/json"):
        p.append("Content-Type %r, want application/json" % ct)
    if (r.header("cache-control") or "") != "no-store":
        p.append("Cache-Control %r, want no-store" % r.header("cache-control"))
    if r.header("content-encoding"):
        body = None
        try:
            body = zlib.decompress(r.body, 31)
        except zlib.error:
            p.append("gzip body does not decompress")
    else:
        body = r.body
    if body is None:
        return p
    v, why = strict_json(body)
    if why:
        return p + ["error body %s: %r" % (why, body[:160])]
    if not isinstance(v, dict) or list(v.keys()) != ["error"] or not isinstance(v["error"], dict):
        return p + ["error body is not {\"error\": {...}}: %r" % body[:160]]
    e = v["error"]
    if e.get("status") != r.status:
        p.append("error.status %r, want %d" % (e.get("status"), r.status))
    if not isinstance(e.get("code"), str) or not re.match(r"^[a-z_]+$", e.get("code", "")):
        p.append("error.code %r" % e.get("code"))
    elif code and e["code"] != code:
        p.append("error.code %r, want %r" % (e["code"], code))
    if not isinstance(e.get("message"), str) or len(e.get("message", "")) < 5:
        p.append("error.message %r" % e.get("message"))
    return p


def error_message(r):
    v, _ = strict_json(r.body)
    try:
        return v["error"]["message"]
    except (TypeError, KeyError):
        return None


# ---------------------------------------------------------------- PNG

PNG_SIG = b"\x89PNG\r\n\x1a\n"


def chunk(kind, data, crc=None):
    c = zlib.crc32(kind + data) & 0xffffffff if crc is None else crc
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", c)


def ihdr(w, h, depth=8, ctype=6, interlace=0, comp=0, filt=0):
    return chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, ctype, comp, filt, interlace))


def raw_rows(w, h, depth=8, ctype=6, seed=1):
    """Filter-0 rows of a deterministic pattern for the given format."""
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[ctype]
    bits = channels * depth
    row_bytes = (w * bits + 7) // 8
    out = bytearray()
    x = seed
    for y in range(h):
        out.append(0)
        for i in range(row_bytes):
            x = (x * 1103515245 + 12345) & 0x7fffffff
            v = (x >> 16) & 0xff
            if ctype == 3:
                v &= (1 << min(depth, 8)) - 1 if depth < 8 else 0x0f
            out.append(v)
    return bytes(out)


def png(w, h, depth=8, ctype=6, interlace=0, extra=b"", seed=1, idat=None, plte=True):
    """A valid PNG (non-interlaced rows; for interlace=1 the Adam7 passes are
    built too). extra: chunks inserted before IDAT."""
    if interlace:
        data = _adam7_rows(w, h, depth, ctype, seed)
    else:
        data = raw_rows(w, h, depth, ctype, seed)
    out = PNG_SIG + ihdr(w, h, depth, ctype, interlace)
    if ctype == 3 and plte:
        out += chunk(b"PLTE", bytes(range(48)))
    out += extra
    out += chunk(b"IDAT", zlib.compress(data) if idat is None else idat)
    out += chunk(b"IEND", b"")
    return out


def _adam7_rows(w, h, depth, ctype, seed):
    passes = [(0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2)]
    out = b""
    for x0, y0, dx, dy in passes:
        pw = (w - x0 + dx - 1) // dx if w > x0 else 0
        ph = (h - y0 + dy - 1) // dy if h > y0 else 0
        if pw and ph:
            out += raw_rows(pw, ph, depth, ctype, seed)
    return out


def split_idat(p, size):
    """The same PNG with its IDAT data split into chunks of `size` bytes."""
    pos = 8
    out = p[:8]
    while pos < len(p):
        n = struct.unpack(">I", p[pos:pos + 4])[0]
        kind = p[pos + 4:pos + 8]
        data = p[pos + 8:pos + 8 + n]
        if kind == b"IDAT":
            for i in range(0, len(data), size):
                out += chunk(b"IDAT", data[i:i + size])
        else:
            out += p[pos:pos + 12 + n]
        pos += 12 + n
    return out


def sha256_hex(b):
    import hashlib
    return hashlib.sha256(b).hexdigest()


class OpenLoopProber:
    """Calls fn() every `period` seconds, each call on its own thread, so a
    stalled server shows as many slow samples rather than one (no
    coordinated omission). fn() -> (ok, seconds, why). samples: list of
    (scheduled time, ok, seconds, why)."""

    def __init__(self, fn, period=0.2, max_threads=2000):
        import threading
        self.fn, self.period, self.max_threads = fn, period, max_threads
        self.samples = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._threads = []
        self._sched = threading.Thread(target=self._run, daemon=True)

    def _one(self, t):
        ok, dt, why = self.fn()
        with self._lock:
            self.samples.append((t, ok, dt, why))

    def _run(self):
        import threading
        t_next = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if now < t_next:
                self._stop.wait(t_next - now)
                continue
            self._threads = [th for th in self._threads if th.is_alive()]
            if len(self._threads) < self.max_threads:
                th = threading.Thread(target=self._one, args=(t_next,), daemon=True)
                th.start()
                self._threads.append(th)
            t_next += self.period

    def start(self):
        self._sched.start()
        return self

    def stop(self, join_s=60):
        self._stop.set()
        self._sched.join(join_s)
        t_end = time.monotonic() + join_s
        for th in self._threads:
            th.join(max(0.0, t_end - time.monotonic()))

    def between(self, t0, t1):
        with self._lock:
            return [s for s in self.samples if t0 <= s[0] <= t1]


def latency_line(label, samples, timeout=None):
    """p50/p90/p99/max of (t, ok, dt, why) samples; unanswered ones count at
    their time (the timeout)."""
    lat = [s[2] for s in samples]
    bad = sum(1 for s in samples if not s[1])
    if not lat:
        return "%-12s no samples" % label
    return "%-12s %5d requests, p50 %8.1f ms, p90 %8.1f ms, p99 %8.1f ms, max %8.1f ms, failed %d" % (
        label, len(lat), percentile(lat, 50) * 1e3, percentile(lat, 90) * 1e3, percentile(lat, 99) * 1e3,
        max(lat) * 1e3, bad)
