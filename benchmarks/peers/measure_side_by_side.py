#!/usr/bin/env python3
"""Side-by-side timing of the double-mass master (issue 5, docs/benchmarks.md): Siconos 4.4 Moreau-Jean
(siconos_double_mass, this directory) and impactkit's simulate/observe with --integrator exact | cvode |
timestep, all over 1000 s at h = 1e-4 for the steppers.

Usage: benchmarks/peers/measure_side_by_side.py [REPETITIONS] [--long] [--build DIR]
  REPETITIONS  passes over the short runs (default 3): Siconos over 200 s (default OpenBLAS threading and
               OPENBLAS_NUM_THREADS=1) and the eight impactkit runs;
  --long       then Siconos over 1000 s, both settings (~40 s each on a quiet 2-core machine);
  --build DIR  the build tree with cli/impactkit and benchmarks/peers/siconos_double_mass (default: build).
One line per run: the 1-min load average, process wall and user+sys CPU (/usr/bin/time), and the internal
time (impactkit: summary.json wall_time_s; Siconos: its stepping loop). Run directories go to a temporary
directory that is removed at the end.
"""
import json
import os
import re
import subprocess
import sys
import tempfile

STEPS_1000S = 10_000_000  # 1000 s at h = 1e-4


def fail(message):
    sys.exit(f"measure_side_by_side.py: {message}")


def parse_args(argv):
    reps, long_runs, build = 3, False, "build"
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--long":
            long_runs = True
        elif a == "--build":
            if i + 1 >= len(argv):
                fail("--build: missing directory")
            build = argv[i + 1]
            i += 1
        elif a.isdigit() and int(a) > 0:
            reps = int(a)
        else:
            fail(f"unknown argument '{a}' (usage: [REPETITIONS] [--long] [--build DIR])")
        i += 1
    return reps, long_runs, build


def load():
    with open("/proc/loadavg") as f:
        return f.read().split()[0]


def timed(cmd, env=None):
    """Runs cmd under /usr/bin/time; returns (stdout, wall s, user + sys s)."""
    full_env = dict(os.environ)
    full_env.update(env or {})
    r = subprocess.run(["/usr/bin/time", "-f", "TIME %e %U %S"] + cmd, capture_output=True, text=True,
                       env=full_env)
    if r.returncode != 0:
        fail(f"'{' '.join(cmd)}' exited with {r.returncode}: {r.stderr.strip()}")
    m = re.search(r"TIME (\S+) (\S+) (\S+)", r.stderr)
    return r.stdout, float(m.group(1)), float(m.group(2)) + float(m.group(3))


def impactkit(build, tmp, label, args, steps=None):
    out = os.path.join(tmp, re.sub(r"\W+", "_", label))
    _, wall, cpu = timed([f"{build}/cli/impactkit"] + args +
                         ["--example", "double-mass", "--t-end", "1000", "--dt-output", "1", "--no-figure",
                          "--quiet", "--out", out])
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    inner = s["wall_time_s"]
    per = f" {1e6 * inner / steps:.3f} us/step" if steps else ""
    print(f"{label:32s} load {load():5s} proc wall {wall:7.2f} cpu {cpu:7.2f}  internal wall {inner:8.4f} s"
          f"{per}  status {s['status']} events {s['events']}", flush=True)


def siconos(build, label, t_end, env=None):
    out, wall, cpu = timed([f"{build}/benchmarks/peers/siconos_double_mass", "--t-end", str(t_end), "--step",
                            "1e-4"], env)
    loop_wall = float(re.search(r"wall time\s+(\S+)", out).group(1))
    loop_cpu = float(re.search(r"cpu time\s+(\S+)", out).group(1))
    steps = int(re.search(r"steps\s+(\d+)", out).group(1))
    impacts = re.search(r"impacts\s+(\d+)", out).group(1)
    print(f"{label:32s} load {load():5s} proc wall {wall:7.2f} cpu {cpu:7.2f}  loop wall {loop_wall:8.3f} s"
          f" cpu {loop_cpu:8.3f} s  {1e6 * loop_wall / steps:.3f} us/step wall {1e6 * loop_cpu / steps:.3f} cpu"
          f"  impacts {impacts}", flush=True)


def main():
    reps, long_runs, build = parse_args(sys.argv[1:])
    one_thread = {"OPENBLAS_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory(prefix="peers_") as tmp:
        for rep in range(reps):
            print(f"--- pass {rep + 1}", flush=True)
            siconos(build, "siconos 200s", 200)
            siconos(build, "siconos 200s OPENBLAS_NUM_THREADS=1", 200, one_thread)
            for command in ["simulate", "observe"]:
                for integrator in ["exact", "cvode"]:
                    impactkit(build, tmp, f"{command} {integrator}", [command, "--integrator", integrator])
                for scheme in ["moreau-jean", "v-preserving"]:
                    impactkit(build, tmp, f"{command} timestep {scheme}",
                              [command, "--integrator", "timestep", "--step", "1e-4", "--scheme", scheme],
                              STEPS_1000S)
        if long_runs:
            siconos(build, "siconos 1000s", 1000)
            siconos(build, "siconos 1000s OPENBLAS_NUM_THREADS=1", 1000, one_thread)


if __name__ == "__main__":
    main()
