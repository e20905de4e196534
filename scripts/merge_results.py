r"""Merge results files of one label into an archive, keeping only complete seeds.

A long benchmark is often run in pieces (a continuation from ``--seed K``, from a later commit
whose records name more settings fields, so that ``pik-bench`` refuses to resume into the old
file). This joins the pieces: records are taken in the order given, a run that appears twice
must have the same actions and outcomes in both (else the merge stops, naming it), and a seed
is kept only if every level has it. Lines are copied byte for byte, so archived records are
not rewritten. With ``--keep-earlier``, a repeated run that differs keeps its earlier copy and
is listed instead (pieces made on two machines, whose floating point can part).

    .venv/bin/python scripts/merge_results.py docs/results/vt-causal-pik.jsonl.gz \
        results/vt-causal-pik-29-99.jsonl --out docs/results/vt-causal-pik.jsonl.gz
"""

from __future__ import annotations

import argparse
import gzip
import json
import sys
from pathlib import Path

from pik_kernel.bench.store import attempt_action, record_key


def _lines(path: Path) -> list[bytes]:
    data = path.read_bytes()
    data = gzip.decompress(data) if path.suffix == ".gz" else data
    if not data.endswith(b"\n"):  # a run cut short while being written: drop it
        data = data[: data.rfind(b"\n") + 1]
    return [line for line in data.split(b"\n") if line.strip()]


def _outcome(record: dict) -> list:
    return [(attempt_action(a), a.get("solved"), a.get("score")) for a in record["attempts"]]


def merge(paths: list[Path], keep_earlier: bool = False) -> tuple[list[bytes], dict]:
    r"""The merged lines and what was kept.

    Args:
        paths: results files (``.jsonl`` or ``.jsonl.gz``) of one label, earliest first.
        keep_earlier: keep the earlier copy of a repeated run that differs (and list it in
            ``info["differ"]``) instead of stopping.

    Returns:
        ``(lines, info)``: the kept lines, and ``{"levels", "seeds", "repeats", "differ",
        "dropped"}``.

    Raises:
        SystemExit: a record is unreadable, the files hold several labels, or a repeated run
            differs (without ``keep_earlier``).
    """
    kept: dict[tuple, tuple[bytes, dict]] = {}
    repeats, differ = 0, []
    for path in paths:
        for i, line in enumerate(_lines(path), 1):
            try:
                record = json.loads(line)
                key = record_key(record)
            except (ValueError, KeyError, TypeError) as err:
                sys.exit(f"{path}: record {i} is unreadable ({err})")
            if key in kept:
                if _outcome(kept[key][1]) == _outcome(record):
                    repeats += 1
                elif keep_earlier:
                    differ.append(key)
                else:
                    sys.exit(f"{path}: run {key} differs from the earlier copy")
                continue
            kept[key] = (line, record)
    labels = {k[0] for k in kept}
    if len(labels) != 1:
        sys.exit(f"the files hold several labels: {sorted(labels)}")
    levels = sorted({k[1] for k in kept})
    seeds = sorted({k[2] for k in kept})
    complete = {s for s in seeds if all((*labels, lvl, s) in kept for lvl in levels)}
    lines = [line for key, (line, _) in kept.items() if key[2] in complete]
    return lines, {"levels": len(levels), "seeds": sorted(complete), "repeats": repeats,
                   "differ": differ, "dropped": sorted(set(seeds) - complete)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("inputs", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, required=True, help="a .jsonl.gz archive")
    parser.add_argument("--keep-earlier", action="store_true",
                        help="keep the earlier copy of a repeated run that differs")
    args = parser.parse_args(argv)
    lines, info = merge(args.inputs, args.keep_earlier)
    seeds = info["seeds"]
    differ = ""
    if info["differ"]:
        differ = f", {len(info['differ'])} differ (earlier copy kept): " + ", ".join(
            f"{lvl} seed {s}" for _, lvl, s in info["differ"])
    print(f"{info['levels']} levels, {len(seeds)} complete seeds ({seeds[0]}-{seeds[-1]}), "
          f"{info['repeats']} repeated runs identical{differ}, incomplete seeds dropped: "
          f"{info['dropped'] or 'none'}")
    if seeds != list(range(seeds[0], seeds[-1] + 1)):
        print("warning: the kept seeds are not contiguous", file=sys.stderr)
    args.out.write_bytes(gzip.compress(b"\n".join(lines) + b"\n", mtime=0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
