r"""The Ray executor on a real Ray cluster (``pytest -m ray``; skipped without Ray).

One cluster for the module: ``ray start --head --block`` in a subprocess, 2 CPUs, its own
temporary folder and ports, stopped (by its process, SIGTERM) at the end. The tests run the
benchmark on it through :func:`run_benchmark` (this process is then the Ray driver) and through
the ``pik-bench`` command in a subprocess given ``--ray-address``, on the tests' tiny family
(``tests/ramp_family``, which the cluster's workers import from ``PYTHONPATH``).
"""

from __future__ import annotations

import faulthandler
import json
import os
import re
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from pik_kernel.agents import RandomAgent
from pik_kernel.bench import executors, read_results, run_benchmark
from pik_kernel.bench.errors import BenchmarkError
from pik_kernel.bench.registry import AGENTS

ray = pytest.importorskip("ray", reason="Ray is not installed: pip install 'pik-kernel[ray]'")
pytestmark = pytest.mark.ray

TESTS = Path(__file__).resolve().parents[2]  # the tests folder, which holds ramp_family
HERE = Path(__file__).resolve().parent  # this module, whose agents the workers unpickle
FAMILY = "ramp_family:FAMILY"
LEVELS = "Ramp,Ramp_low"
SMALL_BO = {"candidates": {"num_candidates": 32, "prior_candidates": 8, "num_prior": 4},
            "deliberation": {"first_mental_rounds": 2, "mental_samples": 2, "num_top": 3}}
WATCHDOG_S = 600  # a hung test ends the test run (with every thread's traceback) after this


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env() -> dict[str, str]:
    r"""This environment with the tests folder (for ``ramp_family``) and this module's folder
    (for its agents) on ``PYTHONPATH``."""
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    paths = (str(TESTS), str(HERE), env.get("PYTHONPATH"))
    env["PYTHONPATH"] = os.pathsep.join(p for p in paths if p)
    env["RAY_USAGE_STATS_ENABLED"] = "0"
    return env


@pytest.fixture(scope="module")
def cluster():
    r"""The address of a one-node Ray cluster of 2 CPUs, as ``ray start --head`` makes one.

    Ray 2.61 and later require a token on every cluster; this one gets a fresh token through
    ``RAY_AUTH_TOKEN``, set for this process (the driver) and its subprocesses while it runs
    (earlier releases ignore it)."""
    previous_token = os.environ.get("RAY_AUTH_TOKEN")
    os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)
    temp = Path(tempfile.mkdtemp(prefix="pik-ray-"))  # short: Ray's socket paths must fit
    ports = [_free_port() for _ in range(5)]
    log = (temp / "head.log").open("w")
    ray_cli = Path(sys.executable).with_name("ray")
    head = subprocess.Popen(
        [str(ray_cli) if ray_cli.exists() else "ray", "start", "--head", "--block",
         f"--port={ports[0]}", "--num-cpus=2", "--include-dashboard=false",
         f"--dashboard-agent-listen-port={ports[1]}", f"--dashboard-agent-grpc-port={ports[2]}",
         f"--runtime-env-agent-port={ports[3]}", f"--metrics-export-port={ports[4]}",
         f"--temp-dir={temp}", "--disable-usage-stats"],
        env=_env(), stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    try:
        address_file = temp / "ray_current_cluster"
        deadline = time.monotonic() + 180
        while "Ray runtime started" not in (temp / "head.log").read_text() \
                or not address_file.is_file():
            if head.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"ray start --head did not start:\n{(temp / 'head.log').read_text()}")
            time.sleep(0.2)
        yield address_file.read_text().strip()
    finally:
        if ray.is_initialized():  # this process connected as a driver
            ray.shutdown()
        head.terminate()  # --block: Ray stops the node's processes on SIGTERM
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:  # pragma: no cover
            head.kill()
            head.wait()
        log.close()
        shutil.rmtree(temp, ignore_errors=True)
        if previous_token is None:
            os.environ.pop("RAY_AUTH_TOKEN", None)
        else:
            os.environ["RAY_AUTH_TOKEN"] = previous_token


@pytest.fixture(autouse=True)
def watchdog():
    r"""A Ray test that hangs fails the run instead of using up CI's time."""
    faulthandler.dump_traceback_later(WATCHDOG_S, exit=True)
    yield
    faulthandler.cancel_dump_traceback_later()


def comparable(rec: dict) -> dict:
    r"""A record without what differs between identical runs: timings (``wall_time``, each
    attempt's ``decision_time``, the seconds in the notes), time of day and host."""
    rec = {k: v for k, v in rec.items() if k not in ("wall_time", "finished_at", "host")}
    rec["attempts"] = [{k: v for k, v in a.items() if k != "decision_time"}
                       for a in rec["attempts"]]
    rec["notes"] = [re.sub(r"\d+\.\d+ s\b", "_ s", n) for n in rec["notes"]]
    return rec


def lines(path: Path) -> list[str]:
    return path.read_text().splitlines()


@pytest.mark.parametrize("agent, levels, config", [("random", LEVELS, None),
                                                   ("rbf", "Ramp", SMALL_BO)])
def test_ray_runs_equal_joblib_runs_action_for_action(cluster, tmp_path, agent, levels, config):
    kw = dict(family=FAMILY, agent_config=config, progress=False)
    local = run_benchmark(agent, levels, 2, tmp_path / "joblib.jsonl", n_jobs=1, **kw)
    remote = run_benchmark(agent, levels, 2, tmp_path / "ray.jsonl", executor="ray", n_jobs=2,
                           ray_address=cluster, **kw)
    assert [(r["puzzle"], r["seed"]) for r in remote] == [(r["puzzle"], r["seed"]) for r in local]
    assert len(remote) == 2 * len(levels.split(","))
    assert [comparable(r) for r in remote] == [comparable(r) for r in local]
    stored = {(r["puzzle"], r["seed"]): comparable(r) for r in read_results(tmp_path / "ray.jsonl")}
    assert stored == {(r["puzzle"], r["seed"]): comparable(r) for r in local}
    assert sum(len(r["attempts"]) for r in remote) > len(remote)  # not only first actions


def test_pik_bench_on_a_ray_cluster_by_address_then_resumed(cluster, tmp_path):
    out = tmp_path / "ray.jsonl"
    cmd = [sys.executable, "-m", "pik_kernel", "run", "--family", FAMILY, "--agent", "random",
           "--levels", LEVELS, "--runs", "2", "--executor", "ray", "--ray-address", cluster,
           "--jobs", "2", "--out", str(out), "--no-progress"]
    res = subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=300,
                         stdin=subprocess.DEVNULL)
    assert res.returncode == 0, res.stdout + res.stderr
    assert f"4 runs in {out}" in res.stdout and "AUCCESS" in res.stdout
    first = lines(out)
    assert len(first) == 4
    # Resumed with a third run per level (this process the driver): only seed 2 runs.
    kw = dict(family=FAMILY, progress=False, executor="ray", ray_address=cluster, n_jobs=2)
    assert len(run_benchmark("random", LEVELS, 3, out, **kw)) == 6
    assert lines(out)[:4] == first and len(lines(out)) == 6
    assert sorted(r["seed"] for r in read_results(out)[4:]) == [2, 2]
    assert len(run_benchmark("random", LEVELS, 3, out, **kw)) == 6  # all stored: nothing runs
    assert len(lines(out)) == 6
    local = run_benchmark("random", LEVELS, 3, tmp_path / "joblib.jsonl", n_jobs=1,
                          family=FAMILY, progress=False)
    assert sorted(json.dumps(comparable(r)) for r in read_results(out)) == \
        sorted(json.dumps(comparable(r)) for r in local)


class DyingAgent(RandomAgent):
    r"""The random agent, whose process dies (as if killed, or out of memory) on seed 1."""

    def solve(self, puzzle, max_attempts: int = 10, seed: int = 0):  # noqa: ANN001
        if seed == 1:
            os._exit(3)
        return super().solve(puzzle, max_attempts=max_attempts, seed=seed)


def test_a_dead_ray_worker_is_a_clear_error_and_the_other_runs_are_saved(cluster, tmp_path,
                                                                         monkeypatch):
    monkeypatch.setitem(AGENTS, "dying", DyingAgent)  # the workers import it from this module
    monkeypatch.setattr(executors, "RAY_MAX_RETRIES", 0)  # (3 by default: 4 deaths)
    out = tmp_path / "r.jsonl"
    with pytest.raises(BenchmarkError, match=r"(?s)1 of 2 runs failed.*Ramp seed 1.*"
                                             r"Ray could not run the task: WorkerCrashedError"), \
            pytest.warns(RuntimeWarning, match="dying on Ramp seed 1 failed"):
        run_benchmark("dying", "Ramp", 2, out, executor="ray", n_jobs=2, ray_address=cluster,
                      family=FAMILY, progress=False)
    assert [(r["puzzle"], r["seed"]) for r in read_results(out)] == [("Ramp", 0)]


def test_a_worker_that_cannot_load_the_agent_is_a_clear_error(cluster, tmp_path, monkeypatch):
    # A module this process has and the workers do not (as on a machine without it installed).
    (tmp_path / "driver_only_agent.py").write_text(
        "from pik_kernel.agents import RandomAgent\n\n\nclass Agent(RandomAgent):\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    from driver_only_agent import Agent

    monkeypatch.setitem(AGENTS, "driver-only", Agent)
    with pytest.raises(BenchmarkError, match=r"(?s)2 of 2 runs failed.*driver_only_agent"), \
            pytest.warns(RuntimeWarning, match="No module named 'driver_only_agent'"):
        run_benchmark("driver-only", "Ramp", 2, tmp_path / "r.jsonl", executor="ray", n_jobs=2,
                      ray_address=cluster, family=FAMILY, progress=False)
    assert read_results(tmp_path / "r.jsonl") == []
    sys.modules.pop("driver_only_agent", None)
