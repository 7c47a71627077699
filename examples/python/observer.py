#!/usr/bin/env python3
"""Figure 3 of the paper from Python: the collision-time observer on the double-mass oscillator
(Example 1), drawn with matplotlib from impactkit.observe.

Usage: examples/python/observer.py [--t-end T] [--out FIGURE.png]
  (PYTHONPATH=build/python, or the installed package; docs/python.md)

Top: V(t) of eq. 47 on a log axis (non-increasing, Theorem 1); middle: q_m1 of the master and
q_s1 of the slave; bottom: the impacts of each contact and the accumulation points.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import impactkit  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-end", type=float, default=200.0, help="simulated horizon [s]")
    parser.add_argument("--out", default="double-mass-observer.png", help="the PNG to write")
    args = parser.parse_args()

    system = impactkit.System.example("double-mass")
    run = impactkit.observe(system, t_end=args.t_end)
    events = run.events

    fig, (top, middle, bottom) = plt.subplots(
        3, 1, figsize=(10, 8), gridspec_kw={"height_ratios": [3, 2, 1]}, constrained_layout=True)
    fig.suptitle(f"double-mass: observe (impactkit {impactkit.__version__})")

    # V > 0 throughout (the slave never meets the master exactly): a log axis is safe.
    top.semilogy(run.t, np.maximum(run.V, np.finfo(float).tiny), color="black", lw=1.2,
                 label="V (eq. 47)")
    top.set_ylabel("V [J]")
    top.legend(loc="upper right")

    middle.plot(run.t, run.q_m[:, 0], color="#2b5797", lw=0.9, label="$q_{m,1}$ (master)")
    middle.plot(run.t, run.q_s[:, 0], color="#c0392b", lw=0.9, ls="--", label="$q_{s,1}$ (slave)")
    middle.set_ylabel("$q_1$ [m]")
    middle.legend(loc="upper right")

    for contact in range(system.contacts):
        mine = events[events["contact"] == contact]
        impacts = mine["t"][mine["kind"] == "impact"]
        bottom.vlines(impacts, contact + 0.6, contact + 1.4, color="#2b5797", lw=0.6,
                      label="impact" if contact == 0 else None)
        accumulations = mine["t"][mine["kind"] == "accumulation"]
        bottom.plot(accumulations, np.full(accumulations.shape, contact + 1.0), "^",
                    color="#c0392b", label="accumulation point" if contact == 0 else None)
    bottom.set_yticks(range(1, system.contacts + 1),
                      [f"$g_{i}$" for i in range(1, system.contacts + 1)])
    bottom.set_ylim(0.4, system.contacts + 0.6)
    bottom.set_ylabel("events")
    bottom.legend(loc="upper right", fontsize="small")

    for ax in (top, middle, bottom):
        ax.set_xlim(0.0, args.t_end)
        ax.set_xlabel("t [s]")
        ax.grid(True, ls=":", alpha=0.6)
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}: V from {run.V[0]:.3g} J to {run.V[-1]:.3g} J, "
          f"{int((events['kind'] == 'impact').sum())} impacts")


if __name__ == "__main__":
    main()
