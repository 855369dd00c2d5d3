// tests/deploy/k8s_schema.mjs - every Kubernetes object of deploy/k8s/*.yaml
// validated offline against the Kubernetes API's JSON schemas of the version
// the manifests target: Kubernetes 1.34, as the npm package kubernetes-models
// 5.1.0 carries them (generated from that release's OpenAPI document; its
// core/v1 has 1.34's ContainerRestartRule and not 1.35's WorkloadReference).
//
// Two checks per object, as `kubectl apply --validate=strict` would make them:
//   - the schema of its apiVersion + kind (types, enums, required fields,
//     formats such as quantities and int-or-string): the package's compiled
//     validator;
//   - no unknown field: the schemas leave additionalProperties open, so the
//     object is handed to the validator behind a Proxy that records which
//     property names the validator looks up in each object; a key that the
//     validator neither read nor enumerated (maps such as labels are
//     enumerated) is a field the schema does not define: a typo the API
//     server would reject or, worse, drop.
// The Kustomization (kustomize.config.k8s.io) is no API object; manifests.py
// checks it. Usage: node k8s_schema.mjs SOURCE_DIR [--self-test]
// Prints one line per object and "N passed, N failed"; exit 1 on any failure.
import { readFileSync, readdirSync } from "node:fs";
import { join } from "node:path";
import { parseAllDocuments } from "yaml";

const src = process.argv[2] || new URL("../..", import.meta.url).pathname;
const K8S = join(src, "deploy", "k8s");
export const KUBERNETES_VERSION = "1.34";

// The compiled validator of apiVersion + kind, found through the package's
// model module (kubernetes-models/<group>/<version>/<Kind>.js imports it).
async function validatorFor(apiVersion, kind) {
    const [group, version] = apiVersion.includes("/") ? apiVersion.split("/") : ["", apiVersion];
    const modelPath = (group ? `${group}/${version}` : version) + `/${kind}`;
    let text;
    try {
        const url = import.meta.resolve(`kubernetes-models/${modelPath}`);
        text = readFileSync(new URL(url), "utf8");
    } catch (e) {
        return { error: `no schema for ${apiVersion} ${kind} in Kubernetes ${KUBERNETES_VERSION}` };
    }
    const m = text.match(/_schemas\/(IoK8s[A-Za-z0-9]+)\.js/);
    if (!m) return { error: `no validator found in kubernetes-models/${modelPath}` };
    const mod = await import(`kubernetes-models/_schemas/${m[1]}`);
    return { validate: mod.validate, schema: m[1] };
}

// Wraps VALUE so that every object's looked-up and enumerated keys are
// recorded in RECORDS ({path, keys, read, enumerated}).
function tracked(value, path, records) {
    if (value === null || typeof value !== "object") return value;
    const isArray = Array.isArray(value);
    const rec = { path, keys: isArray ? [] : Object.keys(value), read: new Set(), enumerated: false };
    if (!isArray) records.push(rec);
    const children = new Map();
    return new Proxy(value, {
        get(t, k, r) {
            const v = Reflect.get(t, k, r);
            if (typeof k !== "string") return v;
            rec.read.add(k);
            if (v === null || typeof v !== "object") return v;
            if (!children.has(k)) children.set(k, tracked(v, isArray ? `${path}[${k}]` : `${path}.${k}`, records));
            return children.get(k);
        },
        has(t, k) {
            if (typeof k === "string") rec.read.add(k);
            return Reflect.has(t, k);
        },
        ownKeys(t) {
            rec.enumerated = true;
            return Reflect.ownKeys(t);
        },
    });
}

// Returns a list of error strings for one object (empty: valid).
export async function checkObject(obj) {
    if (!obj || typeof obj !== "object" || !obj.apiVersion || !obj.kind) return ["no apiVersion/kind"];
    const v = await validatorFor(obj.apiVersion, obj.kind);
    if (v.error) return [v.error];
    const records = [];
    const ok = v.validate(tracked(obj, "", records));
    if (!ok) {
        return (v.validate.errors || []).map((e) => `${e.instancePath || "/"} ${e.message || e.keyword}` +
            (e.params && e.params.allowedValues ? ` (${e.params.allowedValues.join(", ")})` : ""));
    }
    const errs = [];
    for (const r of records) {
        if (r.enumerated) continue;
        for (const k of r.keys) if (!r.read.has(k)) errs.push(`${r.path}.${k}: unknown field (not in ${v.schema})`);
    }
    return errs;
}

function loadManifests() {
    const out = [];
    for (const fn of readdirSync(K8S).filter((f) => f.endsWith(".yaml")).sort()) {
        for (const doc of parseAllDocuments(readFileSync(join(K8S, fn), "utf8"))) {
            if (doc.errors.length) throw new Error(`${fn}: ${doc.errors[0].message}`);
            const obj = doc.toJS();
            if (obj) out.push({ file: fn, obj });
        }
    }
    return out;
}

let passed = 0, failed = 0;
function report(ok, what, errs = []) {
    if (ok) { passed++; console.log(`ok   ${what}`); return; }
    failed++;
    console.log(`FAIL ${what}`);
    for (const e of errs) console.log(`       ${e}`);
}

// The checker itself: broken copies of a valid Deployment must fail.
async function selfTest(good) {
    const clone = () => JSON.parse(JSON.stringify(good));
    const cases = [
        ["a misspelt field (imagePullPolicyy)", (d) => { d.spec.template.spec.containers[0].imagePullPolicyy = "Always"; }],
        ["a field at the wrong level (spec.containers)", (d) => { d.spec.containers = []; }],
        ["a bad enum value (imagePullPolicy: Sometimes)", (d) => { d.spec.template.spec.containers[0].imagePullPolicy = "Sometimes"; }],
        ["a string where an integer goes (containerPort)", (d) => { d.spec.template.spec.containers[0].ports[0].containerPort = "8080"; }],
        ["a bad quantity (memory: lots)", (d) => { d.spec.template.spec.containers[0].resources.limits.memory = "lots"; }],
        ["a missing required field (container name)", (d) => { delete d.spec.template.spec.containers[0].name; }],
        ["an unknown kind (apps/v1 Deploymnet)", (d) => { d.kind = "Deploymnet"; }],
    ];
    for (const [what, mutate] of cases) {
        const d = clone();
        mutate(d);
        const errs = await checkObject(d);
        report(errs.length > 0, `self-test: rejects ${what}${errs.length ? ": " + errs[0] : ""}`);
    }
    const labels = clone();
    labels.metadata.labels["example.com/any-key"] = "x";
    report((await checkObject(labels)).length === 0, "self-test: any key in a map field (labels) is accepted");
}

const manifests = loadManifests();
for (const { file, obj } of manifests) {
    if (obj.apiVersion && obj.apiVersion.startsWith("kustomize.config.k8s.io/")) {
        console.log(`--   ${file}: ${obj.kind} is kustomize's, not an API object (manifests.py checks it)`);
        continue;
    }
    const errs = await checkObject(obj);
    report(errs.length === 0, `${file}: ${obj.apiVersion} ${obj.kind} ${obj.metadata && obj.metadata.name} ` +
        `valid against the Kubernetes ${KUBERNETES_VERSION} schema, no unknown field`, errs);
}
const dep = manifests.find((m) => m.obj.kind === "Deployment");
if (dep) await selfTest(dep.obj);
else report(false, "no Deployment to self-test with");
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
