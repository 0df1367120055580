"""Compiled inner loops of the time-stepping formulations (numba).

A vehicle–track run takes 10⁵ steps per simulated second, so each step's vector work is done
in one pass over the data without temporaries: the known right-hand side of the implicit FE
step from the sparse M, C, K, the end-of-step update of u, v, a, and the sum of cached sparse
influence columns.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _csr_row(i, x, indptr, indices, data):
    acc = 0.0
    for q in range(indptr[i], indptr[i + 1]):
        acc += data[q] * x[indices[q]]
    return acc


@numba.njit(cache=True, nogil=True)
def generalized_alpha_rhs(
    M, C, K, u, v, a, f, dt, beta, gamma, alpha_m, alpha_f, m, c, x1, x2, out
):
    """``out`` = αf f + M(m ũ − αm a) + C(c ũ − (1 − αf) ṽ − αf v) − αf K u.

    M, C, K are (indptr, indices, data) CSR triples; ũ = u + Δt v + Δt²(½ − β) a and
    ṽ = v + Δt (1 − γ) a are the predictors; x1, x2 are work vectors of the field's size.
    """
    n = u.size
    h = dt * dt * (0.5 - beta)
    g = dt * (1.0 - gamma)
    for i in range(n):
        ut = u[i] + dt * v[i] + h * a[i]
        vt = v[i] + g * a[i]
        x1[i] = m * ut - alpha_m * a[i]
        x2[i] = c * ut - (1.0 - alpha_f) * vt - alpha_f * v[i]
    Mp, Mi, Mx = M
    Cp, Ci, Cx = C
    Kp, Ki, Kx = K
    for i in range(n):
        acc = _csr_row(i, x1, Mp, Mi, Mx) + _csr_row(i, x2, Cp, Ci, Cx)
        if alpha_f != 0.0:
            acc += alpha_f * (f[i] - _csr_row(i, u, Kp, Ki, Kx))
        out[i] = acc


@numba.njit(cache=True, nogil=True)
def generalized_alpha_finish(u, v, a, u_new, dt, beta, gamma):
    """Overwrite (u, v, a) with the end-of-step values given the new displacement ``u_new``."""
    h = dt * dt * (0.5 - beta)
    g = dt * (1.0 - gamma)
    for i in range(u.size):
        ut = u[i] + dt * v[i] + h * a[i]
        vt = v[i] + g * a[i]
        a_new = (u_new[i] - ut) / (beta * dt * dt)
        v[i] = vt + gamma * dt * a_new
        a[i] = a_new
        u[i] = u_new[i]


@numba.njit(cache=True, nogil=True)
def add_sparse_columns(x, indices, values, offsets, coefficients):
    """x += Σ_j coefficients[j] · column j, column j stored at offsets[j]:offsets[j + 1]."""
    for j in range(coefficients.size):
        cj = coefficients[j]
        if cj == 0.0:
            continue
        for q in range(offsets[j], offsets[j + 1]):
            x[indices[q]] += cj * values[q]


@numba.njit(cache=True, nogil=True)
def solve_ldlt_vector(perm, lp, Li, Lx, D, b, work, out):
    """x = A⁻¹ b for P A Pᵀ = L D Lᵀ (one right-hand side, no allocation); ``out`` = x."""
    n = D.shape[0]
    for j in range(n):
        work[j] = b[perm[j]]
    for j in range(n):
        xj = work[j]
        for p in range(lp[j], lp[j + 1]):
            work[Li[p]] -= Lx[p] * xj
    for j in range(n):
        work[j] /= D[j]
    for j in range(n - 1, -1, -1):
        acc = work[j]
        for p in range(lp[j], lp[j + 1]):
            acc -= Lx[p] * work[Li[p]]
        work[j] = acc
    for j in range(n):
        out[perm[j]] = work[j]


def unsigned(index: np.ndarray) -> np.ndarray:
    """Index array as uint32 (uint64 if needed): unsigned indices spare the compiled loops
    numba's negative-index wrap-around test, which costs about a quarter of a sparse solve."""
    kind = np.uint32 if index.size == 0 or int(index.max()) < 2**32 else np.uint64
    return np.ascontiguousarray(index, dtype=kind)


def csr_triple(A) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(indptr, indices, data) of a scipy sparse matrix in CSR with sorted, unsigned indices."""
    A = A.tocsr()
    A.sort_indices()
    return unsigned(A.indptr), unsigned(A.indices), np.ascontiguousarray(A.data, dtype=float)


# -- modal superposition ------------------------------------------------------------------------
# One pass over the slot shapes (k, s) per step: the load projection of the step's forces, the
# exact modal update, and the next step's load-free prediction at the slots. Reductions over
# the 2n × 4 slots are reassociated (fastmath) so they vectorise.


@numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def modal_slot_values(columns, q, qd, f, p00, p01, h0, out):
    """out[s] = Σ_j columns[j, s] q̂_j, q̂ = p00 q + p01 q̇ + h0 f (the load-free prediction)."""
    out[:] = 0.0
    for j in range(q.size):
        qf = p00[j] * q[j] + p01[j] * qd[j] + h0[j] * f[j]
        for s in range(out.size):
            out[s] += columns[j, s] * qf


@numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def modal_advance(columns, g, p00, p01, p10, p11, h0, h1, c0, c1, q, qd, f, out, now_u, now_v):
    """Advance real modes one step under slot loads ``g`` (s,); ``out`` = next prediction,
    ``now_u``, ``now_v`` = displacement and velocity at the slots at the end of the step.

    q⁺ = p00 q + p01 q̇ + h0 f + c0 f⁺ (likewise q̇⁺ with p10, p11, h1, c1), f⁺ = columnsᵀ g.
    """
    out[:] = 0.0
    now_u[:] = 0.0
    now_v[:] = 0.0
    for j in range(q.size):
        acc = 0.0
        for s in range(g.size):
            acc += columns[j, s] * g[s]
        qn = p00[j] * q[j] + p01[j] * qd[j] + h0[j] * f[j] + c0[j] * acc
        qdn = p10[j] * q[j] + p11[j] * qd[j] + h1[j] * f[j] + c1[j] * acc
        q[j] = qn
        qd[j] = qdn
        f[j] = acc
        qf = p00[j] * qn + p01[j] * qdn + h0[j] * acc
        for s in range(out.size):
            out[s] += columns[j, s] * qf
            now_u[s] += columns[j, s] * qn
            now_v[s] += columns[j, s] * qdn


@numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def complex_slot_values(columns, y, beta, e, h, out):
    """out[s] = Re Σ_j columns[j, s] ŷ_j, ŷ = e y + h β (the load-free prediction)."""
    out[:] = 0.0
    for j in range(y.size):
        yf = e[j] * y[j] + h[j] * beta[j]
        for s in range(out.size):
            out[s] += columns[j, s].real * yf.real - columns[j, s].imag * yf.imag


@numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def complex_advance(columns, g, e, h, c, weights, lam, y, beta, out, now_u, now_v):
    """Advance complex modes: β⁺ = w columnsᵀ g, y⁺ = e y + h β + c β⁺; ``out``: next
    prediction, ``now_u``, ``now_v``: Re Σ columns y⁺ and Re Σ columns λ y⁺ at the slots."""
    out[:] = 0.0
    now_u[:] = 0.0
    now_v[:] = 0.0
    for j in range(y.size):
        re = 0.0
        im = 0.0
        for s in range(g.size):
            re += columns[j, s].real * g[s]
            im += columns[j, s].imag * g[s]
        bn = weights[j] * (re + 1j * im)
        yn = e[j] * y[j] + h[j] * beta[j] + c[j] * bn
        y[j] = yn
        beta[j] = bn
        yf = e[j] * yn + h[j] * bn
        yv = lam[j] * yn
        for s in range(out.size):
            cr = columns[j, s].real
            ci = columns[j, s].imag
            out[s] += cr * yf.real - ci * yf.imag
            now_u[s] += cr * yn.real - ci * yn.imag
            now_v[s] += cr * yv.real - ci * yv.imag


@numba.njit(cache=True, nogil=True)
def hermite_rows(values, weights, out):
    """out[r] = Σ_k weights[r, k] values[4r + k]: slot values combined into point rows."""
    for r in range(weights.shape[0]):
        acc = 0.0
        for k in range(4):
            acc += weights[r, k] * values[4 * r + k]
        out[r] = acc


@numba.njit(cache=True, nogil=True)
def slot_compliance(block, weights, out):
    """out[r, s] = Σ_kl weights[r, k] weights[s, l] block[4r + k, 4s + l]."""
    n = weights.shape[0]
    for r in range(n):
        for s in range(n):
            acc = 0.0
            for k in range(4):
                for m in range(4):
                    acc += weights[r, k] * weights[s, m] * block[4 * r + k, 4 * s + m]
            out[r, s] = acc


# -- co-running track -----------------------------------------------------------------------------


@numba.njit(cache=True, nogil=True)
def interpolate_rows(rail, x, offsets, positions, rows, out):
    """out[i] = rows linearly interpolated at x[i] on table ``rail[i]`` (positions[offsets[r]:
    offsets[r + 1]] with rows alike); returns the index of a point off its table, or -1."""
    for i in range(x.size):
        lo, hi = offsets[rail[i]], offsets[rail[i] + 1]
        if x[i] < positions[lo] - 1e-9 or x[i] > positions[hi - 1] + 1e-9:
            return i
        if hi - lo == 1:
            out[i] = rows[lo]
            continue
        e = np.searchsorted(positions[lo:hi], x[i], side="right") - 1
        a = lo + min(max(e, 0), hi - lo - 2)
        t = min(max((x[i] - positions[a]) / (positions[a + 1] - positions[a]), 0.0), 1.0)
        out[i] = (1.0 - t) * rows[a] + t * rows[a + 1]
    return -1


@numba.njit(cache=True, nogil=True)
def corunning_prepare(p, u, v, a, f, dt, beta, gamma, alpha_m, alpha_f, cm, cc, ck, free, unit):
    """Load-free end-of-step displacements ``free`` and those per unit rail force ``unit``
    (n, 2, 3) of the three-mass chains with parameters ``p`` (n, 2, 9), generalised-α.

    Chain (rail, sleeper, ballast): masses (m_r, m_s, m_b), Kelvin elements rail–sleeper
    (k_p, c_p), sleeper–ballast (k_b, c_b), ballast–ground (k_g, c_g): tridiagonal K and C,
    so the 3 × 3 effective system is solved by elimination.
    """
    h = dt * dt * (0.5 - beta)
    g = dt * (1.0 - gamma)
    mass = np.empty(3)
    kk = np.empty(4)  # springs (pad, ballast, ground, 0) of the chain
    cd = np.empty(4)
    x1 = np.empty(3)
    x2 = np.empty(3)
    rhs = np.empty(3)
    for i in range(p.shape[0]):
        for d in range(2):
            q = p[i, d]
            mass[0], mass[1], mass[2] = q[0], q[3], q[6]
            kk[0], kk[1], kk[2], kk[3] = q[1], q[4], q[7], 0.0
            cd[0], cd[1], cd[2], cd[3] = q[2], q[5], q[8], 0.0
            for j in range(3):
                ut = u[i, d, j] + dt * v[i, d, j] + h * a[i, d, j]
                vt = v[i, d, j] + g * a[i, d, j]
                x1[j] = cm * ut - alpha_m * a[i, d, j]
                x2[j] = cc * ut - (1.0 - alpha_f) * vt - alpha_f * v[i, d, j]
            # element j joins dof j - 1 and j (j = 0: rail pad between rail 0 and sleeper 1)
            # tridiagonal: diag_j = s_{j} + s_{j+1} with s_0 = pad for the rail only
            for j in range(3):
                kd = kk[0] if j == 0 else kk[j - 1] + kk[j]
                cdg = cd[0] if j == 0 else cd[j - 1] + cd[j]
                acc = mass[j] * x1[j] + cdg * x2[j] - alpha_f * kd * u[i, d, j]
                if j > 0:
                    acc -= cd[j - 1] * x2[j - 1] - alpha_f * kk[j - 1] * u[i, d, j - 1]
                if j < 2:
                    acc -= cd[j] * x2[j + 1] - alpha_f * kk[j] * u[i, d, j + 1]
                rhs[j] = acc
            rhs[0] += alpha_f * f[i, d]
            # effective tridiagonal A = cm M + cc C + ck K
            d0 = cm * mass[0] + cc * cd[0] + ck * kk[0]
            d1 = cm * mass[1] + cc * (cd[0] + cd[1]) + ck * (kk[0] + kk[1])
            d2 = cm * mass[2] + cc * (cd[1] + cd[2]) + ck * (kk[1] + kk[2])
            o0 = -(cc * cd[0] + ck * kk[0])
            o1 = -(cc * cd[1] + ck * kk[1])
            # forward elimination from the ground end, so the rail is solved last
            e2 = d2
            e1 = d1 - o1 * o1 / e2
            e0 = d0 - o0 * o0 / e1
            r2 = rhs[2]
            r1 = rhs[1] - o1 * r2 / e2
            r0 = rhs[0] - o0 * r1 / e1
            x0 = r0 / e0
            y1 = (r1 - o0 * x0) / e1
            free[i, d, 0] = x0
            free[i, d, 1] = y1
            free[i, d, 2] = (r2 - o1 * y1) / e2
            w0 = (1.0 - alpha_f) / e0
            w1 = -o0 * w0 / e1
            unit[i, d, 0] = w0
            unit[i, d, 1] = w1
            unit[i, d, 2] = -o1 * w1 / e2


@numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def weighted_pairs(a, b, w, out):
    """out[i, j] = Re Σ_k a[i, k] w[k] b[j, k] (real or complex a, b, w), single-threaded
    so that a slot refresh inside a time step does not wake BLAS threads."""
    for i in range(a.shape[0]):
        for j in range(b.shape[0]):
            acc = 0.0
            for k in range(a.shape[1]):
                acc += (a[i, k] * w[k] * b[j, k]).real
            out[i, j] = acc


@numba.njit(cache=True, nogil=True)
def scatter_add(out, dofs, weights, forces, scale):
    """out[dofs[r, k]] += scale · weights[r, k] · forces[r]: Hᵀ F added into a load vector."""
    for r in range(dofs.shape[0]):
        f = scale * forces[r]
        for k in range(dofs.shape[1]):
            out[dofs[r, k]] += weights[r, k] * f
