"""Load the built-in crane and compute its joint torques and cylinder forces while the vessel moves.

    python examples/crane_dynamics_at_sea.py            # 60 s of a moderate sea
    python examples/crane_dynamics_at_sea.py --quick    # 10 s (what the test suite runs)

The crane holds the rated load at a fixed pose; the deck under it heaves, rolls and pitches in a seeded
JONSWAP sea (Hs 2 m, Tp 8 s, bow-quartering), so the cylinders see gravity plus the base's motion.
"""
from __future__ import annotations

import argparse
import math

import numpy as np

from liftplan.models.crane import load_crane
from liftplan.models.dynamics import inverse_dynamics
from liftplan.models.hydraulics import lengths_and_transmissions
from liftplan.models.seakeeping.report import base_motion_for_sea_state


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a short record (for the tests)")
    args = parser.parse_args(argv)
    duration = 10.0 if args.quick else 60.0

    crane = load_crane()                                   # urdf/default_crane.toml, rated load at C
    q = crane.neutral()
    q[crane.joint_names.index("phi")] = math.radians(45.0)   # boom raised, sections out: full reach
    q[crane.joint_names.index("tele_middle")] = 1.8
    q[crane.joint_names.index("tele_inner")] = 1.8

    base = base_motion_for_sea_state(hs=2.0, tp=8.0, heading_deg=150.0, pedestal=(20.0, 5.0, 5.0),
                                     duration=duration, dt=0.05, seed=1)
    n = len(base.t)
    Q = np.tile(q, (n, 1))
    zero = np.zeros_like(Q)
    tau_sea = inverse_dynamics(crane, Q, zero, zero, base)    # the crane still, the deck moving
    tau_calm = inverse_dynamics(crane, q, 0 * q, 0 * q)       # the same pose on a level, fixed deck

    # rod force F = tau_j / (dl/dq_j) for the joint each cylinder drives
    _, J = lengths_and_transmissions(crane, q)
    print(f"{crane.name}: holding {crane.load_mass:.0f} kg at full reach, {duration:.0f} s of Hs 2 m Tp 8 s")
    print(f"{'cylinder':<18} {'calm (kN)':>10} {'sea min':>9} {'sea max':>9} {'push cap':>9}")
    for i, cyl in enumerate(crane.cylinders):
        j = cyl.joint_index
        lever = J[i]                                     # dl/dq of its joint (m or m/rad)
        f_calm, f_sea = tau_calm[j] / lever, tau_sea[:, j] / lever
        print(f"{cyl.name:<18} {f_calm / 1e3:10.1f} {f_sea.min() / 1e3:9.1f} {f_sea.max() / 1e3:9.1f} "
              f"{cyl.push_capacity / 1e3:9.1f}")
    dyn = np.abs(tau_sea - tau_calm).max(axis=0)
    print("largest change of joint torque/force by the sea:",
          ", ".join(f"{name} {x / 1e3:.2f} kN(m)" for name, x in zip(crane.joint_names, dyn)))


if __name__ == "__main__":
    main()
