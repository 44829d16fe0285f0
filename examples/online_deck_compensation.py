"""Drive the crane online with ruckig (jerk-limited, limits recomputed every control cycle) on a moving
deck: first a point-to-point move from pick-up to transport, then hold the load above a moving landing spot.

    python examples/online_deck_compensation.py            # 30 s of compensation, 10 ms cycles
    python examples/online_deck_compensation.py --quick    # 6 s, 20 ms cycles (for the tests)

The crane stands on the default barge in a moderate sea; the landing spot is a point on a second vessel's
deck (here: the default barge in beam seas, its own seeded realisation), both in the same earth frame.
"""
from __future__ import annotations

import argparse

import numpy as np

from liftplan.planner.lift import read_lift, sea_motion
from liftplan.planner.online import OnlineGenerator, compensate_deck_motion
from liftplan.models.seakeeping.report import base_motion_for_sea_state


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short runs with a coarser cycle (for the tests)")
    args = parser.parse_args(argv)
    cycle = 0.02 if args.quick else 0.01
    hold = 6.0 if args.quick else 30.0

    lift = read_lift()                                   # default crane, rated load, Hs 2 m Tp 8 s
    crane = lift.crane
    base = sea_motion(lift, np.arange(0.0, 40.0 + hold, 0.05))   # the crane base in the realised sea

    gen = OnlineGenerator(crane, cycle)
    record = gen.run(lift.pickup, lift.transport, base=base, t_max=40.0)
    arrays = record.arrays()
    print(f"point-to-point with ruckig: {'reached' if record.finished else 'NOT reached'} the transport pose in "
          f"{arrays['t'][-1]:.2f} s ({len(arrays['t'])} cycles of {1e3 * cycle:.0f} ms)")

    sea = lift.sea
    spot = base_motion_for_sea_state(sea.hs, sea.tp, sea.gamma, 90.0, 0.0, (0.0, 30.0, 3.0),
                                     duration=hold + 5.0, dt=0.05, seed=7)
    q0 = lift.pickup                                     # boom out over the other deck
    crane_base = base_motion_for_sea_state(sea.hs, sea.tp, sea.gamma, np.degrees(sea.heading), 0.0, sea.pedestal,
                                           duration=hold + 5.0, dt=0.05, seed=sea.seed)
    result = compensate_deck_motion(crane, q0, crane_base, spot, clearance=2.0, duration=hold, cycle=cycle)
    print(f"load above the landing spot over {hold:.0f} s: significant relative heave (4 sigma) "
          f"{result.significant_uncompensated:.2f} m with the crane still, "
          f"{result.significant_compensated:.2f} m compensated by alpha and phi")


if __name__ == "__main__":
    main()
