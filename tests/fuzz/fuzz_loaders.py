"""Fuzz rkarm's file loaders: method files and scenario files, generated and mutated.

    python tests/fuzz/fuzz_loaders.py --count 20000 --workers 2 --seed 1

Case i is generated from (seed, i) alone, so any case can be regenerated (``--only I``). Half of the
cases are mutations of the shipped files (methods/**/*.toml, python/rkarm/scenarios/*.toml: flipped
bytes, dropped, duplicated or swapped lines, values swapped for strange ones: NaN, huge, negative,
strings, deep nesting, non-UTF-8 bytes, truncation), the rest are written from scratch (the known keys
with values of random types and shapes). Each case goes through a loader (``Method.from_toml_text``,
``Method.from_toml`` from a temporary file, or ``rkarm.load_scenario`` from a temporary file) and is
counted as:

- accepted: the loader returned;
- rejected: it raised an ``rkarm.errors.RkarmError`` (the contract: a clear error);
- crash: any other exception (the first examples are saved to ``--out``);
- panic: ``rkarm.errors.InternalError`` (a caught Rust panic);
- hang: the case ran longer than ``--timeout`` seconds (its worker process is killed and replaced);
- died: the worker process died (a segfault, a stack overflow, an abort).

The summary table gives the counts per loader and the throughput. The exit status is 1 if there was a
crash, a panic, a hang or a death, else 0.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import random
import shutil
import sys
import tempfile
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
OUTCOMES = ("accepted", "rejected", "crash", "panic", "hang", "died")
BAD = ("crash", "panic", "hang", "died")
REPORT_EVERY = 200  # cases between two reports of a worker (what a killed worker loses and redoes)


# ----------------------------------------------------------------------------------------------------
# The corpus and the generators (pure functions of a random.Random)


def corpus() -> dict[str, list[tuple[str, bytes]]]:
    """The shipped files, by loader kind."""
    methods = sorted((ROOT / "methods").rglob("*.toml"))
    scenarios = sorted((ROOT / "python" / "rkarm" / "scenarios").glob("*.toml"))
    return {
        "method": [(str(p.relative_to(ROOT)), p.read_bytes()) for p in methods],
        "scenario": [(str(p.relative_to(ROOT)), p.read_bytes()) for p in scenarios],
    }


def _deep(rng: random.Random) -> str:
    depth = rng.choice([3, 40, 200, 5000])
    return "[" * depth + "]" * depth if rng.random() < 0.7 else "{a=" * depth + "1" + "}" * depth


STRANGE_SCALARS = [
    '"nan"', '"NaN"', '"inf"', '"-inf"', "nan", "inf", "-inf", '"1e400"', '"-1e400"', '"1e-400"', "1e400",
    '"1e999999999"', '"1e-999999999"', '"1/0"', '"0/0"', '"1//2"', '""', '" "', '"1 / 2"', '"１"', '"٣"',
    '"1_000"', '"0x10"', '"+-1"', '"1e"', '"e5"', '"."', '"-"', '"1/2/3"', '"0.5/2"', "-1", "0", "1", "2",
    "-9223372036854775808", "9223372036854775807", "18446744073709551616", "1.5", "-0.0", "1e308", "true",
    "false", "1979-05-27", "1979-05-27T07:32:00Z", '"x"', '"RK4"', "[]", "[[]]", '["1"]', "{}", "{a = 1}",
    '"' + "9" * 5000 + '"', '"0.' + "1" * 3000 + '"', '"' + "x" * 10_000 + '"', '"1' + "0" * 999 + '/3"',
]  # fmt: skip


def strange_value(rng: random.Random) -> str:
    r = rng.random()
    if r < 0.08:
        return _deep(rng)
    if r < 0.2:
        n = rng.choice([0, 1, 2, 3, 7, 50])
        items = (
            strange_value(rng) if rng.random() < 0.3 else f'"{rng.randint(-9, 9)}/{rng.randint(1, 9)}"'
            for _ in range(n)
        )
        return "[" + ", ".join(items) + "]"
    if r < 0.3:
        return str(rng.choice([-1, 0, 1, 2, 3, 4, 5, 13, 14, 15, 16, 100, 10**6, 10**12, 2**63 - 1]))
    return rng.choice(STRANGE_SCALARS)


def mutate(rng: random.Random, data: bytes) -> bytes:
    """One to four random mutations of a file's bytes."""
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(9)
        lines = data.split(b"\n")
        if op == 0 and data:  # flip a bit
            i = rng.randrange(len(data))
            data = data[:i] + bytes([data[i] ^ (1 << rng.randrange(8))]) + data[i + 1 :]
        elif op == 1:  # insert a byte, often not UTF-8
            i = rng.randrange(len(data) + 1)
            b = rng.choice([b"\xff", b"\xc3", b"\x00", b"[", b"]", b"{", b'"', b"=", b"\n", b"#"])
            b = bytes([rng.randrange(256)]) if rng.random() < 0.3 else b
            data = data[:i] + b + data[i:]
        elif op == 2 and len(lines) > 1:  # drop a line
            del lines[rng.randrange(len(lines))]
            data = b"\n".join(lines)
        elif op == 3:  # duplicate a line
            i = rng.randrange(len(lines))
            lines.insert(i, lines[i])
            data = b"\n".join(lines)
        elif op == 4 and len(lines) > 1:  # swap two lines
            i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
            data = b"\n".join(lines)
        elif op in (5, 6, 7):  # a value swapped for a strange one (the commonest and most telling mutation)
            candidates = [k for k, ln in enumerate(lines) if b"=" in ln and not ln.lstrip().startswith(b"#")]
            if candidates:
                k = rng.choice(candidates)
                key = lines[k].split(b"=", 1)[0]
                lines[k] = key + b"= " + strange_value(rng).encode()
                data = b"\n".join(lines)
        elif op == 8 and data:  # truncate
            data = data[: rng.randrange(len(data))]
    return data


METHOD_KEYS = {
    "name": "str", "family": "family", "aliases": "strs", "title": "str", "stages": "int", "claimed_order": "int",
    "source": "str", "tolerance": "num", "c": "nums", "b": "nums", "A": "matrix", "embedded": "embedded",
    "dense": "dense", "mean": "mean", "a": "nums", "alpha": "nums", "beta2": "num", "measured": "table",
}  # fmt: skip
SCENARIO_KEYS = {
    "name": "str", "kind": "kind", "title": "str", "source": "str", "notes": "str", "arm": "table",
    "controller": "table", "target": "table", "initial": "table", "simulation": "table", "outputs": "table",
}  # fmt: skip
SUBKEYS = [
    "masses", "lengths", "com", "inertias", "gravity", "law", "kp", "ki", "kd", "theta", "dtheta", "path",
    "duration", "e", "t_span", "method", "h", "rtol", "atol", "t_eval", "format", "A10", "A11", "B10", "T1",
    "friction", "integral", "torque_limit", "rk4", "dopri5",
]  # fmt: skip


def _num(rng: random.Random) -> str:
    r = rng.random()
    if r < 0.6:
        return f'"{rng.randint(-5, 5)}/{rng.randint(1, 12)}"'
    if r < 0.75:
        return f'"{rng.uniform(-2, 2):.{rng.randint(1, 40)}f}"'
    if r < 0.85:
        return str(rng.randint(-3, 3))
    return strange_value(rng)


def _value(rng: random.Random, form: str, s: int) -> str:
    if rng.random() < 0.1:
        return strange_value(rng)
    if form == "str":
        return rng.choice(['"m"', '"RK4"', '"x y"', '""', '"\\u00e9"', "'lit'"])
    if form == "int":
        return str(rng.choice([s, s, 1, 2, 4, 0, -1, 14, 15, 99]))
    if form == "family":
        return rng.choice(['"explicit"', '"nonlinear-mean"', '"limiting"', '"implicit"', "3"])
    if form == "kind":
        return rng.choice(['"chain"', '"reduced-arm"', '"other"'])
    if form == "mean":
        return rng.choice(['"arithmetic"', '"geometric"', '"harmonic"', '"centroidal"', '"cubic"'])
    if form == "strs":
        return "[" + ", ".join(rng.choice(['"a"', '"RKAM"', "1"]) for _ in range(rng.randint(0, 3))) + "]"
    if form == "num":
        return _num(rng)
    if form == "nums":
        n = s if rng.random() < 0.8 else rng.randint(0, s + 2)
        return "[" + ", ".join(_num(rng) for _ in range(n)) + "]"
    if form == "matrix":
        rows = [
            "[" + ", ".join(_num(rng) for _ in range(i if rng.random() < 0.8 else rng.randint(0, s))) + "]"
            for i in range(s if rng.random() < 0.85 else rng.randint(0, s + 2))
        ]
        return "[" + ", ".join(rows) + "]"
    if form == "embedded":
        return "[{order = " + str(rng.randint(0, 6)) + ", b = " + _value(rng, "nums", s) + "}]"
    if form == "dense":
        return "{order = " + str(rng.randint(0, 5)) + ", P = " + _value(rng, "matrix", s) + "}"
    # a table of sub-keys with numbers, lists or strings
    keys = rng.sample(SUBKEYS, rng.randint(0, 5))
    parts = []
    for k in keys:
        v = rng.choice(
            [
                str(rng.uniform(-10, 10)),
                str(rng.randint(-3, 30)),
                "[" + ", ".join(str(rng.uniform(-2, 2)) for _ in range(rng.randint(0, 7))) + "]",
                '"pid"',
                '"RK4"',
                '"quintic"',
                strange_value(rng),
            ]
        )
        parts.append(f"{k} = {v}")
    return "{" + ", ".join(parts) + "}"


def from_scratch(rng: random.Random, kind: str) -> bytes:
    """A file of known keys (some dropped, some unknown added) with values of random forms."""
    schema = METHOD_KEYS if kind == "method" else SCENARIO_KEYS
    s = rng.randint(1, 6)
    lines = []
    for key, form in schema.items():
        if rng.random() < 0.75:
            lines.append(f"{key} = {_value(rng, form, s)}")
    if rng.random() < 0.1:
        lines.append(f"{rng.choice(['bogus', 'Stages', 'b ', 'A.x'])} = {strange_value(rng)}")
    rng.shuffle(lines)
    text = "\n".join(lines)
    return text.encode("utf-8") if rng.random() < 0.97 else text.encode("utf-16")


KINDS = ("method", "scenario")


def generate(
    seed: int, index: int, files: dict[str, list[tuple[str, bytes]]], kinds: tuple[str, ...] = KINDS
) -> tuple[str, str, bytes]:
    """Case `index`: (loader kind, how it was made, the file's bytes)."""
    rng = random.Random(seed * 1_000_003 + index)
    kind = "method" if rng.random() < 0.6 else "scenario"
    if kind not in kinds:
        kind = kinds[0]
    if rng.random() < 0.5:
        name, data = rng.choice(files[kind])
        return kind, f"mutation of {name}", mutate(rng, data)
    return kind, "from scratch", from_scratch(rng, kind)


# ----------------------------------------------------------------------------------------------------
# One case through its loader


def run_case(kind: str, data: bytes, tmp: Path, via_file: bool) -> tuple[str, str]:
    """(outcome, exception summary) of loading one file."""
    import rkarm
    from rkarm import errors

    try:
        if kind == "method":
            if via_file:
                path = tmp / "case.toml"
                path.write_bytes(data)
                rkarm.Method.from_toml(path)
            else:
                rkarm.Method.from_toml_text(data.decode("utf-8"), origin="case.toml")
        else:
            path = tmp / "case.toml"
            path.write_bytes(data)
            rkarm.load_scenario(path)
    except errors.InternalError as e:
        return "panic", f"InternalError: {e}"
    except errors.RkarmError:
        return "rejected", ""
    except BaseException as e:
        if isinstance(e, KeyboardInterrupt) and not isinstance(e, errors.Interrupted):
            raise
        return "crash", f"{type(e).__name__}: {str(e)[:300]}\n{traceback.format_exc(limit=6)}"
    return "accepted", ""


def scratch_dir() -> Path:
    """A folder for the case files, in memory where there is one (a disk write costs ms per case)."""
    shm = Path("/dev/shm")
    return Path(tempfile.mkdtemp(prefix="rkarm-fuzz-", dir=shm if shm.is_dir() and os.access(shm, os.W_OK) else None))


def loader_of(kind: str, data: bytes, index: int, via_file_every: int) -> str:
    """Which loader case `index` goes through: a method file's text, a method file, a scenario file."""
    if kind == "scenario":
        return "scenario"
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return "method file"  # bytes that are not text can only come from a file
    return "method file" if index % via_file_every == 0 else "method text"


def worker(
    seed: int,
    indices: list[int],
    skip: set[int],
    conn: Any,
    current: Any,
    started: Any,
    via_file_every: int,
    kinds: tuple[str, ...],
) -> None:
    """Run the cases `indices` (but not `skip`), reporting counts every REPORT_EVERY cases."""
    import rkarm

    # the one-off costs (the registry's exact checks, the scenario modules' imports) before any clock starts
    rkarm.method("RK4")
    rkarm.load_scenario(ROOT / "python" / "rkarm" / "scenarios" / "reduced-arm.toml")
    files = corpus()
    tmp = scratch_dir()
    counts: Counter[tuple[str, str]] = Counter()
    examples: list[dict[str, Any]] = []
    done = 0
    for n, i in enumerate(indices):
        if i in skip:
            continue
        kind, how, data = generate(seed, i, files, kinds)
        loader = loader_of(kind, data, i, via_file_every)
        via_file = loader != "method text"
        current.value, started.value = i, time.monotonic()
        outcome, what = run_case(kind, data, tmp, via_file)
        started.value = 0.0
        counts[(loader, outcome)] += 1
        if outcome in BAD and len(examples) < 20:
            examples.append({"index": i, "loader": loader, "how": how, "outcome": outcome, "what": what, "data": data})
        done += 1
        if done % REPORT_EVERY == 0 or n == len(indices) - 1:
            conn.send(("report", indices[n], dict(counts), examples))
            counts, examples = Counter(), []
    conn.send(("finished", None, dict(counts), examples))
    shutil.rmtree(tmp, ignore_errors=True)


# ----------------------------------------------------------------------------------------------------
# The parent: workers, hang detection, the summary


class Slot:
    """One worker process and the cases it still owes."""

    def __init__(
        self, ctx: Any, seed: int, indices: list[int], skip: set[int], via_file_every: int, kinds: tuple[str, ...]
    ) -> None:
        self.indices, self.skip = indices, skip
        self.current = ctx.Value("q", -1, lock=False)
        self.started = ctx.Value("d", 0.0, lock=False)
        self.conn, child = ctx.Pipe(duplex=False)
        self.proc = ctx.Process(
            target=worker,
            args=(seed, indices, skip, child, self.current, self.started, via_file_every, kinds),
            daemon=True,
        )
        self.proc.start()
        child.close()
        self.reported_upto = -1  # position in `indices` of the last case covered by a report


def save_example(out: Path, ex: dict[str, Any]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    stem = f"{ex['outcome']}-{ex['index']}"
    (out / f"{stem}.toml").write_bytes(ex["data"])
    (out / f"{stem}.txt").write_text(f"case {ex['index']} ({ex['loader']}, {ex['how']})\n{ex['what']}\n")


def run(
    count: int,
    workers: int,
    seed: int,
    timeout: float,
    out: Path,
    via_file_every: int,
    first: int = 0,
    kinds: tuple[str, ...] = KINDS,
) -> dict[str, Any]:
    ctx = mp.get_context("fork" if sys.platform != "win32" else "spawn")
    cases = list(range(first, first + count))
    chunks = [cases[w::workers] for w in range(workers)]
    slots = [Slot(ctx, seed, chunk, set(), via_file_every, kinds) for chunk in chunks if chunk]
    totals: Counter[tuple[str, str]] = Counter()
    saved = 0
    t0 = time.monotonic()

    def record(examples: list[dict[str, Any]]) -> None:
        nonlocal saved
        for ex in examples:
            if saved < 50:
                save_example(out, ex)
                saved += 1

    while slots:
        for slot in list(slots):
            while slot.conn.poll():
                try:
                    tag, last, counts, examples = slot.conn.recv()
                except EOFError:
                    break
                totals.update(counts)
                record(examples)
                if tag == "report":
                    slot.reported_upto = slot.indices.index(last)
                if tag == "finished":
                    slot.proc.join()
                    slots.remove(slot)
                    break
            if slot not in slots:
                continue
            started, current = slot.started.value, slot.current.value
            hung = started > 0 and time.monotonic() - started > timeout
            died = not slot.proc.is_alive() and not slot.conn.poll()
            if hung or died:
                outcome = "hang" if hung else "died"
                if hung:
                    slot.proc.kill()
                slot.proc.join()
                kind, how, data = generate(seed, current, corpus(), kinds)
                loader = loader_of(kind, data, current, via_file_every)
                totals[(loader, outcome)] += 1
                what = f"over {timeout} s" if hung else f"worker exit code {slot.proc.exitcode}"
                ex = {"index": current, "loader": loader, "how": how, "outcome": outcome, "what": what, "data": data}
                record([ex])
                rest = slot.indices[slot.reported_upto + 1 :]
                slots.remove(slot)
                if rest:
                    slots.append(Slot(ctx, seed, rest, slot.skip | {current}, via_file_every, kinds))
        time.sleep(0.02)
    elapsed = time.monotonic() - t0
    return {"totals": totals, "elapsed": elapsed, "count": count}


def summary(result: dict[str, Any]) -> str:
    totals: Counter[tuple[str, str]] = result["totals"]
    loaders = sorted({loader for loader, _ in totals})
    width = max([len(x) for x in loaders] + [7])
    head = f"{'loader':<{width}} " + " ".join(f"{o:>9}" for o in OUTCOMES) + f" {'total':>9}"
    lines = [head, "-" * len(head)]
    for loader in [*loaders, "all"]:
        row = [sum(v for (ld, o), v in totals.items() if o == oc and loader in (ld, "all")) for oc in OUTCOMES]
        lines.append(f"{loader:<{width}} " + " ".join(f"{v:>9}" for v in row) + f" {sum(row):>9}")
    n = sum(totals.values())
    lines.append(f"{n} cases in {result['elapsed']:.1f} s: {n / max(result['elapsed'], 1e-9):.0f} cases/s")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--count", type=int, default=1000, help="number of cases (default 1000)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--seed", type=int, default=0, help="seed: case i is a function of (seed, i)")
    ap.add_argument("--first", type=int, default=0, help="index of the first case (default 0)")
    ap.add_argument("--timeout", type=float, default=2.0, help="seconds after which a case counts as a hang")
    ap.add_argument("--out", type=Path, default=Path("fuzz-findings"), help="folder for the first bad cases")
    ap.add_argument("--via-file-every", type=int, default=10, help="every k-th UTF-8 method case goes through a file")
    ap.add_argument("--only", type=int, default=None, help="run case I alone, in this process, and print it")
    ap.add_argument("--kinds", default="method,scenario", help="loaders to fuzz: method, scenario or both (default)")
    args = ap.parse_args(argv)
    kinds = tuple(k.strip() for k in args.kinds.split(",") if k.strip())
    if not kinds or any(k not in KINDS for k in kinds):
        ap.error(f"--kinds: a comma-separated list of {', '.join(KINDS)}")
    if args.count < 0 or args.workers < 1 or args.timeout <= 0 or args.via_file_every < 1:
        ap.error("--count must be >= 0, --workers and --via-file-every >= 1, --timeout > 0")
    if args.only is not None:
        kind, how, data = generate(args.seed, args.only, corpus(), kinds)
        print(f"case {args.only}: {kind}, {how}\n{data[:2000]!r}")
        tmp = scratch_dir()
        print(run_case(kind, data, tmp, via_file=True))
        return 0
    result = run(args.count, args.workers, args.seed, args.timeout, args.out, args.via_file_every, args.first, kinds)
    print(summary(result))
    bad = sum(v for (_, o), v in result["totals"].items() if o in BAD)
    if bad:
        print(f"{bad} bad cases; the first examples are in {args.out}/")
    return 1 if bad else 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.exit(main())
