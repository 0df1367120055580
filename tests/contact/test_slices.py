"""Sliced rails: the .slcs/TOML readers, profile interpolation and contact on the blended tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from turnout.contact.geometry import GAMMA, N_FIELDS, SEP, VALID, Y_RAIL
from turnout.contact.hertz import hertz_table
from turnout.contact.kp_step import N_PATCH
from turnout.contact.model import tangential_data
from turnout.contact.profiles import DATA, Profile, manchester_rail
from turnout.contact.sampling import SampledProfile
from turnout.contact.sliced_contact import SlicedContact
from turnout.contact.slices import RailSlices, bundled_slices, read_slcs, read_slices
from turnout.contact.wheel_rail import (
    C_N,
    C_X,
    N_CAND,
    N_TOTAL,
    N_WS,
    T_STATUS,
    WS_OMEGA,
    WS_PSI,
    WS_VX,
    WS_Z,
    wheel_contact,
)
from turnout.errors import DeckError


@pytest.fixture(scope="module")
def nose() -> RailSlices:
    return bundled_slices("cross_nose")


@pytest.fixture(scope="module")
def wing() -> RailSlices:
    return bundled_slices("wing_rail")


# ------------------------------------------------------------------ readers
def test_counts_and_positions(nose: RailSlices, wing: RailSlices) -> None:
    np.testing.assert_allclose(nose.positions, np.linspace(-0.1, 0.1, 21), atol=1e-12)
    np.testing.assert_allclose(wing.positions, np.linspace(0.0, 0.2, 21), atol=1e-12)
    assert nose.features is not None and nose.features.shape == (21, 5)
    assert nose.features[0, 1] == pytest.approx(33.0541e-3)
    both = bundled_slices("cross+wing")
    assert len(both) == 21 and both.x_range == pytest.approx((0.0, 0.6))
    assert both.features is not None and both.features.shape == (21, 10)
    uk = read_slices(Path(str(DATA / "uk_crossing.slcs")))  # S_SCALE 1000 mm/usr: usr = m
    assert len(uk) == 148 and uk.features is None
    assert uk.x_range == pytest.approx((-75.0, 50.0))
    assert uk.positions[3] == pytest.approx(-0.99474)
    for p in uk.profiles:  # plain-column files in metres: a cross-section 5 to 30 cm wide
        assert 0.05 < p.width < 0.3
        assert abs(p.z.min()) < 0.01


def test_nose_rises_one_in_ten(nose: RailSlices) -> None:
    top = np.array([p.z.min() for p in nose.profiles])  # z down: height = −z
    np.testing.assert_allclose(-top, 0.1 * nose.positions, atol=1e-6)


def _gauge_face(p: Profile, depth: float = 0.01) -> float:
    """y [m] of the flank on the small-y side at ``depth`` below the top."""
    top = int(np.argmin(p.z))
    z, y = p.z[: top + 1][::-1], p.y[: top + 1][::-1]
    return float(np.interp(p.z[top] + depth, z, y))


def test_wing_shifts_one_in_ten(wing: RailSlices) -> None:
    face = np.array([_gauge_face(p) for p in wing.profiles])
    np.testing.assert_allclose(face - face[0], 0.1 * wing.positions, atol=1e-6)
    mid = wing.profile_at(0.015)  # arc rule with features: the shift is interpolated exactly
    assert _gauge_face(mid) - face[0] == pytest.approx(0.0015, abs=2e-6)


def test_malformed_slcs_names_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.slcs"
    bad.write_text("% comment\n 0.0 1.0  U_OFFSET, S_SCALE\n  two   NSLC\n")
    with pytest.raises(DeckError) as info:
        read_slcs(bad)
    assert info.value.line == 3 and "bad.slcs:3" in str(info.value) and "NSLC" in str(info.value)
    bad.write_text(" 0.0 1.0\n 1\n 0 0 0\n 1\n  0.0   'missing.prr'\n")
    with pytest.raises(DeckError, match=r"bad\.slcs:5: profile file .*missing\.prr"):
        read_slcs(bad)
    profile = DATA / "cross_nose" / "nose_1.prr"
    bad.write_text(
        f" 0.0 1.0\n 2\n 2 0 0\n 1\n 0.0 '{profile}'\n 10.0 '{profile}'\n 0.0 0 5\n 9 0 5\n"
    )
    with pytest.raises(DeckError, match=r"bad\.slcs:8: feature line at 9"):
        read_slcs(bad)


def test_toml_slices(tmp_path: Path) -> None:
    folder = Path(str(DATA / "cross_nose"))
    deck = tmp_path / "nose.toml"
    deck.write_text(
        'name = "two"\n'
        f'[[slice]]\nposition_m = 0.0\nprofile = "{folder / "nose_1.prr"}"\n'
        f'[[slice]]\nposition_m = 0.01\nprofile = "{folder / "nose_2.prr"}"\n'
    )
    slices = read_slices(deck)
    assert slices.name == "two" and len(slices) == 2 and slices.features is None
    assert slices.profile_at(0.005).z.min() == pytest.approx(0.0095, abs=1e-9)
    deck.write_text(f'[[slice]]\nposition_m = 0.0\nprofile = "{folder / "nose_1.prr"}"\n'
                    '[[slice]]\nposition_m = "x"\nprofile = "a.prr"\n')  # fmt: skip
    with pytest.raises(DeckError, match=r"nose\.toml:4: position_m"):
        read_slices(deck)
    first = f'[[slice]]\nposition_m = 0.01\nprofile = "{folder / "nose_1.prr"}"\n'
    deck.write_text(first + f'[[slice]]\nposition_m = 0.0\nprofile = "{folder / "nose_2.prr"}"\n')
    with pytest.raises(DeckError, match=r"nose\.toml:4: position_m = 0\.0 does not increase"):
        read_slices(deck)  # out of order
    deck.write_text(first + "[[slice]]\nposition_m = 0.02\n")
    with pytest.raises(DeckError, match=r"nose\.toml:4: profile must be a file name"):
        read_slices(deck)  # a slice without its profile


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            'name = "x"\nslice = [1, 2]\n',
            r"bad\.toml:2: slice = \[1, 2\]: the slices are \[\[slice\]\]",
        ),
        ("slice = 5\n", r"bad\.toml:1: slice = 5"),
        ('slice = ["a.prr"]\n', r"bad\.toml:1: slice = \['a\.prr'\]"),
        ("name = 5\n[[slice]]\nposition_m = 0.0\n", r"bad\.toml:1: name must be text"),
        ("", r"bad\.toml:1: no \[\[slice\]\] tables"),
    ],
)
def test_toml_slices_of_the_wrong_type_are_one_error_naming_key_and_file(
    tmp_path: Path, text: str, match: str
) -> None:
    """``slice = [1, 2]`` gave an AttributeError (issue 14, item 11)."""
    deck = tmp_path / "bad.toml"
    deck.write_text(text)
    with pytest.raises(DeckError, match=match) as caught:
        read_slices(deck)
    assert "\n" not in str(caught.value)


def test_toml_slices_not_utf8_name_the_file_and_line(tmp_path: Path) -> None:
    deck = tmp_path / "latin1.toml"
    deck.write_bytes('name = "V\xe4xel"\n'.encode("latin-1"))
    with pytest.raises(DeckError, match=r"latin1\.toml:1: not UTF-8 text"):
        read_slices(deck)


# ------------------------------------------------------------------ interpolation
@pytest.mark.parametrize("method", ["arc", "lateral"])
def test_profile_at_vertical_shift(method: str) -> None:
    a = manchester_rail()
    b = Profile(a.y, a.z - 0.002, "raised 2 mm", "rail")
    slices = RailSlices.from_pairs([(1.0, a), (3.0, b)], "shift", features=[[0.0, 1.0]] * 2)
    assert slices.profile_at(1.0, method) is a and slices.profile_at(3.0, method) is b
    assert slices.profile_at(0.0, method) is a and slices.profile_at(9.0, method) is b
    for x in (1.5, 2.0, 2.9):
        p = slices.profile_at(x, method)
        w = (x - 1.0) / 2.0
        np.testing.assert_allclose(p.y, a.y, atol=1e-12)
        np.testing.assert_allclose(p.z, a.z - 0.002 * w, atol=1e-12)


def test_lateral_rule_different_extents() -> None:
    a = manchester_rail()
    inside = (a.y > a.y[0] + 0.005) & (a.y < a.y[-1] - 0.003)
    y = np.linspace(a.y[inside][0], a.y[inside][-1], 301)  # other points, smaller extent
    b = Profile(y, np.interp(y, a.y, a.z) + 0.001, "narrow", "rail")
    p = RailSlices.from_pairs([(0.0, a), (1.0, b)], "mix").profile_at(0.25)
    assert p.y[0] == pytest.approx(y[0]) and p.y[-1] == pytest.approx(y[-1])
    expected = 0.75 * np.interp(p.y, a.y, a.z) + 0.25 * np.interp(p.y, b.y, b.z)
    np.testing.assert_allclose(p.z, expected, atol=1e-12)
    assert np.all(np.isin(b.y, p.y))  # both slices' points are kept


# ------------------------------------------------------------------ contact
def _max_errors(contact: SlicedContact, dys: np.ndarray) -> tuple[float, float, float]:
    s = contact.slices.positions
    errors = []
    for x in 0.5 * (s[:-1] + s[1:])[::4]:
        for dy in dys:
            for phi in (-0.01, 0.0, 0.01):
                g, status = contact.geometry(x, dy, phi)
                d = contact.direct(x, dy, phi)
                assert status == 0
                for k in range(2):
                    assert (g[k, VALID] > 0.0) == (d[k, VALID] > 0.0)
                    if d[k, VALID] > 0.0:
                        errors.append(
                            np.abs(g[k, [SEP, Y_RAIL, GAMMA]] - d[k, [SEP, Y_RAIL, GAMMA]])
                        )
    assert errors
    return tuple(np.max(errors, axis=0))  # type: ignore[return-value]


def test_sliced_contact_against_direct_search(
    wheel: SampledProfile, nose: RailSlices, wing: RailSlices
) -> None:
    contact = SlicedContact(wheel, nose, rail_offset=0.75, dy_range=(-0.015, 0.015))
    sep, y_rail, gamma = _max_errors(contact, np.linspace(-0.012, 0.012, 5))
    assert sep < 1e-7 and y_rail < 1e-6 and gamma < 1e-5  # a vertical shift: ~exact (5 nm)
    contact = SlicedContact(wheel, wing, rail_offset=0.75, dy_range=(-0.01, 0.04))
    sep, y_rail, gamma = _max_errors(contact, np.linspace(-0.008, 0.038, 5))
    assert sep < 3e-6  # a lateral shift of 1 mm per slice: ~1.4 µm measured


def test_sliced_wheel_contact_matches_wheel_contact(
    wheel: SampledProfile, nose: RailSlices
) -> None:
    contact = SlicedContact(wheel, nose, rail_offset=0.75, dy_range=(-0.015, 0.015))
    ws = np.zeros(N_WS)
    ws[WS_VX], ws[WS_OMEGA] = 30.0, 30.0 / 0.46
    sep0 = contact.geometry(0.0, 0.0)[0][0, SEP]
    ws[WS_Z] = sep0 + 5e-5  # 50 µm into the nose at x = 0
    cand, total = contact.evaluate(1, 0.0, ws, speed=30.0)
    htab, hdu = hertz_table()
    ftab = tangential_data(contact.material)
    ref_cand, ref_total = np.empty((2, N_CAND)), np.empty(N_TOTAL)
    scratch = np.empty((2, N_FIELDS)), np.empty((2, 2, N_PATCH))
    wheel_contact(*contact.table(10).kernel_args(), htab, hdu, ftab, contact.params, 1, 30.0,
                  0.0, ws, np.zeros(5), ref_cand, ref_total, *scratch)  # fmt: skip
    assert total[2] < -1e4  # the wheel is pushed up
    np.testing.assert_allclose(cand, ref_cand, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(total, ref_total, rtol=1e-10, atol=1e-9)
    # the yawed wheel's silhouette and contact lead are the shared physics' too
    yawed = ws.copy()
    yawed[WS_PSI] = 12e-3
    cand_yawed, total_yawed = contact.evaluate(1, 0.0, yawed, speed=30.0)
    wheel_contact(*contact.table(10).kernel_args(), htab, hdu, ftab, contact.params, 1, 30.0, 0.0,
                  yawed, np.zeros(5), ref_cand, ref_total, *scratch)  # fmt: skip
    np.testing.assert_allclose(cand_yawed, ref_cand, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(total_yawed, ref_total, rtol=1e-10, atol=1e-9)
    k = int(np.argmax(cand_yawed[:, C_N]))
    assert cand_yawed[k, C_X] < -5e-3 and total_yawed[2] != total[2]
    # between slices the nose is 0.25 mm higher at x = 2.5 mm: more load; beyond: status 2
    _, higher = contact.evaluate(1, 0.0025, ws, speed=30.0)
    assert higher[2] < total[2]
    _, outside = contact.evaluate(1, 0.5, ws, speed=30.0)
    assert outside[T_STATUS] == 2


def test_cached_table_reads_back_what_it_built(tmp_path: Path) -> None:
    from turnout.cache import CacheWarning
    from turnout.contact.profiles import manchester_wheel
    from turnout.contact.sampling import sample
    from turnout.contact.table import build_table, cached_table

    wheel = sample(manchester_wheel(), 5e-5)
    rail = sample(manchester_rail(), 5e-5)
    built = build_table(wheel, rail, (-0.015, -0.005), n_phi=5)
    first = cached_table(wheel, rail, (-0.015, -0.005), n_phi=5, cache_dir=tmp_path)
    again = cached_table(wheel, rail, (-0.015, -0.005), n_phi=5, cache_dir=tmp_path)
    np.testing.assert_array_equal(first.data, built.data)
    np.testing.assert_array_equal(again.data, built.data)
    assert (again.dy0, again.ddy, again.phi0, again.dphi, again.split) == (
        built.dy0, built.ddy, built.phi0, built.dphi, built.split,
    )  # fmt: skip
    (entry,) = tmp_path.glob("contact-*.entry")
    cached_table(wheel, rail, (-0.015, -0.004), n_phi=5, cache_dir=tmp_path)  # another grid
    assert len(list(tmp_path.glob("contact-*.entry"))) == 2
    entry.write_bytes(entry.read_bytes()[:-8])  # truncated
    with pytest.warns(CacheWarning, match="truncated"):
        rebuilt = cached_table(wheel, rail, (-0.015, -0.005), n_phi=5, cache_dir=tmp_path)
    np.testing.assert_array_equal(rebuilt.data, built.data)
    assert len(list(tmp_path.glob("contact-*.entry"))) == 2


def test_a_cached_table_of_another_shape_is_rebuilt_and_replaced(
    tmp_path: Path, monkeypatch
) -> None:
    # an intact entry (its checksum right) whose arrays are not this grid's table: damaged
    from turnout import cache
    from turnout.cache import CacheWarning
    from turnout.contact.profiles import manchester_wheel
    from turnout.contact.sampling import sample
    from turnout.contact.table import cached_table

    wheel = sample(manchester_wheel(), 5e-5)
    rail = sample(manchester_rail(), 5e-5)
    keys: list[str] = []
    store = cache.store

    def recording(kind: str, content: str, *args, **kwargs):
        keys.append(content)
        return store(kind, content, *args, **kwargs)

    monkeypatch.setattr(cache, "store", recording)
    built = cached_table(wheel, rail, (-0.015, -0.005), n_phi=5, cache_dir=tmp_path)
    wrong = {"grid": np.zeros(5), "data": np.zeros((2, 3, 2, built.data.shape[-1]))}
    store("contact", keys[0], wrong, folder=tmp_path)
    with pytest.warns(CacheWarning, match="unusable"):
        rebuilt = cached_table(wheel, rail, (-0.015, -0.005), n_phi=5, cache_dir=tmp_path)
    np.testing.assert_array_equal(rebuilt.data, built.data)
    again = cached_table(wheel, rail, (-0.015, -0.005), n_phi=5, cache_dir=tmp_path)  # replaced
    np.testing.assert_array_equal(again.data, built.data)
