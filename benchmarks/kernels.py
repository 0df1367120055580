"""The floors of a step, on the turnout with the 47 m extension: the pieces each formulation's
compiled kernel cannot do without.

    python benchmarks/kernels.py

fe: the LDLᵀ forward/back substitution and the fused generalised-α right-hand side (one of each
per step); modal and modal-complex: the one pass over the mode shapes at the slots of 8 wheels
on one rail body each (64 slots), real and complex.
"""

from __future__ import annotations

import time

import numpy as np

from turnout.model import load_model
from turnout.track import ContactPoints, kernels
from turnout.track.registry import build_formulation
from turnout.track.slots import slot_columns


def per_call_us(function, repeat: int = 2000) -> float:
    function()
    start = time.process_time()
    for _ in range(repeat):
        function()
    return 1e6 * (time.process_time() - start) / repeat


def main() -> None:
    model = load_model("turnout", {"extension_front": 47.0})
    rails = ("straight_stock_rail", "curved_stock_rail") * 4
    points = ContactPoints(rails, np.repeat(30 - np.array([0, 2.56, 19, 21.56]), 2))
    forces = np.tile([0.0, 54.55e3], (8, 1))
    fe = build_formulation("fe", model, 1e-5)
    fe.static(points, forces)
    fe.predict(points)
    k = fe.kernel(8)
    rhs = k.work[3].copy()
    print(f"fe: {fe.matrices.n_dofs} dofs, {k.ldlt[2].size} factor entries")
    solve = lambda: kernels.solve_ldlt_vector(*k.ldlt, rhs, k.work[2], k.u_new)  # noqa: E731
    s = k.scheme
    args = (k.M, k.C, k.K, k.u, k.v, k.a, k.f, *s[:7], k.work[0], k.work[1], k.work[3])
    print(f"  LDLᵀ solve          {per_call_us(solve):7.1f} µs")
    print(
        f"  right-hand side     {per_call_us(lambda: kernels.generalized_alpha_rhs(*args)):7.1f} µs"
    )
    for name in ("modal", "modal-complex"):
        modal_pass(build_formulation(name, model, 1e-5), points, forces)


def modal_pass(modal, points: ContactPoints, forces: np.ndarray) -> None:
    """The one pass over the modes at the slots of ``points`` (real or complex modes)."""
    modal.static(points, forces)
    modal.predict(points)
    mk = modal.kernel(len(points))
    ns = int(mk.slots.counts[1])
    columns = slot_columns(mk.table, ns)
    g = np.ones(ns)
    out, now_u, now_v = (np.empty(ns) for _ in range(3))
    if modal.name == "modal":
        q, qd, f = mk.q.copy(), mk.qd.copy(), mk.f.copy()
        c = (mk.p00, mk.p01, mk.p10, mk.p11, mk.h0, mk.h1, mk.c0, mk.c1)

        def step_pass() -> None:
            kernels.modal_advance(columns, g, *c, q, qd, f, out, now_u, now_v)

    else:
        y, beta = mk.y.copy(), mk.beta.copy()

        def step_pass() -> None:
            kernels.complex_advance(
                columns, g, mk.e, mk.h, mk.c, mk.weights, mk.lam, y, beta, out, now_u, now_v
            )

    size = f"{columns.shape[0]} modes × {ns} slots, {columns.nbytes / 1e6:.1f} MB"
    print(f"{modal.name}: {size}")
    print(f"  step pass           {per_call_us(step_pass):7.1f} µs")


if __name__ == "__main__":
    main()
