"""Compute the default barge's RAOs with the boundary element method (Capytaine) and compare them with the
analytic strip estimates of models.seakeeping.vessel.

    python examples/bem_raos.py            # 24 frequencies, the mesh of the shipped table
    python examples/bem_raos.py --quick    # 4 frequencies on a coarse mesh (for the tests)

Needs the optional extra `pip install "liftplan[hydro]"` (Capytaine); without it the script says so and
exits with status 0.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from liftplan.models.seakeeping.bem import box_barge_body, capytaine_available, rao_table_from_capytaine_dataset, solve
from liftplan.models.seakeeping.vessel import default_barge


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a coarse mesh and few frequencies (for the tests)")
    parser.add_argument("--heading", type=float, default=150.0, help="wave direction mu (deg, 180 head seas)")
    args = parser.parse_args(argv)
    if not capytaine_available():
        print("Capytaine is not installed (pip install 'liftplan[hydro]'): skipping the BEM example")
        return 0

    barge = default_barge()
    resolution = (16, 4, 2) if args.quick else (48, 12, 5)
    omega = np.linspace(0.3, 1.5, 4 if args.quick else 24)
    body = box_barge_body(barge, resolution=resolution)
    ds = solve(body, barge, omega, [args.heading])
    bem = rao_table_from_capytaine_dataset(ds, source="Capytaine BEM, default barge")
    analytic = barge.rao_table(omega, [args.heading])
    H_bem = np.abs(bem.interpolate(omega, [args.heading])[:, 0, :])
    H_ana = np.abs(analytic.interpolate(omega, [args.heading])[:, 0, :])
    print(f"{barge.name}, mu = {args.heading:g} deg, mesh {resolution}")
    print(f"{'omega':>6} | {'heave BEM':>9} {'strip':>7} | {'roll BEM':>9} {'strip':>7} | {'pitch BEM':>9} {'strip':>7}")
    for k, w in enumerate(omega):
        print(f"{w:6.2f} | {H_bem[k, 2]:9.3f} {H_ana[k, 2]:7.3f} | {np.degrees(H_bem[k, 3]):9.3f} "
              f"{np.degrees(H_ana[k, 3]):7.3f} | {np.degrees(H_bem[k, 4]):9.3f} {np.degrees(H_ana[k, 4]):7.3f}")
    print("(heave m/m, roll and pitch deg/m)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
