r"""The benchmark (pik_kernel.bench: runner, summary, plots, pik-bench)."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy.stats import pearsonr
from typer.testing import CliRunner

from pik_kernel import bench
from pik_kernel.agents.base import Attempt, Episode
from pik_kernel.auccess import auccess
from pik_kernel.bench import (
    AGENTS,
    BenchmarkError,
    ResultsFileWarning,
    read_results,
    run_benchmark,
    summarise,
    tables,
)
from pik_kernel.bench.cli import app
from pik_kernel.bench.plots import write_plots
from puzzles import Action
from puzzles.families.vt.library import ORIGINAL_LEVELS

runner = CliRunner()
RESULTS = Path(__file__).resolve().parents[3] / "docs" / "results"


@pytest.fixture(scope="module")
def archives() -> list[Path]:
    r"""The archived results files of docs/results/ (not probes/)."""
    files = sorted(RESULTS.glob("*.jsonl.gz"))
    assert files, f"no archives in {RESULTS}"
    return files


# ---------------------------------------------------------------------------------------------
# A fake agent: solves at a seed-determined attempt (or never), no physics.


def fake_solve_at(puzzle: str, seed: int, max_attempts: int) -> int | None:
    r"""Deterministic attempt at which the fake agent solves (None = never)."""
    k = (seed + len(puzzle)) % (max_attempts + 2)
    return None if k >= max_attempts else k + 1


class FakeAgent:
    r"""Solves at :func:`fake_solve_at`; seeds in ``fail_seeds`` raise, ``interrupt_seeds``
    interrupt (as Ctrl-C would)."""

    name = "Fake"
    fail_seeds: frozenset[int] = frozenset()
    interrupt_seeds: frozenset[int] = frozenset()

    def __init__(self, offset: int = 0) -> None:
        self.offset = offset

    def solve(self, puzzle, max_attempts: int = 10, seed: int = 0) -> Episode:
        if seed in self.fail_seeds:
            raise RuntimeError("fake failure")
        if seed in self.interrupt_seeds:
            raise KeyboardInterrupt
        at = fake_solve_at(puzzle.name, seed + self.offset, max_attempts)
        n = at if at is not None else max_attempts
        ep = Episode(self.name, puzzle.name, seed, max_attempts)
        for i in range(1, n + 1):
            ep.attempts.append(Attempt(Action("obj1", float(i), np.float64(2.0)),
                                       np.bool_(i == at), float(i == at), 0.01 * i))
        return ep


@pytest.fixture
def fake(monkeypatch):
    monkeypatch.setitem(AGENTS, "fake", FakeAgent)
    return "fake"


def lines(path) -> list[dict]:
    return [json.loads(x) for x in path.read_text().splitlines() if x.strip()]


def keys(path) -> list[tuple]:
    return [(r["label"], r["puzzle"], r["seed"]) for r in lines(path)]


# ---------------------------------------------------------------------------------------------
# Runner


def test_runner_writes_one_line_per_run(fake, tmp_path):
    out = tmp_path / "sub" / "r.jsonl"
    recs = run_benchmark(fake, ["Basic", "Gap"], 3, out, n_jobs=1, progress=False)
    assert len(recs) == 6 and len(lines(out)) == 6
    assert sorted(keys(out)) == sorted(("fake", lvl, s) for lvl in ("Basic", "Gap")
                                       for s in range(3))
    r = lines(out)[0]
    assert r["agent"] == "Fake" and r["agent_key"] == "fake" and r["config"] == {}
    assert r["attempts_to_solve"] == fake_solve_at(r["puzzle"], r["seed"], 10)
    assert isinstance(r["attempts"][0]["solved"], bool) and r["wall_time"] >= 0
    assert Episode.from_dict(r).attempts_to_solve == r["attempts_to_solve"]
    assert set(r["platform"]) == {"machine", "cpu", "numpy", "numpy_simd", "torch",
                                  "torch_cpu"}
    assert r["platform"]["numpy"] == np.__version__ and r["platform"]["machine"]


def test_runner_freezes_the_objects_alive_before_its_first_episode(fake, tmp_path):
    import gc

    gc.unfreeze()
    try:
        run_benchmark(fake, ["Basic"], 2, tmp_path / "r.jsonl", n_jobs=1, progress=False)
        frozen = gc.get_freeze_count()
        assert frozen > 1000  # the imports, out of the collector's reach
        run_benchmark(fake, ["Gap"], 1, tmp_path / "r.jsonl", n_jobs=1, progress=False)
        assert gc.get_freeze_count() == frozen  # once per process
    finally:
        gc.unfreeze()


def test_runner_resumes_without_loss_or_duplicates(fake, tmp_path, monkeypatch):
    out = tmp_path / "r.jsonl"
    levels = ["Basic", "Gap", "Unbox"]
    # interrupted (Ctrl-C) at seed 2: everything finished before is on disk
    monkeypatch.setattr(FakeAgent, "interrupt_seeds", frozenset({2}))
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(fake, levels, 4, out, n_jobs=1, progress=False)
    monkeypatch.setattr(FakeAgent, "interrupt_seeds", frozenset())
    first = keys(out)
    assert len(first) == 6 and len(set(first)) == 6  # seeds 0 and 1, run-major order
    # a crash mid-write leaves a truncated last line
    with out.open("a") as f:
        f.write('{"agent": "Fake", "puzzle": "Basic", "se')
    with pytest.warns(ResultsFileWarning, match="truncated"):
        assert len(read_results(out)) == 6
    # a different config under the same label is refused
    with pytest.raises(BenchmarkError, match="another --out or --label"), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore", ResultsFileWarning)
        run_benchmark(fake, levels, 4, out, n_jobs=1, progress=False,
                      agent_config={"offset": 1})
    with pytest.warns(ResultsFileWarning, match="truncated"):
        recs = run_benchmark(fake, levels, 4, out, n_jobs=1, progress=False)
    assert len(recs) == 12
    k = keys(out)
    assert len(k) == 12 and len(set(k)) == 12 and k[:6] == first
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read_results(out)) == 12  # file is clean again
        # nothing left to do: nothing appended
        run_benchmark(fake, levels, 4, out, n_jobs=1, progress=False)
    assert len(lines(out)) == 12
    # more runs later: only the new seeds run
    run_benchmark(fake, levels, 5, out, n_jobs=1, progress=False)
    assert len(set(keys(out))) == len(keys(out)) == 15


def test_runner_failed_runs_are_retried(fake, tmp_path, monkeypatch):
    out = tmp_path / "r.jsonl"
    monkeypatch.setattr(FakeAgent, "fail_seeds", frozenset({1}))
    with pytest.raises(BenchmarkError, match="2 of 4 runs failed"), \
            pytest.warns(RuntimeWarning, match="fake failure"):
        run_benchmark(fake, ["Basic", "Gap"], 2, out, n_jobs=1, progress=False)
    assert sorted(keys(out)) == [("fake", "Basic", 0), ("fake", "Gap", 0)]
    monkeypatch.setattr(FakeAgent, "fail_seeds", frozenset())  # the bug is fixed
    recs = run_benchmark(fake, ["Basic", "Gap"], 2, out, n_jobs=1, progress=False)
    assert len(recs) == 4 and len(lines(out)) == 4 and len(set(keys(out))) == 4


def test_runner_parallel_two_jobs(fake, tmp_path):
    try:
        import cloudpickle  # joblib >= 1.5
    except ImportError:  # pragma: no cover
        from joblib.externals import cloudpickle
    # ship FakeAgent by value, so the workers need not import this test module (and its imports)
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        _parallel_two_jobs(fake, tmp_path)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def _parallel_two_jobs(fake, tmp_path):
    out = tmp_path / "r.jsonl"
    recs = run_benchmark(fake, "Basic,Gap", 4, out, n_jobs=2, progress=True, seed0=10)
    assert len(recs) == 8 and len(set(keys(out))) == 8 and len(lines(out)) == 8
    assert {r["seed"] for r in recs} == set(range(10, 14))
    for r in recs:
        assert r["attempts_to_solve"] == fake_solve_at(r["puzzle"], r["seed"], 10)


def test_runner_errors(fake, tmp_path):
    out = tmp_path / "r.jsonl"
    with pytest.raises(BenchmarkError, match="unknown agent"):
        run_benchmark("nope", ["Basic"], 1, out)
    with pytest.raises(BenchmarkError, match="unknown level 'Nope'"):
        run_benchmark(fake, ["Basic", "Nope"], 1, out)
    with pytest.raises(BenchmarkError, match="unknown executor"):
        run_benchmark(fake, ["Basic"], 1, out, executor="dask")
    with pytest.raises(BenchmarkError, match="not valid JSON"):
        run_benchmark(fake, ["Basic"], 1, out, agent_config="{oops")
    assert not out.exists()
    assert bench.resolve_levels(None) == list(ORIGINAL_LEVELS)
    for name in ("random", "ssup", "causal-pik", "rbf"):  # may not exist yet: a clear error
        try:
            assert callable(bench.agent_factory(name))
        except BenchmarkError as err:
            assert name in str(err)


def test_ray_missing_gives_clear_error(fake, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(BenchmarkError, match=r"pip install ray.*pik-kernel\[ray\]"):
        run_benchmark(fake, ["Basic"], 1, tmp_path / "r.jsonl", executor="ray")
    res = runner.invoke(app, ["vt", "--agent", "fake", "--runs", "1", "--levels", "Basic",
                              "--executor", "ray", "--out", str(tmp_path / "r.jsonl")])
    assert res.exit_code == 1 and "pip install ray" in res.output


# ---------------------------------------------------------------------------------------------
# Summary


def synthetic(label: str, per_level: dict[str, list[int | None]], dt: float = 0.5) -> list[dict]:
    out = []
    for lvl, ats in per_level.items():
        for seed, a in enumerate(ats):
            n = a if a is not None else 10
            out.append({"label": label, "agent": label, "puzzle": lvl, "seed": seed,
                        "max_attempts": 10, "attempts_to_solve": a, "wall_time": 2.0 * n,
                        "attempts": [{"decision_time": dt * (i + 1)} for i in range(n)]})
    return out


def test_summary_numbers():
    a_runs = {"Basic": [1, 1, 2, None], "Gap": [1, None], "Unbox": [3, 3, 3], "Catapult": [None]}
    b_runs = {"Basic": [1, 2], "Gap": [None, None]}
    ref = {"humans": {"Basic": 80.0, "Gap": 70.0, "Unbox": 75.0, "Catapult": 10.0},
           "ssup": {"Basic": 50.0, "Gap": 40.0}}
    recs = synthetic("A", a_runs) + synthetic("B", b_runs, dt=1.0)
    with pytest.warns(ResultsFileWarning, match="1 duplicate"):
        s = summarise(recs + recs[:1], reference=ref, n_boot=500)
    assert s.agents == ["A", "B"]
    assert s.levels == ["Basic", "Catapult", "Gap", "Unbox"]  # game order
    per = {lvl: auccess(v) for lvl, v in a_runs.items()}
    for lvl, v in per.items():
        assert s.per_level["A"][lvl].auccess == pytest.approx(v)
        assert s.per_level["A"][lvl].n_runs == len(a_runs[lvl])
    a = s.row("A")
    vals = np.array(list(per.values()))
    assert a.auccess_mean == pytest.approx(vals.mean())
    assert a.auccess_std == pytest.approx(vals.std(ddof=1))
    assert (a.runs_min, a.runs_max, a.n_levels) == (1, 4, 4)
    lvls = list(per)
    r = pearsonr([per[x] for x in lvls], [ref["humans"][x] for x in lvls])
    assert a.pearson_r == pytest.approx(r[0]) and a.pearson_p == pytest.approx(r[1])
    assert a.n_corr_levels == 4
    dts = [0.5 * (i + 1) for v in a_runs.values() for x in v for i in range(x or 10)]
    assert a.median_decision_time == pytest.approx(np.median(dts))
    assert a.median_run_time == pytest.approx(np.median([2.0 * (x or 10) for v in a_runs.values()
                                                         for x in v]))
    assert a.solve_rate == pytest.approx(np.mean([0.75, 0.5, 1.0, 0.0]))
    assert a.ci_low <= a.auccess_mean <= a.ci_high
    b = s.row("B")
    assert b.pearson_r is None  # 2 levels: no correlation
    assert b.auccess_mean == pytest.approx(auccess([1, 2]) / 2)
    assert b.median_decision_time == pytest.approx(np.median([1.0, 1.0, 2.0] + [
        1.0 * (i + 1) for i in range(10)] * 2))
    assert s.reference_means()["ssup"] == (45.0, pytest.approx(np.std([50, 40], ddof=1)), 2)
    md = tables.to_markdown(s)
    assert "| A | 4 | 1–4 |" in md and "humans (published)" in md
    json.dumps(s.to_dict())
    from rich.console import Console

    con = Console(record=True, width=200)
    con.print(tables.agent_table(s))
    con.print(tables.level_table(s))
    assert "AUCCESS" in con.export_text()


def test_summary_default_reference_and_bootstrap_over_runs():
    recs = synthetic("A", {lvl: [1] * 3 for lvl in ORIGINAL_LEVELS[:5]})
    s = summarise(recs)
    assert s.row("A").auccess_mean == pytest.approx(100.0)
    assert s.row("A").ci_low == pytest.approx(100.0)  # no spread across runs
    assert s.row("A").pearson_r is None  # constant
    assert s.reference["humans"]["Basic"] == pytest.approx(77.40, abs=0.01)


def test_plots_written(tmp_path):
    recs = (synthetic("A", {"Basic": [1, 2, None], "Gap": [3, None], "Unbox": [1]})
            + synthetic("B", {"Basic": [None], "Gap": [1], "Unbox": [5, 6]}))
    paths = write_plots(recs, tmp_path / "img")
    assert [p.name for p in paths] == ["success_curves.png", "level_auccess.png"]
    for p in paths:
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 300
    # a variation with no published figures still plots
    write_plots(synthetic("A", {"Basic_Basic_0": [1]}), tmp_path / "var")


# ---------------------------------------------------------------------------------------------
# CLI


def test_cli_vt_summary(fake, tmp_path):
    out_a = tmp_path / "a.jsonl"
    res = runner.invoke(app, ["vt", "--agent", "fake", "--runs", "3", "--levels", "Basic,Gap",
                              "--out", str(out_a), "--jobs", "1", "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "6 runs" in res.output and "AUCCESS" in res.output and "Basic" in res.output
    out_b = tmp_path / "b.jsonl"
    res = runner.invoke(app, ["vt", "-a", "fake", "--runs", "2", "--levels", "Basic,Gap",
                              "--out", str(out_b), "--jobs", "1", "--no-progress",
                              "--config", '{"offset": 3}', "--label", "fake3"])
    assert res.exit_code == 0, res.output
    assert lines(out_b)[0]["config"] == {"offset": 3}
    img, md = tmp_path / "img", tmp_path / "docs" / "table.md"
    res = runner.invoke(app, ["summary", str(out_a), str(out_b), "--plots", str(img),
                              "--markdown", str(md)])
    assert res.exit_code == 0, res.output
    assert "fake3" in res.output and (img / "success_curves.png").exists()
    assert (img / "level_auccess.png").exists() and "| fake3 |" in md.read_text()
    assert "AUCCESS per level" in md.read_text()
    md2 = tmp_path / "first2.md"
    res = runner.invoke(app, ["summary", str(out_a), "--runs", "2", "--markdown", str(md2)])
    assert res.exit_code == 0, res.output
    assert "| fake | 2 | 2 |" in md2.read_text()  # 2 levels, seeds 0 and 1 only
    res = runner.invoke(app, ["summary", str(out_a), "--first-seed", "1", "--runs", "2",
                              "--markdown", str(md2)])
    assert res.exit_code == 0, res.output
    assert "| fake | 2 | 1 |" in md2.read_text()  # seed 1 only
    res = runner.invoke(app, ["agents"])
    assert res.exit_code == 0 and "causal-pik" in res.output


def test_cli_errors(fake, tmp_path):
    out = str(tmp_path / "x.jsonl")
    res = runner.invoke(app, ["vt", "--agent", "nope", "--out", out])
    assert res.exit_code == 1 and "unknown agent 'nope'" in res.output
    res = runner.invoke(app, ["vt", "--agent", "fake", "--levels", "Basic,Nope", "--out", out])
    assert res.exit_code == 1 and "unknown level 'Nope'" in res.output
    res = runner.invoke(app, ["summary", str(tmp_path / "missing.jsonl")])
    assert res.exit_code == 1 and "no such results file" in res.output


def test_ray_executor_with_a_stub_ray(fake, tmp_path, monkeypatch):
    r"""The Ray path (init fallback, in-flight limit, one line per task) on a stand-in module;
    tests/pik_kernel/bench/test_ray.py runs it on a real Ray cluster."""
    import types

    calls: dict[str, list] = {"init": [], "in_flight": []}

    class Ref:
        def __init__(self, value):
            self.value = value

    def init(address=None):
        calls["init"].append(address)
        if address == "auto":
            raise ConnectionError("no cluster")

    def remote(**_):
        def wrap(fn):
            return types.SimpleNamespace(remote=lambda *a: Ref(fn(*a)))
        return wrap

    def wait(pending, num_returns=1):
        calls["in_flight"].append(len(pending))
        return pending[:num_returns], pending[num_returns:]

    class RayError(Exception):
        pass

    stub = types.SimpleNamespace(is_initialized=lambda: False, init=init, remote=remote,
                                 wait=wait, get=lambda r: r.value, cancel=lambda r: None,
                                 cluster_resources=lambda: {"CPU": 2.0},
                                 exceptions=types.SimpleNamespace(RayError=RayError))
    monkeypatch.setitem(sys.modules, "ray", stub)
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    out = tmp_path / "r.jsonl"
    recs = run_benchmark(fake, ["Basic", "Gap"], 3, out, executor="ray", n_jobs=2, progress=False)
    assert len(recs) == 6 and len(set(keys(out))) == 6
    assert calls["init"] == ["auto", None] and max(calls["in_flight"]) == 2
    # A HOST:PORT where nothing listens is a one-line error, not minutes of Ray's retries.
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        free = f"127.0.0.1:{s.getsockname()[1]}"
    with pytest.raises(BenchmarkError, match=f"no Ray cluster answers at {free}"):
        run_benchmark(fake, ["Basic"], 1, tmp_path / "r2.jsonl", executor="ray", ray_address=free,
                      progress=False)
    assert calls["init"] == ["auto", None]


def test_results_file_is_locked_while_running(fake, tmp_path):
    fcntl = pytest.importorskip("fcntl")
    out = tmp_path / "r.jsonl"
    with out.open("a") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)  # another benchmark
        with pytest.raises(BenchmarkError, match="another benchmark"):
            run_benchmark(fake, ["Basic"], 1, out, n_jobs=1, progress=False)
    assert len(run_benchmark(fake, ["Basic"], 1, out, n_jobs=1, progress=False)) == 1


def test_real_random_agent_if_available(tmp_path):
    try:
        bench.agent_factory("random")
    except BenchmarkError:
        pytest.skip("RandomAgent not available yet")
    out = tmp_path / "r.jsonl"
    recs = run_benchmark("random", ["Basic"], 2, out, n_jobs=1, progress=False)
    assert len(recs) == 2 and len(lines(out)) == 2
    assert all(0 < len(r["attempts"]) <= 10 for r in recs)
    assert summarise(recs, n_boot=0).row("random").n_levels == 1


def test_gzipped_results_read_like_plain(tmp_path):
    import gzip

    records = [{"agent": "a", "puzzle": "Basic", "seed": s, "attempts": []} for s in range(3)]
    plain = tmp_path / "r.jsonl"
    plain.write_text("".join(json.dumps(r) + "\n" for r in records))
    packed = tmp_path / "r.jsonl.gz"
    packed.write_bytes(gzip.compress(plain.read_bytes()))
    today = [{**r, "format": bench.RECORD_FORMAT} for r in records]  # read as today's
    assert bench.read_results(packed) == bench.read_results(plain) == today


def test_resuming_with_other_agent_defaults_is_refused(tmp_path, monkeypatch):
    from dataclasses import dataclass

    @dataclass
    class Knobs:
        depth: int = 1

    class Configured(FakeAgent):
        def __init__(self, config: Knobs | None = None) -> None:
            super().__init__()
            self.config = config or Knobs()

    monkeypatch.setitem(AGENTS, "configured", Configured)
    out = tmp_path / "r.jsonl"
    run_benchmark("configured", ["Basic"], 1, out, n_jobs=1, progress=False)
    monkeypatch.setattr(Knobs, "__init__", lambda self, depth=2: setattr(self, "depth", depth))
    with pytest.raises(BenchmarkError, match=r"other agent settings \(differing: depth\)"):
        run_benchmark("configured", ["Basic"], 2, out, n_jobs=1, progress=False)
    assert len(lines(out)) == 1  # nothing lost, nothing mixed in


# ---------------------------------------------------------------------------------------------
# Record formats, level files, worker counts, old import paths


def test_attempt_action_reads_old_and_new_records(tmp_path):
    from pik_kernel.bench.store import attempt_action

    old = {"agent": "a", "puzzle": "Basic", "seed": 0, "attempts": [
        {"tool": "obj1", "x": 98.2, "y": 548.7, "solved": False, "score": 0.1,
         "decision_time": 0.5}]}
    new = {"agent": "a", "puzzle": "Basic", "seed": 1, "attempts": [
        {"action": {"tool": "obj1", "x": 98.2, "y": 548.7}, "solved": False, "score": 0.1,
         "decision_time": 0.5}]}
    path = tmp_path / "r.jsonl"
    path.write_text(json.dumps(old) + "\n" + json.dumps(new) + "\n")
    a, b = read_results(path)
    assert attempt_action(a["attempts"][0]) == attempt_action(b["attempts"][0]) == \
        {"tool": "obj1", "x": 98.2, "y": 548.7}
    assert summarise([a, b], n_boot=0).row("a").n_levels == 1
    with pytest.raises(KeyError, match="no action"):
        attempt_action({"solved": True})


def test_archived_records_have_an_action(archives):
    from pik_kernel.bench.store import attempt_action

    rec = read_results(archives[0])[0]
    action = attempt_action(rec["attempts"][0])
    assert set(action) == {"tool", "x", "y"} and isinstance(action["x"], float)


def test_levels_from_puzzle_files(fake, tmp_path):
    from puzzles.families.vt.format import write_vt_level
    from puzzles.families.vt.library import load_puzzle_spec
    from puzzles.spec import save_spec

    mine = tmp_path / "mine.json"
    save_spec(load_puzzle_spec("Gap").model_copy(update={"name": "MyGap"}), mine)
    vt_file = tmp_path / "VTBasic.json"  # a Virtual Tools level file is named by its file
    write_vt_level(load_puzzle_spec("Basic"), vt_file)
    assert bench.level_sources(f"Basic,{mine},{vt_file}") == {
        "Basic": "Basic", "MyGap": str(mine.resolve()), "VTBasic": str(vt_file.resolve())}
    assert bench.load_puzzle(str(mine)).name == "MyGap"
    out = tmp_path / "r.jsonl"
    recs = run_benchmark(fake, ["Basic", str(mine), str(vt_file)], 2, out, n_jobs=1,
                         progress=False)
    assert sorted(keys(out)) == sorted(("fake", lvl, s) for lvl in ("Basic", "MyGap", "VTBasic")
                                       for s in range(2))
    by = {r["puzzle"]: r for r in recs}
    assert by["MyGap"]["puzzle_file"] == str(mine.resolve()) and "puzzle_file" not in by["Basic"]
    assert all(r["attempts_to_solve"] == fake_solve_at(r["puzzle"], r["seed"], 10) for r in recs)
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    with pytest.raises(BenchmarkError, match="cannot read level file"):
        bench.resolve_levels([str(bad)])
    with pytest.raises(BenchmarkError, match="no such file"):
        bench.resolve_levels([str(tmp_path / "missing.json")])
    other = tmp_path / "other.json"
    save_spec(load_puzzle_spec("Unbox").model_copy(update={"name": "MyGap"}), other)
    with pytest.raises(BenchmarkError, match="two different levels are named 'MyGap'"):
        bench.resolve_levels([str(mine), str(other)])
    res = runner.invoke(app, ["vt", "--agent", "fake", "--runs", "1", "--levels", str(bad),
                              "--out", str(tmp_path / "x.jsonl")])
    assert res.exit_code == 1 and "cannot read level file" in res.output


def test_zero_jobs_is_a_one_line_error(fake, tmp_path):
    out = tmp_path / "r.jsonl"
    with pytest.raises(BenchmarkError, match="not 0"):
        run_benchmark(fake, ["Basic"], 1, out, n_jobs=0)
    res = runner.invoke(app, ["vt", "--agent", "fake", "--runs", "1", "--levels", "Basic",
                              "--jobs", "0", "--out", str(out)])
    assert res.exit_code == 1 and "Traceback" not in res.output
    assert res.output.strip().splitlines() == [
        "Error: --jobs (n_jobs) must be a number of workers (1 or more) or negative (-1 = all "
        "cores), not 0"]
    assert not out.exists()


def test_manifest_matches_the_archives(archives):
    import shlex

    from pik_kernel.bench.manifest import describe_records, load_manifest

    manifest = load_manifest()
    by_file = {e.file: e for e in manifest.values()}
    assert len(by_file) == len(manifest)  # one entry per file
    assert sorted(by_file) == sorted(p.name for p in archives)  # and vice versa
    for path in archives:
        entry, facts = by_file[path.name], describe_records(read_results(path))
        assert (entry.label, entry.agent, entry.config, entry.runs, entry.seeds) == (
            facts["label"], facts["agent"], facts["config"], facts["runs"], facts["seeds"]), path
        assert entry.agent in AGENTS and entry.commit and entry.note.endswith(".")
        # the command makes this file: same agent, runs and label, --out is its source
        words = shlex.split(entry.command)
        assert words[:2] == ["pik-bench", "vt"], entry.command
        opts = {w: (words[i + 1] if i + 1 < len(words) and not words[i + 1].startswith("--")
                    else True) for i, w in enumerate(words) if w.startswith("--")}
        assert opts["--agent"] == entry.agent and int(opts["--runs"]) == entry.runs
        assert opts.get("--label", entry.agent) == entry.label
        assert Path(opts["--out"]).name + ".gz" == entry.file
        json.loads(opts.get("--config", "{}"))


def test_a_file_run_in_pieces_lists_its_configs_in_seed_order():
    from pik_kernel.bench.manifest import describe_records

    def rec(seed, config):
        return {"label": "x", "agent_key": "causal-pik", "puzzle": "Basic", "seed": seed,
                "config": config}

    pinned = {"effects": {"model": "simulator"}}
    assert describe_records([rec(0, {}), rec(1, {})])["config"] == {}
    facts = describe_records([rec(2, pinned), rec(0, {}), rec(1, {})])
    assert facts["config"] == [{}, pinned] and facts["runs"] == 3 and facts["seeds"] == (0, 2)
