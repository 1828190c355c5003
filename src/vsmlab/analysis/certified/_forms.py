r"""The box arithmetic of the control quantities (SPEC section 11): bounds of ``k_d``, ``lambda_max``,
``lambda_min`` and the anisotropy over boxes of a spring space's ``z``, as forms ``mu . (K11, K12, K22)`` in the
spring stiffnesses, and enclosures of their gradients.

:class:`FormProblem` answers what the search of :mod:`._directional` asks of a box; the arithmetic is the
compiled loop over boxes :func:`~._form_kernels.form_box_bounds` (its docstring has the formulas), fed with
the packed tables of :mod:`._kernels`.  Its NumPy version is the tests' independent reference
(``tests/analysis/_reference_forms.py``), not production code.
"""

from __future__ import annotations

import numpy as np

from ._form_kernels import (B_FEASIBLE_CENTRE, B_KEEP, F_CENTRE, F_HI, F_LO, G_HI, G_LO, QUANTITY_CODES,
                            form_box_bounds, form_tangent_bounds)
from ._problem import LndetProblem
from ._spring_space import SpringSpace

__all__ = ["FormProblem", "eig_parts"]


def eig_parts(a, b, c):
    """Mean ``(a + c) / 2`` and radius ``sqrt(((a - c) / 2)^2 + b^2)`` of the eigenvalues of ``[[a, b], [b, c]]``."""
    return 0.5 * (a + c), np.hypot(0.5 * (a - c), b)


class FormProblem(LndetProblem):
    """The box arithmetic of :class:`~vsmlab.analysis.certified._problem.LndetProblem` over ``z``, with forms."""

    def __init__(self, ss: SpringSpace):
        super().__init__(ss.A, ss.basis, ss.offset, ss.caps, ss.tables, ss.hessians)
        if self.m != 2 or self.packed is None:
            # the forms are those of a 2x2 K_x (SPEC section 11), and LndetProblem packs the tables wherever
            # kernel_applies (every table since callable laws are tabulated): there is no other path to fall back on
            raise NotImplementedError("the control quantities' box bounds need a 2x2 K_x and packed tables "
                                      "(kernel_applies)")
        # the compiled loop's arrays (LndetProblem made basis, tau0, caps contiguous)
        W = self._kW = np.ascontiguousarray(np.stack(self.w, axis=-1), dtype=float)  # (N, S, 3)
        # per pose, what the eigenvalues' gradient enclosures read of every spring row and geometric rate:
        # twice the row's angle, and the geometric rate's (mean, R, psi) (v^T G v = mean + R cos(2 theta - psi))
        self._kphi2 = np.ascontiguousarray(np.arctan2(2.0 * W[..., 1], W[..., 0] - W[..., 2]))
        if self.geometric:
            g = self.Gu
            half = 0.5 * (g[..., 0] - g[..., 2])
            # spectral norms of the geometric term's rate along every coordinate (Weyl's bound)
            norm = np.hypot(half, g[..., 1]) + 0.5 * np.abs(g[..., 0] + g[..., 2])
            gang = np.stack([0.5 * (g[..., 0] + g[..., 2]), np.hypot(half, g[..., 1]), np.arctan2(g[..., 1], half)],
                            axis=-1)
            self._kG = (self.G0, self.Gu, np.ascontiguousarray(norm), np.ascontiguousarray(gang))
        else:
            self._kG = (np.zeros((1, 3)), np.zeros((1, 1, 3)), np.zeros((1, 1)), np.zeros((1, 1, 3)))

    def form_bounds(self, pose, lo, hi, quantity, d=None, gradient: bool = False, sense: str | None = None,
                    skip_dropped: bool = False, target=None):
        """Bounds of the objective over boxes, and the value at their centres.

        Returns
        -------
        st : dict
            The box state (contracted ``lo``, ``hi``, centres ``c``, ``keep``, ``feas``).
        f_lo, f_hi, f_c : ndarray, shape (B,)
        grad : tuple of ndarray, shape (B, m) each
            With ``gradient``: an enclosure of the objective's gradient over the box (``(-inf, inf)`` where it
            may not be differentiable there).

        With ``sense="max"`` the bounds that only sharpen ``f_lo`` (a minimum's) are skipped.  A box that holds
        no feasible point (``keep`` False) has NaN bounds and centre value (the compiled loop does not bound it).
        With ``skip_dropped`` (and ``gradient``), an anisotropy box whose gradient enclosure through
        ``t = |w| / mu`` excludes 0 has NaN bounds and that enclosure: the search drops it unbounded (the
        kernel's ``skip``).  ``target`` (B,): the bound on the searched side at which the search drops each box (NaN:
        none; the kernel's ``target``: the anisotropy's and ``lambda_min``'s minimum's), past which the bounds are
        not sharpened further.
        """
        if quantity not in QUANTITY_CODES:
            raise ValueError(f"unknown quantity {quantity!r}")
        pose = np.ascontiguousarray(pose, dtype=np.int64)
        B = pose.size
        m = self.d
        lo = np.array(lo, dtype=float, order="C")  # contracted in place: the caller's arrays stay
        hi = np.array(hi, dtype=float, order="C")
        dirs = np.zeros((1, 2)) if d is None else np.ascontiguousarray(np.broadcast_to(d, (B, 2)), dtype=float)
        out_c = np.empty((B, m))
        out_f = np.empty((3, B))
        out_b = np.empty((2, B), dtype=np.bool_)
        out_g = np.empty((2, B, m)) if gradient else np.empty((2, 1, m))
        G0, Gu, Gn, Gang = self._kG
        target = np.full(1, np.nan) if target is None else np.ascontiguousarray(target, dtype=float)
        if target.shape not in ((1,), (B,)):
            raise ValueError(f"target has shape {target.shape}; one value per box ({B},) is needed")
        form_box_bounds(pose, lo, hi, QUANTITY_CODES[quantity], dirs, bool(gradient), sense != "max",
                        bool(skip_dropped), self.basis, self.tau0, self.caps, self._kW, self._kphi2, self.geometric,
                        G0, Gu, Gn, Gang, self.packed, target, out_c, out_f, out_b, out_g)
        st = dict(pose=pose, lo=lo, hi=hi, c=out_c, keep=out_b[B_KEEP], feas=out_b[B_FEASIBLE_CENTRE])
        out = (st, out_f[F_LO], out_f[F_HI], out_f[F_CENTRE])
        return out + ((out_g[G_LO], out_g[G_HI]),) if gradient else out

    def tangent_bounds(self, pose, lo, hi, keep, anchor, quantity, d, convex_cap):
        """Lower bounds of ``k_d`` or an eigenvalue over boxes where every spring's stiffness is convex, from
        the tangent at the point of each box nearest to ``anchor`` (:func:`~._form_kernels.form_tangent_bounds`).

        Parameters
        ----------
        pose : ndarray of int, shape (B,)
        lo, hi : ndarray, shape (B, m)
            Contracted boxes (``st["lo"]``, ``st["hi"]`` of :meth:`form_bounds`).
        keep : ndarray of bool, shape (B,)
        anchor : ndarray, shape (B, m)
            NaN: the box's centre.
        quantity : {"kdir", "lambda-max", "lambda-min"}
        d : ndarray, shape (B, 2), or None
            ``kdir``'s directions.
        convex_cap : ndarray, shape (S,)
            Where every spring's ``ln kappa`` is convex (``EvenFunctionTable.log_convex_cap``).

        Returns
        -------
        ndarray, shape (B,)
            NaN where a box is not kept or some torque leaves its convex range.
        """
        B = len(pose)
        out = np.empty(B)
        dirs = np.zeros((1, 2)) if d is None else np.ascontiguousarray(np.broadcast_to(d, (B, 2)), dtype=float)
        form_tangent_bounds(np.ascontiguousarray(pose, dtype=np.int64), np.ascontiguousarray(lo, dtype=float),
                            np.ascontiguousarray(hi, dtype=float), np.ascontiguousarray(keep, dtype=np.bool_),
                            np.ascontiguousarray(anchor, dtype=float), QUANTITY_CODES[quantity], dirs, self.basis,
                            self.tau0, np.ascontiguousarray(convex_cap, dtype=float), self._kW, self.packed, out)
        return out
