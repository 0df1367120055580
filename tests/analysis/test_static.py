"""Static track response against the beam on elastic foundation, and exact FE identities.

Reference: an infinite beam on a continuous Winkler foundation (Hetényi 1946). The discrete
supports (one pad + sleeper + ballast every s = 0.6 m) are smeared into a foundation modulus
k = k_s / s, with k_s the per-rail support stiffness: the rail pad in series with the rail's
share of the ballast. To make that share exact the sleepers are made rigid (E × 1000) and both
rails are loaded at the same x (a wheelset): by symmetry the sleeper neither bends nor rocks,
so each rail carries half of the sleeper's ballast, k_s = 1 / (1/k_pad + 2/K_ballast), with
K_ballast summed from the model's own lumped bushings.

For an Euler-Bernoulli beam, β = (k / 4EI)^(1/4), w(0) = F β / (2k), stiffness 2k/β and
w(x)/w(0) = e^(-β|x|) (cos β|x| + sin β|x|). Here β s ≈ 0.65, where discrete and continuous
supports differ by a few tenths of a percent: the FE stiffness is higher above a sleeper and
lower at mid-span than the continuous value (measured: +0.16 % and -0.29 %), so 1 % bounds the
smearing error with margin while still catching e.g. a lost factor in EI (19 % in stiffness per
factor 2) or in the pad/ballast share.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import quad

from turnout.analysis.static import static_deflection, stiffness_along
from turnout.design import PlainLineDesign, RailPad
from turnout.design.sections import rail_60e1, sleeper_concrete
from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices, assemble, beam_properties
from turnout.fe.dofs import RX, RY, RZ, UY, UZ
from turnout.fe.elements.beam import global_beam_matrices
from turnout.fe.interpolation import hermite, load_vector, point_map
from turnout.fe.model import FEModel
from turnout.fe.solvers import UnsupportedLoadError, factorize_spd, factorize_stiffness
from turnout.model import build_plain_line

LENGTH = 60.0  # βL ≈ 65: the ends are e^-32 away from a load in the middle
SPACING = 0.6
ON_SLEEPER = 29.7  # sleepers at 0.3 + 0.6 k
MID_SPAN = 30.0  # the model's plane of symmetry
RAIL = rail_60e1()
EI = RAIL.youngs_modulus * RAIL.second_moment_horizontal_axis
GA_S = RAIL.shear_factor * RAIL.shear_modulus * RAIL.area
RIGID_SLEEPER = dataclasses.replace(sleeper_concrete(), youngs_modulus=40e12)


def build(**kw) -> tuple[FEModel, SystemMatrices]:
    model = build_plain_line(PlainLineDesign(length=LENGTH, **kw))
    return model, assemble(model)


def ballast_per_sleeper(model: FEModel) -> tuple[float, float]:
    """(Σ k_i, Σ k_i y_i²) of the vertical ballast springs under one sleeper, from the model."""
    kind = model.bushings.kind == model.bushing_kinds.index("ballast")
    first = model.bodies["sleeper_0001"].nodes
    rows = np.isin(model.bushings.nodes[:, 0], first) & kind
    k = model.bushings.stiffness[rows, UZ]
    y = model.coords[model.bushings.nodes[rows, 0], 1]
    return float(k.sum()), float((k * y * y).sum())


def winkler(k_support: float) -> tuple[float, float]:
    """(foundation modulus k [N/m²], β [1/m]) for a per-rail support stiffness every SPACING."""
    k = k_support / SPACING
    return k, (k / (4.0 * EI)) ** 0.25


def continuous_stiffness(k: float, k_rot: float, shear_stiffness: float) -> float:
    """Point stiffness of an infinite Timoshenko beam on a Winkler foundation k with a
    rotational foundation k_rot acting on the section rotation (pads' θy springs, smeared).

    Wavenumber domain: D(q) = k + κGA q² (EI q² + k_rot) / (κGA + EI q² + k_rot) and
    w(0)/F = (1/π) ∫₀^∞ dq / D(q). With κGA → ∞ and k_rot = 0 this is π / ∫ = 2k/β.
    """

    def flexibility(q: float) -> float:
        bend = EI * q * q + k_rot
        return 1.0 / (k + shear_stiffness * q * q * bend / (shear_stiffness + bend))

    integral, _ = quad(flexibility, 0.0, np.inf, epsabs=0.0, epsrel=1e-12, limit=200)
    return math.pi / integral


def wheelset_deflection(model: FEModel, K, x0: float) -> np.ndarray:
    """u under 1 N down on both rails at x0 (symmetric: rigid sleepers neither bend nor rock)."""
    f = load_vector(model, "left_rail", x0, "z") + load_vector(model, "right_rail", x0, "z")
    return factorize_spd(K)(f)


def read(model: FEModel, u: np.ndarray, rail: str, x, direction: str = "z") -> np.ndarray:
    return point_map(model, rail, x, direction).matrix(u.size) @ u


@pytest.fixture(scope="module")
def euler_track():
    """Euler-Bernoulli rails, rigid sleepers, (almost) no rotational pad stiffness: the FE
    model then differs from the Winkler beam only by the discreteness of the supports."""
    return build(
        element_formulation="euler",
        sleeper=RIGID_SLEEPER,
        rail_pad=RailPad(stiffness_rotational=1e-6),
    )


@pytest.fixture(scope="module")
def default_track():
    return build()


def test_winkler_stiffness_brackets_discrete_supports(euler_track):
    model, S = euler_track
    k_ballast, _ = ballast_per_sleeper(model)
    assert k_ballast == pytest.approx(20e6 * 2.6, rel=1e-12)
    k_support = 1.0 / (1.0 / 120e6 + 2.0 / k_ballast)  # 21.4 MN/m per rail seat
    k, beta = winkler(k_support)
    reference = 2.0 * k / beta  # 65.5 MN/m
    above, middle = (
        1.0 / read(model, wheelset_deflection(model, S.K, x0), "right_rail", x0)[0]
        for x0 in (ON_SLEEPER, MID_SPAN)
    )
    # discrete supports: stiffer above a sleeper, softer mid-span, the continuous value between
    assert middle < reference < above
    assert above / reference - 1 == pytest.approx(0.0, abs=0.01)
    assert middle / reference - 1 == pytest.approx(0.0, abs=0.01)
    # and the deflection under the load itself is F β / 2k (positive: z is downwards)
    w0 = read(model, wheelset_deflection(model, S.K, MID_SPAN), "right_rail", MID_SPAN)[0]
    assert w0 > 0
    assert w0 == pytest.approx(beta / (2.0 * k), rel=0.01)


def test_deflection_line_is_the_winkler_shape(euler_track):
    model, S = euler_track
    k_ballast, _ = ballast_per_sleeper(model)
    _, beta = winkler(1.0 / (1.0 / 120e6 + 2.0 / k_ballast))
    u = wheelset_deflection(model, S.K, MID_SPAN)
    w0 = read(model, u, "right_rail", MID_SPAN)[0]
    bx = np.array([0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0])  # through the first zero at 3π/4
    w = read(model, u, "right_rail", MID_SPAN + bx / beta) / w0
    shape = np.exp(-bx) * (np.cos(bx) + np.sin(bx))
    # within 1 % of w0: the supports' discreteness again (measured ≤ 0.3 %)
    np.testing.assert_allclose(w, shape, atol=0.01)
    # the other rail deflects the same (symmetric load); round-off grows with the stiff
    # sleepers' conditioning (E × 1000), hence 1e-7 rather than 1e-12
    other = read(model, u, "left_rail", MID_SPAN + bx / beta) / w0
    np.testing.assert_allclose(other, w, rtol=1e-7, atol=1e-9)


def test_single_rail_load_with_rigid_sleeper_estimate(euler_track):
    """One rail loaded (static_deflection): the rigid sleeper now also rocks, so the ballast
    under the loaded seat is 1 / (1/ΣK + a²/Σk y²) (from the model's springs), ≈ half of it."""
    model, S = euler_track
    k_sum, k_rock = ballast_per_sleeper(model)
    a = 0.5 * (1.435 + 0.072)
    ballast_share = 1.0 / (1.0 / k_sum + a * a / k_rock)
    assert ballast_share == pytest.approx(0.5 * k_sum, rel=0.01)
    k, beta = winkler(1.0 / (1.0 / 120e6 + 1.0 / ballast_share))
    reference = 2.0 * k / beta
    above = static_deflection(model, S, "right_rail", ON_SLEEPER, force_N=100e3)
    middle = static_deflection(model, S, "right_rail", MID_SPAN, force_N=100e3)
    assert above.stiffness_N_per_m == pytest.approx(100e3 / above.displacement_m, rel=1e-12)
    assert middle.stiffness_N_per_m < reference < above.stiffness_N_per_m
    # 1 %: the discreteness as above plus the neglected load share of the other rail
    assert above.stiffness_N_per_m == pytest.approx(reference, rel=0.01)
    assert middle.stiffness_N_per_m == pytest.approx(reference, rel=0.01)


def test_default_track_against_continuous_timoshenko_reference():
    """Timoshenko rails (κ = 1) and the pads' rotational springs: the continuous reference then
    needs shear flexibility (−1.8 % on the Winkler value) and the smeared 100 kNm/rad per seat
    (+0.3 %); the FE stiffness again brackets it (measured +0.38 % / −0.60 %)."""
    model, S = build(sleeper=RIGID_SLEEPER)
    k_ballast, _ = ballast_per_sleeper(model)
    k, beta = winkler(1.0 / (1.0 / 120e6 + 2.0 / k_ballast))
    reference = continuous_stiffness(k, 100e3 / SPACING, GA_S)
    assert reference / (2.0 * k / beta) == pytest.approx(0.985, abs=0.005)
    above, middle = (
        1.0 / read(model, wheelset_deflection(model, S.K, x0), "right_rail", x0)[0]
        for x0 in (ON_SLEEPER, MID_SPAN)
    )
    assert middle < reference < above
    assert above == pytest.approx(reference, rel=0.01)
    assert middle == pytest.approx(reference, rel=0.01)


def test_continuous_reference_reduces_to_winkler():
    k = 35.6e6
    beta = (k / (4 * EI)) ** 0.25
    assert continuous_stiffness(k, 0.0, 1e30) == pytest.approx(2 * k / beta, rel=1e-9)


def test_deflection_line_symmetric_about_the_load(default_track):
    model, S = default_track
    for x0 in (MID_SPAN, ON_SLEEPER):
        result = static_deflection(model, S, "left_rail", x0, force_N=1.0)
        d = np.linspace(0.0, 8.0, 33)
        f = point_map(model, "left_rail", x0 + d, "z").matrix(S.n_dofs)
        b = point_map(model, "left_rail", x0 - d, "z").matrix(S.n_dofs)
        u = factorize_spd(S.K)(load_vector(model, "left_rail", x0, "z"))
        # the mesh is symmetric about both positions; the ends are e^-30 away: round-off only
        np.testing.assert_allclose(f @ u, b @ u, rtol=1e-8, atol=1e-10 * result.displacement_m)
        # static_deflection's line agrees with the direct solve
        line = np.interp(x0 + d, result.line_position_m, result.line_displacement_m)
        assert line[0] == pytest.approx(result.displacement_m, rel=1e-3)


def transfer(model: FEModel, solve, load: tuple, response: tuple) -> float:
    """Displacement at ``response`` (rail, x, direction) under 1 N at ``load``."""
    return float(read(model, solve(load_vector(model, *load)), *response)[0])


@pytest.mark.parametrize(
    ("a", "b"),
    [
        (("right_rail", 29.93, "z"), ("left_rail", 30.12, "z")),  # across the track
        (("right_rail", 29.93, "z"), ("right_rail", 30.6, "z")),  # along the rail
        (("left_rail", 28.05, "y"), ("right_rail", 29.2, "y")),  # lateral, across
    ],
)
def test_maxwell_betti_reciprocity(default_track, a, b):
    model, S = default_track
    solve = factorize_spd(S.K)
    ab, ba = transfer(model, solve, a, b), transfer(model, solve, b, a)
    # displacement at B due to a unit load at A equals that at A due to B (K symmetric and
    # the same Hermite weights spread and read): round-off only
    assert abs(ab) > 1e-4 * transfer(model, solve, a, a)  # a real coupling, not two zeros
    assert ab == pytest.approx(ba, rel=1e-9)
    # superposition: the response to 3 A + 2 B is 3 u_A + 2 u_B
    u_a, u_b = solve(load_vector(model, *a)), solve(load_vector(model, *b))
    u_sum = solve(3.0 * load_vector(model, *a) + 2.0 * load_vector(model, *b))
    np.testing.assert_allclose(u_sum, 3.0 * u_a + 2.0 * u_b, rtol=1e-9, atol=1e-12 * abs(u_a).max())


def cubic_field(model: FEModel, rail: str, coef: np.ndarray, direction: str) -> np.ndarray:
    """Nodal values of the cubic p(x) = Σ coef_i x^i on a rail with the documented slopes."""
    u = np.zeros(model.dofs.n_dofs)
    nodes = model.rail(rail).nodes
    x = model.coords[nodes, 0]
    p = np.polynomial.Polynomial(coef)
    translation, rotation, sign = (UZ, RY, -1.0) if direction == "z" else (UY, RZ, 1.0)
    u[model.dofs.index[nodes, translation]] = p(x)
    u[model.dofs.index[nodes, rotation]] = sign * p.deriv()(x)  # dw/dx = -θy, dv/dx = +θz
    return u


@pytest.mark.parametrize("direction", ["z", "y"])
def test_hermite_interpolation_is_exact_for_cubics(default_track, direction):
    model, _ = default_track
    rng = np.random.default_rng(7)
    coef = np.array([1e-3, -2e-4, 3e-5, -4e-6])
    u = cubic_field(model, "right_rail", coef, direction)
    x = np.concatenate([rng.uniform(0.0, LENGTH, 200), [0.0, 0.15, 29.7, LENGTH]])
    got = point_map(model, "right_rail", x, direction).matrix(u.size) @ u
    want = np.polynomial.Polynomial(coef)(x)
    # a cubic lies in the Hermite space: only round-off (values up to ~1 at x = 60)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-13)
    # the other rail carries nothing
    other = point_map(model, "left_rail", x, direction).matrix(u.size) @ u
    assert np.all(other == 0.0)


def test_hermite_weights_partition_of_unity_and_slope():
    xi = np.linspace(0.0, 1.0, 11)
    length = np.full(xi.size, 0.15)
    w = hermite(xi, length)
    np.testing.assert_allclose(w[:, 0] + w[:, 2], 1.0, rtol=0, atol=1e-15)
    # a linear field x = ξ L: nodal (0, 1, L, 1)
    np.testing.assert_allclose(w[:, 1] + w[:, 2] * 0.15 + w[:, 3], xi * 0.15, atol=1e-15)


@pytest.mark.parametrize(("direction", "t", "r", "sign"), [("z", UZ, RY, -1.0), ("y", UY, RZ, 1.0)])
def test_slope_convention_matches_the_beam_element(default_track, direction, t, r, sign):
    """A rigid rotation of a rail with the documented slope sign strains no beam element;
    with the opposite sign it does, so the interpolation and the element agree."""
    model, _ = default_track
    body = model.rail("right_rail")
    k_beam, _ = global_beam_matrices(
        model.coords,
        model.beams.connectivity[body.elements],
        _rail_properties(model, body.elements),
        model.element_formulation,
    )
    conn = model.beams.connectivity[body.elements]
    x = model.coords[:, 0]
    for slope_sign, should_vanish in ((sign, True), (-sign, False)):
        u = np.zeros((model.n_nodes, 6))
        u[:, t] = 0.01 * x
        u[:, r] = slope_sign * 0.01
        ue = u[conn].reshape(conn.shape[0], 12)
        forces = np.einsum("nij,nj->ni", k_beam, ue)
        scale = np.abs(k_beam).max() * 0.01 * 0.15
        assert (np.abs(forces).max() < 1e-9 * scale) == should_vanish


def _rail_properties(model: FEModel, elements: np.ndarray):
    props = beam_properties(model)
    return type(props)(**{f: getattr(props, f)[elements] for f in props.__dataclass_fields__})


def test_load_vector_is_work_conjugate(default_track):
    model, S = default_track
    rng = np.random.default_rng(3)
    for rail, x, direction in [
        ("right_rail", 17.37, "z"),
        ("left_rail", 0.04, "y"),
        ("left_rail", 29.7, "z"),
    ]:
        f = load_vector(model, rail, x, direction, force=2.5)
        for _ in range(3):
            u = rng.standard_normal(S.n_dofs)
            assert f @ u == pytest.approx(2.5 * read(model, u, rail, x, direction)[0], rel=1e-12)
        # statically equivalent: resultant 2.5 N and its moment about the load point vanish
        rows = model.rail(rail).nodes
        t, r, sign = (UZ, RY, -1.0) if direction == "z" else (UY, RZ, 1.0)
        ft = f[model.dofs.index[rows, t]]
        fr = f[model.dofs.index[rows, r]]
        xs = model.coords[rows, 0]
        assert ft.sum() == pytest.approx(2.5, rel=1e-12)
        assert (ft * (xs - x)).sum() + sign * fr.sum() == pytest.approx(0.0, abs=1e-12)


def test_vertical_load_gives_no_lateral_displacement(default_track):
    model, S = default_track
    u = factorize_spd(S.K)(load_vector(model, "right_rail", 29.93, "z", force=1e5))
    uy = u[model.dofs.index[:, UY][model.dofs.index[:, UY] >= 0]]
    uz = u[model.dofs.index[:, UZ][model.dofs.index[:, UZ] >= 0]]
    # vertical and lateral planes decouple on a straight track: round-off only
    assert np.abs(uy).max() < 1e-12 * np.abs(uz).max()


def test_stiffness_along_is_periodic_and_higher_above_sleepers(default_track):
    model, S = default_track
    x = ON_SLEEPER + np.linspace(0.0, SPACING, 13)
    shifted = [stiffness_along(model, S, "right_rail", x + j * SPACING) for j in (-2, 0, 3)]
    base = shifted[1].stiffness_N_per_m
    for other in shifted:
        # periodic to the end effects, e^-(β·26 m) ≈ 1e-12
        np.testing.assert_allclose(other.stiffness_N_per_m, base, rtol=1e-8)
    # symmetric about mid-span, lowest there, higher above the sleeper (measured +0.95 %)
    np.testing.assert_allclose(base, base[::-1], rtol=1e-8)
    assert base.argmin() == 6
    assert base[0] / base[6] - 1 > 0.005
    # With Timoshenko rails the Hermite (Euler) read-out of nodal section rotations leaves a
    # ripple inside each element: measured up to +0.15 % above the sleeper value 0.05 m from it
    # (see test_stiffness_along_is_monotone_with_euler_rails). Bound it at 0.5 %.
    assert base.max() / base[0] - 1 < 0.005
    # the default positions are above every pad and mid-way between them
    default = stiffness_along(model, S, "right_rail")
    assert default.position_m.size == 2 * 100 - 1
    np.testing.assert_allclose(default.position_m[::2], 0.3 + SPACING * np.arange(100))
    on_pads = np.zeros(default.position_m.size, dtype=bool)
    on_pads[::2] = True
    centre = np.abs(default.position_m - MID_SPAN) < 6.0
    above = default.stiffness_N_per_m[on_pads & centre]
    between = default.stiffness_N_per_m[~on_pads & centre]
    assert above.min() > between.max()
    # stiffness_along and static_deflection agree
    single = static_deflection(model, S, "right_rail", ON_SLEEPER)
    assert single.stiffness_N_per_m == pytest.approx(base[0], rel=1e-10)


def test_stiffness_along_is_monotone_with_euler_rails():
    model, S = build(element_formulation="euler")
    x = ON_SLEEPER + np.linspace(0.0, 0.5 * SPACING, 13)
    k = stiffness_along(model, S, "right_rail", x).stiffness_N_per_m
    # Euler elements: Hermite cubics are the element's own shape functions, no ripple
    assert np.all(np.diff(k) < 0)
    assert k[0] / k[-1] - 1 == pytest.approx(0.0043, abs=0.002)


def test_lateral_stiffness_is_lower_than_vertical(default_track):
    model, S = default_track
    z = stiffness_along(model, S, "right_rail", [ON_SLEEPER], direction="z").stiffness_N_per_m
    y = stiffness_along(model, S, "right_rail", [ON_SLEEPER], direction="y").stiffness_N_per_m
    assert 0 < y[0] < z[0]


def test_static_inputs_are_validated(default_track):
    model, S = default_track
    with pytest.raises(InputError, match="force_N"):
        static_deflection(model, S, "right_rail", 30.0, force_N=0.0)
    with pytest.raises(InputError, match="direction"):
        static_deflection(model, S, "right_rail", 30.0, direction="x")
    with pytest.raises(InputError, match="rail"):
        static_deflection(model, S, "middle_rail", 30.0)
    with pytest.raises(InputError, match="position on right_rail"):
        static_deflection(model, S, "right_rail", 61.0)


# ---------------------------------------------------------------------- models without supports


def _with_bushing_stiffness(model: FEModel, keep: list[int]) -> FEModel:
    """``model`` with every bushing's stiffness zero except in the directions ``keep``."""
    stiffness = np.zeros_like(model.bushings.stiffness)
    stiffness[:, keep] = model.bushings.stiffness[:, keep]
    return dataclasses.replace(
        model, bushings=dataclasses.replace(model.bushings, stiffness=stiffness)
    )


@pytest.fixture(scope="module")
def short_track() -> FEModel:
    return build_plain_line(PlainLineDesign(length=12.0))


def test_a_model_free_across_the_track_still_has_its_vertical_stiffness(short_track):
    """Issue 14, item 3: a deck that holds its rails only vertically (the springs of the
    reference decks) is singular along and across the track. That is no error while no load
    acts there: the vertical stiffness is the fully supported model's (vertical and lateral
    bending are uncoupled on straight track), and a lateral load is an error naming the rail
    nodes and the direction, not a stiffness of roundoff."""
    free = _with_bushing_stiffness(short_track, [UZ, RX, RY, RZ])  # no ux, uy stiffness
    x = [3.3, 6.0]
    expected = stiffness_along(short_track, assemble(short_track), "left_rail", x)
    S = assemble(free)
    found = stiffness_along(free, S, "left_rail", x)
    np.testing.assert_allclose(found.stiffness_N_per_m, expected.stiffness_N_per_m, rtol=1e-9)
    static = factorize_stiffness(S.K, free)
    assert static.n_free >= 2  # at least the rigid motions along and across the track
    with pytest.raises(UnsupportedLoadError, match=r"nodes \d+ … \d+ move freely in .*uy"):
        stiffness_along(free, S, "left_rail", x, direction="y")


def test_a_model_whose_bushings_have_no_stiffness_is_an_error_not_4e_8_n_per_m(short_track):
    floating = _with_bushing_stiffness(short_track, [])
    S = assemble(floating)
    with pytest.raises(UnsupportedLoadError, match=r"no supports.*move freely in .*uz") as caught:
        stiffness_along(floating, S, "left_rail")
    assert isinstance(caught.value, InputError) and "\n" not in str(caught.value)
    with pytest.raises(UnsupportedLoadError):
        static_deflection(floating, S, "right_rail", 6.0)
