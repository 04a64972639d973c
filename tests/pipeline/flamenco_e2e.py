"""The Flamenco job type on a real Flamenco Manager and Worker, on loopback.

  python3 flamenco_e2e.py FLAMENCO_MANAGER FLAMENCO_WORKER

Lays out a Manager (its executable copied beside scripts/mien_check.js, a config with a
variable {mien_check} naming the built mien-check) and one Worker taking `misc` tasks, submits
mien-check jobs through the Manager's REST API and waits for them: a job whose takes all pass
completes; a job with a shot that fails QC ends failed through its gate task only, every check
task completed, and the worker is not blocked. Failure handling as Flamenco's defaults set it
(a task failed by every worker that could run it, here the only one, is failed). Needs MIEN_CHECK, MIEN_SOURCE_DIR, MIEN_SHARED_DIR. Standard library only.

Not registered in ctest: Flamenco is not served by the Go module proxy, so its executables must
be built from its source (go build ./cmd/flamenco-manager ./cmd/flamenco-worker).
"""
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.environ.get("MIEN_SOURCE_DIR", os.path.join(HERE, "..", ".."))
SHARED = os.environ.get("MIEN_SHARED_DIR", os.path.join(SOURCE, "..", "shared"))
DATA = os.path.join(SHARED, "data", "livelinkface")
CHECK = os.path.abspath(os.environ["MIEN_CHECK"])
REQS = os.path.join(SOURCE, "examples", "requirements", "livelinkface-take.toml")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def api(base, method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(base + path, data=data, method=method, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=10) as r:
        text = r.read()
        return json.loads(text) if text else None


def excerpt(take, rows, out):
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(os.path.join(DATA, take), encoding="utf-8") as f:
        lines = f.readlines()
    with open(out, "w", encoding="utf-8") as f:
        f.writelines(lines[:rows + 1])


def main(manager_exe, worker_exe):
    tmp = tempfile.mkdtemp(prefix="mien-flamenco-e2e-")
    processes = []
    try:
        port = free_port()
        base = "http://127.0.0.1:%d" % port
        manager_dir = os.path.join(tmp, "manager")
        worker_dir = os.path.join(tmp, "worker")
        shared = os.path.join(tmp, "shared")
        for d in (os.path.join(manager_dir, "scripts"), worker_dir, os.path.join(shared, "qc")):
            os.makedirs(d)
        shutil.copy(manager_exe, manager_dir)
        shutil.copy(os.path.join(SOURCE, "integrations", "flamenco", "mien_check.js"), os.path.join(manager_dir, "scripts"))
        with open(os.path.join(manager_dir, "flamenco-manager.yaml"), "w") as f:
            f.write("""_meta:
  version: 3
manager_name: mien e2e
database: flamenco-manager.sqlite
listen: 127.0.0.1:%d
autodiscoverable: false
local_manager_storage_path: ./storage
shared_storage_path: %s
shaman:
  enabled: false
task_timeout: 2m
worker_timeout: 1m
blocklist_threshold: 3
task_fail_after_softfail_count: 3
variables:
  mien_check:
    values:
      - platform: all
        value: %s
  blender:
    values:
      - platform: all
        value: blender
  blenderArgs:
    values:
      - platform: all
        value: -b -y
""" % (port, shared, CHECK))
        with open(os.path.join(worker_dir, "flamenco-worker.yaml"), "w") as f:
            f.write("manager_url: %s\ntask_types: [misc]\nworker_name: mien-e2e-worker\n" % base)
        takes = os.path.join(shared, "takes")
        excerpt("facial.csv", 120, os.path.join(takes, "sh010", "facial_a.csv"))
        excerpt("facial.csv", 60, os.path.join(takes, "sh010", "facial_b.csv"))
        excerpt("apfel.csv", 450, os.path.join(takes, "sh020", "apfel_jaw.csv"))

        log = open(os.path.join(tmp, "manager.log"), "w")
        processes.append(subprocess.Popen([os.path.join(manager_dir, "flamenco-manager")], cwd=manager_dir,
                                          stdout=log, stderr=subprocess.STDOUT))
        for _ in range(300):
            try:
                version = api(base, "GET", "/api/v3/version")
                break
            except OSError:
                time.sleep(0.1)
        else:
            raise SystemExit("the Manager did not answer; its log: " + open(log.name).read()[-3000:])
        print("Manager", version.get("version"), "on", base)
        job_types = [t["name"] for t in api(base, "GET", "/api/v3/jobs/types")["job_types"]]
        assert "mien-check" in job_types, job_types
        wlog = open(os.path.join(tmp, "worker.log"), "w")
        processes.append(subprocess.Popen([os.path.join(os.path.abspath(worker_exe))], cwd=worker_dir,
                                          stdout=wlog, stderr=subprocess.STDOUT))

        def run_job(name, shots):
            job = api(base, "POST", "/api/v3/jobs", {
                "name": name, "type": "mien-check", "priority": 50, "submitter_platform": "linux",
                "settings": {"takes_root": takes, "shots": shots, "requirements": REQS,
                             "report_dir": os.path.join(shared, "qc", name), "mien_check": "{mien_check}"}})
            os.makedirs(os.path.join(shared, "qc", name))
            deadline = time.time() + 180
            while time.time() < deadline:
                status = api(base, "GET", "/api/v3/jobs/%s" % job["id"])["status"]
                if status in ("completed", "failed", "canceled"):
                    break
                time.sleep(0.5)
            tasks = api(base, "GET", "/api/v3/jobs/%s/tasks" % job["id"])["tasks"]
            return status, {t["name"]: t["status"] for t in tasks}, job["id"]

        status, tasks, _ = run_job("pass", "sh010")
        print("job 'pass':", status, tasks)
        assert status == "completed", (status, tasks)
        assert tasks == {"check-sh010": "completed", "qc-gate": "completed"}, tasks

        status, tasks, job_id = run_job("findings", "sh010 sh020")
        print("job 'findings':", status, tasks)
        assert status == "failed", (status, tasks)
        assert tasks == {"check-sh010": "completed", "check-sh020": "completed", "qc-gate": "failed"}, tasks
        with open(os.path.join(shared, "qc", "findings", "sh020.json"), encoding="utf-8") as f:
            assert json.load(f)["exit"] == 1
        assert os.path.exists(os.path.join(shared, "qc", "findings", "mien-check.junit.xml"))
        workers = api(base, "GET", "/api/v3/worker-mgt/workers")["workers"]
        print("workers:", [(w["name"], w["status"]) for w in workers])
        assert [w["status"] for w in workers] == ["awake"], workers
        blocked = api(base, "GET", "/api/v3/jobs/%s/blocklist" % job_id)
        print("blocklist of 'findings':", blocked)
        assert blocked == [], blocked
        print("flamenco e2e: 2 passed, 0 failed")
    finally:
        for p in reversed(processes):
            p.terminate()
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        if os.environ.get("MIEN_KEEP"):
            print("kept", tmp)
        else:
            shutil.rmtree(tmp, True)


if __name__ == "__main__":
    main(*sys.argv[1:3])
