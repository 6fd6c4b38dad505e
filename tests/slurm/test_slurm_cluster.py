"""profiles/slurm: its requests stay within the node size it states (a dry run, seconds, no SLURM needed),
and on a real SLURM, tests/slurm/slurm_cluster.py (Debian's slurm-wlm and munge installed with apt where
missing, a one-node cluster on loopback, the tiny study through the profile compared with a local run).
That one needs root and takes minutes, so it runs where CRMSIM_SLURM_TEST=1 or CI is set (.ci/run sets
the first) and fails there if it cannot install or start SLURM; elsewhere it is skipped with that reason.
Its local reference is a run of its own in the same environment as the SLURM run (see the test's comment).
"""
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
PROFILE = REPO / "profiles" / "slurm"
SCRIPT = Path(__file__).with_name("slurm_cluster.py")
WANTED = (os.environ.get("CRMSIM_SLURM_TEST", "") not in ("", "0")
          or os.environ.get("CI", "").lower() in ("1", "true", "yes"))
TIMEOUT_S = 2400


def test_profile_requests_fit_the_stated_node_size(tmp_path):
    """Seconds, no SLURM needed: the tiny study's dry run through the profile, every request within the
    node size the profile states, groups of one CPU, a status command that works without accounting."""
    pytest.importorskip("snakemake_executor_plugin_slurm")      # in the test extras, as for test_workflow
    prof = yaml.safe_load((PROFILE / "profile.yaml").read_text())
    assert prof["slurm-status-command"] == "squeue"
    assert prof["resources"]["group_slots"] == 1 and prof["set-resource-scopes"]["group_slots"] == "local"
    out = tmp_path / "requests.json"
    r = subprocess.run([sys.executable, str(PROFILE / "check_requests.py"),
                        "--configfile", str(REPO / "config" / "test.yaml"), "--json", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr[-3000:]
    got = yaml.safe_load(out.read_text())
    assert got["node"] == {"cores": prof["cores"], "mem_mb": prof["resources"]["mem_mb"]}
    jobs = got["jobs"]
    assert all(j["cpus"] <= prof["cores"] and j["mem_mb"] <= prof["resources"]["mem_mb"] for j in jobs)
    groups = [j for j in jobs if j["name"].startswith("group sims")]
    sizes = sorted(j["rule_jobs"] for j in groups)
    assert sizes[-1] == prof["group-components"]["sims"] and sum(sizes) > sizes[-1]   # the tiny study: 20 + 1
    assert all(j["cpus"] == 1 for j in groups)      # one simulate job at a time (group_slots)
    assert all(f"--cpus-per-task={j['cpus']}" in j["sbatch"] and "--mem" in j["sbatch"] for j in jobs)
    # side by side in two processes: the kernel groups' compile (crmsim.warmup), the statistics' groups and
    # the figures (crmsim.process.forked_map); everything else asks for one CPU
    two = {"rule compile_kernels", "rule stats", "rule figures"}
    assert {j["name"] for j in jobs} >= two
    assert {j["cpus"] for j in jobs if j["name"] in two} == {2}
    assert all(j["cpus"] == 1 for j in jobs if j["name"] not in two)


@pytest.mark.slow
@pytest.mark.skipif(not WANTED, reason="real SLURM cluster (root, apt, minutes): CRMSIM_SLURM_TEST=1 runs it")
def test_tiny_study_through_profiles_slurm_on_a_one_node_cluster(capsys):
    # the script's own local run is the reference, made in the same environment as the SLURM run: with the
    # session's finished run as reference (tests/conftest.py) the figure PDFs of the two differed in CI
    # (the PNGs did not), so the comparison would have tested the environments, not the cluster
    proc = subprocess.Popen([sys.executable, str(SCRIPT)], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    # SIGTERM, not SIGKILL: the script then stops its daemons before it exits
    watchdog = threading.Timer(TIMEOUT_S, proc.terminate)
    watchdog.start()
    lines = []
    try:
        with capsys.disabled():                  # its progress and measurements show in the test log
            print()
            for line in proc.stdout:
                print(line, end="", flush=True)
                lines.append(line)
        proc.wait()
    finally:
        watchdog.cancel()
        if proc.poll() is None:
            proc.terminate()
            proc.wait(timeout=120)
    assert proc.returncode == 0, "".join(lines[-60:])
    assert any("PASSED" in line for line in lines)
