"""An NLP made of families of identical small blocks, its derivatives assembled by fixed index maps.

The lift OCP is N copies of a few small problems: the integrator of one interval, the limits at the
start, end and middle of one interval. CasADi's own derivatives of the expanded whole NLP treat it as one
large graph (the Hessian of the OCP at N = 100 is 2 million SX instructions and most of a solve). Here each
family is one small function rows = F(w, p) of its local variables w (a few states, controls, slacks and
T) and parameters p; its Jacobian dF/dw and the upper triangle of the Hessian of lam^T F are derived once,
on the block, optionally compiled to C (`models.compiled.external_function_groups`, side by side), mapped over the family's K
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

from liftplan.models.compiled import external_function_groups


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


def block_derivatives(function: ca.Function) -> tuple[list, ca.Sparsity, ca.Sparsity]:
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
        self.nx, self.families, self.assembled = nx, families, assemble
        x = ca.MX.sym("x", nx)
        sizes = [f.function.size1_in(1) * f.copies for f in families]
        self.np, self.ng = int(sum(sizes)), int(sum(f.rows * f.copies for f in families))
        p = ca.MX.sym("p", self.np)
        self.row_offset = list(np.cumsum([0] + [f.rows * f.copies for f in families[:-1]]))
        p_offset = np.cumsum([0] + sizes[:-1])
        # each family's local variables and parameters, (nw, K) and (np, K)
        local = [(ca.reshape(x[f.index.ravel(order="F").tolist()], f.index.shape[0], f.copies),
                  ca.reshape(p[int(o):int(o) + size], f.function.size1_in(1), f.copies))
                 for f, o, size in zip(families, p_offset, sizes)]
        xs = ca.SX.sym("x", nx)
        fx = objective(xs)
        objective_fn = ca.Function("objective", [xs], [fx])
        self.compiled = False
        if not assemble:
            g = ca.vertcat(*[ca.vec(f.function.map(f.copies)(W, P)) for f, (W, P) in zip(families, local)])
        else:
            blocks = [block_derivatives(f.function) for f in families]
            triples = [triple for triple, _, _ in blocks]
            functions = (external_function_groups([(triple, f"{name}_{f.name}") for f, triple in zip(families, triples)])
                         if compile else triples)
            self.compiled = compile and all(F.class_name() == "External" for F, _, _ in functions)
            g = ca.vertcat(*[ca.vec(F.map(f.copies)(W, P)) for f, (F, _, _), (W, P) in zip(families, functions, local)])
            jac = self._jacobian(x, blocks, functions, local)
            lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self.ng)
            # the objective keeps CasADi's derivatives: a cheap expression of x
            hess_obj = ca.Function("objective_hess", [xs], [ca.triu(ca.hessian(fx, xs)[0])])
            hess = self._hessian(lam_g, blocks, functions, local) + lam_f * hess_obj(x)
            self.jac_g = ca.Function("nlp_jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac_g_x"])
            self.hess_lag = ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [hess],
                                        ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
        self.g_function = ca.Function("nlp_g", [x, p], [g])
        self.nlp = {"x": x, "p": p, "f": objective_fn(x), "g": g}

    def _jacobian(self, x, blocks, functions, local) -> ca.MX:
        """J: every block entry dF_i/dw_j at (row offset + k m + i, index[j, k]); no two blocks share a row,
        so the blocks' nonzeros are a permutation of J's."""
        rows, cols, values = [], [], []
        for f, offset, (_, jsp, _), (_, J, _), (W, P) in zip(self.families, self.row_offset, blocks, functions, local):
            i, j = (np.asarray(v, int) for v in jsp.get_triplet())
            k = np.arange(f.copies)[:, None]
            rows.append((offset + k * f.rows + i[None, :]).ravel())       # (K, nnz), as J.map's columns
            cols.append(f.index[j, :].T.ravel())
            values.append(ca.vec(J.map(f.copies)(W, P)))
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        order = np.lexsort((rows, cols))                                  # column-major: by column, then row
        sparsity = ca.Sparsity.triplet(self.ng, self.nx, rows[order].tolist(), cols[order].tolist())
        if sparsity.nnz() != len(rows):
            raise ValueError("two blocks write the same Jacobian entry")
        return ca.MX(sparsity, ca.vertcat(*values)[order.tolist()])

    def _hessian(self, lam_g, blocks, functions, local) -> ca.MX:
        """The upper triangle of sum_k d2(lam_k^T F)/dw2: each block entry (i, j) of the upper triangle at
        (min, max) of its variables' places; entries of blocks sharing variables (T, a node between two
        intervals) summed by a 0/1 matrix onto the global nonzeros."""
        rows, cols, values = [], [], []
        for f, offset, (_, _, hsp), (_, _, H), (W, P) in zip(self.families, self.row_offset, blocks, functions, local):
            i, j = (np.asarray(v, int) for v in hsp.get_triplet())
            a, b = f.index[i, :].T, f.index[j, :].T                       # (K, nnz)
            rows.append(np.minimum(a, b).ravel())
            cols.append(np.maximum(a, b).ravel())
            L = ca.reshape(lam_g[int(offset):int(offset) + f.copies * f.rows], f.rows, f.copies)
            values.append(ca.vec(H.map(f.copies)(W, P, L)))
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        sparsity = ca.Sparsity.triplet(self.nx, self.nx, rows.tolist(), cols.tolist())
        summation = ca.DM(ca.Sparsity(sparsity.nnz(), len(rows), np.arange(len(rows) + 1).tolist(),
                                      _nonzero_places(sparsity, rows, cols).tolist()), np.ones(len(rows)))
        return ca.MX(sparsity, ca.mtimes(summation, ca.vertcat(*values)))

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


def _nonzero_places(sp: ca.Sparsity, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """The nonzero index in sp (column-major) of each (row, col) pair."""
    colind, row = np.asarray(sp.colind(), int), np.asarray(sp.row(), int)
    key = cols * sp.size1() + rows
    all_keys = np.repeat(np.arange(sp.size2()), np.diff(colind)) * sp.size1() + row
    return np.searchsorted(all_keys, key)
