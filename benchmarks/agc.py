"""Speed of the AGC emulator: emulated AGC seconds per wall second, and MIPS.

    .venv/bin/python benchmarks/agc.py [--rope FILE] [--seconds 60]

Cases (Luminary 099 unless --rope): the idle loop after a cold start; a busy executive (the V35E
lamp test, then V16N65E monitoring the clock once a second); the same in small steps (the cost
of returning to Python, as a closed loop calling the computer every 10 ms would); and a tight
two-instruction loop (the interpreter's bare dispatch cost). Also: where the AGC's own time goes
(sampled: interrupt service routines versus jobs versus the idle job's loop), and the first-call
compile time. Prints wall time and process CPU time (the machine may be shared).
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time
from pathlib import Path

import numpy as np

from apollo_descent.agc import cpu
from apollo_descent.agc.computer import Computer

ROOT = Path(__file__).resolve().parents[1]


def _default_rope() -> Path:
    env = os.environ.get("APOLLO_DESCENT_ROPE")
    if env:
        p = Path(env)
        return p / "Luminary099.binsource" if p.is_dir() else p
    return (ROOT / ".." / "shared" / "rope" / "Luminary099.binsource").resolve()


def _measure(c: Computer, seconds: float, chunk_s: float):
    n0 = int(c.S[cpu.NINSTR])
    w0, p0 = time.perf_counter(), time.process_time()
    c.run_for(seconds, chunk_s=chunk_s)
    wall, cpu_s = time.perf_counter() - w0, time.process_time() - p0
    n = int(c.S[cpu.NINSTR]) - n0
    return wall, cpu_s, n


def _line(name, seconds, wall, cpu_s, n):
    print(f"{name:<44} {seconds:6.1f} AGC s  wall {wall:7.3f} s  cpu {cpu_s:7.3f} s  "
          f"{seconds / wall:8.0f}x real time (cpu {seconds / cpu_s:8.0f}x)  "
          f"{n / wall / 1e6:6.1f} MIPS (cpu {n / cpu_s / 1e6:6.1f})  {n / seconds / 1e3:5.1f} k instr per AGC s")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rope", default=str(_default_rope()))
    ap.add_argument("--seconds", type=float, default=60.0)
    args = ap.parse_args(argv)
    if not Path(args.rope).is_file():
        print(f"no rope at {args.rope}: pass --rope or set APOLLO_DESCENT_ROPE", file=sys.stderr)
        return 2
    T = args.seconds
    t0 = time.perf_counter()
    c = Computer(args.rope)
    print(f"rope {args.rope}; first Computer (compile or cache load + cold start): "
          f"{time.perf_counter() - t0:.1f} s wall")
    c.run_for(2.0)

    _line("idle loop, 0.1 s steps", T, *_measure(c, T, 0.1))
    _line("idle loop, one call", T, *_measure(c, T, T + 1))
    _line("idle loop, 10 ms steps (closed-loop-like)", T / 4, *_measure(c, T / 4, 0.01))

    c.type("V35E")
    _line("busy: V35E lamp test (5 s)", 5.0, *_measure(c, 5.0, 0.1))
    c.type("V16N65E")
    _line("busy: V16N65E clock monitor", T, *_measure(c, T, 0.1))
    print(f"  after the runs: alarms {c.alarms() or 'none'}, restarts {c.restarts() or 'none'}")

    # the bare interpreter: two instructions (CA 0067, TCF back) forever, interrupts inhibited
    fixed = np.zeros(36 * 1024, dtype=np.int32)
    E, F, C, S, P, OUT, DL = cpu.new_state(fixed)
    F[2048 + 0o100: 2048 + 0o103] = [0o4, 0o30067, 0o14101]
    cpu.power_on(E, C, S)
    S[cpu.ALARMS] = 0
    E[5] = 0o4100
    n_mct = int(T / cpu.MCT_SECONDS)
    w0, p0 = time.perf_counter(), time.process_time()
    cpu.run(E, F, C, S, P, OUT, DL, n_mct)
    _line("bare dispatch: CA/TCF loop", T, time.perf_counter() - w0, time.process_time() - p0, int(S[cpu.NINSTR]))

    # where the AGC's time goes (Luminary idle, then with V16N65E): sample (FB, Z, in-ISR)
    for label, keys in (("idle", None), ("V16N65E", "V16N65E")):
        d = Computer(args.rope)
        if keys:
            d.type(keys)
        hist = collections.Counter()
        isr = 0
        samples = 20000
        for _ in range(samples):
            d.step(97)
            isr += int(d.S[cpu.INISR])
            hist[(int(d.E[4]) >> 10, int(d.E[5]))] += 1
        top = hist.most_common(8)
        share = sum(n for _, n in top) / samples
        print(f"AGC time, {label}: {100 * isr / samples:.1f}% in interrupt routines; the 8 most frequent "
              f"(bank, Z) hold {100 * share:.0f}% of the samples: "
              + ", ".join(f"{fb:02o},{z:04o}" for (fb, z), _ in top))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
