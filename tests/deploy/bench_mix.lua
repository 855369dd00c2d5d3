-- bench_mix.lua - wrk script for tests/deploy/bench.sh: a mix of cached
-- blobs and new renders through the proxy.
-- Environment:
--   BENCH_BLOBS   file with one request path per line (cached blobs)
--   BENCH_RENDER  render path with its query, without `t` ("" = no renders)
--   BENCH_EVERY   one request in N is a render (1 = renders only)
--   BENCH_SALT    integer making this run's `t` values differ from others'
-- Each render gets a `t` no other request uses, so it is an nginx MISS that
-- a replica renders; the blob paths repeat, so they are nginx HITs.
-- done() prints "mix: requests R non2xx N hit H miss M other O".
local threads = {}
local tid = 0

function setup(thread)
    thread:set("id", tid)
    tid = tid + 1
    table.insert(threads, thread)
end

function init(args)
    blobs = {}
    local f = os.getenv("BENCH_BLOBS")
    if f and f ~= "" then
        for line in io.lines(f) do
            if line ~= "" then blobs[#blobs + 1] = line end
        end
    end
    render = os.getenv("BENCH_RENDER") or ""
    every = tonumber(os.getenv("BENCH_EVERY") or "0") or 0
    salt = tonumber(os.getenv("BENCH_SALT") or "0") or 0
    n, non2xx, hit, miss, other = 0, 0, 0, 0, 0
end

function request()
    n = n + 1
    if render ~= "" and every > 0 and (n % every == 0 or #blobs == 0) then
        return wrk.format("GET", render .. "&t=" .. string.format("%d%03d.%d", salt, id + 1, n))
    end
    return wrk.format("GET", blobs[(n % #blobs) + 1])
end

function response(status, headers, body)
    if status < 200 or status > 299 then non2xx = non2xx + 1 end
    local cs = headers["X-Cache-Status"]
    if cs == "HIT" then hit = hit + 1
    elseif cs == "MISS" then miss = miss + 1
    else other = other + 1 end
end

function done(summary, latency, requests)
    local t = { non2xx = 0, hit = 0, miss = 0, other = 0 }
    for _, th in ipairs(threads) do
        for k, _ in pairs(t) do t[k] = t[k] + (th:get(k) or 0) end
    end
    io.write(string.format("mix: requests %d non2xx %d hit %d miss %d other %d p50_ms %.2f p99_ms %.2f\n",
        summary.requests, t.non2xx, t.hit, t.miss, t.other,
        latency:percentile(50) / 1000, latency:percentile(99) / 1000))
end
