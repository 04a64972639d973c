// Flamenco job type "mien-check": quality control of facial animation takes on the farm.
//
// Put this file in the `scripts` folder beside the flamenco-manager executable (the job type
// is named after the file: mien_check.js gives "mien-check"). Workers need mien-check on
// their PATH (or the executable named by the `mien_check` setting, which may be a Flamenco
// variable such as {mien_check}), and the takes, requirement files and report folder on
// storage they share.
//
// The job is one check task per shot (a folder of takes) or per chunk of take files, each
// running `mien-check ... --exit-zero`, then one gate task that depends on all of them.
//
// Why a gate: Flamenco retries a failed task on other workers and blocks a worker from a job
// after it failed several of its tasks. A take that fails QC fails it on every worker, so if
// the check task failed on findings, one bad shot would be retried three times, then block
// healthy workers. With --exit-zero a check task succeeds whenever mien-check ran and wrote
// its reports (the verdict is inside them: JSON and JUnit), and fails only when it could not
// run (mien-check missing, storage not mounted, bad options), which another worker may well
// not suffer from. The gate (`mien-check --gate REPORT.json...`) reads every report, logs one
// line per take, writes the job's JUnit report and fails on the verdict: the job ends failed
// when QC failed, with every check task done and no worker blocked.
//
// The engine is goja (ECMAScript 5.1 and most of ES2015): const/let, arrow functions and
// template literals, as Flamenco's own job types use, and nothing newer.

const JOB_TYPE = {
    label: "Mien Check",
    description: "Check facial animation takes (Live Link Face .csv, Blender .blend) against Mien " +
                 "requirements: one task per shot or chunk of takes, then a gate that fails the job when QC fails",
    settings: [
        { key: "takes_root", type: "string", subtype: "dir_path",
          description: "Folder of the takes; each shot is a folder in it (needed for 'shots' and for " +
                       "relative paths in 'takes')" },
        { key: "shots", type: "string",
          description: "Shot folders under takes_root, one task each, separated by spaces (quote names " +
                       "with spaces). Leave empty to check the take files of the 'takes' setting" },
        { key: "takes", type: "string",
          eval: "bpy.data.filepath",
          evalInfo: { showLinkButton: true, description: "The current blend file" },
          description: "Take files (.csv, .blend), absolute or under takes_root, separated by spaces; " +
                       "checked in tasks of chunk_size takes when 'shots' is empty" },
        { key: "chunk_size", type: "int32", default: 20, propargs: { min: 1 },
          description: "Takes per check task when checking the 'takes' setting" },
        { key: "requirements", type: "string", subtype: "file_path", required: true,
          description: "Requirement file (TOML); several separated by spaces" },
        { key: "report_dir", type: "string", subtype: "dir_path", required: true,
          description: "Existing folder the reports are written to: SHOT.json and SHOT.junit.xml per " +
                       "task, mien-check.junit.xml for the whole job" },
        { key: "fps", type: "float", default: 0, propargs: { min: 0 },
          description: "Frame rate for seconds in requirements (0: mien-check's default, the scene's rate or 30)" },
        { key: "threads", type: "int32", default: 1, propargs: { min: 0 }, visible: "submission",
          description: "Takes one task checks at once (mien-check -j; 0: one per core of the worker)" },
        { key: "mien_check", type: "string", default: "mien-check", visible: "submission",
          description: "The mien-check executable on the workers: a name on their PATH, a path, or a " +
                       "Flamenco variable such as {mien_check}" },
        { key: "blender", type: "string", default: "", visible: "submission",
          description: "The Blender that reads .blend takes, for example {blender} (empty: the workers' " +
                       "$MIEN_BLENDER, else blender on their PATH)" },
    ],
};

const CHECK_TASK_TYPE = "misc";  // a type every worker takes by default

function compileJob(job) {
    const settings = withDefaults(job.settings);
    const requirements = shellSplit(settings.requirements);
    if (requirements.length == 0) throw "Mien Check: no requirement file given (setting 'requirements')";
    if (!settings.report_dir) throw "Mien Check: no report folder given (setting 'report_dir')";

    const units = checkUnits(settings);
    const gate = author.Task("qc-gate", CHECK_TASK_TYPE);
    const reports = [];
    for (const unit of units) {
        const report = path.join(settings.report_dir, unit.report);
        reports.push(`${report}.json`);
        const task = author.Task(`check-${unit.name}`, CHECK_TASK_TYPE);
        task.addCommand(author.Command("exec", {
            exe: settings.mien_check,
            args: unit.inputs.concat(checkArgs(settings, requirements),
                                     ["--json", `${report}.json`, "--junit", `${report}.junit.xml`, "--exit-zero"]),
        }));
        job.addTask(task);
        gate.addDependency(task);
    }
    gate.addCommand(author.Command("exec", {
        exe: settings.mien_check,
        args: ["--gate"].concat(reports, ["--junit", path.join(settings.report_dir, "mien-check.junit.xml")]),
    }));
    job.addTask(gate);
}

// Flamenco passes the settings as submitted; the defaults of JOB_TYPE are the submitter's to
// fill in, so a job submitted through the API may lack them.
function withDefaults(submitted) {
    const settings = {};
    for (const setting of JOB_TYPE.settings) {
        const value = submitted[setting.key];
        settings[setting.key] = value === undefined || value === null ? setting.default : value;
        if (settings[setting.key] === undefined) settings[setting.key] = setting.type == "string" ? "" : 0;
    }
    return settings;
}

// The check tasks to make: {name, inputs, report} with report a file name without extension,
// unique within the job.
function checkUnits(settings) {
    const root = settings.takes_root;
    const shots = shellSplit(settings.shots);
    const used = new Set();
    const unique = (name) => {
        let stem = name.replace(/[^A-Za-z0-9._-]+/g, "_").replace(/^[._]+/, "") || "shot";
        for (let n = 2; used.has(stem); n++) stem = `${stem.replace(/-\d+$/, "")}-${n}`;
        used.add(stem);
        return stem;
    };
    if (shots.length > 0) {
        if (!root) throw "Mien Check: shots are folders under takes_root, which is not given";
        return shots.map((shot) => {
            const name = unique(shot);
            return { name: name, inputs: [path.join(root, shot)], report: name };
        });
    }
    const takes = shellSplit(settings.takes).map((take) => {
        if (isAbsolute(take)) return take;
        if (!root) throw `Mien Check: the take ${take} is a relative path, and takes_root is not given`;
        return path.join(root, take);
    });
    if (takes.length == 0) throw "Mien Check: nothing to check: give shot folders ('shots') or take files ('takes')";
    const chunkSize = Math.max(1, Math.floor(settings.chunk_size) || 1);
    const chunks = [];
    for (let i = 0; i < takes.length; i += chunkSize) chunks.push(takes.slice(i, i + chunkSize));
    return chunks.map((inputs) => {
        const first = path.stem(inputs[0]);
        const label = inputs.length == 1 ? first : `${first}-and-${inputs.length - 1}-more`;
        const name = unique(label);
        return { name: name, inputs: inputs, report: name };
    });
}

function checkArgs(settings, requirements) {
    const args = [];
    for (const file of requirements) args.push("--requirements", file);
    args.push("--jobs", `${Math.max(0, Math.floor(settings.threads) || 0)}`);
    if (settings.fps > 0) args.push("--fps", `${settings.fps}`);
    if (settings.blender) args.push("--blender", settings.blender);
    return args;
}

// An absolute path on any worker platform: /..., \\server\..., C:\... or C:/...
function isAbsolute(p) {
    return /^([\/\\]|[A-Za-z]:[\/\\])/.test(p);
}
