#!/usr/bin/env python3
"""Feeds `reel` hostile and careless inputs on every surface and tallies what happened.

Each case runs `reel` with a time limit (a hang), an address-space limit of 4 GiB (an
exhausted memory aborts), and is judged by its exit: 0, 1 (a tree that failed), 2 (an
error) and 130/143/129 (a signal's halt) are fine; 101 is a panic; a signal or another code
an abort; the time limit a hang. An input error that does not name its file (a tree stopped at
run time names its node instead) is a "wrong message". docs/limits.md describes the limits these inputs meet.

    python3 scripts/hostile_inputs.py [--reel target/debug/reel] [--per-surface N] [--seed S]

Prints one line per surface (inputs, panics, aborts, hangs, wrong messages) and every failing
case with its command, so it can be run again by hand.
"""

import argparse
import os
import random
import resource
import struct
import subprocess
import sys
import tempfile
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FINE = {0, 1, 2, 129, 130, 143}


def limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))


def run(reel, args, timeout_s):
    try:
        p = subprocess.run([reel] + args, cwd=ROOT, capture_output=True, text=True, errors="replace", timeout=timeout_s, preexec_fn=limit_memory)
        return p.returncode, p.stderr
    except subprocess.TimeoutExpired:
        return None, ""


def mutate(text, rng):
    """One careless or hostile edit of a text file."""
    lines = text.splitlines()
    kind = rng.randrange(10)
    if kind == 0 and text:
        return text[: rng.randrange(len(text))]
    if kind == 1 and text:
        i = rng.randrange(len(text))
        return text[:i] + rng.choice(":-[]{}#&*!|>'\"\t\ufeff\x00") + text[i + 1 :]
    if kind == 2 and lines:
        del lines[rng.randrange(len(lines))]
        return "\n".join(lines) + "\n"
    if kind == 3 and lines:
        i = rng.randrange(len(lines))
        lines.insert(i, lines[i])
        return "\n".join(lines) + "\n"
    if kind == 4:
        nums = [i for i, ch in enumerate(text) if ch.isdigit()]
        if nums:
            i = rng.choice(nums)
            return text[:i] + rng.choice(["1e309", "-1e30", "NaN", ".inf", "-7", "99999999999999999999", "0x10", "1e-320"]) + text[i + 1 :]
    if kind == 5 and lines:
        i = rng.randrange(len(lines))
        lines[i] = lines[i].replace(":", "x:", 1)
        return "\n".join(lines) + "\n"
    if kind == 6:
        return "\ufeff" + text
    if kind == 7:
        return text + "\n---\n" + text
    if kind == 8 and lines:
        i = rng.randrange(len(lines))
        lines[i] = "    " * rng.randrange(1, 4) + lines[i]
        return "\n".join(lines) + "\n"
    return text + "\n" + rng.choice(["x: *nope", "&a [*a, *a]", "{", "[[[[[[[[[[", "'unterminated", "? complex key"]) + "\n"


def bombs():
    laughs = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}]\n" for i in range(8))
    doubling = "main: t0\ntrees:\n" + "".join(f"  t{i}:\n    sequence:\n      - subtree: {{tree: t{i + 1}}}\n      - subtree: {{tree: t{i + 1}}}\n" for i in range(20)) + "  t20:\n    always_success: {}\n"
    chain = "main: t0\ntrees:\n" + "".join(f"  t{i}:\n    subtree: {{tree: t{i + 1}}}\n" for i in range(3000)) + "  t3000:\n    always_success: {}\n"
    deep = "trees:\n  t:\n" + "".join("  " * (i + 2) + "inverter:\n" for i in range(400)) + "  " * 402 + "always_success: {}\n"
    wide = "trees:\n  t:\n    sequence:\n" + "".join(f"      - wait: {{name: w{i}, duration: 1ms}}\n" for i in range(10000))
    return [laughs + "trees:\n  t: {always_success: {}}\n", doubling, chain, deep, wide]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reel", default=os.path.join(ROOT, "target/debug/reel"))
    ap.add_argument("--per-surface", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=30.0)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    tmp = tempfile.mkdtemp(prefix="reel-hostile-")
    read = lambda p: open(os.path.join(ROOT, p), encoding="utf-8").read()
    trees = [read(p) for p in ["trees/grasp_thread.yaml", "trees/demo.yaml", "trees/needle_pickup.yaml", "trees/idioms/retry_with_backoff.yaml", "trees/idioms/try_catch_cleanup.yaml"] if os.path.exists(os.path.join(ROOT, p))]
    scene = read("scenes/medium-7.yaml")
    rules = read("trees/idioms/rules/substitution.yaml")
    mock = read("trees/tests/mocks/miss_once.yaml")
    test_file = read("trees/tests/idioms.yaml")

    surfaces = {}

    def case(surface, name, text, args_of, names_file=True):
        path = os.path.join(tmp, f"{surface}-{len(surfaces.get(surface, []))}-{name}")
        if text is not None:
            with open(path, "w", encoding="utf-8", errors="surrogatepass") as f:
                f.write(text)
        surfaces.setdefault(surface, []).append((args_of(path), path if names_file and text is not None else None))

    for i in range(a.per_surface):
        t = mutate(rng.choice(trees), rng)
        case("tree check", "t.yaml", t, lambda p: ["check", p])
        case("tree run", "t.yaml", t, lambda p: ["run", p, "--backend", "none", "--quiet"])
        case("scene", "s.yaml", mutate(scene, rng), lambda p: ["sim", "render", p, "--out", p + ".out"])
        case("substitution", "r.yaml", mutate(rules, rng), lambda p: ["run", "trees/demo.yaml", "--backend", "none", "--quiet", "--substitute", p])
        case("mock script", "m.yaml", mutate(mock, rng), lambda p: ["run", "trees/grasp_thread.yaml", "--quiet", "--mock", p])
        case("test file", "x.yaml", mutate(test_file, rng), lambda p: ["test", p])
    for b in bombs():
        case("tree check", "bomb.yaml", b, lambda p: ["check", p])
        case("tree run", "bomb.yaml", b, lambda p: ["run", p, "--backend", "none", "--quiet"])
    for dev in ["/dev/zero", "/dev/null", "/tmp", "/no/such/file.yaml"]:
        case("tree check", "dev", None, lambda p, d=dev: ["check", d], names_file=False)
        case("substitution", "dev", None, lambda p, d=dev: ["run", "trees/demo.yaml", "--backend", "none", "--substitute", d], names_file=False)
    flags = [["--time-scale", v] for v in ["1e-300", "1e300", "-1", "NaN", "inf", "0"]] + [["--max-rate", v] for v in ["1e-300", "-5", "NaN"]] + [["--seed", v] for v in ["-1", "1e3", "18446744073709551616"]]
    for f in flags:
        case("CLI flags", "flag", None, lambda p, f=f: ["run", "trees/demo.yaml", "--backend", "none", "--quiet"] + f, names_file=False)
    for f in [["--n", "0"], ["--shard", "0/0"], ["--shard", "5/2"], ["--jobs", "100000"], ["--setup", "everything"]]:
        case("CLI flags", "flag", None, lambda p, f=f: ["trials", "--tree", "trees/demo.yaml", "--out", p + ".trials"] + f, names_file=False)
    # PNG headers claiming huge images, and garbage, as mock camera frames.
    for w, h in [(30000, 30000), (0, 0), (1, 1 << 31)]:
        def chunk(kind, data):
            return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
        png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) + chunk(b"IDAT", b"") + chunk(b"IEND", b"")
        p = os.path.join(tmp, f"img-{w}x{h}.png")
        open(p, "wb").write(png)
        script = f"camera:\n  frames:\n    - {{left: {p}, right: {p}}}\n"
        case("images", "m.yaml", script, lambda q: ["run", "trees/grasp_thread.yaml", "--quiet", "--mock", q], names_file=False)

    print(f"{'surface':<14} {'inputs':>6} {'panics':>6} {'aborts':>6} {'hangs':>6} {'wrong messages':>15}")
    failures = []
    totals = [0, 0, 0, 0, 0]
    for surface, cases in surfaces.items():
        counts = [len(cases), 0, 0, 0, 0]
        for args, named in cases:
            code, err = run(a.reel, args, a.timeout)
            what = None
            if code is None:
                what, k = "hang", 3
            elif code == 101 or "panicked" in err:
                what, k = "panic", 1
            elif code not in FINE:
                what, k = f"abort (exit {code})", 2
            # a load error names the file; a tree stopped at run time names its node instead
            elif code == 2 and named and os.path.basename(named) not in err and "stopped: " not in err:
                what, k = "message names no file", 4
            if what:
                counts[k] += 1
                failures.append((surface, what, args, err.strip().splitlines()[-3:] if err else []))
        totals = [x + y for x, y in zip(totals, counts)]
        print(f"{surface:<14} {counts[0]:>6} {counts[1]:>6} {counts[2]:>6} {counts[3]:>6} {counts[4]:>15}")
    print(f"{'all':<14} {totals[0]:>6} {totals[1]:>6} {totals[2]:>6} {totals[3]:>6} {totals[4]:>15}")
    for surface, what, args, tail in failures:
        print(f"\n{surface}: {what}: reel {' '.join(args)}")
        for l in tail:
            print(f"    {l[:200]}")
    print(f"\ninputs kept in {tmp}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
