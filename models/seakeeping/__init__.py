"""Seakeeping: from a sea state and the vessel's RAOs to the motion of the crane base.

After Chapter 6 of J.M.J. Journee and W.W. Massie, "Offshore Hydromechanics" (TU Delft, 2001).
Conventions (docs/design.md): SI units; body axes
G(xb, yb, zb) x forward, y to port, z up; wave direction mu = 0 for following waves, 90 deg for
waves travelling to port (coming from starboard), 180 deg head waves; phases are leads relative to
the wave elevation at G (eqs. 6.9-6.11), i.e. a response is Re(H zeta_a exp(i omega_e t)); RAO
amplitudes per metre of wave amplitude (m/m, rad/m).

Modules: `spectra` (wave spectra, moments), `rao` (RAO tables, frequency of encounter),
`vessel` (analytic box barge), `response` (motion of a point, response spectra, realisations ->
`BaseMotion`), `io` (the RAO CSV), `bem` (Capytaine solves and its NetCDF datasets, optional extra
``liftplan[hydro]``), `report` (the ``liftplan sea`` report, base motion for a sea state, design envelope,
the vessel argument resolved), `record` (one seeded record per sea and its windows), `row_statistics` (the
base's load channels and their spectral moment matrices, for the probabilistic load rows).

Imports run one way, each module importing only those on its left (checked by
tests/test_seakeeping_layers.py): spectra -> rao -> vessel, io, response -> bem -> report ->
record, row_statistics. Capytaine, xarray and scipy submodules are imported where they are used, for
start-up time.
"""
from .spectra import WaveSpectrum, jonswap, pierson_moskowitz  # noqa: F401
from .rao import DOFS, RAOTable, encounter_frequency  # noqa: F401,E402
from .vessel import BoxBarge, default_barge  # noqa: F401,E402
from .response import base_motion, realise, response_statistics  # noqa: F401,E402
from .report import (MotionEnvelope, base_motion_for_sea_state, design_envelope, format_sea_report,  # noqa: F401,E402
                     sea_report)
