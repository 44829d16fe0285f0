"""Drive the crane online with ruckig (jerk-limited, limits recomputed every control cycle) on a moving
deck: first a point-to-point move from pick-up to transport, then hold the load above a moving landing spot.

    python examples/online_deck_compensation.py            # 30 s of compensation, 10 ms cycles
    python examples/online_deck_compensation.py --quick    # 6 s, 20 ms cycles (for the tests)

The crane stands on the default barge in a moderate sea; the landing spot is a point on a second vessel's
deck (here: another default barge 25 m to starboard), both in one wave field (the same seeded record's
components, each vessel its own position and RAOs).
"""
from __future__ import annotations

import argparse

import numpy as np

import math

from liftplan.models.seakeeping.record import sea_record
from liftplan.planner.lift import read_lift, sea_motion
from liftplan.planner.online import OnlineGenerator, compensate_deck_motion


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
    times = np.arange(0.0, hold + 5.0, 0.05)
    crane_base = sea_motion(lift, times)                 # the crane's vessel, its record's window
    # the supply vessel in the same wave field: same sea and seed, its G 25 m to starboard, a spot 3 m above it
    spot = sea_record(sea.hs, sea.tp, sea.gamma, math.degrees(sea.heading), sea.speed, (0.0, 0.0, 3.0), sea.seed,
                      sea.vessel, sea.record_period, position=(20.0, -25.0)).window(sea.start_time, times)
    q0 = lift.pickup                                     # boom out over the other deck
    result = compensate_deck_motion(crane, q0, crane_base, spot, clearance=2.0, duration=hold, cycle=cycle,
                                    settle_time=hold / 2)
    print(f"load above the landing spot over {hold:.0f} s: significant relative heave (4 sigma) "
          f"{result.significant_uncompensated:.2f} m with the crane still, "
          f"{result.significant_compensated:.2f} m compensated by alpha and phi")


if __name__ == "__main__":
    main()
