// The Flamenco job type integrations/flamenco/mien_check.js, compiled by the stand-in of
// Flamenco's job compiler (flamenco_stand_in.js), and its tasks then run the way a Worker's
// `exec` command runs them (the executable and its arguments, no shell), with the real
// mien-check on real Live Link Face takes.
//
//   MIEN_CHECK=build/native/tools/mien-check node --test tests/pipeline/test_flamenco_job.js
// Needs MIEN_CHECK, MIEN_SOURCE_DIR and MIEN_SHARED_DIR (set by ctest).
"use strict";

const test = require("node:test");
const assert = require("node:assert/strict");
const fs = require("node:fs");
const os = require("node:os");
const path = require("node:path");
const { spawnSync } = require("node:child_process");
const flamenco = require("./flamenco_stand_in.js");

const SOURCE = process.env.MIEN_SOURCE_DIR || path.join(__dirname, "..", "..");
const SHARED = process.env.MIEN_SHARED_DIR || path.join(SOURCE, "..", "shared");
const MIEN_CHECK = process.env.MIEN_CHECK;
const JOB_SCRIPT = path.join(SOURCE, "integrations", "flamenco", "mien_check.js");
const REQUIREMENTS = path.join(SOURCE, "examples", "requirements", "livelinkface-take.toml");
const DATA = path.join(SHARED, "data", "livelinkface");

const loaded = flamenco.loadJobType(JOB_SCRIPT);

function submit(settings) {
    return flamenco.compile(loaded, { name: "QC of the week", type: loaded.name, priority: 50, settings });
}

function execOf(task) {
    assert.equal(task.commands.length, 1, `task ${task.name}: one command`);
    assert.equal(task.commands[0].name, "exec");
    return task.commands[0].parameters;
}

function argAfter(args, flag) {
    const i = args.indexOf(flag);
    return i < 0 ? undefined : args[i + 1];
}

test("the job type is named after its file and its settings are what the Manager accepts", () => {
    assert.equal(loaded.name, "mien-check");
    assert.deepEqual(flamenco.validateJobType(loaded.jobType), []);
    const keys = loaded.jobType.settings.map((s) => s.key);
    for (const key of ["takes_root", "shots", "takes", "requirements", "report_dir"]) assert.ok(keys.includes(key), key);
});

test("one check task per shot, then a gate that depends on all of them", () => {
    const { tasks } = submit({ takes_root: "/mnt/show/takes", shots: "sh010 sh020 'sh 030'",
                               requirements: "/mnt/show/face.toml /mnt/show/char.toml", report_dir: "/mnt/show/qc" });
    assert.deepEqual(flamenco.checkAuthored(tasks, flamenco.DEFAULT_WORKER_TASK_TYPES), []);
    assert.deepEqual(tasks.map((t) => t.name), ["check-sh010", "check-sh020", "check-sh_030", "qc-gate"]);
    const checks = tasks.slice(0, 3);
    const gate = tasks[3];
    assert.deepEqual(gate.dependencies.map((d) => d.uuid).sort(), checks.map((t) => t.uuid).sort());
    const reports = [];
    for (const [i, shot] of ["sh010", "sh020", "sh 030"].entries()) {
        const { exe, args } = execOf(checks[i]);
        assert.equal(exe, "mien-check");
        assert.equal(args[0], `/mnt/show/takes/${shot}`);
        assert.deepEqual(args.filter((a, k) => args[k - 1] === "--requirements"), ["/mnt/show/face.toml", "/mnt/show/char.toml"]);
        assert.ok(args.includes("--exit-zero"), "a check task succeeds whenever the check ran");
        assert.equal(argAfter(args, "--jobs"), "1");
        reports.push(argAfter(args, "--json"));
        assert.equal(argAfter(args, "--junit"), argAfter(args, "--json").replace(/\.json$/, ".junit.xml"));
    }
    assert.equal(new Set(reports).size, 3, "each task its own report");
    const gateArgs = execOf(gate).args;
    assert.equal(gateArgs[0], "--gate");
    assert.ok(!gateArgs.includes("--exit-zero"), "the gate fails on the verdict");
    assert.deepEqual(gateArgs.slice(1, 4), reports);
    assert.equal(argAfter(gateArgs, "--junit"), "/mnt/show/qc/mien-check.junit.xml");
});

test("take files are checked in chunks; relative ones under takes_root, absolute ones as given", () => {
    const { tasks } = submit({ takes_root: "/takes", takes: "a.csv b.csv /other/c.blend 'D:\\shots\\d.csv' e.csv",
                               chunk_size: 2, requirements: "/r.toml", report_dir: "/qc", threads: 0, fps: 24,
                               blender: "{blender}" });
    assert.deepEqual(flamenco.checkAuthored(tasks, flamenco.DEFAULT_WORKER_TASK_TYPES), []);
    const checks = tasks.filter((t) => t.name !== "qc-gate");
    const inputs = checks.map((t) => execOf(t).args.filter((a) => /\.(csv|blend)$/.test(a)));
    assert.deepEqual(inputs, [["/takes/a.csv", "/takes/b.csv"], ["/other/c.blend", "D:\\shots\\d.csv"], ["/takes/e.csv"]]);
    const args = execOf(checks[0]).args;
    assert.equal(argAfter(args, "--jobs"), "0");
    assert.equal(argAfter(args, "--fps"), "24");
    assert.equal(argAfter(args, "--blender"), "{blender}", "Flamenco replaces its variables on the worker");
    assert.equal(new Set(checks.map((t) => argAfter(execOf(t).args, "--json"))).size, 3);
});

test("the current blend file alone, as the Blender add-on submits it", () => {
    const { tasks } = submit({ takes: "/projects/sh010/anim.blend", requirements: "/r.toml", report_dir: "/qc" });
    assert.deepEqual(tasks.map((t) => t.name), ["check-anim", "qc-gate"]);
    assert.equal(execOf(tasks[0]).args[0], "/projects/sh010/anim.blend");
});

test("settings left out of a submission take the job type's defaults", () => {
    const { tasks } = submit({ takes_root: "/t", takes: "1.csv 2.csv 3.csv", requirements: "/r.toml", report_dir: "/qc" });
    const defaults = Object.fromEntries(loaded.jobType.settings.map((s) => [s.key, s.default]));
    assert.equal(tasks.length - 1, Math.ceil(3 / defaults.chunk_size));
    assert.equal(execOf(tasks[0]).exe, defaults.mien_check);
    assert.equal(argAfter(execOf(tasks[0]).args, "--jobs"), String(defaults.threads));
    assert.ok(!execOf(tasks[0]).args.includes("--fps"));
});

test("a submission that cannot be checked is refused with a message", () => {
    const base = { takes_root: "/t", shots: "sh010", requirements: "/r.toml", report_dir: "/qc" };
    assert.throws(() => submit({ ...base, requirements: "" }), /no requirement file/);
    assert.throws(() => submit({ ...base, report_dir: "" }), /no report folder/);
    assert.throws(() => submit({ ...base, shots: "", takes: "" }), /nothing to check/);
    assert.throws(() => submit({ ...base, shots: "'sh010" }), /closing quote/);
    assert.throws(() => submit({ ...base, takes_root: "" }), /takes_root, which is not given/);
    assert.throws(() => submit({ ...base, takes_root: "", shots: "", takes: "a.csv" }), /a\.csv is a relative path/);
});

// ---- the compiled job run by a stand-in worker ---------------------------------------------

function makeShows() {
    const root = fs.mkdtempSync(path.join(os.tmpdir(), "mien-flamenco-"));
    const lines = (name) => fs.readFileSync(path.join(DATA, name), "utf8").split("\n");
    const facial = lines("facial.csv");
    const apfel = lines("apfel.csv");
    const write = (file, text) => {
        fs.mkdirSync(path.dirname(path.join(root, file)), { recursive: true });
        fs.writeFileSync(path.join(root, file), text);
    };
    write("takes/sh010/facial_a.csv", facial.slice(0, 121).join("\n") + "\n");     // passes
    write("takes/sh010/facial_b.csv", facial.slice(0, 61).join("\n") + "\n");      // passes
    write("takes/sh020/apfel_jaw.csv", apfel.slice(0, 451).join("\n") + "\n");     // jaw speed at 399-400
    write("takes/sh030/broken.csv", "Timecode,BlendShapeCount,JawOpen\nnot a take\n");
    return root;
}

// Runs every task in dependency order like a Worker: exe and args, no shell; returns
// {taskName: {status, stdout, stderr}}.
function runJob(tasks) {
    const results = {};
    for (const task of flamenco.runOrder(tasks)) {
        const { exe, args } = execOf(task);
        const p = spawnSync(exe, args, { encoding: "utf8", timeout: 120000 });
        assert.equal(p.error, undefined, `task ${task.name} could not start: ${p.error}`);
        results[task.name] = { status: p.status, stdout: p.stdout, stderr: p.stderr };
    }
    return results;
}

test("on a worker: findings leave the check tasks green and fail only the gate", () => {
    assert.ok(MIEN_CHECK, "MIEN_CHECK must name the mien-check binary");
    const root = makeShows();
    try {
        fs.mkdirSync(path.join(root, "qc"));
        const settings = { takes_root: path.join(root, "takes"), requirements: REQUIREMENTS,
                           report_dir: path.join(root, "qc"), mien_check: MIEN_CHECK, threads: 2 };
        // sh010 passes, sh020 has findings, sh030 holds a take that is not one.
        const all = runJob(submit({ ...settings, shots: "sh010 sh020 sh030" }).tasks);
        for (const name of ["check-sh010", "check-sh020", "check-sh030"])
            assert.equal(all[name].status, 0, `${name}: ${all[name].stderr}`);
        assert.equal(all["qc-gate"].status, 2, "a take that could not be read is the worst verdict");
        assert.match(all["qc-gate"].stdout, /facial_a\.csv: 52 channels, 6240 keys, \d+ constraints checked: PASS/);
        assert.match(all["qc-gate"].stdout, /apfel_jaw\.csv: 52 channels, .*: \d+ violations? \(.*jaw speed 1/);
        assert.match(all["qc-gate"].stderr, /broken\.csv: error: /);
        assert.match(all["qc-gate"].stdout, /^4 inputs: 2 pass, 1 with violations \(\d+ in all\), 1 bad$/m);
        const sh020 = JSON.parse(fs.readFileSync(path.join(root, "qc", "sh020.json"), "utf8"));
        assert.equal(sh020.exit, 1, "the verdict is in the report");
        const junit = fs.readFileSync(path.join(root, "qc", "mien-check.junit.xml"), "utf8");
        assert.equal((junit.match(/<testsuite /g) || []).length, 4);
        assert.match(junit, /<testcase classname="[^"]*apfel_jaw\.csv" name="jaw speed">\s*<failure /);

        // Without the broken take the job fails on findings (1); with passing shots only, it passes.
        assert.equal(runJob(submit({ ...settings, shots: "sh010 sh020" }).tasks)["qc-gate"].status, 1);
        const good = runJob(submit({ ...settings, shots: "sh010" }).tasks);
        assert.equal(good["qc-gate"].status, 0, good["qc-gate"].stdout + good["qc-gate"].stderr);

        // A task that cannot run at all (its requirement file is not there) fails, to be retried.
        const missing = runJob(submit({ ...settings, shots: "sh010", requirements: path.join(root, "absent.toml") }).tasks);
        assert.equal(missing["check-sh010"].status, 2);
        assert.match(missing["check-sh010"].stderr, /absent\.toml/);
        const nowhere = runJob(submit({ ...settings, shots: "sh010", report_dir: path.join(root, "no-such-folder") }).tasks);
        assert.equal(nowhere["check-sh010"].status, 2);
        assert.match(nowhere["check-sh010"].stderr, /cannot write the report/);
    } finally {
        fs.rmSync(root, { recursive: true, force: true });
    }
});
