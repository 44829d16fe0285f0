"""RAOs from the boundary element method with Capytaine (optional extra ``liftplan[hydro]``).

Capytaine is imported lazily: everything else in `models.seakeeping` runs without it, and the default
vessel's BEM table ships as ``models/data/default_barge_bem_rao.csv`` (regenerate it with
``python -m models.seakeeping.bem``).

Conventions converted once, here (see `rao.capytaine_to_lead`): Capytaine's time factor is
exp(-i omega t), so its complex amplitudes are phase lags; its ``wave_direction`` beta is the direction
the waves travel to, from +x towards +y, equal to mu (0 = following). The incident elevation is
referred to the origin of the mesh's coordinates, so the hull is meshed with G above the origin
(x = y = 0) and the rotations are about G: the phases are then relative to the wave at G (eq. 6.10).
Irregular frequencies are removed with a lid on the waterplane (``lid_mesh``).
"""
from __future__ import annotations

import os
import sys

from pathlib import Path

import numpy as np

from ..constants import SEA_WATER_DENSITY
from ..errors import LiftplanError
from .io import read_rao_csv, write_rao_csv
from .rao import DOFS, RAOTable, capytaine_to_lead
from .vessel import BoxBarge, default_barge, equivalent_linear_damping

CAPYTAINE_DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
DATA_DIR = Path(__file__).resolve().parent.parent / "data"
DEFAULT_TABLE = DATA_DIR / "default_barge_bem_rao.csv"


def _import_capytaine():
    try:
        import capytaine as cpt
        import xarray as xr
    except ImportError as err:
        raise LiftplanError(f"the BEM solver needs the optional extra: pip install 'liftplan[hydro]' ({err})",
                            key="capytaine") from None
    cpt.set_logging("WARNING")
    return cpt, xr


def capytaine_available() -> bool:
    try:
        _import_capytaine()
        return True
    except LiftplanError:
        return False


def box_barge_body(barge: BoxBarge, resolution=(48, 12, 5)):
    """A Capytaine FloatingBody of the barge's wetted box (no deck panels) with a waterplane lid,
    rigid-body DOFs about G = (0, 0, KG - T), the barge's mass and inertia."""
    cpt, _ = _import_capytaine()
    L, B, T = barge.length, barge.beam, barge.draft
    mesh = cpt.mesh_parallelepiped(size=(L, B, T), center=(0.0, 0.0, -T / 2.0), resolution=tuple(resolution),
                                   missing_sides={"top"}, name="box barge")
    return _body(cpt, mesh, barge)


def _body(cpt, mesh, barge: BoxBarge):
    G = (0.0, 0.0, barge.zg)
    lid = mesh.generate_lid(z=0.0)
    if lid.nb_faces == 0:  # a lid panel larger than the waterplane holds no point inside it: refine
        lid = mesh.generate_lid(z=0.0, faces_max_radius=0.25 * float(np.min(mesh.faces_radiuses)))
    if lid.nb_faces == 0:
        raise LiftplanError("could not mesh a lid on the waterplane (irregular frequencies)", key="mesh")
    return cpt.FloatingBody(mesh=mesh, lid_mesh=lid, dofs=cpt.rigid_body_dofs(rotation_center=G),
                            center_of_mass=G, mass=barge.mass, name="hull")


def mesh_file_body(path, barge: BoxBarge):
    """A Capytaine FloatingBody from a hull mesh file (any format Capytaine reads), immersed part only,
    with a lid; ``barge`` supplies the mass, KG and radii of gyration (G above the mesh origin)."""
    cpt, _ = _import_capytaine()
    try:
        mesh = cpt.load_mesh(str(path))
    except Exception as err:  # noqa: BLE001  (Capytaine raises many kinds)
        raise LiftplanError(f"cannot read the mesh: {err}", file=str(path)) from None
    return _body(cpt, mesh.immersed_part(), barge)


def solve(body, barge: BoxBarge, omega, heading_deg, rho: float = SEA_WATER_DENSITY):
    """Radiation and diffraction problems for all omega and headings (deep water); returns the Capytaine
    dataset with ``inertia_matrix`` (diagonal, from the barge) and ``hydrostatic_stiffness`` (from the mesh)."""
    cpt, xr = _import_capytaine()
    omega = np.asarray(omega, dtype=float)
    beta = np.deg2rad(np.asarray(heading_deg, dtype=float))
    test = xr.Dataset(coords={"omega": omega, "wave_direction": beta, "radiating_dof": list(body.dofs),
                              "water_depth": [np.inf], "rho": [rho], "g": [barge.g]})
    # Capytaine's own progress bar, on a terminal only (LIFTPLAN_PROGRESS=0 silences it, as ours)
    bar = sys.stderr.isatty() and os.environ.get("LIFTPLAN_PROGRESS", "1") != "0"
    ds = cpt.BEMSolver().fill_dataset(test, body, progress_bar=bar)
    dof = list(body.dofs)
    inertia = xr.DataArray(np.diag(barge.inertia), dims=["influenced_dof", "radiating_dof"],
                           coords={"influenced_dof": dof, "radiating_dof": dof})
    ds["inertia_matrix"] = inertia
    ds["hydrostatic_stiffness"] = body.compute_hydrostatic_stiffness(rho=rho, g=barge.g)
    return ds


def _squeeze(da):
    for dim in ("water_depth", "rho", "g"):
        if dim in da.dims:
            da = da.isel({dim: 0})
    return da


def viscous_roll_damping(barge: BoxBarge) -> float:
    """The barge's viscous roll damping (N m s/rad) as in the analytic model (fraction of critical on the
    analytic added inertia, plus the linearised quadratic part): BEM gives potential damping only."""
    m, a, c = barge.inertia, barge.added_mass, barge.restoring
    b = 2.0 * barge.roll_damping_ratio * np.sqrt((m[3] + a[3]) * c[3])
    if barge.roll_quadratic_damping > 0:
        b += equivalent_linear_damping(0.0, barge.roll_quadratic_damping, 0.0, 2 * np.pi / barge.natural_periods()
                                       ["roll"], barge.roll_amplitude)
    return float(b)


def rao_table_from_capytaine_dataset(ds, dissipation=None, source: str = "Capytaine dataset",
                                     speed: float = 0.0) -> RAOTable:
    """Solve the RAOs of a Capytaine dataset (needs ``inertia_matrix`` and ``hydrostatic_stiffness``) and
    convert them to Journee & Massie leads and headings mu, as a `RAOTable`."""
    cpt, xr = _import_capytaine()
    for var in ("inertia_matrix", "hydrostatic_stiffness", "excitation_force", "added_mass"):
        if var not in ds:
            raise LiftplanError(f"dataset has no variable '{var}'", file=source, key=var)
    rao = cpt.post_pro.rao(ds, dissipation=dissipation)
    rao = _squeeze(rao).transpose("omega", "wave_direction", "radiating_dof")
    missing = [d for d in CAPYTAINE_DOFS if d not in rao.radiating_dof.values]
    if missing:
        raise LiftplanError(f"dataset lacks the rigid-body dofs {missing}", file=source, key="radiating_dof",
                            valid=", ".join(CAPYTAINE_DOFS))
    values = capytaine_to_lead(rao.sel(radiating_dof=list(CAPYTAINE_DOFS)).values)
    omega = np.asarray(rao.omega.values, dtype=float)
    mu = np.rad2deg(np.asarray(rao.wave_direction.values, dtype=float))
    order_h = np.argsort(np.mod(mu, 360.0))
    mu = np.mod(mu, 360.0)[order_h]
    values = values[:, order_h]
    order_w = np.argsort(omega)
    periods = natural_periods(ds)
    meta = {"method": "Capytaine BEM (models.seakeeping.bem)",
            **{f"natural_period_{k}_s": f"{v:.4f}" for k, v in periods.items()}}
    return RAOTable(omega[order_w], mu, values[order_w], speed=speed, source=source, meta=meta)


def read_capytaine_netcdf(path) -> RAOTable:
    """A Capytaine dataset saved to NetCDF (complex values separated, as `capytaine.export_dataset`
    writes them): the RAOs are solved from it (`rao_table_from_capytaine_dataset`) and converted to leads
    (`rao.capytaine_to_lead`). Needs the ``hydro`` extra (capytaine, xarray)."""
    cpt, xr = _import_capytaine()
    path = Path(path)
    try:
        ds = xr.open_dataset(path)
    except (OSError, ValueError) as err:
        raise LiftplanError(f"cannot read as NetCDF: {err}", file=str(path)) from None
    ds = cpt.io.xarray.merge_complex_values(ds)
    return rao_table_from_capytaine_dataset(ds, source=str(path))


def natural_periods(ds) -> dict:
    """Undamped natural periods of heave, roll and pitch from a BEM dataset, solving
    omega0^2 = c / (m + a(omega0)) (eq. 6.38b) with a(omega) interpolated over the dataset's frequencies."""
    omega = np.asarray(ds.omega.values, dtype=float)
    order = np.argsort(omega)
    out = {}
    for name, dof in (("heave", "Heave"), ("roll", "Roll"), ("pitch", "Pitch")):
        a = _squeeze(ds.added_mass.sel(radiating_dof=dof, influenced_dof=dof)).values[order]
        m = float(ds.inertia_matrix.sel(radiating_dof=dof, influenced_dof=dof))
        c = float(_squeeze(ds.hydrostatic_stiffness.sel(radiating_dof=dof, influenced_dof=dof)))
        w0 = np.sqrt(c / (m + a[len(a) // 2]))
        for _ in range(100):
            w0_new = np.sqrt(c / (m + np.interp(w0, omega[order], a)))
            if abs(w0_new - w0) < 1e-10:
                break
            w0 = 0.5 * (w0 + w0_new)
        out[name] = float(2.0 * np.pi / w0)
    return out


def compute_rao_table(barge: BoxBarge | None = None, omega=None, heading_deg=None, resolution=(48, 12, 5),
                      mesh_file=None) -> RAOTable:
    """BEM RAOs of a box barge (or of a hull mesh file with the barge's mass properties), with the
    analytic model's viscous roll damping added (BEM has none), as a `RAOTable`."""
    barge = default_barge() if barge is None else barge
    if barge.speed != 0:
        raise LiftplanError("the BEM tables are computed at zero speed", key="speed", valid="0")
    omega = np.linspace(0.1, 2.5, 49) if omega is None else np.asarray(omega, dtype=float)
    heading = np.arange(0.0, 360.0, 15.0) if heading_deg is None else np.asarray(heading_deg, dtype=float)
    body = mesh_file_body(mesh_file, barge) if mesh_file is not None else box_barge_body(barge, resolution)
    ds = solve(body, barge, omega, heading)
    dissipation = np.zeros((6, 6))
    dissipation[3, 3] = viscous_roll_damping(barge)
    _, xr = _import_capytaine()
    dofs = list(body.dofs)
    diss = xr.DataArray(dissipation, dims=["influenced_dof", "radiating_dof"],
                        coords={"influenced_dof": dofs, "radiating_dof": dofs})
    table = rao_table_from_capytaine_dataset(ds, dissipation=diss, source=f"Capytaine: {barge.name}")
    meta = dict(table.meta)
    meta.update({"vessel": barge.name, "zg_m": f"{barge.zg:.6g}",
                 "regenerate_with": "python -m models.seakeeping.bem  (models.seakeeping.bem.regenerate_default_table)",
                 "mesh": (str(mesh_file) if mesh_file is not None else
                          f"box {barge.length:g} x {barge.beam:g} x {barge.draft:g} m, resolution {tuple(resolution)} "
                          "(length, beam, depth panels), lid on the waterplane"),
                 "computed_with": f"capytaine {_capytaine_version()}, deep water, rho {SEA_WATER_DENSITY:g}, g {barge.g:g}; "
                                  f"KG {barge.kg:g} m, r_xx {barge.r_xx:g}, r_yy {barge.r_yy:g}, r_zz {barge.r_zz:g} m; "
                                  f"viscous roll damping {dissipation[3, 3]:.4e} N m s/rad added"})
    return RAOTable(table.omega, table.heading_deg, table.values, speed=0.0, source=table.source, meta=meta)


def _capytaine_version() -> str:
    cpt, _ = _import_capytaine()
    return getattr(cpt, "__version__", "?")


def regenerate_default_table(path=None, resolution=(48, 12, 5)) -> Path:
    """Recompute and write the shipped BEM table of the default barge (``models/data``)."""
    table = compute_rao_table(default_barge(), resolution=resolution)
    return write_rao_csv(table, DEFAULT_TABLE if path is None else path)


def load_default_bem_table() -> RAOTable:
    """The shipped BEM RAO table of the default barge (no Capytaine needed)."""
    return read_rao_csv(DEFAULT_TABLE)


if __name__ == "__main__":  # python -m models.seakeeping.bem [path]
    print(regenerate_default_table(sys.argv[1] if len(sys.argv) > 1 else None))
