// A stand-in for the Flamenco Manager's job compiler, as its Go sources define it
// (internal/manager/job_compilers: author.go, js_globals.go, js_path.go, js_process.go,
// job_compilers.go; pkg/crosspath; pkg/api/flamenco-openapi.yaml for the JOB_TYPE schema;
// internal/worker/command_exec.go and cmd_executor.go for what a Worker accepts from `exec`).
// It loads a job-type script into a fresh context with the same globals and runs its
// compileJob on a job made from a submitted job, the way Service.Compile does.
"use strict";

const fs = require("node:fs");
const posix = require("node:path").posix;
const vm = require("node:vm");
const crypto = require("node:crypto");

// ---- the `author` module (author.go) ------------------------------------------------------

class AuthoredTask {
    constructor(name, type) {
        this.uuid = crypto.randomUUID();
        this.name = name;
        this.type = type;
        this.priority = 50;
        this.commands = [];
        this.dependencies = [];
    }
    addCommand(command) {
        this.commands.push(command);
    }
    addDependency(task) {
        if (!(task instanceof AuthoredTask)) throw new TypeError("addDependency: not a task made by author.Task");
        this.dependencies.push(task);
    }
}

const author = {
    Task(name, taskType) {
        name = String(name === undefined ? "" : name).trim();
        taskType = String(taskType === undefined ? "" : taskType).trim();
        if (name === "") throw new Error("author.Task(name, type): name is required");
        if (taskType === "") throw new Error("author.Task(name, type): type is required");
        return new AuthoredTask(name, taskType);
    },
    Command(name, parameters, totalStepCount) {
        // A JS object becomes a Go map[string]any: plain data only.
        return { name: String(name), parameters: JSON.parse(JSON.stringify(parameters || {})),
                 totalStepCount: totalStepCount === undefined ? 0 : Math.trunc(totalStepCount) };
    },
};

// ---- the `path` module (crosspath) ----------------------------------------------------------

const toSlash = (p) => String(p).replace(/\\/g, "/");
// Go's path.Clean: no trailing slash, "" for nothing at all (path.Join of empty elements).
const clean = (p) => {
    if (p === "") return "";
    const out = posix.normalize(p);
    return out.length > 1 && out.endsWith("/") ? out.slice(0, -1) : out;
};
const pathModule = {
    basename: (p) => posix.basename(toSlash(p)) || (toSlash(p).startsWith("/") ? "/" : "."),
    dirname: (p) => {
        if (p === "") return ".";
        const s = toSlash(p);
        const cut = s.lastIndexOf("/");
        if (cut < 0) return ".";
        return cut === 0 ? "/" : s.slice(0, cut);
    },
    join: (...elements) => toSlash(clean(elements.filter((e) => e !== "").join("/"))),
    stem: (p) => {
        const base = pathModule.basename(p);
        const ext = posix.extname(base);
        return base.slice(0, base.length - ext.length);
    },
};

// ---- shellSplit (github.com/google/shlex) --------------------------------------------------
// Words split on space, tab, CR and LF; single quotes literal; a backslash escapes the next
// character, inside double quotes too; # at the start of a word comments out the rest of the
// line. An unclosed quote or a trailing backslash is an error.
function shellSplit(text) {
    const words = [];
    let word = null;
    let i = 0;
    const s = String(text === undefined || text === null ? "" : text);
    while (i < s.length) {
        const c = s[i];
        if (" \t\r\n".includes(c)) {
            if (word !== null) words.push(word);
            word = null;
            i++;
        } else if (c === "#" && word === null) {
            while (i < s.length && s[i] !== "\n") i++;
        } else if (c === "'") {
            const end = s.indexOf("'", i + 1);
            if (end < 0) throw new Error("EOF found when expecting closing quote");
            word = (word || "") + s.slice(i + 1, end);
            i = end + 1;
        } else if (c === '"') {
            let j = i + 1;
            let part = "";
            while (j < s.length && s[j] !== '"') {
                if (s[j] === "\\") {
                    if (j + 1 >= s.length) throw new Error("EOF found after escape character");
                    j++;
                }
                part += s[j++];
            }
            if (j >= s.length) throw new Error("EOF found when expecting closing quote");
            word = (word || "") + part;
            i = j + 1;
        } else if (c === "\\") {
            if (i + 1 >= s.length) throw new Error("EOF found after escape character");
            word = (word || "") + s[i + 1];
            i += 2;
        } else {
            word = (word || "") + c;
            i++;
        }
    }
    if (word !== null) words.push(word);
    return words;
}

// ---- JOB_TYPE as the OpenAPI schema AvailableJobType allows it ------------------------------

const SETTING_TYPES = ["string", "int32", "float", "bool"];
const SUBTYPES = ["file_path", "dir_path", "file_name", "hashed_file_path"];
const VISIBILITY = ["visible", "hidden", "submission", "web"];
const SETTING_FIELDS = ["key", "type", "subtype", "choices", "propargs", "description", "label", "default",
                        "eval", "evalInfo", "visible", "required", "editable"];

function validateJobType(jobType) {
    const problems = [];
    if (!jobType || typeof jobType.label !== "string" || jobType.label === "") problems.push("JOB_TYPE.label is required");
    if (!Array.isArray(jobType.settings)) problems.push("JOB_TYPE.settings must be an array");
    const keys = new Set();
    for (const s of jobType.settings || []) {
        const where = `setting ${JSON.stringify(s.key)}`;
        for (const field of Object.keys(s)) if (!SETTING_FIELDS.includes(field)) problems.push(`${where}: unknown field ${field}`);
        if (typeof s.key !== "string" || s.key === "") problems.push("a setting without a key");
        if (keys.has(s.key)) problems.push(`${where}: key used twice`);
        keys.add(s.key);
        if (!SETTING_TYPES.includes(s.type)) problems.push(`${where}: type ${s.type} not in ${SETTING_TYPES}`);
        if (s.subtype !== undefined && (!SUBTYPES.includes(s.subtype) || s.type !== "string"))
            problems.push(`${where}: subtype ${s.subtype} (strings only, one of ${SUBTYPES})`);
        if (s.visible !== undefined && !VISIBILITY.includes(s.visible)) problems.push(`${where}: visible ${s.visible}`);
        if (s.choices !== undefined && (s.type !== "string" || !Array.isArray(s.choices))) problems.push(`${where}: choices`);
        if (s.evalInfo !== undefined && (typeof s.evalInfo.showLinkButton !== "boolean" || typeof s.evalInfo.description !== "string"))
            problems.push(`${where}: evalInfo needs showLinkButton and description`);
        if (s.default !== undefined) {
            const ok = { string: "string", int32: "number", float: "number", bool: "boolean" }[s.type] === typeof s.default &&
                       (s.type !== "int32" || Number.isInteger(s.default));
            if (!ok) problems.push(`${where}: default ${JSON.stringify(s.default)} is not a ${s.type}`);
        }
    }
    return problems;
}

// ---- loading and compiling (scripts.go, job_compilers.go) -----------------------------------

function loadJobType(file) {
    const printed = [];
    const context = vm.createContext({
        print: (...args) => printed.push(args.map(String).join(" ")),
        alert: (...args) => printed.push(args.map(String).join(" ")),
        author,
        path: pathModule,
        process: { cwd: () => process.cwd(), platform: process.platform },
        shellSplit,
        formatTimestampLocal: (date) => {
            const pad = (n) => String(n).padStart(2, "0");
            return `${date.getFullYear()}-${pad(date.getMonth() + 1)}-${pad(date.getDate())}_` +
                   `${pad(date.getHours())}${pad(date.getMinutes())}${pad(date.getSeconds())}`;
        },
    });
    vm.runInContext(fs.readFileSync(file, "utf8"), context, { filename: file });
    const jobType = vm.runInContext("typeof JOB_TYPE === 'undefined' ? undefined : JOB_TYPE", context);
    const compileJob = vm.runInContext("typeof compileJob === 'function' ? compileJob : undefined", context);
    if (!jobType) throw new Error(`${file}: no JOB_TYPE`);
    if (!compileJob) throw new Error(`${file}: does not define a compileJob(job) function`);
    // The job type name is the file stem with _ turned into - (filenameToJobType).
    const name = posix.basename(toSlash(file)).replace(/\.js$/, "").replace(/_/g, "-");
    return { name, jobType, compileJob, printed };
}

// Compiles a SubmittedJob ({name, type, priority, settings, metadata}) like Service.Compile:
// returns the authored tasks, or throws what the script threw.
function compile(loaded, submitted) {
    const tasks = [];
    const job = {
        jobID: crypto.randomUUID(),
        name: submitted.name,
        jobType: submitted.type,
        priority: submitted.priority,
        created: new Date(),
        // JSON numbers arrive as float64: plain JS numbers, as goja exports them.
        settings: JSON.parse(JSON.stringify(submitted.settings || {})),
        metadata: { ...(submitted.metadata || {}) },
        // The job keeps a copy of the task as it is now (Go appends the struct by value):
        // commands added to the task afterwards are lost.
        addTask(task) {
            if (!(task instanceof AuthoredTask)) throw new TypeError("job.addTask: not a task made by author.Task");
            tasks.push({ uuid: task.uuid, name: task.name, type: task.type, priority: task.priority,
                         commands: task.commands.slice(), dependencies: task.dependencies.slice() });
        },
    };
    loaded.compileJob(job);
    return { job, tasks };
}

// What a Worker would refuse or the Manager could not schedule; empty when all is well.
function checkAuthored(tasks, workerTaskTypes) {
    const problems = [];
    const byUUID = new Map(tasks.map((t) => [t.uuid, t]));
    const names = new Set();
    for (const t of tasks) {
        if (names.has(t.name)) problems.push(`task name ${t.name} used twice`);
        names.add(t.name);
        if (!workerTaskTypes.includes(t.type)) problems.push(`task ${t.name}: type ${t.type} is taken by no worker`);
        if (t.commands.length === 0) problems.push(`task ${t.name} has no command`);
        for (const d of t.dependencies) if (!byUUID.has(d.uuid)) problems.push(`task ${t.name} depends on a task not in the job`);
        for (const c of t.commands) {
            if (c.name !== "exec") continue;
            const p = c.parameters;
            if (typeof p.exe !== "string" || p.exe === "") problems.push(`task ${t.name}: exec without exe`);
            if (p.args !== undefined && (!Array.isArray(p.args) || p.args.some((a) => typeof a !== "string")))
                problems.push(`task ${t.name}: exec args must be a list of strings`);
        }
    }
    // Tasks run in an order the dependencies allow: no cycle.
    const state = new Map();
    const visit = (t) => {
        if (state.get(t.uuid) === "done") return;
        if (state.get(t.uuid) === "open") throw new Error(`dependency cycle through ${t.name}`);
        state.set(t.uuid, "open");
        for (const d of t.dependencies) visit(byUUID.get(d.uuid) || d);
        state.set(t.uuid, "done");
    };
    try {
        tasks.forEach(visit);
    } catch (e) {
        problems.push(e.message);
    }
    return problems;
}

// The tasks in an order a Manager may hand them out: every task after its dependencies.
function runOrder(tasks) {
    const done = new Set();
    const order = [];
    while (order.length < tasks.length) {
        const ready = tasks.filter((t) => !done.has(t.uuid) && t.dependencies.every((d) => done.has(d.uuid)));
        if (ready.length === 0) throw new Error("no task can run: a cycle or a missing dependency");
        for (const t of ready) {
            done.add(t.uuid);
            order.push(t);
        }
    }
    return order;
}

// The default task_types of flamenco-worker.yaml.
const DEFAULT_WORKER_TASK_TYPES = ["blender", "ffmpeg", "file-management", "misc"];

module.exports = { author, pathModule, shellSplit, validateJobType, loadJobType, compile, checkAuthored, runOrder,
                   DEFAULT_WORKER_TASK_TYPES };
