"""An NLP made of families of identical small blocks, its derivatives assembled by fixed index maps.

The lift OCP is N copies of a few small problems: the integrator of one interval, the limits at the
start, end and middle of one interval. CasADi's own derivatives of the expanded whole NLP treat it as one
large graph (the Hessian of the OCP at N = 100 is 2 million SX instructions and most of a solve). Here each
family is one small function rows = F(w, p) of its local variables w (a few states, controls, slacks and
T) and parameters p; its Jacobian dF/dw and the upper triangle of the Hessian of lam^T F are derived once,
on the block, optionally compiled to C (`models.compiled.external_functions`), mapped over the family's K
copies, and placed into IPOPT's `jac_g` and `hess_lag` by index maps fixed at build time:

    J[row(f, k, i), x_index(f, j, k)]            = dF_i/dw_j (w_k)          (no two blocks share a row)
    H[min(a, b), max(a, b)] += sum over blocks   d2(lam^T F)/dw_i dw_j,     a, b = x_index(f, i|j, k)

the second a sparse 0/1 matrix times the blocks' stacked nonzeros (variables shared by blocks, such as T
or a node between two intervals, sum). The objective, a cheap expression of x, keeps CasADi's derivatives.
Rows are ordered by family, then copy, then row: family f's copy k row i is row offset_f + k m_f + i.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from liftplan.models.compiled import external_functions


@dataclass
class Family:
    """K copies of rows = function(w, p): `index` (nw, K) places w in x, `params` (np, K) the numbers of p
    (set per solve), `lower`/`upper` (m, K) the bounds of the rows, `groups` a name per row (reports)."""

    name: str
    function: ca.Function              # SX, (w (nw,), p (np,)) -> rows (m,)
    index: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    groups: list
    params: np.ndarray = field(default=None)

    @property
    def copies(self) -> int:
        return self.index.shape[1]

    @property
    def rows(self) -> int:
        return self.function.size1_out(0)


def block_derivatives(function: ca.Function) -> list[ca.Function]:
    """The triple of one block: F(w, p) -> rows, its Jacobian's nonzeros J(w, p), and the upper triangle's
    nonzeros of the Hessian of lam^T F, H(w, p, lam); with the two sparsity patterns."""
    w, p = ca.SX.sym("w", function.size1_in(0)), ca.SX.sym("p", function.size1_in(1))
    rows = function(w, p)
    lam = ca.SX.sym("lam", rows.shape[0])
    jac = ca.jacobian(rows, w)
    hess = ca.triu(ca.hessian(ca.dot(lam, rows), w)[0])
    name = function.name()
    return ([ca.Function(f"{name}_rows", [w, p], [rows]),
             ca.Function(f"{name}_jac", [w, p], [jac.nz[:]]),
             ca.Function(f"{name}_hess", [w, p, lam], [hess.nz[:]])],
            jac.sparsity(), hess.sparsity())


class StructuredNLP:
    """x (nx,), p the families' parameters stacked, g the families' rows; `solver()` an IPOPT nlpsol with
    the assembled `jac_g` and `hess_lag` (module docstring). objective(x_sx) -> SX scalar. assemble False:
    no derivatives of our own (CasADi derives the whole; the baseline they are measured against)."""

    def __init__(self, nx: int, families: list[Family], objective, *, compile: bool = True, name: str = "nlp",
                 assemble: bool = True):
        self.nx, self.families = nx, families
        x = ca.MX.sym("x", nx)
        sizes = [f.function.size1_in(1) * f.copies for f in families]
        self.np = int(sum(sizes))
        p = ca.MX.sym("p", self.np)
        self.ng = int(sum(f.rows * f.copies for f in families))
        rows_out, jac_nz, hess_nz = [], [], []
        jac_rows, jac_cols, hess_rows, hess_cols = [], [], [], []
        self.row_offset, p_offset, row = [], 0, 0
        self.compiled = bool(families) and compile
        for f, size in zip(families, sizes):
            K, m, nw = f.copies, f.rows, f.index.shape[0]
            triple, jsp, hsp = block_derivatives(f.function)
            F, J, H = external_functions(triple, f"{name}_{f.name}") if compile else triple
            self.compiled = self.compiled and F.class_name() == "External"
            W = ca.reshape(x[f.index.ravel(order="F").tolist()], nw, K)
            P = ca.reshape(p[p_offset:p_offset + size], f.function.size1_in(1), K)
            rows_out.append(ca.vec(F.map(K)(W, P)))
            jac_nz.append(ca.vec(J.map(K)(W, P)))
            # the blocks' Jacobian entries in x: (row offset + k m + i, index[j, k])
            ji, jj = jsp.get_triplet()
            ji, jj = np.asarray(ji, int), np.asarray(jj, int)
            k = np.arange(K)
            jac_rows.append((row + k[:, None] * m + ji[None, :]).ravel())
            jac_cols.append(f.index[jj, :].T.ravel())
            hi, hj = hsp.get_triplet()
            hi, hj = np.asarray(hi, int), np.asarray(hj, int)
            a, b = f.index[hi, :].T, f.index[hj, :].T          # (K, nnz)
            hess_rows.append(np.minimum(a, b).ravel())
            hess_cols.append(np.maximum(a, b).ravel())
            self.row_offset.append(row)
            hess_nz.append((f, H, W, P, row, K, m))
            row += K * m
            p_offset += size
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self.ng)
        # the objective, CasADi's derivatives of a cheap expression
        xs = ca.SX.sym("x", nx)
        fx = objective(xs)
        objective_fn = ca.Function("objective", [xs], [fx])
        hess_obj = ca.Function("objective_hess", [xs], [ca.triu(ca.hessian(fx, xs)[0])])
        g = ca.vertcat(*rows_out)
        # Jacobian: each block entry has its own place (no two blocks share a row)
        jr, jc = np.concatenate(jac_rows), np.concatenate(jac_cols)
        order = np.lexsort((jr, jc))                      # column-major: by column, then row
        jsp_all = ca.Sparsity.triplet(self.ng, nx, jr[order].tolist(), jc[order].tolist())
        if jsp_all.nnz() != len(jr):
            raise ValueError("two blocks write the same Jacobian entry")
        jac = ca.MX(jsp_all, ca.vertcat(*jac_nz)[order.tolist()])
        # Hessian: entries of blocks sharing variables sum, by a 0/1 matrix onto the global nonzeros
        hr, hc = np.concatenate(hess_rows), np.concatenate(hess_cols)
        hsp_all = ca.Sparsity.triplet(nx, nx, hr.tolist(), hc.tolist())
        place = _nonzero_places(hsp_all, hr, hc)
        summation = ca.DM(ca.Sparsity(hsp_all.nnz(), len(hr), np.arange(len(hr) + 1).tolist(), place.tolist()),
                          np.ones(len(hr)))
        blocks = []
        for f, H, W, P, offset, K, m in hess_nz:
            L = ca.reshape(lam_g[offset:offset + K * m], m, K)
            blocks.append(ca.vec(H.map(K)(W, P, L)))
        hess = ca.MX(hsp_all, ca.mtimes(summation, ca.vertcat(*blocks))) + lam_f * hess_obj(x)
        self.assembled = assemble
        self.jac_g = ca.Function("nlp_jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac_g_x"])
        self.hess_lag = ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [ca.triu(hess)],
                                    ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
        self.g_function = ca.Function("nlp_g", [x, p], [g])
        self.nlp = {"x": x, "p": p, "f": objective_fn(x), "g": g}

    def solver(self, ipopt: dict, casadi: dict | None = None) -> ca.Function:
        """IPOPT on this NLP with its assembled derivatives."""
        # no gradient of the Lagrangian by CasADi, no multipliers of p: they would need derivatives of the
        # compiled rows, IPOPT has its own
        opts = {"print_time": False, "record_time": True, "calc_lam_p": False, "no_nlp_grad": True,
                **(casadi or {})}
        if self.assembled:
            opts.update(jac_g=self.jac_g, hess_lag=self.hess_lag)
        return ca.nlpsol("structured", "ipopt", self.nlp, {**opts, "ipopt": ipopt})

    def parameters(self) -> np.ndarray:
        """p from the families' `params` (column-major per family, as the build reshapes it)."""
        parts = [np.asarray(f.params, float).ravel(order="F") for f in self.families
                 if f.function.size1_in(1) * f.copies]
        return np.concatenate(parts) if parts else np.zeros(0)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """lbg, ubg in the order of g."""
        lo = [np.asarray(f.lower, float).ravel(order="F") for f in self.families]
        hi = [np.asarray(f.upper, float).ravel(order="F") for f in self.families]
        return np.concatenate(lo), np.concatenate(hi)

    def rows_of(self, g: np.ndarray, family: Family) -> np.ndarray:
        """The family's rows (m, K) out of a g vector."""
        i = self.families.index(family)
        off = self.row_offset[i]
        return np.asarray(g, float).ravel()[off:off + family.rows * family.copies].reshape(family.copies,
                                                                                            family.rows).T


def _nonzero_places(sp: ca.Sparsity, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """The nonzero index in sp (column-major) of each (row, col) pair."""
    colind, row = np.asarray(sp.colind(), int), np.asarray(sp.row(), int)
    key = cols * sp.size1() + rows
    all_keys = np.repeat(np.arange(sp.size2()), np.diff(colind)) * sp.size1() + row
    return np.searchsorted(all_keys, key)
