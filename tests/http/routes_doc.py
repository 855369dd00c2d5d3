#!/usr/bin/env python3
"""routes_doc.py DUMP_ROUTES UNDERSTORY SOURCE_DIR

The route table, server/openapi.json and docs/api.md cannot disagree:
  - every row of the route table (dump_routes) is an operation of the
    OpenAPI document with the row's path parameters, query parameters,
    security and answers, and every operation of the document is a row;
  - the error codes docs/api.md lists are exactly those the code answers
    with (the HTTP layer's and the API's tables);
  - the options table of docs/api.md is `understory serve --help`: the same
    options with the same defaults;
  - every "FIELD: expected ... in [a, b]" that docs/api.md quotes for a
    recipe field is the range of the recipe table (`understory recipe --doc`),
    and for an asset pack's models.SLOT.scale the range of render/ur_pack.h.
Prints one line per problem; exits 1 when there is any.
"""
import json
import re
import subprocess
import sys

dump, binary, src = sys.argv[1:4]
problems = []


def bad(msg):
    problems.append(msg)
    print("not ok - " + msg)


table = json.loads(subprocess.run([dump], check=True, capture_output=True, text=True).stdout)
doc = json.load(open(f"{src}/server/openapi.json"))
api_md = open(f"{src}/docs/api.md").read()


def resolve(obj):
    while isinstance(obj, dict) and "$ref" in obj:
        node = doc
        for part in obj["$ref"].lstrip("#/").split("/"):
            node = node[part]
        obj = node
    return obj


def oa_path(pattern):
    return re.sub(r"\{(\w+)\+\}", r"{\1}", pattern)


rows = {}
for r in table["routes"]:
    if not r["valid"]:
        bad(f"route pattern {r['pattern']} is not well formed")
    methods = [m.lower() for m in r["methods"].split(", ") if m not in ("HEAD", "OPTIONS")]
    for m in methods:
        rows[(oa_path(r["pattern"]), m)] = r

# every row is an operation, with its parameters and answers
for (path, method), r in rows.items():
    item = doc["paths"].get(path)
    if item is None or method not in item:
        bad(f"{method.upper()} {path} (route table) is not in openapi.json")
        continue
    op = item[method]
    params = [resolve(p) for p in item.get("parameters", []) + op.get("parameters", [])]
    in_path = {p["name"] for p in params if p.get("in") == "path"}
    captures = set(re.findall(r"\{(\w+)\+?\}", r["pattern"]))
    if in_path != captures:
        bad(f"{method.upper()} {path}: path parameters {sorted(in_path)} in openapi.json, "
            f"{sorted(captures)} in the pattern")
    in_query = {p["name"] for p in params if p.get("in") == "query"}
    if not r["any_query"] and in_query != set(r["query"]):
        bad(f"{method.upper()} {path}: query {sorted(in_query)} in openapi.json, "
            f"{sorted(r['query'])} in the route table")
    answers = set(op.get("responses", {}))
    need = set()
    if not any("405" in o.get("responses", {}) for k, o in item.items() if isinstance(o, dict)):
        bad(f"{path}: no operation of openapi.json lists the 405 answer for other methods")
    if captures or r["query"]:
        need.add("400" if r["query"] or "seed" in captures else "404")
    if r["query"]:
        need.add("400")
    if r["body_limit"]:
        need |= {"413"}
        if "requestBody" not in op:
            bad(f"{method.upper()} {path} takes a body but openapi.json has no requestBody")
    if r["auth"]:
        need.add("401")
        sec = op.get("security", doc.get("security", []))
        if not any("bearer" in s for s in sec):
            bad(f"{method.upper()} {path} needs the token but its security has no bearer")
    for code in sorted(need - answers):
        bad(f"{method.upper()} {path}: openapi.json lists no {code} answer")
    if not any(a.startswith("2") for a in answers):
        bad(f"{method.upper()} {path}: openapi.json lists no 2xx answer")

# every operation is a row (OPTIONS is the HTTP layer's, for every path)
for path, item in doc["paths"].items():
    for method in item:
        if method in ("parameters", "summary", "description"):
            continue
        if method == "options":
            if not any(p == path for (p, _m) in rows):
                bad(f"OPTIONS {path} in openapi.json: no route has that path")
            continue
        if (path, method) not in rows:
            bad(f"{method.upper()} {path} is in openapi.json but not in the route table")
for path in {p for (p, _m) in rows}:
    if "options" not in doc["paths"].get(path, {}):
        bad(f"OPTIONS {path} (the preflight every route answers) is not in openapi.json")

# error codes
m = re.search(r"`code` is one of (.*?)\. Error responses", api_md, re.S)
if not m:
    bad("docs/api.md: the sentence listing the error codes is missing")
else:
    listed = set(re.findall(r"`([a-z_]+)`", m.group(1)))
    codes = set(table["http_codes"]) | set(table["api_codes"])
    for c in sorted(codes - listed):
        bad(f"docs/api.md does not list the error code {c}")
    for c in sorted(listed - codes):
        bad(f"docs/api.md lists the error code {c}, which the server never answers")

# serve options
help_text = subprocess.run([binary, "serve", "--help"], check=True, capture_output=True, text=True).stdout
opts = {}
entries = []   # (name, help text joined over its continuation lines)
for line in help_text.splitlines():
    mo = re.match(r"  --([a-z-]+)(?: \S+)?(?:\s{2,}(.*))?$", line)
    if mo:
        entries.append([mo.group(1), mo.group(2) or ""])
    elif entries and re.match(r"\s{20,}\S", line):
        entries[-1][1] += " " + line.strip()
for name, text in entries:
    if name != "help":
        d = re.search(r"\[([^\]]*)\]$", text)
        opts[name] = d.group(1) if d else None
doc_opts = {}
for mo in re.finditer(r"^\| `--([a-z-]+)(?: [^`]*)?` \| (.*?) \|", api_md, re.M):
    doc_opts[mo.group(1)] = mo.group(2).strip().strip("`")
for o in sorted(set(opts) - set(doc_opts)):
    bad(f"docs/api.md's option table lacks --{o}")
for o in sorted(set(doc_opts) - set(opts)):
    bad(f"docs/api.md documents --{o}, which `understory serve` does not have")
for o in sorted(set(opts) & set(doc_opts)):
    if opts[o] is not None and opts[o] != doc_opts[o]:
        bad(f"--{o}: default '{doc_opts[o]}' in docs/api.md, '{opts[o]}' in --help")

# recipe ranges quoted in the docs
recipe_doc = subprocess.run([binary, "recipe", "--doc"], check=True, capture_output=True, text=True).stdout
ranges = {}
for mo in re.finditer(r"^\| `([^`]+)` \| [^|]* \| [^|]* \| (\[[^\]]*\]) \|", recipe_doc, re.M):
    ranges[mo.group(1)] = mo.group(2)
# asset packs: models.<slot>.scale in [UR_PACK_SCALE_MIN, UR_PACK_SCALE_MAX]
pack_h = open(f"{src}/render/ur_pack.h").read()
lim = [re.search(r"#define UR_PACK_SCALE_%s ([0-9.]+)f" % k, pack_h) for k in ("MIN", "MAX")]
if not all(lim):
    bad("render/ur_pack.h: UR_PACK_SCALE_MIN / UR_PACK_SCALE_MAX not found")
else:
    def num(t):
        v = float(t)
        return str(int(v)) if v == int(v) else t.rstrip("0")
    for slot in ("sapling", "bush", "shrub", "tree"):
        ranges[f"models.{slot}.scale"] = f"[{num(lim[0].group(1))}, {num(lim[1].group(1))}]"
for path in ("docs/api.md", "docs/recipe.md", "docs/assets.md"):
    text = open(f"{src}/{path}").read()
    for mo in re.finditer(r"([a-z_]+(?:\.[a-z_]+)+): expected an? (?:integer|number) in (\[[^\]]*\])", text):
        field, rng = mo.group(1), re.sub(r"\s+", " ", mo.group(2))
        if field not in ranges:
            bad(f"{path} quotes a range for {field}, which is not a recipe or pack field")
        elif ranges[field] != rng:
            bad(f"{path} gives {rng} for {field}; the recipe table (or ur_pack.h) says {ranges[field]}")

if problems:
    print(f"{len(problems)} problem(s)")
    sys.exit(1)
print(f"ok - {len(rows)} route rows, {len(doc['paths'])} documented paths, "
      f"{len(opts)} serve options and the error codes agree with openapi.json and docs/api.md")
