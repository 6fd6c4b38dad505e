"""The tiny study through profiles/slurm on a real one-node SLURM cluster started on this machine.

    .venv/bin/python tests/slurm/slurm_cluster.py [--shipped-profile] [--reference DIR] [--keep]

1. Installs Debian's slurm-wlm and munge with apt-get where their commands are missing (root; the
   packages' services are kept from starting while they install).
2. Starts munged, slurmctld and slurmd from a temporary folder (SLURM_CONF, its own munge key and socket,
   ports on 127.0.0.1 only, accounting off): one node of exactly the size profiles/slurm states.
3. Runs config/test.yaml locally (snakemake --cores 2): the reference, and the run that compiles the
   kernels into the shared NUMBA_CACHE_DIR the SLURM jobs then load (an exported NUMBA_CACHE_DIR is
   used, else one in the temporary folder). --reference DIR: a finished local run of it made elsewhere
   (the test suite's shared one) is the reference instead.
4. Runs it again through profiles/slurm with the test's overrides (TEST_OVERRIDES: short polls, the
   simulate jobs in two groups that run side by side on the node's 2 CPUs; --shipped-profile: the profile
   exactly as shipped), failing at once if a job pends on a request no node can hold. Checks that every
   rule job ran inside a SLURM job that COMPLETED, that the SLURM allocations are the ones
   profiles/slurm/check_requests.py predicts (given the same grouping), and that every file under
   results/ and reports/ is byte-identical to the local run's.
5. Dry-runs config/config.yaml through the profile and prints its largest SLURM request, checked
   against the node size and the running cluster (profiles/slurm/check_requests.py).
The daemons are stopped by PID at the end, on failure and on SIGINT/SIGTERM too; the temporary folder
is removed (kept with --keep). Exit status 0 only if every check passed.
"""
import argparse
import ctypes
import hashlib
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
PROFILE = REPO / "profiles" / "slurm"
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
TEST_CONFIG = REPO / "config" / "test.yaml"
COMMANDS = ("munged", "munge", "slurmctld", "slurmd", "sbatch", "squeue", "srun", "sinfo", "scontrol", "scancel")
PACKAGES = ("slurm-wlm", "munge")
T0 = time.monotonic()


def say(msg):
    print(f"[slurm-test {time.monotonic() - T0:6.1f} s] {msg}", flush=True)


class Failure(Exception):
    pass


def _on_signal(signum, frame):
    raise SystemExit(f"stopped by signal {signum}")


def _die_with_parent():
    """In a daemon's child process: SIGTERM when this script dies, even by SIGKILL (PR_SET_PDEATHSIG)."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)


# ---- 1. packages ---------------------------------------------------------------------------------------

def install():
    missing = [c for c in COMMANDS if not shutil.which(c)]
    if not missing:
        say("SLURM and munge already installed")
        return
    if os.geteuid() != 0 or not shutil.which("apt-get"):
        raise Failure(f"missing {', '.join(missing)} and cannot install them (needs root and apt-get): "
                      f"apt-get install {' '.join(PACKAGES)}")
    say(f"missing {', '.join(missing)}: apt-get install {' '.join(PACKAGES)}")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    # keep the packages' init scripts from starting munge/slurm services while they install
    policy = Path("/usr/sbin/policy-rc.d")
    ours = not policy.exists()
    if ours:
        policy.write_text("#!/bin/sh\n# temporary, written by crmsim tests/slurm/slurm_cluster.py\nexit 101\n")
        policy.chmod(0o755)
    try:
        for cmd in (["apt-get", "update", "-q"],
                    ["apt-get", "install", "-y", "-q", "--no-install-recommends", *PACKAGES]):
            r = subprocess.run(cmd, env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True)
            if r.returncode != 0:
                raise Failure(f"{' '.join(cmd)} failed:\n{r.stdout[-3000:]}{r.stderr[-3000:]}")
    finally:
        if ours:
            policy.unlink()
    missing = [c for c in COMMANDS if not shutil.which(c)]
    if missing:
        raise Failure(f"still missing after apt-get install: {', '.join(missing)}")
    say("installed " + ", ".join(PACKAGES))


# ---- 2. the cluster --------------------------------------------------------------------------------------

def node_size():
    """The node size profiles/slurm states: (cores, mem_mb)."""
    prof = yaml.safe_load((PROFILE / "profile.yaml").read_text())
    mem = prof["resources"]
    mem = mem["mem_mb"] if isinstance(mem, dict) else int(dict(x.split("=") for x in mem)["mem_mb"])
    return int(prof["cores"]), int(mem)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """munged, slurmctld and slurmd of a one-node cluster, everything in `root` (a temporary folder)."""

    def __init__(self, root):
        self.root = root
        self.procs = {}                      # name -> Popen of the daemons this script started
        self.host = socket.gethostname().split(".")[0]
        self.cores, self.mem_mb = node_size()
        self.conf = root / "etc" / "slurm.conf"

    def env(self):
        # bin/ first: the srun wrapper (see write_config)
        return dict(os.environ, SLURM_CONF=str(self.conf), PATH=f"{self.root / 'bin'}:{os.environ['PATH']}")

    def write_config(self):
        r = self.root
        for d in ("etc", "log", "state", "spool", "bin", "munge"):
            (r / d).mkdir(parents=True, exist_ok=True)
        key = r / "munge" / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o600)
        self.socket = r / "munge" / "munge.socket"
        self.ctld_port, self.d_port = free_port(), free_port()
        (r / "etc" / "plugstack.conf").write_text("")
        self.conf.write_text(f"""# one-node test cluster of crmsim tests/slurm/slurm_cluster.py (temporary)
ClusterName=crmsimtest
SlurmctldHost={self.host}(127.0.0.1)
SlurmctldPort={self.ctld_port}
SlurmdPort={self.d_port}
CommunicationParameters=NoInAddrAny,NoCtldInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={self.socket}
StateSaveLocation={r / 'state'}
SlurmdSpoolDir={r / 'spool'}
SlurmctldPidFile={r / 'state' / 'slurmctld.pid'}
SlurmdPidFile={r / 'spool' / 'slurmd.pid'}
SlurmctldLogFile={r / 'log' / 'slurmctld.log'}
SlurmdLogFile={r / 'log' / 'slurmd.log'}
PlugStackConfig={r / 'etc' / 'plugstack.conf'}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
# accounting off, as on many small clusters: sacct answers "Slurm accounting storage is disabled"
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
# every finished job, for the checks (not accounting: sacct does not read it)
JobCompType=jobcomp/filetxt
JobCompLoc={r / 'log' / 'jobcomp.txt'}
MinJobAge=600
ReturnToService=2
# the node is what profiles/slurm states, whatever this machine has
SlurmdParameters=config_overrides
NodeName={self.host} NodeAddr=127.0.0.1 CPUs={self.cores} RealMemory={self.mem_mb} State=UNKNOWN
PartitionName=main Nodes={self.host} Default=YES MaxTime=INFINITE State=UP
""")
        # The jobstep plugin runs each job's srun with the SLURM_* variables removed, SLURM_CONF too; a real
        # cluster has its config where srun looks by default (/etc/slurm), this one keeps it in the
        # temporary folder, so srun gets SLURM_CONF back from this wrapper (first on PATH).
        srun = r / "bin" / "srun"
        srun.write_text(f"#!/bin/sh\nSLURM_CONF={self.conf} exec {shutil.which('srun')} \"$@\"\n")
        srun.chmod(0o755)

    def _start(self, name, cmd, ready, timeout=60):
        with open(self.root / "log" / f"{name}.out", "w") as log:
            self.procs[name] = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                                env=self.env(), preexec_fn=_die_with_parent)
        deadline = time.time() + timeout
        while time.time() < deadline:
            if self.procs[name].poll() is not None:
                raise Failure(f"{name} exited at start:\n{(self.root / 'log' / f'{name}.out').read_text()[-3000:]}")
            if ready():
                say(f"{name} started (pid {self.procs[name].pid})")
                return
            time.sleep(0.5)
        raise Failure(f"{name} not ready after {timeout} s")

    def _run(self, *cmd):
        return subprocess.run(cmd, env=self.env(), capture_output=True, text=True, stdin=subprocess.DEVNULL)

    def start(self):
        self.write_config()
        r = self.root
        self._start("munged", ["munged", "--foreground", "--force", f"--key-file={r / 'munge' / 'munge.key'}",
                               f"--socket={self.socket}", f"--pid-file={r / 'munge' / 'munged.pid'}",
                               f"--seed-file={r / 'munge' / 'munged.seed'}", f"--log-file={r / 'log' / 'munged.log'}"],
                    lambda: self.socket.exists())
        self._start("slurmctld", ["slurmctld", "-D", "-i", "-f", str(self.conf)],
                    lambda: self._run("scontrol", "ping").returncode == 0)
        self._start("slurmd", ["slurmd", "-D", "-N", self.host, "-f", str(self.conf)],
                    lambda: self._run("sinfo", "-h", "-N", "-o", "%T").stdout.strip() == "idle")
        self.check_loopback()
        say(f"one node {self.host}: {self._run('sinfo', '-h', '-N', '-o', '%c CPUs, %m MB').stdout.strip()}; "
            f"sacct: {(self._run('sacct', '-X', '-n').stderr.strip() or 'works')}")

    def check_loopback(self):
        """Every TCP port the daemons listen on is bound to 127.0.0.1."""
        ports = {self.ctld_port, self.d_port}
        inodes = set()
        for p in self.procs.values():
            for fd in Path(f"/proc/{p.pid}/fd").iterdir():
                link = os.readlink(fd) if fd.is_symlink() else ""
                if link.startswith("socket:["):
                    inodes.add(link[8:-1])
        listening = []
        for table in ("/proc/net/tcp", "/proc/net/tcp6"):
            if not Path(table).exists():
                continue
            for line in Path(table).read_text().splitlines()[1:]:
                f = line.split()
                if f[3] == "0A" and f[9] in inodes:          # LISTEN, one of our daemons' sockets
                    addr, port = f[1].split(":")
                    listening.append((addr, int(port, 16)))
        if not listening or any(a != "0100007F" for a, _ in listening):
            raise Failure(f"daemons listen on {listening} (want 127.0.0.1 only, ports {sorted(ports)})")
        say(f"daemons listen on 127.0.0.1 only (ports {sorted(p for _, p in listening)})")

    def squeue(self):
        r = self._run("squeue", "-h", "--states=all", "-o", "%i|%T|%r|%C|%m|%l|%k")
        return [line.split("|") for line in r.stdout.splitlines() if line]

    def stop(self):
        """scancel what is left, then stop the daemons this script started, by PID, slurmd first."""
        if "slurmctld" in self.procs and self.procs["slurmctld"].poll() is None:
            self._run("scancel", "--full", "--user", str(os.geteuid()))
            deadline = time.time() + 30
            while time.time() < deadline and any(j[1] in ("RUNNING", "COMPLETING", "PENDING", "CONFIGURING")
                                                  for j in self.squeue()):
                time.sleep(1)
        for name in ("slurmd", "slurmctld", "munged"):
            p = self.procs.get(name)
            if p is None or p.poll() is not None:
                continue
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
            say(f"{name} (pid {p.pid}) stopped")
        # job processes started through this cluster that outlived it (only after a failure): by PID
        for pid in leftover_pids(self.root):
            try:
                os.kill(pid, signal.SIGKILL)
                say(f"killed leftover job process {pid}")
            except ProcessLookupError:
                pass


def leftover_pids(root):
    """Processes whose command line or working directory is inside `root`."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            cwd = os.readlink(d / "cwd")
        except OSError:
            continue
        if str(root) in cmd or cwd.startswith(str(root)):
            out.append(int(d.name))
    return out


# ---- 3. the study through the profile -------------------------------------------------------------------

def snakemake_cmd(workdir, *args):
    return [SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(workdir), *args,
            "--configfile", str(TEST_CONFIG)]


# The test's command-line overrides of profiles/slurm (not with --shipped-profile). Its jobs take seconds,
# so the status polls start 2 s apart (the plugin adds 10 s per poll that finds no job done). The 21
# simulate jobs of the tiny study go in groups of 11 (11 + 10), one per CPU of the 2-CPU node, not 20 + 1,
# where one SLURM job ran 20 of them one after another while the other CPU idled. check_requests.py gets
# the same grouping, so the allocations are still checked against its prediction.
POLLS = ["--slurm-init-seconds-before-status-checks", "2", "--seconds-between-status-checks", "2"]
GROUPING = ["--group-components", "sims=11"]
TEST_OVERRIDES = POLLS + GROUPING


def run_through_slurm(cluster, workdir, env, shipped, timeout):
    args = ["--workflow-profile", str(PROFILE)] + ([] if shipped else TEST_OVERRIDES)
    cmd = snakemake_cmd(workdir, *args)
    say("SLURM run: " + " ".join(cmd[:1] + [a.replace(str(REPO) + "/", "") for a in cmd[1:]]))
    log_path = workdir.parent / "slurm_run.log"
    t = time.monotonic()
    with open(log_path, "w") as log:
        proc = subprocess.Popen(cmd, cwd=workdir, env=env, stdin=subprocess.DEVNULL, stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True)
        try:
            last = ""
            while proc.poll() is None:
                time.sleep(3)
                jobs = cluster.squeue()
                # a request no node can hold pends for ever: fail now, not at the timeout
                stuck = [j for j in jobs if j[1] == "PENDING" and j[2] in ("PartitionConfig", "PartitionNodeLimit",
                                                                          "PartitionTimeLimit", "BadConstraints")]
                if stuck:
                    raise Failure(f"job(s) pending for ever: {stuck}")
                state = ", ".join(f"{n} {s.lower()}" for s, n in sorted(_count(j[1] for j in jobs).items()))
                if state != last:
                    say(f"  SLURM jobs: {state}")
                    last = state
                if time.monotonic() - t > timeout:
                    raise Failure(f"SLURM run not done after {timeout} s; squeue:\n{jobs}")
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
    wall = time.monotonic() - t
    text = log_path.read_text()
    if proc.returncode != 0:
        raise Failure(f"SLURM run failed (exit {proc.returncode}):\n{text[-5000:]}")
    say(f"SLURM run done in {wall:.0f} s ({wall / 60:.1f} min)")
    return text, wall


def _count(items):
    out = {}
    for i in items:
        out[i] = out.get(i, 0) + 1
    return out


RULE_BLOCK = re.compile(r"^\s*(?:local)?rule (\w+):\n(?:\s+input: .*\n)?\s+output: (.*)$", re.M)


def job_stats(log):
    """The rule job counts of the first 'Job stats:' table of a snakemake log."""
    lines = log.splitlines()
    i = lines.index("Job stats:")
    out = {}
    for line in lines[i + 3:]:
        parts = line.split()
        if len(parts) != 2 or parts[0] == "total":
            break
        out[parts[0]] = int(parts[1])
    return out


def check_every_job_went_through_slurm(cluster, log):
    """Every rule job of the run (its rule and outputs) shows up in the log of a SLURM job that COMPLETED."""
    stats = job_stats(log)
    n_expected = sum(n for rule, n in stats.items() if rule != "all")   # all: no action, nothing to submit
    expected = set(RULE_BLOCK.findall(log))
    local = sorted(set(re.findall(r"^localrule (\w+):", log, re.M)) - {"all"})
    if local:
        raise Failure(f"rule jobs run by the main snakemake process, not SLURM: {local}")
    if len(expected) != n_expected:
        raise Failure(f"{len(expected)} rule jobs listed in the log, {n_expected} in its job stats")
    submitted = re.findall(r"^Job (\S+) has been submitted with SLURM jobid (\d+) \(log: (.+)\)\.$", log, re.M)
    comp = {}
    for line in (cluster.root / "log" / "jobcomp.txt").read_text().splitlines():
        f = dict(x.split("=", 1) for x in line.split() if "=" in x)
        comp[f["JobId"]] = f
    ran = set()
    for _, slurm_id, path in submitted:
        rec = comp.get(slurm_id)
        if rec is None or rec["JobState"] != "COMPLETED":
            raise Failure(f"SLURM job {slurm_id} not COMPLETED in SLURM's job completion log: {rec}")
        # the SLURM job's own log: the snakemake inside it lists each rule job it ran
        ran |= set(RULE_BLOCK.findall(Path(path).read_text()))
    if ran != expected:
        raise Failure(f"rule jobs not run inside a SLURM job: {sorted(expected - ran)[:5]}; "
                      f"unexpected: {sorted(ran - expected)[:5]}")
    alloc = sorted((int(comp[s]["ProcCnt"]), int(re.search(r"mem=(\d+)M", comp[s]["Tres"]).group(1)))
                   for _, s, _ in submitted)
    per_rule = ", ".join(f"{r} {n}" for r, n in stats.items() if r != "all")
    say(f"every rule job went through SLURM: {len(ran)} rule jobs ({per_rule}) in {len(submitted)} SLURM jobs, "
        f"all COMPLETED; largest allocation {max(alloc)[0]} CPUs / {max(m for _, m in alloc)} MB "
        f"(node: {cluster.cores} CPUs / {cluster.mem_mb} MB)")
    return alloc


# ---- 4. the local reference and the comparison ------------------------------------------------------------

def run_local(workdir, env):
    cmd = snakemake_cmd(workdir, "--cores", "2")
    say("local run: snakemake --cores 2 --configfile config/test.yaml")
    t = time.monotonic()
    r = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    if r.returncode != 0:
        raise Failure(f"local run failed:\n{(r.stdout + r.stderr)[-5000:]}")
    wall = time.monotonic() - t
    say(f"local run done in {wall:.0f} s")
    return wall


def digests(workdir):
    out = {}
    for top in ("results", "reports"):
        for p in sorted((workdir / top).rglob("*")):
            if p.is_file():
                out[str(p.relative_to(workdir))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def compare(slurm_dir, local_dir):
    a, b = digests(slurm_dir), digests(local_dir)
    if a != b:
        diff = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
        raise Failure(f"{len(diff)} files differ between the SLURM and the local run: {diff[:20]}")
    kinds = _count(Path(k).suffix or "other" for k in a)
    say(f"byte-identical: all {len(a)} files under results/ and reports/ "
        f"({', '.join(f'{n} {k}' for k, n in sorted(kinds.items()))})")


# ---- 5. predicted requests ---------------------------------------------------------------------------------

def requests(env, config, json_path, overrides=()):
    cmd = [sys.executable, str(PROFILE / "check_requests.py"), "--configfile", str(config), "--json", str(json_path)]
    if overrides:
        cmd += ["--", *overrides]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    for line in r.stdout.splitlines():
        say("  " + line)
    if r.returncode != 0:
        raise Failure(f"check_requests.py --configfile {config.name} failed:\n{r.stdout}{r.stderr[-3000:]}")
    return yaml.safe_load(Path(json_path).read_text())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shipped-profile", action="store_true",
                    help="run profiles/slurm exactly as shipped (no command-line overrides; slower polls)")
    ap.add_argument("--reference", type=Path, help="a finished local run of config/test.yaml (snakemake "
                    "--cores 2) to compare with, instead of running it here")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder (printed)")
    ap.add_argument("--timeout", type=float, default=1200, help="seconds for the SLURM run (default 1200)")
    a = ap.parse_args(argv)
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, _on_signal)
    if sys.platform != "linux":
        raise SystemExit("needs Linux (Debian's slurm-wlm and munge)")
    root = Path(tempfile.mkdtemp(prefix="crmsim-slurm-"))
    root.chmod(0o755)                                # munged wants its socket's folders searchable by all
    cluster = Cluster(root)
    ok = False
    try:
        install()
        cluster.start()
        env = cluster.env()
        # the one variable to export (a shared path): the exported one (the test suite's), else our own
        env["NUMBA_CACHE_DIR"] = os.environ.get("NUMBA_CACHE_DIR") or str(root / "numba_cache")
        env["XDG_CACHE_HOME"] = str(root / "cache")          # Snakemake's and matplotlib's caches, not ~/.cache
        slurm_dir = root / "slurm_run"
        slurm_dir.mkdir()
        if a.reference:
            local_dir, wall_local = a.reference.resolve(), None
            if not (local_dir / "reports").is_dir() or not (local_dir / "results").is_dir():
                raise Failure(f"--reference {local_dir}: no finished run there (results/ and reports/)")
            say(f"local run: the finished one in {local_dir}")
        else:
            # the local reference first: it compiles the kernels into the shared cache, which the SLURM jobs
            # then load (what NUMBA_CACHE_DIR on a shared path is for), so the compile is paid once
            local_dir = root / "local_run"
            local_dir.mkdir()
            wall_local = run_local(local_dir, env)
        overrides = [] if a.shipped_profile else GROUPING
        predicted = requests(env, TEST_CONFIG, root / "requests_test.json", overrides)
        log, wall_slurm = run_through_slurm(cluster, slurm_dir, env, a.shipped_profile, a.timeout)
        actual = check_every_job_went_through_slurm(cluster, log)
        want = sorted((j["cpus"], j["mem_mb"]) for j in predicted["jobs"])
        if actual != want:
            raise Failure(f"SLURM allocations {actual} != check_requests.py's prediction {want}")
        say("the SLURM allocations are the ones check_requests.py predicted")
        compare(slurm_dir, local_dir)
        say("default study (config/config.yaml), dry run through profiles/slurm:")
        requests(env, REPO / "config" / "config.yaml", root / "requests_default.json")
        ok = True
        how = "shipped profile" if a.shipped_profile else " ".join(TEST_OVERRIDES)
        local = "given" if wall_local is None else f"{wall_local:.0f} s"
        say(f"PASSED: SLURM run {wall_slurm:.0f} s ({how}), local run {local}, total {time.monotonic() - T0:.0f} s")
    except Failure as exc:
        say(f"FAILED: {exc}")
    finally:
        if not ok:
            for name in ("slurmctld.log", "slurmd.log"):
                p = root / "log" / name
                if p.exists():
                    say(f"last lines of {name}:\n" + "\n".join(p.read_text().splitlines()[-15:]))
        cluster.stop()
        if a.keep:
            say(f"kept {root}")
        else:
            shutil.rmtree(root, ignore_errors=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
