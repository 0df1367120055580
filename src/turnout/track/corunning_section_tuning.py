"""Automatic tuning of the co-running section to the FE model along a route.

At every position of :class:`~turnout.track.corunning_section.SectionSlots` the parameters of
the wheelset's section (:mod:`turnout.track.corunning_section`) are fitted, lateral and
vertical separately, to the FE model's **receptance matrix** between the rail points the
section carries there: the point terms of every rail body and the transfer terms between them
(left–right, stock–switch, wing–nose), over a wide band (60 log-spaced frequencies from 20 Hz
to 2 kHz by default: the crossing impact P1 lies near 1 kHz, and a band ending there leaves the
rails' response above it free — two fits of equal error to 1 kHz gave P1 +8 % and +41 % of
``fe``), with the static point stiffness of every rail body held **exactly**:

- unknowns θ: the logarithms of the rail masses and pad dampers of the slots that hold a body,
  of the sleeper, ballast masses (and the sleeper's roll inertia) and of the ballast and ground
  dampers; logits of the foundation's share of the static compliance (per side vertically)
  and of its split between ballast and ground. Each rail pad's stiffness is then what makes
  that rail's static point compliance the FE value: 1/k_pad = G_FE − (foundation compliance at
  the rail's lateral position);
- residuals over the band: ln(H/H_FE) of every point term (log amplitude in nepers and phase
  in radians alike) and (H − H_FE)/√(|H_FE,ss| |H_FE,tt|) of every transfer term, the static
  compliance included as the band's first point, weighted as :data:`STATIC_WEIGHT`
  frequencies (its point terms are exact by construction; its transfer terms say how much of
  a rail's static deflection its neighbour shares: without them the stock–switch static
  transfer came out 0.14 of the point compliance against the FE model's 0.68), plus a pull
  ``smoothing`` × (θ − θ_neighbour) towards the previous position's solution;
  ``scipy.optimize.least_squares`` (trust-region reflective) with the analytic Jacobian
  (∂H = −Xᵀ ∂A X, X the section's response to unit rail loads);
- the first position is fitted from several starting points, the next ones warm-started from
  their neighbour (refitted from the starts where the warm fit is much worse);
- a slot empty at a position (the switch rail ahead of its toe) is fitted without it, then
  given the parameters of the nearest position where it holds a body and the section refitted
  with it on board, so the rails that carry are tuned to the section the run will have.

The FE side: one LDLᵀ factorisation per frequency, and per position one sparse forward solve
per rail point restricted to its elimination-tree reach (:mod:`turnout.track.corunning_fe`);
the Gram products of those vectors are the receptance matrix.
"""

from __future__ import annotations

import itertools
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares
from threadpoolctl import threadpool_limits

from turnout import cache
from turnout.analysis.receptance import frequency_grid
from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.interpolation import PointMap, point_map
from turnout.fe.ldlt import LDLT
from turnout.fe.model import FEModel
from turnout.fe.solvers import DynamicStiffness
from turnout.track import corunning_section as cs
from turnout.track.corunning_section import N_ROW, N_SLOTS, SectionSlots
from turnout.validation import require_non_negative, require_positive, require_positive_int

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
DB_PER_NEPER = 20.0 / np.log(10.0)
DIRECTIONS = ("y", "z")

_MAX_MASS = 1e5  # kg (kg m² for the roll inertia)
_DAMPING = (1e2, 1e8)  # N s/m
_MAX_LOGIT = 12.0
_FOUNDATION_SHARE = 0.98  # most of a rail's static compliance the foundation may take
_PAD_FLOOR = 0.02  # least share of a rail's static compliance left to its pad
_RESTART_RATIO = 2.0
TUNING_VERSION = 9
STATIC_WEIGHT = 30.0
"""The static compliance's weight in the fit, in frequencies of the band."""
HIGH_BAND_HZ, HIGH_BAND_WEIGHT = 700.0, 4.0
"""The band above this frequency [Hz] weighs this much more in the fit: the crossing impact
P1 is set by the rails' response there (weights 1, 2 and 4 gave P1 +11 %, +16 % and −4 % of
fe on the through route, +14 %, +6 % and −9 % on the diverging one)."""
RAIL_PULL = 0.2
"""The smoothing's weight on the rails' own parameters, relative to the shared ones'."""
"""Part of every cached table's key: raised when the fit itself changes."""


# -- the FE receptance matrix at the section's rail points ------------------------------------


@numba.njit(cache=True, nogil=True)
def _group_inverse(lp, Li, Lx, D, parent, rows, weights, out):  # pragma: no cover - compiled
    """out[g, a, b] = h_aᵀ A⁻¹ h_b for the members a, b of group g (rows (g, m, 4) of factor
    rows, −1 unused), A = Pᵀ L D Lᵀ P factorised: y_a = L⁻¹ P h_a on its reach, then Gram."""
    n = D.shape[0]
    m = rows.shape[1]
    Y = np.zeros((m, n), dtype=Lx.dtype)
    mark = np.full(n, -1, dtype=np.int64)
    union = np.zeros(n, dtype=np.bool_)
    reach = np.empty(n, dtype=np.int64)
    members = np.empty(m * n, dtype=np.int64)
    for g in range(rows.shape[0]):
        total = 0
        for a in range(m):
            count = 0
            for k in range(4):
                i = rows[g, a, k]
                if i < 0:
                    continue
                Y[a, i] += weights[g, a, k]
                while i != -1 and mark[i] != g * m + a:
                    mark[i] = g * m + a
                    reach[count] = i
                    count += 1
                    i = parent[i]
            path = np.sort(reach[:count])
            for j in path:
                yj = Y[a, j]
                for p in range(lp[j], lp[j + 1]):
                    Y[a, Li[p]] -= Lx[p] * yj
                if not union[j]:
                    union[j] = True
                    members[total] = j
                    total += 1
        for a in range(m):
            for b in range(a, m):
                acc = Y[0, 0] * 0.0
                for q in range(total):
                    j = members[q]
                    acc += Y[a, j] * Y[b, j] / D[j]
                out[g, a, b] = acc
                out[g, b, a] = acc
        for q in range(total):
            j = members[q]
            union[j] = False
            for a in range(m):
                Y[a, j] = 0.0


def _group_receptance(factor: LDLT, dofs: NDArray[np.int64], weights: FloatArray) -> NDArray:
    symbolic = factor.symbolic
    inverse = np.empty(symbolic.n, dtype=np.int64)
    inverse[symbolic.perm] = np.arange(symbolic.n)
    rows = np.where(dofs >= 0, inverse[np.maximum(dofs, 0)], -1)
    out = np.empty((dofs.shape[0], dofs.shape[1], dofs.shape[1]), dtype=factor.D.dtype)
    _group_inverse(
        symbolic.lp, factor.Li, factor.Lx, factor.D, symbolic.parent,
        np.ascontiguousarray(rows), np.ascontiguousarray(weights, dtype=float), out,
    )  # fmt: skip
    return out


def fe_section_receptance(
    model: FEModel,
    slots: SectionSlots,
    frequency_hz: FloatArray,
    matrices: SystemMatrices | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[FloatArray, ComplexArray]:
    """The FE model's static compliance (g, 2, 4, 4) [m/N] and receptance (g, 2, 4, 4, f)
    [m/N] between the section's rail points (per direction y, z; zero for empty slots)."""
    matrices = matrices or assemble(model)
    g = slots.x.size
    dofs = np.full((g, 2 * N_SLOTS, 4), -1, dtype=np.int64)
    weights = np.zeros((g, 2 * N_SLOTS, 4))
    for s in range(N_SLOTS):
        side = s // 2
        for b in np.unique(slots.body[:, s][slots.body[:, s] >= 0]):
            where = np.flatnonzero(slots.body[:, s] == b)
            for d, direction in enumerate(DIRECTIONS):
                mapping = point_map(model, slots.names[b], slots.side_x[where, side], direction)
                dofs[where, d * N_SLOTS + s] = mapping.dofs
                weights[where, d * N_SLOTS + s] = mapping.weights
    pencil = DynamicStiffness.of(matrices.K, matrices.M, matrices.C)
    static_k = pencil.static(model)
    if static_k.n_free:  # a point on a free motion has no static compliance: an error
        points = PointMap(dofs.reshape(-1, 4), weights.reshape(-1, 4))
        static_k.require_supported(points.matrix(matrices.n_dofs).T)
    full = _group_receptance(static_k.factor, dofs, weights).real
    static = np.stack([full[:, :N_SLOTS, :N_SLOTS], full[:, N_SLOTS:, N_SLOTS:]], axis=1)
    h = np.empty((g, 2, N_SLOTS, N_SLOTS, frequency_hz.size), dtype=complex)
    for i, f in enumerate(frequency_hz):
        block = _group_receptance(pencil.at_frequency(2.0 * np.pi * f), dofs, weights)
        h[:, 0, :, :, i] = block[:, :N_SLOTS, :N_SLOTS]
        h[:, 1, :, :, i] = block[:, N_SLOTS:, N_SLOTS:]
        if progress is not None:
            progress(i + 1, frequency_hz.size)
    return static, h


# -- the fit of one direction at one position ---------------------------------------------------


def _sigmoid(s: float) -> float:
    return 1.0 / (1.0 + np.exp(-s))


def _logit(p: float) -> float:
    p = min(max(p, 1e-5), 1.0 - 1e-5)
    return float(np.clip(np.log(p / (1.0 - p)), -_MAX_LOGIT + 1e-6, _MAX_LOGIT - 1e-6))


class _Fit:
    """Least-squares fit of one direction (0 lateral, 1 vertical) of one section position."""

    def __init__(
        self,
        direction: int,
        base: FloatArray,
        present: NDArray[np.bool_],
        static: FloatArray,
        h_fe: ComplexArray,
        omega: FloatArray,
        rail_floor: FloatArray,
    ) -> None:
        self.d = direction
        self.base = base.copy()
        self.present = np.flatnonzero(present)
        self.G = np.diag(static).copy()  # static point compliance of each slot
        # the static compliance as the band's first point (ω = 0), weighted as STATIC_WEIGHT
        # frequencies: its point terms are exact by construction, its transfer terms (how
        # much of a rail's static deflection its neighbour shares) are fitted there too
        self.omega = np.r_[0.0, omega]
        h_fe = np.concatenate([np.asarray(static, dtype=complex)[..., None], h_fe], axis=-1)
        self.h_fe = h_fe  # (4, 4, f + 1)
        high = np.where(omega > 2.0 * np.pi * HIGH_BAND_HZ, np.sqrt(HIGH_BAND_WEIGHT), 1.0)
        self.weight_f = np.r_[np.sqrt(STATIC_WEIGHT), high]
        p = self.present
        self.ln_h = np.log(h_fe[p, p])  # (P, f)
        self.point_scale = self.weight_f
        pairs = [(a, b) for i, a in enumerate(p) for b in p[i + 1 :]]
        self.pairs = pairs
        self.pair_a = np.array([a for a, _ in pairs], dtype=np.int64)
        self.pair_b = np.array([b for _, b in pairs], dtype=np.int64)
        self.h_pairs = h_fe[self.pair_a, self.pair_b]  # (pairs, f)
        self.norm_pairs = (
            np.sqrt(np.abs(h_fe[self.pair_a, self.pair_a]) * np.abs(h_fe[self.pair_b, self.pair_b]))
            / self.weight_f
        )
        slots = [int(s) for s in p]
        self.log_index: list[int]
        if direction == 0:
            self.log_index = [6 * s + cs.MASS_Y for s in slots]
            self.log_index += [6 * s + cs.PAD_C_Y for s in slots]
            self.log_index += [cs.SLEEPER_MASS_Y, cs.BALLAST_MASS_Y]
            self.log_index += [cs.BALLAST_C_Y, cs.GROUND_C_Y]
            self.n_logit = 2
        else:
            self.log_index = [6 * s + cs.MASS_Z for s in slots]
            self.log_index += [6 * s + cs.PAD_C_Z for s in slots]
            self.log_index += [cs.SLEEPER_MASS_Z, cs.SLEEPER_INERTIA]
            for side in (0, 1):
                z = cs.SIDE_Z + 5 * side
                self.log_index += [z + cs.BALLAST_MASS_Z, z + cs.BALLAST_C_Z, z + cs.GROUND_C_Z]
            self.n_logit = 4
        n_log = len(self.log_index)
        lower, upper = [], []
        for i in self.log_index:
            lo: float
            hi: float
            if i < 6 * N_SLOTS and i % 6 in (cs.MASS_Y, cs.MASS_Z):
                lo, hi = float(rail_floor[i // 6]), _MAX_MASS
            elif i in _MASSES:
                lo, hi = 1.0, _MAX_MASS
            else:
                lo, hi = _DAMPING
            lower.append(np.log(lo))
            upper.append(np.log(hi))
        self.lower = np.r_[lower, np.full(self.n_logit, -_MAX_LOGIT)]
        self.upper = np.r_[upper, np.full(self.n_logit, _MAX_LOGIT)]
        self.n = n_log + self.n_logit
        self.a = float(base[cs.SUPPORT_Y])
        b = base[cs.SLOT_Y : cs.SLOT_Y + N_SLOTS]
        self.w = np.stack([(self.a - b) / (2 * self.a), (self.a + b) / (2 * self.a)])  # (2, 4)
        self.clamped = False
        self._prepare_geometry()
        # the pull towards the neighbour: full on the shared sleeper and ballast (one body
        # along the track), weaker on each rail's own mass and pad, which follow the
        # stiffness variation between sleepers
        n_slot = 2 * len(slots)
        self.pull = np.r_[np.full(n_slot, RAIL_PULL), np.ones(self.n - n_slot)]

    # θ ↔ row
    def row(self, theta: FloatArray) -> FloatArray:
        r = self.base.copy()
        n_log = len(self.log_index)
        r[self.log_index] = np.exp(theta[:n_log])
        sig = [_sigmoid(t) for t in theta[n_log:]]
        p = self.present
        if self.d == 0:
            c_f = sig[0] * _FOUNDATION_SHARE * self.G[p].min()
            r[cs.BALLAST_K_Y] = 1.0 / (c_f * sig[1])
            r[cs.GROUND_K_Y] = 1.0 / (c_f * (1.0 - sig[1]))
            found = np.full(N_SLOTS, c_f)
            pads = [6 * s + cs.PAD_K_Y for s in p]
        else:
            c = np.empty(2)
            for side in (0, 1):
                ref = self._reference(side)
                c[side] = sig[side] * _FOUNDATION_SHARE * ref
                b = cs.SIDE_Z + 5 * side
                r[b + cs.BALLAST_K_Z] = 1.0 / (c[side] * sig[2 + side])
                r[b + cs.GROUND_K_Z] = 1.0 / (c[side] * (1.0 - sig[2 + side]))
            found = c[0] * self.w[0] ** 2 + c[1] * self.w[1] ** 2
            pads = [6 * s + cs.PAD_K_Z for s in p]
        pad = self.G[p] - found[p]
        floor = _PAD_FLOOR * self.G[p]
        self.clamped = bool(np.any(pad < floor))
        r[pads] = 1.0 / np.maximum(pad, floor)
        return r

    def _reference(self, side: int) -> float:
        p = self.present
        w2 = self.w[side, p] ** 2
        near = w2 > 0.25
        if not np.any(near):
            return float(self.G[p].min())
        return float((self.G[p][near] / w2[near]).min())

    def theta_of(self, row: FloatArray) -> FloatArray:
        """θ of a row (a neighbour's solution): masses and dampers as they are, the shares
        recomputed from its springs (clipped to this position's bounds)."""
        theta = np.empty(self.n)
        n_log = len(self.log_index)
        theta[:n_log] = np.log(np.maximum(row[self.log_index], 1e-30))
        if self.d == 0:
            c_f = 1.0 / row[cs.BALLAST_K_Y] + 1.0 / row[cs.GROUND_K_Y]
            theta[n_log] = _logit(c_f / (_FOUNDATION_SHARE * self.G[self.present].min()))
            theta[n_log + 1] = _logit(1.0 / row[cs.BALLAST_K_Y] / c_f)
        else:
            for side in (0, 1):
                b = cs.SIDE_Z + 5 * side
                c = 1.0 / row[b + cs.BALLAST_K_Z] + 1.0 / row[b + cs.GROUND_K_Z]
                theta[n_log + side] = _logit(c / (_FOUNDATION_SHARE * self._reference(side)))
                theta[n_log + 2 + side] = _logit(1.0 / row[b + cs.BALLAST_K_Z] / c)
        return np.clip(theta, self.lower + 1e-9, self.upper - 1e-9)

    def starts(self) -> list[FloatArray]:
        out = []
        for scale in (0.5, 2.0):
            for share in (0.3, 0.7):
                r = self.base.copy()
                for s in self.present:
                    r[6 * s + cs.MASS_Y] = r[6 * s + cs.MASS_Z] = scale * 40.0
                    r[6 * s + cs.PAD_C_Y] = r[6 * s + cs.PAD_C_Z] = 5e4
                r[cs.SLEEPER_MASS_Y] = r[cs.SLEEPER_MASS_Z] = scale * 150.0
                r[cs.SLEEPER_INERTIA] = scale * 150.0 * 0.75**2 / 3.0
                r[cs.BALLAST_MASS_Y] = scale * 300.0
                r[cs.BALLAST_C_Y] = r[cs.GROUND_C_Y] = 8e4
                for side in (0, 1):
                    b = cs.SIDE_Z + 5 * side
                    r[b + cs.BALLAST_MASS_Z] = scale * 300.0
                    r[b + cs.BALLAST_C_Z] = r[b + cs.GROUND_C_Z] = 8e4
                theta = self.theta_of(r)
                theta[len(self.log_index) :] = _logit(share)
                out.append(theta)
        return out

    # residuals and Jacobian
    def _prepare_geometry(self) -> None:
        """The direction's dofs, its rail dofs, and the element vectors there (fixed: the
        geometry is not fitted)."""
        dofs = cs.LATERAL_DOFS if self.d == 0 else cs.VERTICAL_DOFS
        self.dofs = dofs
        vec = np.empty(cs.N_DOFS)
        elements, vectors = [], []
        for e in range(cs.ELEMENT_K.size):
            cs.element_vector(self.base, e, vec)
            if np.any(vec[dofs] != 0.0) and not np.any(np.delete(vec, dofs) != 0.0):
                elements.append(e)
                vectors.append(vec[dofs].copy())
        self.elements = np.array(elements)
        self.vectors = np.array(vectors)  # (n_e, nd)
        self.masses = cs.MASS_OF[dofs]
        # the parameters of the direction: its masses, springs and dampers, row index → slot
        self.params = np.unique(
            np.r_[self.masses, cs.ELEMENT_K[self.elements], cs.ELEMENT_C[self.elements]]
        )

    def _response(self, row: FloatArray) -> tuple[ComplexArray, ComplexArray]:
        """(X (f, nd, 4) the direction's response to unit rail loads, H (f, 4, 4))."""
        M, C, K = (np.empty((cs.N_DOFS, cs.N_DOFS)) for _ in range(3))
        cs.assemble(row, M, C, K)
        d = self.dofs
        w = self.omega[:, None, None]
        A = (K[np.ix_(d, d)] - w**2 * M[np.ix_(d, d)]) + 1j * w * C[np.ix_(d, d)]
        E = np.zeros((d.size, N_SLOTS))
        E[np.arange(N_SLOTS), np.arange(N_SLOTS)] = 1.0  # the rail dofs come first
        X = np.asarray(
            np.linalg.solve(A, np.broadcast_to(E, (w.shape[0], d.size, N_SLOTS))), dtype=complex
        )
        return X, X[:, :N_SLOTS, :]

    def residuals(self, theta: FloatArray, prior: FloatArray | None, weight: float) -> FloatArray:
        _, H = self._response(self.row(theta))
        return self._pack(H, theta, prior, weight)

    def _pack(
        self, H: ComplexArray, theta: FloatArray, prior: FloatArray | None, weight: float
    ) -> FloatArray:
        p = self.present
        point = (np.log(H[:, p, p]).T - self.ln_h) * self.point_scale  # (P, f)
        parts = [point.real.ravel(), point.imag.ravel()]
        if self.pairs:
            a, b = self.pair_a, self.pair_b
            r = (H[:, a, b].T - self.h_pairs) / self.norm_pairs
            parts += [r.real.ravel(), r.imag.ravel()]
        if prior is not None:
            parts.append(weight * self.pull * (theta - prior))
        return np.concatenate(parts)

    def jacobian(self, theta: FloatArray, prior: FloatArray | None, weight: float) -> FloatArray:
        row = self.row(theta)
        X, H = self._response(row)
        dp = np.zeros((self.params.size, self.n))
        n_log = len(self.log_index)
        column = {int(q): i for i, q in enumerate(self.params)}
        for j, q in enumerate(self.log_index):  # row[q] = exp θ_j
            dp[column[int(q)], j] = row[q]
        step = 1e-6
        for j in range(n_log, self.n):  # the springs of the shares: central differences
            t = theta.copy()
            t[j] += step
            up = self.row(t)[self.params]
            t[j] -= 2 * step
            dp[:, j] = (up - self.row(t)[self.params]) / (2 * step)
        self.row(theta)  # leaves ``clamped`` as at θ
        dH = self._dH(X)  # (n_params, f, 4, 4)
        total = (dp.T @ dH.reshape(dH.shape[0], -1)).reshape(self.n, *dH.shape[1:])
        p = self.present
        point = (total[:, :, p, p] / H[None, :, p, p]).transpose(0, 2, 1) * self.point_scale
        parts = [point.real.reshape(self.n, -1), point.imag.reshape(self.n, -1)]
        if self.pairs:
            r = total[:, :, self.pair_a, self.pair_b].transpose(0, 2, 1) / self.norm_pairs
            parts += [r.real.reshape(self.n, -1), r.imag.reshape(self.n, -1)]
        J = np.concatenate(parts, axis=1).T
        if prior is not None:
            J = np.vstack([J, weight * np.diag(self.pull)])
        return J

    def _dH(self, X: ComplexArray) -> ComplexArray:
        """∂H/∂row[params] (n_params, f, 4, 4): ∂A is −ω² on a mass, e eᵀ (iω e eᵀ) on a
        spring (damper), and ∂H = −Xᵀ ∂A X."""
        w = self.omega[:, None, None]
        out = np.zeros((self.params.size, self.omega.size, N_SLOTS, N_SLOTS), dtype=complex)
        where = {int(q): i for i, q in enumerate(self.params)}
        for i, q in enumerate(self.masses):
            x = X[:, i, :]
            out[where[int(q)]] += w**2 * x[:, :, None] * x[:, None, :]
        q = np.matmul(self.vectors[None], X).transpose(1, 0, 2)  # (n_e, f, 4)
        outer = q[:, :, :, None] * q[:, :, None, :]
        for n, e in enumerate(self.elements):
            out[where[int(cs.ELEMENT_K[e])]] -= outer[n]
            out[where[int(cs.ELEMENT_C[e])]] -= 1j * w * outer[n]
        return out

    def solve(
        self, start: FloatArray, prior: FloatArray | None, weight: float
    ) -> tuple[FloatArray, float, float]:
        """(θ, total cost, misfit cost) of a fit from ``start``."""
        x0 = np.clip(start, self.lower + 1e-9, self.upper - 1e-9)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            result = least_squares(
                self.residuals, x0, jac=self.jacobian, bounds=(self.lower, self.upper),
                method="trf", args=(prior, weight), x_scale=1.0, ftol=1e-7, xtol=1e-7,
                max_nfev=60,
            )  # fmt: skip
        n_fit = result.fun.size - (self.n if prior is not None else 0)
        misfit = 0.5 * float(np.sum(result.fun[:n_fit] ** 2))
        return result.x, float(result.cost), misfit

    def best(
        self, starts: list[FloatArray], prior: FloatArray | None, weight: float
    ) -> tuple[FloatArray, float]:
        found: tuple[float, FloatArray, float] | None = None
        for start in starts:
            theta, total, misfit = self.solve(start, prior, weight)
            if found is None or total < found[0]:
                found = (total, theta, misfit)
        assert found is not None
        return found[1], found[2]


_MASSES = {
    cs.SLEEPER_MASS_Y, cs.SLEEPER_MASS_Z, cs.SLEEPER_INERTIA, cs.BALLAST_MASS_Y,
    cs.SIDE_Z + cs.BALLAST_MASS_Z, cs.SIDE_Z + 5 + cs.BALLAST_MASS_Z,
}  # fmt: skip


# -- the table ---------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SectionError:
    """How well the section reproduces the FE receptance matrix at each position.

    Arrays (g, 2, 4[, 4]) per position, direction (y, z) and slot (pair of slots); NaN where a
    slot holds no body. Over ``band_hz``.

    Attributes:
        point_rms_db: RMS over the band of 20 log10 |H_ss / H_FE,ss| [dB].
        point_phase_rms_deg: RMS of the phase of H_ss / H_FE,ss [deg].
        transfer_rms: RMS over the band of |H_st − H_FE,st| / √(|H_FE,ss| |H_FE,tt|) (a
            fraction of the point receptances).
        transfer_fe: the FE transfer ratio |H_FE,st| / √(|H_FE,ss| |H_FE,tt|) at the band's
            lowest frequency, to tell strongly coupled pairs from weakly coupled ones.
        static_error: the section's static point compliance / the FE one − 1.
    """

    x: FloatArray
    band_hz: tuple[float, float]
    point_rms_db: FloatArray
    point_phase_rms_deg: FloatArray
    transfer_rms: FloatArray
    transfer_fe: FloatArray
    static_error: FloatArray

    def summary(self) -> str:
        """One line per direction: worst and mean errors of point and transfer terms."""
        lines = []
        for d, name in enumerate(DIRECTIONS):
            p = self.point_rms_db[:, d]
            t = self.transfer_rms[:, d]
            k = np.nanmax(np.abs(self.static_error[:, d]))
            lines.append(
                f"{name}: point terms RMS {np.nanmean(p):.2f} dB mean, {np.nanmax(p):.2f} dB "
                f"max; transfer terms RMS {100 * np.nanmean(t):.1f} % mean, "
                f"{100 * np.nanmax(t):.1f} % max of the point receptance; static |error| "
                f"≤ {100 * k:.2g} %"
            )
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class SectionTable:
    """Tuned section rows along a route, interpolated linearly in the section's abscissa.

    Attributes:
        slots: what the section carries where (the positions ``slots.x``).
        rows: (g, N_ROW) parameter rows (:func:`~turnout.track.corunning_section.
            parameter_names`).
        frequency_hz: the tuning frequencies [Hz].
        fe_static: (g, 2, 4, 4) the FE static compliance [m/N] between the section's points.
        fe_receptance: (g, 2, 4, 4, f) the FE receptance [m/N] there.
        model_name: the FE model tuned to.
        options: the tuning options and time (``seconds``).
    """

    slots: SectionSlots
    rows: FloatArray
    frequency_hz: FloatArray
    fe_static: FloatArray
    fe_receptance: ComplexArray
    model_name: str = ""
    options: dict[str, float] = field(default_factory=dict)

    def carried(self) -> NDArray[np.int64]:
        """(g, 4) the body each slot carries at each position (index into ``slots.names``):
        its own where it holds one, else that of the nearest position where it does (the
        parameters it was given, :func:`_hold`); −1 for a slot that never holds one."""
        body = self.slots.body
        out = body.copy()
        for s in range(N_SLOTS):
            where = np.flatnonzero(body[:, s] >= 0)
            if where.size == 0:
                continue
            for i in np.flatnonzero(body[:, s] < 0):
                before = where[where < i]
                out[i, s] = body[before[-1] if before.size else where[where > i][0], s]
        return out

    def row_at(self, x: float) -> FloatArray:
        """The parameter row at section abscissa ``x`` [m], linear between positions."""
        s = self.slots.x
        if not s[0] - 1e-9 <= x <= s[-1] + 1e-9:
            raise InputError("section position", x, f"{s[0]:.3f} m ≤ x ≤ {s[-1]:.3f} m")
        i = int(np.clip(np.searchsorted(s, x, side="right") - 1, 0, s.size - 2))
        t = float(np.clip((x - s[i]) / (s[i + 1] - s[i]), 0.0, 1.0))
        return (1.0 - t) * self.rows[i] + t * self.rows[i + 1]

    def receptance(self) -> ComplexArray:
        """(g, 2, 4, 4, f) the section's own receptance at the tuning positions."""
        omega = 2.0 * np.pi * self.frequency_hz
        out = np.empty_like(self.fe_receptance)
        for i, row in enumerate(self.rows):
            H = cs.receptance_matrix(row, omega)  # (f, 8, 8)
            for d in (0, 1):
                block = H[:, d * N_SLOTS : (d + 1) * N_SLOTS, d * N_SLOTS : (d + 1) * N_SLOTS]
                out[i, d] = np.moveaxis(block, 0, -1)
        return out

    def error(self, band_hz: tuple[float, float] | None = None) -> SectionError:
        """The tuning error at every position (:class:`SectionError`), over the table's
        frequencies within ``band_hz`` [Hz] (default: all of them)."""
        H = self.receptance()
        fe = self.fe_receptance
        f = self.frequency_hz
        if band_hz is not None:
            keep = (f >= band_hz[0] * (1 - 1e-9)) & (f <= band_hz[1] * (1 + 1e-9))
            if not keep.any():
                raise InputError(
                    "band_hz", band_hz, f"a band holding some of {f[0]:g}–{f[-1]:g} Hz"
                )
            H, fe, f = H[..., keep], fe[..., keep], f[keep]
        present = self.slots.body >= 0  # (g, 4)
        diag = np.arange(N_SLOTS)
        ratio = H[:, :, diag, diag] / np.where(fe[:, :, diag, diag] == 0, 1.0, fe[:, :, diag, diag])
        amp = DB_PER_NEPER * np.log(np.abs(ratio))
        mask = present[:, None, :]
        point_db = np.where(mask, np.sqrt(np.mean(amp**2, axis=-1)), np.nan)
        phase = np.where(mask, np.degrees(np.sqrt(np.mean(np.angle(ratio) ** 2, axis=-1))), np.nan)
        point = np.abs(fe[:, :, diag, diag])  # (g, 2, 4, f)
        norm = np.sqrt(point[:, :, :, None, :] * point[:, :, None, :, :])
        norm = np.where(norm == 0, 1.0, norm)
        transfer = np.sqrt(np.mean(np.abs(H - fe) ** 2 / norm**2, axis=-1))
        pair = present[:, None, :, None] & present[:, None, None, :]
        transfer = np.where(pair, transfer, np.nan)
        transfer[:, :, diag, diag] = np.nan
        coupling = np.where(pair, np.abs(fe[..., 0]) / norm[..., 0], np.nan)
        static = np.empty((self.rows.shape[0], 2, N_SLOTS))
        for i, row in enumerate(self.rows):
            G = cs.static_compliance(row)
            for d in (0, 1):
                g = np.diag(G)[d * N_SLOTS : (d + 1) * N_SLOTS]
                fe_g = np.diag(self.fe_static[i, d])
                static[i, d] = np.where(fe_g > 0, g / np.where(fe_g > 0, fe_g, 1.0) - 1.0, np.nan)
        static = np.where(mask, static, np.nan)
        return SectionError(
            self.slots.x, (float(f[0]), float(f[-1])), point_db, phase, transfer, coupling, static
        )

    # -- persistence ------------------------------------------------------------------------
    def to_arrays(self) -> dict[str, NDArray]:
        s = self.slots
        return {
            "x": s.x, "side_x": s.side_x, "body": s.body, "lateral_m": s.lateral_m,
            "names": np.array(s.names, dtype=str), "support_m": np.array(s.support_m),
            "route": np.array(s.route), "zones": np.array(s.zones, dtype=float),
            "rows": self.rows, "frequency_hz": self.frequency_hz,
            "fe_static": self.fe_static, "fe_receptance": self.fe_receptance.astype(np.complex64),
            "model_name": np.array(self.model_name),
            "option_names": np.array(list(self.options), dtype=str),
            "option_values": np.array(list(self.options.values()), dtype=float),
        }  # fmt: skip

    @classmethod
    def from_arrays(cls, data: dict[str, NDArray]) -> SectionTable:
        slots = SectionSlots(
            np.asarray(data["x"], dtype=float), np.asarray(data["side_x"], dtype=float),
            np.asarray(data["body"], dtype=np.int64), np.asarray(data["lateral_m"], dtype=float),
            tuple(str(n) for n in data["names"]), float(data["support_m"]), str(data["route"]),
            tuple(float(z) for z in data["zones"]),
        )  # fmt: skip
        options = dict(
            zip(
                (str(n) for n in data["option_names"]),
                (float(v) for v in data["option_values"]),
                strict=True,
            )
        )
        return cls(
            slots, np.asarray(data["rows"], dtype=float),
            np.asarray(data["frequency_hz"], dtype=float), np.asarray(data["fe_static"]),
            np.asarray(data["fe_receptance"]).astype(complex), str(data["model_name"]), options,
        )  # fmt: skip


# -- tuning -----------------------------------------------------------------------------------


def tune_section(
    model: FEModel,
    slots: SectionSlots,
    *,
    fmin_hz: float = 20.0,
    fmax_hz: float = 2000.0,
    n_frequencies: int = 60,
    min_rail_mass_length_m: float = 0.1,
    smoothing: float = 1.0,
    zones: bool = False,
    matrices: SystemMatrices | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> SectionTable:
    """Tune the co-running section to ``model`` at every position of ``slots``.

    ``zones``: the paper's own variant (UoB in Simpack, whose masses could not vary during a
    simulation): one parameter set per zone between ``slots.zones`` (plain line, switch
    panel, crossing panel, plain line), fitted as below to the zone's mean FE receptance
    matrix with its mean static compliance held (see :func:`_zone_rows`).

    ``min_rail_mass_length_m``: lower bound of each rail mass, in metres of its rail (as the
    point-chain tuning: the mass-like part of a rail's point impedance near 1 kHz);
    ``smoothing``: the pull towards the neighbouring position's solution; ``progress`` is
    called as ``progress(stage, done, total)``, stage ``fe`` or ``fit``.
    """
    start = time.perf_counter()
    require_positive("min_rail_mass_length_m", min_rail_mass_length_m)
    require_non_negative("smoothing", smoothing)
    require_positive_int("n_frequencies", n_frequencies)
    f = frequency_grid(fmin_hz, fmax_hz, n_frequencies)

    def fe_progress(done: int, total: int) -> None:
        if progress is not None:
            progress("fe", done, total)

    static, h = fe_section_receptance(model, slots, f, matrices, fe_progress)
    floors = _rail_mass_floor(model, slots, min_rail_mass_length_m)
    omega = 2.0 * np.pi * f
    g = slots.x.size
    on = slots.on()
    present = slots.body >= 0
    base = _template(slots.support_m)
    rows = np.empty((g, N_ROW))
    for i in range(g):
        rows[i] = base
        rows[i, cs.SLOT_Y : cs.SLOT_Y + N_SLOTS] = slots.lateral_m[i]
        rows[i, cs.SLOT_ON : cs.SLOT_ON + N_SLOTS] = present[i]
    for s in np.flatnonzero(~on):  # never carries: a decoupled dummy (see the module doc)
        rows[:, 6 * s : 6 * s + 6] = 1.0
    with threadpool_limits(1):  # small dense algebra: a BLAS pool costs more than it saves
        fitted = _fit_positions(
            rows, present, static, h, omega, floors, smoothing, range(g), progress
        )
        held = _hold(fitted, present, on, slots)
        again = [i for i in range(g) if np.any(on & ~present[i])]
        rows = held
        if again:
            refit = held.copy()
            refit[:, cs.SLOT_ON : cs.SLOT_ON + N_SLOTS] = on
            rows = _fit_positions(
                refit, present, static, h, omega, floors, smoothing, again, progress, fitted
            )
    rows[:, cs.SLOT_ON : cs.SLOT_ON + N_SLOTS] = on
    if zones:
        with threadpool_limits(1):
            rows = _zone_rows(rows, present, static, h, omega, floors, slots)
    options = {
        "fmin_hz": float(f[0]), "fmax_hz": float(f[-1]), "n_frequencies": float(f.size),
        "min_rail_mass_length_m": float(min_rail_mass_length_m), "smoothing": float(smoothing),
        "zones": float(zones), "seconds": time.perf_counter() - start,
    }  # fmt: skip
    return SectionTable(slots, rows, f, static, h, model.name, options)


def _fit_positions(
    rows: FloatArray,
    present: NDArray[np.bool_],
    static: FloatArray,
    h: ComplexArray,
    omega: FloatArray,
    floors: FloatArray,
    smoothing: float,
    positions: range | list[int],
    progress: Callable[[str, int, int], None] | None,
    warm: FloatArray | None = None,
) -> FloatArray:
    """Fit ``rows`` (copied) at ``positions`` in order, both directions; ``warm``: rows to
    start each position from (else the previous position's solution, which each fit is also
    pulled towards: the parameters vary smoothly along the track instead of jumping between
    equally good fits; a prior on every other position instead, support to support and
    mid-span to mid-span, let the two kinds drift apart: twice fe's sleeper-passing load
    variation on plain line)."""
    out = rows.copy()
    previous: list[tuple[FloatArray, float] | None] = [None, None]
    order = list(positions)
    done: set[int] = set()
    for n, i in enumerate(order):
        kin = i - 1 if i - 1 in done else None
        for d in (0, 1):
            fit = _Fit(d, out[i], present[i], static[i, d], h[i, d], omega, floors[i])
            seed = warm[i] if warm is not None else (out[kin] if kin is not None else None)
            prior = fit.theta_of(out[kin]) if kin is not None else None
            weight = smoothing if prior is not None else 0.0
            if seed is None:
                theta, cost = fit.best(fit.starts(), None, 0.0)
            else:
                theta, cost = fit.best([fit.theta_of(seed)], prior, weight)
                ref = previous[d]
                if ref is not None and cost > _RESTART_RATIO * ref[1]:
                    theta, cost = fit.best([theta, *fit.starts()], prior, weight)
            row = fit.row(theta)
            out[i] = row
            previous[d] = (theta, cost)
        done.add(i)
        if progress is not None:
            progress("fit", n + 1, len(order))
    return out


def _zone_rows(
    rows: FloatArray,
    present: NDArray[np.bool_],
    static: FloatArray,
    h: ComplexArray,
    omega: FloatArray,
    floors: FloatArray,
    slots: SectionSlots,
) -> FloatArray:
    """Rows constant per zone: in each zone, the slots' most common occupation there, the FE
    static compliance and receptance averaged over the zone's positions with that occupation,
    and one fit per direction started from the continuous row nearest the zone's middle."""
    out = rows.copy()
    edges = np.r_[-np.inf, np.asarray(slots.zones, dtype=float), np.inf]
    for lo, hi in itertools.pairwise(edges):
        inside = np.flatnonzero((slots.x >= lo) & (slots.x < hi))
        if inside.size == 0:
            continue
        kinds, counts = np.unique(present[inside], axis=0, return_counts=True)
        mode = kinds[np.argmax(counts)]
        same = inside[np.all(present[inside] == mode, axis=1)]
        middle = same[same.size // 2]
        row = rows[middle].copy()
        for d in (0, 1):
            fit = _Fit(
                d, row, mode, static[same, d].mean(axis=0), h[same, d].mean(axis=0), omega,
                floors[same].mean(axis=0),
            )  # fmt: skip
            theta, _ = fit.best([fit.theta_of(row)], None, 0.0)
            row = fit.row(theta)
        out[inside] = row
    return out


def _hold(
    rows: FloatArray, present: NDArray[np.bool_], on: NDArray[np.bool_], slots: SectionSlots
) -> FloatArray:
    """Rows where each on-slot empty at a position takes its rail and pad parameters from the
    nearest position where it holds a body (before it, else after it)."""
    out = rows.copy()
    g = rows.shape[0]
    for s in np.flatnonzero(on):
        where = np.flatnonzero(present[:, s])
        for i in np.flatnonzero(~present[:, s]):
            before = where[where < i]
            source = before[-1] if before.size else where[where > i][0]
            out[i, 6 * s : 6 * s + 6] = rows[source, 6 * s : 6 * s + 6]
            if g and not present[i, s]:
                out[i, cs.SLOT_Y + s] = slots.lateral_m[source, s]
    return out


def _template(support_m: float) -> FloatArray:
    """A row of plausible values (a 60E1 track's order of magnitude) that every fit starts
    from and that keeps the direction not being fitted regular."""
    r = np.zeros(N_ROW)
    for s in range(N_SLOTS):
        r[6 * s + cs.MASS_Y] = r[6 * s + cs.MASS_Z] = 40.0
        r[6 * s + cs.PAD_K_Y] = r[6 * s + cs.PAD_K_Z] = 2e8
        r[6 * s + cs.PAD_C_Y] = r[6 * s + cs.PAD_C_Z] = 5e4
    r[cs.SLEEPER_MASS_Y] = r[cs.SLEEPER_MASS_Z] = 150.0
    r[cs.SLEEPER_INERTIA] = 150.0 * support_m**2 / 3.0
    r[cs.BALLAST_MASS_Y] = 300.0
    r[cs.BALLAST_K_Y] = r[cs.GROUND_K_Y] = 1e8
    r[cs.BALLAST_C_Y] = r[cs.GROUND_C_Y] = 8e4
    for side in (0, 1):
        b = cs.SIDE_Z + 5 * side
        r[b + cs.BALLAST_MASS_Z] = 300.0
        r[b + cs.BALLAST_K_Z] = r[b + cs.GROUND_K_Z] = 1e8
        r[b + cs.BALLAST_C_Z] = r[b + cs.GROUND_C_Z] = 8e4
    r[cs.SUPPORT_Y] = support_m
    return r


def _rail_mass_floor(model: FEModel, slots: SectionSlots, length_m: float) -> FloatArray:
    """(g, 4) the least rail mass of each slot [kg]: ``length_m`` of its rail at the point."""
    from turnout.fe.interpolation import rail_positions

    out = np.full((slots.x.size, N_SLOTS), 1.0)
    for s in range(N_SLOTS):
        for b in np.unique(slots.body[:, s][slots.body[:, s] >= 0]):
            where = np.flatnonzero(slots.body[:, s] == b)
            body = model.rail(slots.names[b])
            x = rail_positions(model, body)
            element = np.clip(np.searchsorted(x, slots.side_x[where, s // 2]) - 1, 0, x.size - 2)
            sections = model.beams.section[body.elements[element]]
            mass = np.array([model.sections[k].mass_per_length for k in sections])
            out[where, s] = length_m * mass
    return out


def cached_section_tuning(
    model: FEModel,
    slots: SectionSlots,
    *,
    matrices: SystemMatrices | None = None,
    cache_dir: str | None = None,
    **options: float | bool,
) -> SectionTable:
    """:func:`tune_section` through the project's cache (kind ``corunning``): the key is the
    FE matrices, the slots and the options; a damaged entry is warned about and tuned again."""
    matrices = matrices or assemble(model)
    key = cache.digest(
        f"section-{TUNING_VERSION}",
        cache.matrix_hash(matrices.M, matrices.C, matrices.K),
        json.dumps(sorted(options.items())),
        cache.array_digest(slots.x, slots.side_x, slots.body, slots.lateral_m),
        json.dumps([list(slots.names), slots.support_m, list(slots.zones)]),
    )
    stored = cache.load_as(
        "corunning", key, lambda e: SectionTable.from_arrays(dict(e.arrays)), cache_dir
    )
    if stored is not None and stored.model_name == model.name:
        return stored
    table = tune_section(model, slots, matrices=matrices, **options)  # type: ignore[arg-type]
    cache.store("corunning", key, table.to_arrays(), folder=cache_dir)
    return table
