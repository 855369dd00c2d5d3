"""tests/hostile/cases.py - the hostile-client cases, as data.

Every case is one dict, built by case() below; the runner
(tests/hostile/run_cases.py) applies the same checks to all of them, so the
expectations live here and only here:

  group     framing | headers | paths | params | bodies | png | recipes |
            conditional | head | auth | startup
  name      what is sent, in words
  item      the item of issue 12 the case belongs to (None: documented
            behaviour that already holds today, kept as a regression check)
  profile   which server runs it (PROFILES below; default "open")
  send      list of parts: bytes (written), float (seconds of pause while
            reading), or a function ctx -> list of parts (for cases that need
            a value known at run time: an ETag, the token)
  status    the exact final status; None = no answer at all (the server
            closes the connection without writing anything); a tuple only
            where RFC 9112 lets the server choose, e.g. (None, 408): an
            incomplete request may be answered before the close, or not
  code      error.code wanted in the JSON error body (optional)
  close     the answer says "Connection: close" and the server closes
  responses number of final responses on the connection (default 1, 0 for
            status None)
  smuggle   a path that must never reach the server as a request (checked in
            its --log-requests log and by counting responses)
  headers   {name: regex} the first response must carry
  absent    header names the first response must not carry
  body      regex the body must match (bytes); "empty" = no body
  message   regex the JSON error message must match
  statuses  the statuses of all final responses, in order (pipelining)
  interim   list of interim (1xx) statuses wanted (default: none checked,
            [] = none allowed)
  within    seconds the answer (or the close, for status None) must come in
  timeout   read timeout for this case (default HOSTILE_TIMEOUT, 5 s)
  head      the first request is HEAD (its answer has no body)
  shut_wr   half-close the connection after sending
  check     function(ctx, exchange) -> list of problems, for comparisons
            (HEAD against GET, ...)
  log       regex the server's log must match (startup cases, no request)

Every answer is also checked for the CORS headers (docs/api.md: "Every
response"), every status >= 400 for the JSON error body
{"error":{"status","code","message"}} in strict UTF-8 JSON with
Content-Type application/json and Cache-Control: no-store, every upload
that fails for "nothing new in the data directory", and every case for
"/healthz still answers 200 afterwards".
"""
import re
import struct
import zlib

import json

from hostile import (chunk, ihdr, png, PNG_SIG, raw_rows, request, split_idat)

CASES = []
Z64 = "0" * 64
F64 = "f" * 64
TOKEN = "s3cret-T0ken-4hostile"
RS = "GET /%s HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"     # a smuggled request

# Servers the cases run against. Options are `understory serve` options
# (the runner adds --port 0, --ready-file, --data). "needs" names what the
# profile assumes of phase 2 when an option does not exist yet.
PROFILES = {
    "open": {"args": ["--render-backend", "none", "--threads", "4", "--log-requests"]},
    "token": {"args": ["--render-backend", "none", "--threads", "2", "--log-requests",
                       "--token", TOKEN]},
    # Item 9: the token from a file or the environment (not visible in ps).
    "token_file": {"args": ["--render-backend", "none", "--threads", "2", "--log-requests",
                            "--token-file", "{tmp}/token.txt"],
                   "files": {"token.txt": TOKEN + "\n"}},
    "token_env": {"args": ["--render-backend", "none", "--threads", "2", "--log-requests"],
                  "env": {"UNDERSTORY_TOKEN": TOKEN}},
    # Item 3: deadlines for a complete request head and a whole upload
    # (--header-timeout, default 10 s; --body-timeout, default 120 s).
    "deadlines": {"args": ["--render-backend", "none", "--threads", "2", "--log-requests",
                           "--header-timeout", "2", "--body-timeout", "4"]},
    # Item 9: a FIFO under the web root must not block the only worker.
    "fifo": {"args": ["--render-backend", "none", "--threads", "1", "--log-requests",
                      "--web-root", "{tmp}/fifo-web"],
             "files": {"fifo-web/index.html": "<!doctype html><title>x</title>\n"},
             "fifos": ["fifo-web/pipe.js"]},
    # Item 10: serve warns at start when what the page needs is missing.
    "novendor": {"args": ["--render-backend", "none", "--threads", "1",
                          "--vendor-root", "{tmp}/empty-vendor"],
                 "dirs": ["empty-vendor"]},
    "noweb": {"args": ["--render-backend", "none", "--threads", "1", "--web-root", "{tmp}/empty-web"],
              "dirs": ["empty-web"]},
    # Item 4: a generation cost ceiling (millions of units) and a render pixel budget.
    "ceilings": {"args": ["--render-backend", "none", "--threads", "2", "--log-requests",
                          "--max-scene-cost", "10", "--max-render-pixels", "1M"]},
}

_n = [0]


def case(group, name, send, status, item=None, **kw):
    _n[0] += 1
    c = {"id": _n[0], "group": group, "name": name, "send": send, "status": status, "item": item,
         "profile": "open"}
    c.update(kw)
    if "responses" not in c:
        c["responses"] = 0 if status is None else 1
    CASES.append(c)
    return c


def R(method, path, headers=(), body=None, **kw):
    return request(method, path, headers, body, **kw)


def GET(path, headers=(), **kw):
    return [R("GET", path, headers, **kw)]


def smug(tag):
    return "smuggled-%s" % tag


# ======================================================================
# framing: request line, Content-Length, Transfer-Encoding, smuggling
# ======================================================================
G = "framing"
POSTR = "POST /v1/recipes HTTP/1.1\r\nHost: 127.0.0.1\r\n"


def raw(*lines, body=b""):
    return [("\r\n".join(lines) + "\r\n\r\n").encode("latin-1") + body]


def cl_case(name, values, body, status, item, smuggle=None, **kw):
    head = POSTR + "".join("Content-Length: %s\r\n" % v for v in values) + "\r\n"
    case(G, name, [head.encode() + body], status, item=item, close=status >= 400, smuggle=smuggle, **kw)


s = smug("cl-2-37")
cl_case("two Content-Length (2, then 37); the rest is a second request",
        ["2", "37"], b"{}" + (RS % s).encode(), 400, 1, smuggle=s)
s = smug("cl-37-2")
cl_case("two Content-Length (37, then 2)", ["37", "2"], b"{}" + (RS % s).encode(), 400, 1, smuggle=s)
s = smug("cl-2-2")
cl_case("two identical Content-Length (2, 2)", ["2", "2"], b"{}" + (RS % s).encode(), 400, 1, smuggle=s)
s = smug("cl-list")
cl_case("Content-Length: 2, 2 (a list)", ["2, 2"], b"{}" + (RS % s).encode(), 400, 2, smuggle=s, mhd="malformed Content-Length")
s = smug("cl-list2")
cl_case("Content-Length: 37, 2 (a list of different values)", ["37, 2"], b"{}" + (RS % s).encode(), 400,
        2, smuggle=s, mhd="malformed Content-Length")
case(G, "two Content-Length differing in case (Content-Length 2, content-length 37)",
     [(POSTR + "Content-Length: 2\r\ncontent-length: 37\r\n\r\n{}" + RS % smug("cl-case")).encode()],
     400, item=1, close=True, smuggle=smug("cl-case"))
cl_case("Content-Length: -1", ["-1"], b"{}", 400, 2, mhd="malformed Content-Length")
cl_case("Content-Length: +2", ["+2"], b"{}", 400, 2, mhd="malformed Content-Length")
cl_case("Content-Length: 0x2", ["0x2"], b"{}", 400, 2, mhd="malformed Content-Length")
cl_case("Content-Length: (empty)", [""], b"{}", 400, 2, mhd="malformed Content-Length")
cl_case("Content-Length: abc", ["abc"], b"{}", 400, 2, mhd="malformed Content-Length")
cl_case("Content-Length: 1e3", ["1e3"], b"{}", 400, 2, mhd="malformed Content-Length")
cl_case("Content-Length: 2.0", ["2.0"], b"{}", 400, 2, mhd="malformed Content-Length")
cl_case("Content-Length: 2 with a NUL after it", ["2\x00"], b"{}", 400, 2, mhd="malformed Content-Length")
cl_case("Content-Length: 99999999999999999999999 (overflows 64 bits: too large)",
        ["99999999999999999999999"], b"", 413, 2, code="payload_too_large", mhd="Content-Length too large")
cl_case("Content-Length: 0002 (leading zeros are digits)", ["0002"], b"{}", 200, None)
case(G, "Content-Length with tabs as whitespace (OWS)",
     [(POSTR + "Content-Length:\t2\t\r\nConnection: close\r\n\r\n{}").encode()], 200, item=2)
s = smug("clte")
case(G, "Content-Length and Transfer-Encoding: chunked (CL first)",
     [(POSTR + "Content-Length: 40\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n" + RS % s).encode()],
     400, item=1, close=True, smuggle=s, mhd="Content-Length with Transfer-Encoding")
s = smug("tecl")
case(G, "Transfer-Encoding: chunked and Content-Length (TE first)",
     [(POSTR + "Transfer-Encoding: chunked\r\nContent-Length: 3\r\n\r\n2\r\n{}\r\n0\r\n\r\n" + RS % s).encode()],
     400, item=1, close=True, smuggle=s, mhd="Content-Length with Transfer-Encoding")
s = smug("clte0")
case(G, "Content-Length: 0 and Transfer-Encoding: chunked",
     [(POSTR + "Content-Length: 0\r\nTransfer-Encoding: chunked\r\n\r\n" + "%x\r\n" % len(RS % s)
       + RS % s + "\r\n0\r\n\r\n").encode()], 400, item=1, close=True, smuggle=s, mhd="Content-Length with Transfer-Encoding")
case(G, "Content-Length and Transfer-Encoding on GET /healthz",
     raw("GET /healthz HTTP/1.1", "Host: 127.0.0.1", "Content-Length: 5", "Transfer-Encoding: chunked",
         body=b"0\r\n\r\n"), 400, item=1, close=True, mhd="Content-Length with Transfer-Encoding")
s = smug("te-space")
case(G, "'Transfer-Encoding : chunked' (space before the colon) with Content-Length",
     [(POSTR + "Content-Length: 2\r\nTransfer-Encoding : chunked\r\n\r\n{}" + RS % s).encode()],
     400, item=1, close=True, smuggle=s, mhd="whitespace before a field's colon")
s = smug("te-ows")
case(G, "Transfer-Encoding with leading whitespace in the value, and Content-Length",
     [(POSTR + "Content-Length: 44\r\nTransfer-Encoding:  \tchunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n" + RS % s).encode()],
     400, item=1, close=True, smuggle=s, mhd="Content-Length with Transfer-Encoding")
case(G, "'Content-Length : 2' (space before the colon)",
     [(POSTR + "Content-Length : 2\r\n\r\n{}").encode()], 400, item=2, close=True, mhd="whitespace before a field's colon")
case(G, "Transfer-Encoding: gzip", [(POSTR + "Transfer-Encoding: gzip\r\n\r\n{}").encode()], 400, item=2,
     close=True, mhd="unsupported Transfer-Encoding")
case(G, "Transfer-Encoding: gzip, chunked",
     [(POSTR + "Transfer-Encoding: gzip, chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n").encode()], 400, item=2, close=True, mhd="unsupported Transfer-Encoding")
case(G, "Transfer-Encoding: chunked, gzip",
     [(POSTR + "Transfer-Encoding: chunked, gzip\r\n\r\n2\r\n{}\r\n0\r\n\r\n").encode()], 400, item=2, close=True, mhd="unsupported Transfer-Encoding")
case(G, "Transfer-Encoding: identity", [(POSTR + "Transfer-Encoding: identity\r\n\r\n{}").encode()], 400,
     item=2, close=True, mhd="unsupported Transfer-Encoding")
case(G, "Transfer-Encoding: xchunked", [(POSTR + "Transfer-Encoding: xchunked\r\n\r\n{}").encode()], 400,
     item=2, close=True, mhd="unsupported Transfer-Encoding")
case(G, "Transfer-Encoding: chunked then a second header Transfer-Encoding: identity",
     [(POSTR + "Transfer-Encoding: chunked\r\nTransfer-Encoding: identity\r\n\r\n2\r\n{}\r\n0\r\n\r\n").encode()],
     501, item=2, close=True)
s = smug("te-twice")
case(G, "Transfer-Encoding: chunked, chunked",
     [(POSTR + "Transfer-Encoding: chunked, chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n" + RS % s).encode()],
     400, item=2, close=True, smuggle=s, mhd="unsupported Transfer-Encoding")
case(G, "two Transfer-Encoding: chunked headers",
     [(POSTR + "Transfer-Encoding: chunked\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n").encode()],
     400, item=2, close=True)
case(G, "Transfer-Encoding: chunked in an HTTP/1.0 request (faulty framing, RFC 9112 6.1)",
     [b"POST /v1/recipes HTTP/1.0\r\nHost: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n"],
     400, item=2, close=True)
case(G, "Transfer-Encoding: (empty value)", [(POSTR + "Transfer-Encoding: \r\n\r\n{}").encode()], 400,
     item=2, close=True, mhd="unsupported Transfer-Encoding")
# valid chunked bodies (baselines: strictness must not break them)
case(G, "chunked body {} (valid)",
     [(POSTR + "Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n2\r\n{}\r\n0\r\n\r\n").encode()], 200)
case(G, "Transfer-Encoding: CHUNKED (codings are case-insensitive)",
     [(POSTR + "Transfer-Encoding: CHUNKED\r\nConnection: close\r\n\r\n2\r\n{}\r\n0\r\n\r\n").encode()], 200)
case(G, "chunked body with a chunk extension (2;x=y)",
     [(POSTR + "Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n2;x=y\r\n{}\r\n0\r\n\r\n").encode()], 400, mhd="malformed chunked body")
case(G, "chunked body split in one-byte chunks and a trailer field",
     [(POSTR + "Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n1\r\n{\r\n1\r\n}\r\n0\r\nX-T: 1\r\n\r\n")
      .encode()], 200)
# broken chunked bodies
for nm, body in [("a chunk size that is not hex (zz)", "zz\r\n{}\r\n0\r\n\r\n"),
                 ("a negative chunk size (-2)", "-2\r\n{}\r\n0\r\n\r\n"),
                 ("a chunk size written 0x2", "0x2\r\n{}\r\n0\r\n\r\n"),
                 ("chunk data not followed by CRLF", "2\r\n{}XX0\r\n\r\n"),
                 ("chunk lines ending in bare LF", "2\n{}\n0\n\n"),
                 ("a chunk size with a space inside (2 0)", "2 0\r\n{}\r\n0\r\n\r\n")]:
    case(G, "chunked body with " + nm, [(POSTR + "Transfer-Encoding: chunked\r\n\r\n" + body).encode()], 400,
         item=2, close=True, mhd="malformed chunked body")
case(G, "chunked body with a chunk size of 17 hex digits (overflows 64 bits: too large)",
     [(POSTR + "Transfer-Encoding: chunked\r\n\r\n1" + "f" * 16 + "\r\n{}\r\n0\r\n\r\n").encode()], 413,
     item=2, close=True, code="payload_too_large", mhd="chunk size too large")
# request line
case(G, "GARBAGE request line", [b"GARBAGE\r\n\r\n"], None, item=2, close=True, mhd="unparseable request line")
case(G, "request line of a method alone (GET)", [b"GET\r\n\r\n"], None, item=2, close=True, mhd="unparseable request line")
case(G, "HTTP/0.9 style request line (GET /healthz)", [b"GET /healthz\r\n\r\n"], 400, item=2, close=True, mhd="malformed request line")
case(G, "request line with a fourth word", raw("GET /healthz HTTP/1.1 extra", "Host: x"), 400, item=2, close=True, mhd="malformed request line")
case(G, "request line with two spaces", raw("GET  /healthz HTTP/1.1", "Host: x"), 400, item=2, close=True, mhd="malformed request line")
case(G, "request line separated by tabs", raw("GET\t/healthz\tHTTP/1.1", "Host: x"), None, item=2, close=True, mhd="unparseable request line")
case(G, "lowercase protocol name (http/1.1)", raw("GET /healthz http/1.1", "Host: x"), 400, item=2, close=True, mhd="malformed request line")
case(G, "version HTTP/01.1", raw("GET /healthz HTTP/01.1", "Host: x"), 400, item=2, close=True, mhd="malformed request line")
case(G, "version HTTP/2.0 on the HTTP/1 port", raw("GET /healthz HTTP/2.0", "Host: x"), 505, item=2,
     close=True, mhd="HTTP/2 or HTTP/3")
case(G, "version HTTP/3.0", raw("GET /healthz HTTP/3.0", "Host: x"), 505, item=2, close=True, mhd="HTTP/2 or HTTP/3")
case(G, "HTTP/2 connection preface (PRI * HTTP/2.0)", [b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n"], 505, item=2,
     close=True, mhd="HTTP/2 or HTTP/3")
case(G, "asterisk-form target on GET", raw("GET * HTTP/1.1", "Host: x"), 400, item=None)
case(G, "unknown method FOO", [R("FOO", "/healthz")], 405, item=None,
     headers={"Allow": "^GET, HEAD, OPTIONS$"})
case(G, "lowercase method (get is another method)", [R("get", "/healthz")], 405, item=None,
     headers={"Allow": "^GET, HEAD, OPTIONS$"})
case(G, "method with a character outside token (G@T)", raw("G@T /healthz HTTP/1.1", "Host: x"), 400, item=2,
     close=True)
case(G, "NUL byte in the raw request target", raw("GET /heal\x00thz HTTP/1.1", "Host: x"), None, item=2,
     close=True, mhd="unparseable request line")
case(G, "raw space inside the target (GET /a b HTTP/1.1)", raw("GET /web/a b HTTP/1.1", "Host: x"), 400,
     item=2, close=True, mhd="malformed request line")
case(G, "raw non-ASCII byte in the target", raw("GET /web/\xe9.html HTTP/1.1", "Host: x"), 400, item=2)
case(G, "an empty line before the request line is ignored (RFC 9112 2.2: at least one)",
     [b"\r\n" + R("GET", "/healthz")], 200)
case(G, "two empty lines before the request line", [b"\r\n\r\n" + R("GET", "/healthz")], None,
     mhd="unparseable request line")
# line endings
case(G, "whole request with bare LF line endings", [b"GET /healthz HTTP/1.1\nHost: x\n\n"], 400, item=2,
     close=True, mhd="malformed field line")
case(G, "bare LF ending one header line", [b"GET /healthz HTTP/1.1\r\nHost: x\nX-A: 1\r\n\r\n"], 400, item=2,
     close=True, mhd="malformed field line")
case(G, "bare CR inside a header value", [b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-A: 1\r2\r\n\r\n"], 400,
     item=2, close=True, mhd="malformed field line")
case(G, "obs-fold (a header line continued by a line starting with a space)",
     [b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-A: 1\r\n 2\r\n\r\n"], 400, item=2, close=True, mhd="malformed field line")
case(G, "header line without a colon", raw("GET /healthz HTTP/1.1", "Host: x", "NoColonHere"), 400, item=2,
     close=True, mhd="malformed field line")
case(G, "header with an empty name (': x')", raw("GET /healthz HTTP/1.1", "Host: x", ": x"), 400, item=2,
     close=True, mhd="malformed field line")
case(G, "header name with a space inside ('Bad Name: x')", raw("GET /healthz HTTP/1.1", "Host: x", "Bad Name: x"),
     400, item=2, close=True, mhd="malformed field line")
case(G, "header name with a character outside token ('X(y): z')",
     raw("GET /healthz HTTP/1.1", "Host: x", "X(y): z"), 400, item=2, close=True)
# Host
case(G, "HTTP/1.1 request without Host", [b"GET /healthz HTTP/1.1\r\nConnection: close\r\n\r\n"], 400,
     item=2, close=True, mhd="HTTP/1.1 without Host")
case(G, "two Host headers", raw("GET /healthz HTTP/1.1", "Host: a", "Host: b"), 400, item=2, close=True)
case(G, "HTTP/1.0 request without Host", [b"GET /healthz HTTP/1.0\r\n\r\n"], 200)
# sizes
case(G, "request line of 16 KiB", raw("GET /web/" + "a" * 16384 + " HTTP/1.1", "Host: x"), 414, item=2,
     close=True)
case(G, "one header line of 200 KiB", raw("GET /healthz HTTP/1.1", "Host: x", "X-Big: " + "a" * 204800), 431,
     item=2, close=True, mhd="request head too large")
case(G, "1000 header lines of 200 bytes", raw("GET /healthz HTTP/1.1", "Host: x",
                                               *["X-H%d: %s" % (i, "b" * 190) for i in range(1000)]),
     431, item=2, close=True, mhd="request head too large")
# keep-alive and pipelining (baselines)
case(G, "two pipelined GETs in one write", [R("GET", "/healthz", close=False) + R("GET", "/healthz")], 200,
     responses=2, statuses=[200, 200])
case(G, "a request after an error on the same connection (404, then 200)",
     [R("GET", "/nope", close=False) + R("GET", "/healthz")], 404, responses=2, statuses=[404, 200])
case(G, "Expect: 100-continue on a recipe upload", [
    (POSTR + "Content-Length: 2\r\nExpect: 100-continue\r\nConnection: close\r\n\r\n").encode(), 0.5, b"{}"],
    200)

# ======================================================================
# headers: NUL and control bytes in values, sizes
# ======================================================================
G = "headers"
for nm, val in [("NUL", b"a\x00b"), ("SOH (0x01)", b"a\x01b"), ("ESC (0x1b)", b"a\x1bb"),
                ("DEL (0x7f)", b"a\x7fb"), ("VT (0x0b)", b"a\x0bb"), ("FF (0x0c)", b"a\x0cb"),
                ("NUL at the end", b"ab\x00")]:
    case(G, "%s in a header value (X-Test)" % nm, [R("GET", "/healthz", [("X-Test", val)])], 400, item=2,
         close=True, mhd="NUL in a field value" if b"\x00" in val else None)
case(G, "NUL in User-Agent", [R("GET", "/healthz", [("User-Agent", b"curl\x00/8")])], 400, item=2, close=True, mhd="NUL in a field value")
case(G, "NUL in If-None-Match", [R("GET", "/v1/maps/default", [("If-None-Match", b"\"x\x00\"")])], 400, item=2,
     close=True, mhd="NUL in a field value")
case(G, "NUL in Accept-Encoding", [R("GET", "/openapi.json", [("Accept-Encoding", b"gzip\x00")])], 400, item=2,
     close=True, mhd="NUL in a field value")
case(G, "NUL in Host", [R("GET", "/healthz", [("Host", b"a\x00b")], host=False)], 400, item=2, close=True, mhd="NUL in a field value")
case(G, "control byte (0x01) in a header name", [R("GET", "/healthz", [(b"X-\x01", b"1")])], 400, item=2,
     close=True)
case(G, "NUL in Content-Type of an upload",
     [R("POST", "/v1/recipes", [("Content-Type", b"application/json\x00x")], b"{}")], 400, item=2, close=True, mhd="NUL in a field value")
case(G, "tab inside a header value (allowed)", [R("GET", "/healthz", [("X-Test", b"a\tb")])], 200)
case(G, "obs-text byte 0xE9 in a header value (allowed)", [R("GET", "/healthz", [("User-Agent", b"caf\xe9")])],
     200)
case(G, "UTF-8 in a header value (allowed)", [R("GET", "/healthz", [("User-Agent", "caf\u00e9".encode())])], 200)
case(G, "empty header value (allowed)", [R("GET", "/healthz", [("X-Empty", b"")])], 200)
case(G, "header value of 8 KiB (within the limit)", [R("GET", "/healthz", [("X-Big", b"v" * 8192)])], 200)
case(G, "100 header lines (within the limit)", [R("GET", "/healthz", [("X-H%d" % i, b"1") for i in range(100)])],
     200)
case(G, "a header given twice (Accept)", [R("GET", "/healthz", [("Accept", "a/b"), ("Accept", "c/d")])], 200)

# ======================================================================
# paths: trailing slash, dot segments, percent-encoding, length
# ======================================================================
G = "paths"
for p in ["/healthz/", "/metrics/", "/readyz/", "/openapi.json/"]:
    case(G, "trailing slash: GET %s" % p, GET(p), 404, item=9)
for p in ["/v1/maps/", "/v1/recipes/", "/v1/maps/default/", "/v1/recipes/default/", "/v1/scenes/1/",
          "/v1/scenes/1/height.f32/", "/v1/scenes/1/render.png/", "/v1/scenes/1/instances/tree.bin/",
          "/web/index.html/", "/web/", "/assets/index.json/", "/assets/", "/vendor/gl-matrix/esm/index.js/"]:
    case(G, "trailing slash: GET %s" % p, GET(p), 404, item=9)
for p in ["/./healthz", "/healthz/.", "/v1/../healthz", "/%2e/healthz", "/%2E%2E/healthz", "/web/./index.html",
          "/web/.%2e/index.html", "/vendor/gl-matrix/../gl-matrix/package.json",
          "/assets/textures/../index.json", "/web/..%00"]:
    case(G, "dot segment: GET %s" % p, GET(p), 400, code="bad_path")
case(G, "a segment starting with '.' (/web/.hidden) is not served", GET("/web/.hidden"), 404)
case(G, "percent-encoded letter (/%68ealthz = /healthz)", GET("/%68ealthz"), 200)
case(G, "percent-encoded digit seed (/v1/scenes/%31)", GET("/v1/scenes/%31"), 200)
for p, what in [("/healthz%00", "encoded NUL"), ("/heal%zzthz", "bad escape %zz"), ("/healthz%", "bare %"),
                ("/healthz%2", "truncated escape"), ("/%2Fhealthz", "encoded slash"),
                ("/web/a%5Cb", "encoded backslash"), ("/web/a\\b", "raw backslash"),
                ("/web/%0A", "encoded LF"), ("/web/%7F", "encoded DEL"), ("/healthz#frag", "fragment"),
                ("//healthz", "empty segment"), ("/v1//maps", "empty segment inside")]:
    case(G, "%s: GET %s" % (what, p), GET(p), 400, code="bad_path")
case(G, "encoded UTF-8 name of a missing file (/web/%C3%A9.html)", GET("/web/%C3%A9.html"), 404)
case(G, "encoded invalid UTF-8 (/web/%FF%FE.html): the error body stays valid UTF-8",
     GET("/web/%FF%FE.html"), 404, item=8)
case(G, "encoded invalid UTF-8 in an asset path (/assets/%FF%FE): error body valid UTF-8",
     GET("/assets/%FF%FE"), 404, item=8)
case(G, "encoded invalid UTF-8 as a map id (/v1/maps/%C3%28): error body valid UTF-8",
     GET("/v1/maps/%C3%28"), 404, item=8)
for p in ["/HEALTHZ", "/V1/maps", "/healthzz", "/health", "/v1", "/v1/", "/v2/maps", "/v1/maps/default/x",
          "/v1/scenes/1/instances", "/v1/scenes/1/normals.f32", "/v1/scenes/1/instances/tree.bin/x",
          "/vendor/nope/x.js", "/vendor/", "/assets/nope.png"]:
    case(G, "no such route: GET %s" % p, GET(p), 404)
case(G, "unknown foliage kind (instances/fern.bin)", GET("/v1/scenes/1/instances/fern.bin"), 404,
     code="unknown_kind")
case(G, "unknown foliage kind in invalid UTF-8 (instances/%FF.bin): error body valid UTF-8",
     GET("/v1/scenes/1/instances/%FF.bin"), 404, code="unknown_kind", item=8)
case(G, "path of 1024 bytes (the limit)", GET("/web/" + "a" * 1019), 404)
case(G, "path of 1025 bytes", GET("/web/" + "a" * 1020), 414, code="uri_too_long")
case(G, "query of 4097 bytes", GET("/healthz?" + "a" * 4097), 414, code="uri_too_long")
case(G, "100 segments in 200 bytes (short: no route, not too long)", GET("/a" * 100), 404, item=9)

# ======================================================================
# params: unknown and repeated keys on every route, empty ids, ranges
# ======================================================================
G = "params"
for p in ["/web/index.html?foo=1", "/vendor/gl-matrix/esm/index.js?v=1", "/assets/index.json?x=1",
          "/assets/textures/moss.png?x=1"]:
    case(G, "unknown query key on a static route: GET %s" % p, GET(p), 400, code="unknown_parameter", item=9)
# "/" is the page, and its query is the page's own permalink (docs/api.md, docs/web.md): any key
case(G, "a query on / is the page's permalink: GET /?foo=1", GET("/?foo=1"), 200, item=9)
for p in ["/healthz?x=1", "/readyz?x", "/metrics?x=1", "/openapi.json?x=1", "/v1/maps?x=1", "/v1/recipes?x=1",
          "/v1/maps/default?x=1", "/v1/recipes/default?x=1", "/v1/scenes/1?x=1",
          "/v1/scenes/1/height.f32?width=5", "/v1/scenes/1/render.png?x=1", "/v1/scenes/1?MAP=default"]:
    case(G, "unknown query key: GET %s" % p, GET(p), 400, code="unknown_parameter")
case(G, "unknown query key in invalid UTF-8 (?%FF=1): error body valid UTF-8", GET("/v1/scenes/1?%FF=1"), 400,
     code="unknown_parameter", item=8)
case(G, "17 query keys", GET("/v1/scenes/1?" + "&".join("k%d=1" % i for i in range(17))), 400)
for p in ["/v1/scenes/1?map=default&map=default", "/v1/scenes/1?recipe=default&recipe=" + Z64,
          "/v1/scenes/1/height.f32?map=default&map=" + Z64, "/v1/scenes/1/render.png?width=2&width=2"]:
    case(G, "repeated query key: GET %s" % p[:70], GET(p), 400)
case(G, "percent-encoded key (?m%61p=default = map)", GET("/v1/scenes/1?m%61p=default"), 200)
case(G, "empty query (/healthz?)", GET("/healthz?"), 200)
# an empty map= / recipe= is refused, not taken as "default" (docs/api.md, Scenes: 400 bad_parameter)
for p in ["/v1/scenes/1?map=", "/v1/scenes/1?map", "/v1/scenes/1?recipe=", "/v1/scenes/1/height.f32?map=",
          "/v1/scenes/1/render.png?recipe="]:
    case(G, "empty id is refused: GET %s" % p, GET(p), 400, code="bad_parameter", item=9)
case(G, "blank id is an unknown id: GET /v1/scenes/1?map=%20", GET("/v1/scenes/1?map=%20"), 404, item=9)
for p in ["/v1/scenes/1?map=" + "A" * 64, "/v1/scenes/1?map=" + "0" * 63, "/v1/scenes/1?map=" + "0" * 65,
          "/v1/scenes/1?recipe=..%2F..%2Fetc%2Fpasswd", "/v1/scenes/1?map=" + Z64]:
    case(G, "unknown id: GET %s" % p[:70], GET(p), 404)
case(G, "map id in invalid UTF-8 (?map=%FF%FE): error body valid UTF-8", GET("/v1/scenes/1?map=%FF%FE"), 404,
     item=8)
case(G, "map id with an encoded NUL", GET("/v1/scenes/1?map=default%00"), 400)
for sd in ["-1", "4294967296", "99999999999999999999", "007", "%2B5", "%205", "0x10", "1e3", "1.5", "abc"]:
    case(G, "seed %s" % sd, GET("/v1/scenes/%s" % sd), 400, code="bad_seed")
case(G, "seed in invalid UTF-8 (/v1/scenes/%FF): error body valid UTF-8", GET("/v1/scenes/%FF"), 400,
     code="bad_seed", item=8)
case(G, "seed 4294967295 (the largest)", GET("/v1/scenes/4294967295/height.f32"), 200)
case(G, "seed 0", GET("/v1/scenes/0"), 200)
RP = "/v1/scenes/1/render.png?"
for q, item in [("width=0", None), ("width=4097", None), ("width=-1", None), ("width=1.5", None),
                ("width=abc", None), ("width=", None), ("width=1e3", None), ("height=0", None),
                ("height=4097", None), ("fov=0", None), ("fov=180", None), ("fov=-5", None), ("fov=nan", None),
                ("t=nan", None), ("t=inf", None), ("t=1e999", None), ("t=1000001", 9), ("t=-1e7", 9),
                ("eye=1,2", None), ("eye=1,2,3,4", None), ("eye=a,b,c", None), ("eye=100001,0,0", 9),
                ("target=0,0,1e6", 9), ("target=nan,0,0", None), ("eye=2,2,2&target=2,2,2", None),
                ("eye=2,2,5&target=2,2,0", None)]:
    case(G, "render parameter %s (validated before the backend)" % q, GET(RP + q), 400, code="bad_parameter",
         item=item)
case(G, "render parameter in invalid UTF-8 (width=%FF): error body valid UTF-8", GET(RP + "width=%FF"), 400,
     code="bad_parameter", item=8)
case(G, "valid render parameters without a backend: 503 + Retry-After",
     GET(RP + "width=64&height=32&t=1.5&fov=50"), 503, code="render_unavailable", headers={"Retry-After": r"^\d+$"})

# ======================================================================
# bodies: limits, truncation, slow clients, bodies where none is taken
# ======================================================================
G = "bodies"
case(G, "map upload with Content-Length: 0", [R("POST", "/v1/maps", body=b"")], 400, code="empty_body")
case(G, "map upload with no Content-Length and no Transfer-Encoding",
     [b"POST /v1/maps HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"], 400, code="empty_body")
case(G, "map Content-Length of 16 MiB + 1, body not sent: 413 before reading",
     [b"POST /v1/maps HTTP/1.1\r\nHost: x\r\nContent-Length: 16777217\r\n\r\n"], 413, code="payload_too_large",
     close=True)
case(G, "recipe Content-Length of 64 KiB + 1, body not sent: 413 before reading",
     [b"POST /v1/recipes HTTP/1.1\r\nHost: x\r\nContent-Length: 65537\r\n\r\n"], 413, code="payload_too_large",
     close=True)
case(G, "Expect: 100-continue with a map Content-Length over the limit: 413, no 100",
     [b"POST /v1/maps HTTP/1.1\r\nHost: x\r\nExpect: 100-continue\r\nContent-Length: 16777217\r\n\r\n"], 413,
     code="payload_too_large", close=True, interim=[])
_big = b"{\"$comment\": \"" + b"x" * 70000 + b"\"}"
case(G, "chunked recipe of 70 KB (over 64 KiB while it streams)",
     [b"POST /v1/recipes HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n"
      + b"".join(b"%x\r\n%s\r\n" % (len(_big[i:i + 4096]), _big[i:i + 4096]) for i in range(0, len(_big), 4096))
      + b"0\r\n\r\n"], 413, code="payload_too_large")
case(G, "truncated body (Content-Length 1000, 10 bytes, then half-close): closed, nothing stored",
     [b"POST /v1/maps HTTP/1.1\r\nHost: x\r\nContent-Length: 1000\r\n\r\n" + PNG_SIG + b"ab"], (None, 400),
     shut_wr=True, item=3)
case(G, "truncated chunked body (half-close inside a chunk): closed, nothing stored",
     [b"POST /v1/recipes HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\nff\r\n{\"grid\":"],
     (None, 400), shut_wr=True, item=3)
case(G, "POST with a body to GET-only /healthz", [R("POST", "/healthz", body=b"hello")], 405,
     code="method_not_allowed", headers={"Allow": "^GET, HEAD, OPTIONS$"})
case(G, "POST with a body to a scene", [R("POST", "/v1/scenes/1", body=b"hello")], 405)
case(G, "POST with a body to no route", [R("POST", "/nope", body=b"hello")], 404)
case(G, "POST with a body to /v1/recipes/ (trailing slash)", [R("POST", "/v1/recipes/", body=b"{}")], 404)
case(G, "PUT with a body to /v1/maps", [R("PUT", "/v1/maps", body=b"x")], 405,
     headers={"Allow": "^GET, HEAD, POST, OPTIONS$"})
_slow = b"{\"version\": 1}" + b" " * 10
case(G, "slow but steady body: a recipe one byte per 0.1 s (2.4 s)",
     [b"POST /v1/recipes HTTP/1.1\r\nHost: x\r\nContent-Length: %d\r\nConnection: close\r\n\r\n" % len(_slow)]
     + [x for ch in _slow for x in (bytes([ch]), 0.1)], 200)
case(G, "slow but steady head: one header line per 0.3 s (1.5 s)",
     [b"GET /healthz HTTP/1.1\r\n", 0.3, b"Host: x\r\n", 0.3, b"X-A: 1\r\n", 0.3, b"X-B: 2\r\n", 0.3,
      b"Connection: close\r\n", 0.3, b"\r\n"], 200)
# Item 3: deadlines (profile "deadlines": --header-timeout 2 --body-timeout 4)
case(G, "request head never completed (a header line per second for 8 s): 408 within the head deadline",
     [b"GET /healthz HTTP/1.1\r\n"] + [x for i in range(8) for x in (b"X-%d: 1\r\n" % i, 1.0)],
     408, item=3, profile="deadlines", close=True, within=4.5, timeout=10)
case(G, "connection that sends nothing: closed by the head deadline", [6.0], (None, 408), item=3,
     profile="deadlines",
     within=4.5, timeout=10)
case(G, "upload trickled a byte every 0.5 s: 408 within the upload deadline, nothing stored",
     [b"POST /v1/recipes HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n"]
     + [x for i in range(20) for x in (b" ", 0.5)], 408, item=3, profile="deadlines", close=True, within=6.5,
     timeout=12)
case(G, "deadlines profile: a normal upload still works",
     [R("POST", "/v1/recipes", body=b"{\"foliage\": {\"bush\": {\"limit\": 9}}}")], 201, profile="deadlines",
     item=3)

# ======================================================================
# png: map uploads (corrupt, huge dimensions, bombs) and valid variants
# ======================================================================
G = "png"


def up(data, headers=()):
    return [R("POST", "/v1/maps", headers, data)]


def with_ihdr(w, h, depth=8, ctype=6, interlace=0, comp=0, filt=0, data=b"\0" * 10):
    return PNG_SIG + ihdr(w, h, depth, ctype, interlace, comp, filt) + chunk(b"IDAT", zlib.compress(data)) \
        + chunk(b"IEND", b"")


ok16 = png(16, 16)
case(G, "valid 16x16 RGBA map", up(ok16), 201, headers={"Location": "^/v1/maps/[0-9a-f]{64}$"})
case(G, "the same map again: 200", up(ok16), 200)
case(G, "text instead of a PNG", up(b"definitely not a png"), 415, code="not_png")
case(G, "PNG signature only", up(PNG_SIG), 422, code="bad_png")
case(G, "signature and IHDR only", up(PNG_SIG + ihdr(16, 16)), 422, code="bad_png")
_b = bytearray(ok16)
_b[29] ^= 0xff     # IHDR CRC
case(G, "IHDR with a bad CRC", up(bytes(_b)), 422, code="bad_png")
_b = bytearray(ok16)
_b[-20] ^= 0xff    # inside IDAT
case(G, "IDAT with a bad CRC", up(bytes(_b)), 422, code="bad_png")
case(G, "truncated to half its bytes", up(ok16[:len(ok16) // 2]), 422, code="bad_png")
case(G, "without IEND (truncated after IDAT)", up(ok16[:-12]), 422, code="bad_png")
for w, h in [(0, 16), (16, 0), (4097, 1), (1, 4097), (5000, 5000), (2 ** 31 - 1, 1), (0xffffffff, 1),
             (65535, 65535)]:
    case(G, "IHDR %dx%d" % (w, h), up(with_ihdr(w, h)), 422, code="bad_png")
for nm, kw in [("bit depth 3", dict(depth=3)), ("colour type 5", dict(ctype=5)),
               ("colour type 2 with bit depth 1", dict(ctype=2, depth=1)), ("interlace method 2", dict(interlace=2)),
               ("compression method 1", dict(comp=1)), ("filter method 1", dict(filt=1))]:
    case(G, "IHDR with " + nm, up(with_ihdr(16, 16, **kw)), 422, code="bad_png")
case(G, "palette image without PLTE", up(png(8, 8, 8, 3, plte=False)), 422, code="bad_png")
case(G, "IDAT with too few rows", up(png(64, 64, idat=zlib.compress(raw_rows(64, 10)))), 422, code="bad_png")
case(G, "IDAT that is not zlib", up(png(16, 16, idat=b"\x00garbage" * 8)), 422, code="bad_png")
case(G, "rows with an invalid filter type (7)",
     up(png(8, 8, idat=zlib.compress(b"".join(b"\x07" + b"\x10" * 32 for _ in range(8))))), 422, code="bad_png")
case(G, "unknown critical chunk (ABCD) before IDAT", up(png(8, 8, extra=chunk(b"ABCD", b"xx"))), 422,
     code="bad_png")
case(G, "ancillary chunk claiming 2 GiB of data", up(PNG_SIG + ihdr(8, 8) + struct.pack(">I", 0x7fffffff)
                                                     + b"tEXt" + b"abc"), 422, code="bad_png")
case(G, "IHDR 4096x4096 with almost no image data", up(with_ihdr(4096, 4096, data=b"\0" * 100)), 422,
     code="bad_png")
case(G, "2000 small ancillary chunks (tEXt)", up(png(8, 8, extra=b"".join(
    chunk(b"tEXt", b"k\0v%d" % i) for i in range(2000)))), 201)
case(G, "IDAT split into one-byte chunks", up(split_idat(png(12, 12, seed=7), 1)), 201)
case(G, "Adam7-interlaced 33x17 RGBA", up(png(33, 17, interlace=1, seed=3)), 201)
case(G, "16-bit greyscale 64x64", up(png(64, 64, 16, 0, seed=4)), 201)
case(G, "1-bit palette 9x9", up(png(9, 9, 1, 3, seed=5)), 201)
case(G, "8-bit grey + alpha 20x20", up(png(20, 20, 8, 4, seed=6)), 201)
case(G, "16-bit RGB 30x30", up(png(30, 30, 16, 2, seed=8)), 201)
case(G, "1x1 map", up(png(1, 1, seed=9)), 201)
case(G, "4096x1 map (the widest)", up(png(4096, 1, 8, 0, seed=10)), 201)
case(G, "1x4096 map (the tallest)", up(png(1, 4096, 8, 0, seed=11)), 201)
# bombs: small files that decode to a lot (built when the case runs)
_lazy = {}


def lazy(key, build):
    def send(ctx):
        if key not in _lazy:
            _lazy[key] = build()
        return up(_lazy[key])
    return send


def _bomb16():
    rows = (b"\0" * (1 + 4096 * 8)) * 4096
    return PNG_SIG + ihdr(4096, 4096, 16, 6) + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")


case(G, "decompression bomb: 4096x4096 16-bit RGBA of zeros (about 130 KB, 128 MiB decoded; legal)",
     lazy("bomb16", _bomb16), 201, timeout=60)
case(G, "IDAT bomb: 16x16 image whose IDAT inflates to 64 MiB",
     lazy("idat", lambda: png(16, 16, idat=zlib.compress(raw_rows(16, 16) + b"\0" * (64 << 20), 9))), 422,
     code="bad_png", timeout=30)
case(G, "zTXt bomb: a text chunk inflating to 64 MiB (ignored)",
     lazy("ztxt", lambda: png(8, 8, extra=chunk(b"zTXt", b"Comment\0\0" + zlib.compress(b"a" * (64 << 20), 9)))),
     201, timeout=30)
case(G, "iCCP bomb: a colour profile inflating to 64 MiB (ignored)",
     lazy("iccp", lambda: png(8, 8, extra=chunk(b"iCCP", b"icc\0\0" + zlib.compress(b"\0" * (64 << 20), 9)))),
     201, timeout=30)

# ======================================================================
# recipes: JSON strictness, UTF-8, ranges
# ======================================================================
G = "recipes"


def rec(body):
    return [R("POST", "/v1/recipes", body=body if isinstance(body, bytes) else body.encode())]


for b in ["{", "{\"extent\": [15,", "[]", "\"x\"", "1", "null", "true", "{}x", "{} {}", "{\"grid\":[2,2],}",
          "{'grid':[2,2]}", "{\"grid\":[2,2]", "{\"grid\" [2,2]}", "{\"grid\":[2,2,]}",
          "{\"extent\":[.5,15]}", "{\"extent\":[+15,15]}", "{\"extent\":[0x10,15]}", "{\"extent\":[NaN,15]}",
          "{\"extent\":[Infinity,15]}", "{\"extent\":[1e999,15]}", "{\"grid\":[2,2]}//", "{/*c*/}"]:
    case(G, "invalid JSON %s" % b, rec(b), 422, code="invalid_recipe")
for b in ["{\"extent\":[15.,15]}", "{\"extent\":[15.e1,15]}", "{\"extent\":[1e,15]}", "{\"extent\":[-,15]}"]:
    case(G, "invalid JSON number: %s" % b, rec(b), 422, code="invalid_recipe", item=8)
for b in ["{\"grid\":[0256,256]}", "{\"version\":01}", "{\"extent\":[-015,15]}", "{\"extent\":[00,15]}"]:
    case(G, "leading zeros: %s" % b, rec(b), 422, code="invalid_recipe", item=8)
case(G, "\\u0000 inside a string", rec("{\"$comment\":\"a\\u0000b\"}"), 422, code="invalid_recipe", item=8)
case(G, "\\u0000 inside a key", rec("{\"a\\u0000\":1}"), 422, code="invalid_recipe", item=8)
case(G, "raw NUL inside a string", rec(b"{\"$comment\":\"a\x00b\"}"), 422, code="invalid_recipe")
case(G, "raw NUL after the object", rec(b"{}\x00"), 422, code="invalid_recipe")
for nm, ch in [("SOH", b"\x01"), ("tab", b"\t"), ("newline", b"\n"), ("ESC", b"\x1b"), ("DEL is allowed", None)]:
    if ch is None:
        case(G, "raw DEL (0x7f) inside a string (allowed by JSON)", rec(b"{\"$comment\":\"a\x7fb\"}"), 200)
    else:
        case(G, "raw %s inside a string" % nm, rec(b"{\"$comment\":\"a" + ch + b"b\"}"), 422,
             code="invalid_recipe", item=8)
for nm, bad in [("0xFF", b"\xff"), ("a lone continuation byte", b"\x80"), ("a truncated sequence", b"\xc3"),
                ("an overlong '/' (C0 AF)", b"\xc0\xaf"), ("a UTF-8-encoded surrogate (ED A0 80)", b"\xed\xa0\x80"),
                ("a code point over U+10FFFF (F4 90 80 80)", b"\xf4\x90\x80\x80")]:
    case(G, "invalid UTF-8 in a string: %s" % nm, rec(b"{\"$comment\":\"a" + bad + b"b\"}"), 422,
         code="invalid_recipe", item=8)
case(G, "invalid UTF-8 in an unknown key (echoed: the error body must stay valid UTF-8)",
     rec(b"{\"\xff\xfe\":1}"), 422, code="invalid_recipe", item=8)
case(G, "invalid UTF-8 in a nested unknown key", rec(b"{\"foliage\":{\"\xc3\x28\":1}}"), 422,
     code="invalid_recipe", item=8)
case(G, "lone high surrogate escape \\ud800", rec("{\"$comment\":\"\\ud800\"}"), 422, code="invalid_recipe",
     item=8)
case(G, "lone low surrogate escape \\udc00", rec("{\"$comment\":\"\\udc00\"}"), 422, code="invalid_recipe",
     item=8)
case(G, "unknown key echoed with a control escape (\\u001b)", rec("{\"a\\u001bb\":1}"), 422,
     code="invalid_recipe")
case(G, "escaped non-ASCII in a comment (\\u00e9, allowed)", rec("{\"$comment\":\"caf\\u00e9\"}"), 200)
case(G, "UTF-8 in a comment (allowed)", rec("{\"$comment\":\"caf\u00e9 \u6728\"}"), 200)
case(G, "surrogate pair escape for U+1F332 (allowed)", rec("{\"$comment\":\"\\ud83c\\udf32\"}"), 200)
case(G, "nesting 5000 deep inside a comment", rec("{\"$comment\":" + "[" * 5000 + "]" * 5000 + "}"), 422,
     code="invalid_recipe")
case(G, "nesting 60000 deep", rec("[" * 60000), 422, code="invalid_recipe")
case(G, "a key given twice", rec("{\"grid\":[2,2],\"grid\":[2,2]}"), 422, code="invalid_recipe", message="grid")
case(G, "a key given twice in a nested object",
     rec("{\"foliage\":{\"tree\":{\"limit\":1,\"limit\":2}}}"), 422, code="invalid_recipe", message="limit")
case(G, "unknown key (colour)", rec("{\"colour\":\"red\"}"), 422, code="invalid_recipe", message="colour")
case(G, "key in the wrong case (Grid)", rec("{\"Grid\":[2,2]}"), 422, code="invalid_recipe", message="Grid")
for b, field in [("{\"grid\":[2049,2]}", "grid"), ("{\"grid\":[1,2]}", "grid"), ("{\"grid\":[2.5,2]}", "grid"),
                 ("{\"grid\":[2]}", "grid"), ("{\"grid\":[2,2,2]}", "grid"), ("{\"grid\":\"x\"}", "grid"),
                 ("{\"height\":{\"detail\":{\"noise\":{\"octaves\":13}}}}", "octaves"),
                 ("{\"height\":{\"rocks\":{\"mask\":{\"octaves\":0}}}}", "octaves"),
                 ("{\"foliage\":{\"bush\":{\"density\":-1}}}", "density"),
                 ("{\"foliage\":{\"bush\":{\"density\":10001}}}", "density"),
                 ("{\"foliage\":{\"tree\":{\"limit\":200001}}}", "limit"),
                 ("{\"foliage\":{\"tree\":{\"limit\":1.5}}}", "limit"),
                 ("{\"foliage\":{\"tree\":{\"limit\":1e20}}}", "limit"),
                 ("{\"foliage\":{\"tree\":{\"limit\":true}}}", "limit"),
                 ("{\"foliage\":{\"tree\":{\"limit\":null}}}", "limit"),
                 ("{\"extent\":[0.5,15]}", "extent"), ("{\"version\":2}", "version"),
                 ("{\"version\":\"1\"}", "version"), ("{\"variant\":{\"channel\":\"purple\"}}", "channel"),
                 ("{\"variant\":{\"channel\":1}}", "channel"),
                 ("{\"foliage\":{\"shrub\":{\"scale\":[2,1]}}}", "scale"),
                 ("{\"foliage\":{\"shrub\":{\"bounds\":[5,0,5,15]}}}", "bounds"),
                 ("{\"foliage\":{\"sapling\":{\"density\":10000,\"bounds\":[-1000,-1000,1000,1000]}}}", "sapling")]:
    case(G, "out of range or wrong type: %s" % b, rec(b), 422, code="invalid_recipe", message=re.escape(field))
case(G, "{} (the defaults: already stored)", rec("{}"), 200)
case(G, "{\"version\": 1} (the defaults)", rec("{\"version\": 1}"), 200)
case(G, "$schema and $comment with any values", rec("{\"$schema\":\"x\",\"$comment\":[1,{\"a\":null}]}"), 200)
case(G, "a new recipe", rec("{\"foliage\":{\"tree\":{\"limit\":5}}}"), 201,
     headers={"Location": "^/v1/recipes/[0-9a-f]{64}$"})
case(G, "the same recipe written differently: 200", rec(" { \"foliage\" : { \"tree\" : { \"limit\" : 5.0 } } } "),
     200)
HEAVY = ("{\"grid\":[2048,2048],\"height\":{\"detail\":{\"noise\":{\"octaves\":12}},"
         "\"rocks\":{\"octaves\":{\"octaves\":12},\"mask\":{\"octaves\":12}}},"
         "\"variant\":{\"noise\":{\"octaves\":12}},\"leaf_layer\":{\"noise\":{\"octaves\":12}},"
         "\"foliage\":{\"sapling\":{\"noise\":{\"octaves\":12}},\"bush\":{\"noise\":{\"octaves\":12}},"
         "\"shrub\":{\"noise\":{\"octaves\":12}},\"tree\":{\"noise\":{\"octaves\":12}}}}")
case(G, "the heavy legal recipe (grid 2048, every octave 12) is accepted", rec(HEAVY), 201)

# ======================================================================
# conditional: If-None-Match on things that do not exist (item 6)
# ======================================================================
G = "conditional"
INM = [("If-None-Match", "*")]
for p in ["/v1/maps/" + Z64, "/v1/recipes/" + Z64, "/v1/scenes/1?map=" + Z64,
          "/v1/scenes/1/height.f32?recipe=" + Z64, "/v1/scenes/1/instances/tree.bin?map=" + Z64,
          "/v1/scenes/1/height.png?map=" + F64 + "&recipe=" + Z64]:
    case(G, "If-None-Match: * on a missing object: GET %s" % p[:60], GET(p, INM), 404, item=6,
         absent=["ETag"])
case(G, "If-None-Match: * with HEAD on a missing map", [R("HEAD", "/v1/maps/" + Z64, INM)], 404, item=6,
     head=True, body="empty")
case(G, "If-None-Match with the tag a missing map would have", GET("/v1/maps/" + Z64,
                                                                  [("If-None-Match", "\"%s\"" % Z64[:32])]),
     404, item=6)
case(G, "If-None-Match with the tag a missing recipe would have", GET("/v1/recipes/" + F64,
                                                                     [("If-None-Match", "\"%s\"" % F64[:32])]),
     404, item=6)
case(G, "If-None-Match: * on an unknown kind", GET("/v1/scenes/1/instances/fern.bin", INM), 404,
     code="unknown_kind")
case(G, "If-None-Match: * on a bad seed", GET("/v1/scenes/abc", INM), 400, code="bad_seed")
case(G, "If-None-Match: * on no route", GET("/nope", INM), 404)
case(G, "If-None-Match: * on the default map: 304", GET("/v1/maps/default", INM), 304, body="empty",
     headers={"ETag": "^\"[0-9a-f]{32}\"$"})
case(G, "If-None-Match: * on an existing scene: 304", GET("/v1/scenes/1", INM), 304, body="empty")


def etag_of(path, headers=()):
    def f(ctx):
        return ctx.etag(path, headers)
    return f


def inm_case(name, path, tag_fn, status, headers=(), **kw):
    def send(ctx):
        return [R("GET", path, list(headers) + [("If-None-Match", tag_fn(ctx))])]
    case(G, name, send, status, **kw)


H32 = "/v1/scenes/1/height.f32"
inm_case("If-None-Match with the blob's ETag: 304 with that ETag", H32, etag_of(H32), 304, body="empty")
inm_case("If-None-Match with the weak form W/<etag>: 304", H32, lambda c: "W/" + c.etag(H32), 304)
inm_case("If-None-Match with a list holding the ETag: 304", H32, lambda c: "\"nope\", " + c.etag(H32), 304)
inm_case("If-None-Match with another blob's ETag: 200", H32, etag_of("/v1/scenes/1/variant.f32"), 200)
inm_case("If-None-Match with the gzip ETag and Accept-Encoding gzip: 304", H32,
         etag_of(H32, [("Accept-Encoding", "gzip")]), 304, headers=[("Accept-Encoding", "gzip")])
inm_case("If-None-Match with the OpenAPI document's ETag: 304", "/openapi.json", etag_of("/openapi.json"), 304)
inm_case("If-None-Match with a stored recipe's ETag: 304", "/v1/recipes/default", etag_of("/v1/recipes/default"),
         304)

# ======================================================================
# head: HEAD answers what GET answers, body apart (item 9)
# ======================================================================
G = "head"


def head_vs_get(path, headers):
    def check(ctx, ex):
        g, gex = ctx.fetch("GET", path, headers)
        h = ex.first
        p = []
        if g is None or h is None:
            return ["no answer (GET: %s)" % gex.summary()]
        for name in ["etag", "content-length", "content-encoding", "content-type", "vary", "cache-control"]:
            if g.header(name) != h.header(name):
                p.append("%s: HEAD %r, GET %r" % (name, h.header(name), g.header(name)))
        if g.status != h.status:
            p.append("status: HEAD %d, GET %d" % (h.status, g.status))
        return p
    return check


for p in ["/v1/scenes/1/height.f32", "/v1/scenes/1/variant.f32", "/v1/scenes/1/leaf_layer.f32",
          "/v1/scenes/1", "/v1/scenes/1/instances/sapling.bin", "/v1/recipes/default", "/openapi.json",
          "/assets/index.json", "/web/index.html", "/v1/scenes/1/height.png"]:
    for gz in (True, False):
        hd = [("Accept-Encoding", "gzip")] if gz else []
        case(G, "HEAD %s%s: same ETag, Content-Length, Content-Encoding as GET" % (p, " (gzip accepted)" if gz else ""),
             [R("HEAD", p, hd)], 200, head=True, body="empty", check=head_vs_get(p, hd), item=9 if gz else None)
case(G, "HEAD on a missing map: 404 like GET, no body", [R("HEAD", "/v1/maps/" + Z64)], 404, head=True,
     body="empty", check=head_vs_get("/v1/maps/" + Z64, []))

# ======================================================================
# auth: the upload token (profile "token", --token)
# ======================================================================
G = "auth"
T = "token"
RB = b"{\"foliage\":{\"sapling\":{\"limit\":%d}}}"


def auth_rec(value, n, **kw):
    hd = [] if value is None else [("Authorization", value)]
    return [R("POST", "/v1/recipes", hd, RB % n, **kw)]


case(G, "upload without Authorization (Content-Length 1000, body never sent): 401 before reading",
     [b"POST /v1/maps HTTP/1.1\r\nHost: x\r\nContent-Length: 1000\r\n\r\n"], 401, code="unauthorized",
     profile=T, headers={"WWW-Authenticate": "^Bearer"}, close=True)
case(G, "recipe upload without Authorization", auth_rec(None, 1), 401, code="unauthorized", profile=T)
case(G, "wrong token", auth_rec("Bearer wrong", 2), 401, profile=T)
case(G, "a prefix of the token", auth_rec("Bearer " + TOKEN[:-1], 3), 401, profile=T)
case(G, "the token with trailing junk", auth_rec("Bearer " + TOKEN + "x", 4), 401, profile=T)
case(G, "the token, a space and junk", auth_rec("Bearer " + TOKEN + " junk", 5), 401, profile=T)
case(G, "the token followed by NUL and junk", auth_rec(b"Bearer " + TOKEN.encode() + b"\x00junk", 6), 400,
     profile=T, item=2, close=True, mhd="NUL in a field value")
case(G, "the token followed by a control byte", auth_rec(b"Bearer " + TOKEN.encode() + b"\x01", 7), 400,
     profile=T, item=2, close=True)
case(G, "Basic credentials", auth_rec("Basic dXNlcjpwYXNz", 8), 401, profile=T)
case(G, "empty Authorization", auth_rec("", 9), 401, profile=T)
case(G, "'Bearer' with no token", auth_rec("Bearer", 10), 401, profile=T)
case(G, "two Authorization headers (right, then wrong)",
     [R("POST", "/v1/recipes", [("Authorization", "Bearer " + TOKEN), ("Authorization", "Bearer x")], RB % 11)],
     400, profile=T, close=True, item=2)
case(G, "the right token: 201", auth_rec("Bearer " + TOKEN, 12), 201, profile=T)
case(G, "the right token on a map", [R("POST", "/v1/maps", [("Authorization", "Bearer " + TOKEN)], png(5, 5))],
     201, profile=T)
case(G, "the scheme in lower case (bearer; schemes are case-insensitive, RFC 9110 11.1)",
     auth_rec("bearer " + TOKEN, 13), 201, profile=T)
case(G, "the token with trailing whitespace (OWS, not part of the value)", auth_rec("Bearer " + TOKEN + "  ", 12),
     200, profile=T)
case(G, "GET needs no token", GET("/v1/recipes"), 200, profile=T)
case(G, "OPTIONS preflight needs no token", [R("OPTIONS", "/v1/maps")], 204, profile=T,
     headers={"Access-Control-Allow-Headers": "Authorization"})
case(G, "--token-file: the right token", auth_rec("Bearer " + TOKEN, 20), 201, profile="token_file", item=9)
case(G, "--token-file: no token", auth_rec(None, 21), 401, profile="token_file", item=9)
case(G, "UNDERSTORY_TOKEN: the right token", auth_rec("Bearer " + TOKEN, 30), 201, profile="token_env", item=9)
case(G, "UNDERSTORY_TOKEN: no token", auth_rec(None, 31), 401, profile="token_env", item=9)

# ======================================================================
# startup and the file system: the FIFO, missing page files
# ======================================================================
G = "startup"
case(G, "a FIFO under the web root (one worker): 404 at once, the worker stays free",
     GET("/web/pipe.js"), 404, profile="fifo", item=9, within=2.0)
case(G, "after the FIFO: the page itself is still served", GET("/web/index.html"), 200, profile="fifo", item=9)
case(G, "serve warns at start when the vendor root lacks gl-matrix", None, None, profile="novendor", item=10,
     log=r"(?i)warn.*gl-matrix|gl-matrix.*(missing|not found)")
case(G, "serve warns at start when the web root lacks index.html", None, None, profile="noweb", item=10,
     log=r"(?i)warn.*index\.html|index\.html.*(missing|not found)")

# ======================================================================
# admission: the generation cost ceiling and the render pixel budget
# (profile "ceilings": --max-scene-cost 10, --max-render-pixels 1M)
# ======================================================================
G = "admission"
_heavy_id = {}


def remember_heavy(ctx, ex):
    try:
        _heavy_id[ctx.port] = json.loads(ex.first.body)["id"]
        return []
    except (ValueError, KeyError, TypeError, AttributeError) as e:
        return ["no recipe id in the answer: %s" % e]


def heavy_scene(path_fmt, headers=()):
    """A request for the heavy recipe's scene (uploaded by the first case)."""
    def send(ctx):
        return [request("GET", path_fmt % _heavy_id.get(ctx.port, "0" * 64), list(headers))]
    return send


C = "ceilings"
case(G, "the heavy recipe is legal: stored (201)", rec(HEAVY), 201, item=4, profile=C, check=remember_heavy)
case(G, "the heavy recipe over the cost ceiling: 422 naming the cost and the ceiling",
     heavy_scene("/v1/scenes/1?recipe=%s"), 422, item=4, profile=C, code="scene_too_costly",
     message=r"cost is 355\.\d M units.*ceiling of 10\.0 M")
case(G, "a blob of the heavy recipe's scene: 422 too", heavy_scene("/v1/scenes/2/height.f32?recipe=%s"), 422,
     item=4, profile=C, code="scene_too_costly")
case(G, "If-None-Match: * on the heavy recipe's scene: 422, not 304", heavy_scene("/v1/scenes/3?recipe=%s", INM), 422,
     item=4, profile=C, code="scene_too_costly")
case(G, "the default recipe under the ceiling: 200", GET("/v1/scenes/1"), 200, item=4, profile=C, timeout=30)
case(G, "a render over the pixel budget (2048x1024 > 1M): 422 before the backend's 503",
     GET("/v1/scenes/1/render.png?width=2048&height=1024"), 422, item=5, profile=C, code="render_too_large",
     message=r"2097152 pixels.*1048576", timeout=30)   # answered once the service has started
case(G, "a render within the pixel budget (1024x1024): the missing backend's 503",
     GET("/v1/scenes/1/render.png?width=1024&height=1024"), 503, item=5, profile=C, code="render_unavailable")
case(G, "the memory budget and its parts in /metrics", GET("/metrics"), 200, item=5, profile=C,
     body=rb"understory_memory_budget_bytes \d+\n(.|\n)*understory_memory_generation_limit_bytes 268435456")


# Requests for /assets/ and render.png wait for the service's start (the
# generated textures and the render threads: seconds, a minute under ASan on
# loaded cores; docs/api.md "Start-up"): their read timeout is longer, and
# the runner takes them last in their profile, while the server starts.
for _c in CASES:
    _s = _c["send"]
    if isinstance(_s, list) and any(isinstance(x, bytes) and (b" /assets/" in x or b"/render.png" in x) for x in _s):
        _c["timeout"] = max(_c.get("timeout", 0), 90)
        _c["after_start"] = True
