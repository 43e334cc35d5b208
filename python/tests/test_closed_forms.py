"""The closed forms against the paper's equations and the geometry they come from."""
import math

import numpy as np
import pytest

import poresift


def test_threshold_w_is_the_sss_triad_of_the_paper():
    # Eq. 1: R_t(SSS) = R_t0 / (1 - w); the acceptance value 8.08...
    assert poresift.threshold_w(0.2) == pytest.approx(poresift.RT0 / 0.8, rel=1e-14)
    assert str(poresift.threshold_w(0.2)).startswith("8.08")
    assert poresift.RT0 == pytest.approx(math.sqrt(3) / (2 - math.sqrt(3)), rel=1e-15)


def test_threshold_w_is_vectorised_and_equals_the_papers_equations():
    w = np.linspace(0.0, 0.5, 101)
    for triad in ("SSS", "LLL", "SLL", "SSL"):
        ours = poresift.threshold_w(w, triad=triad)
        paper = poresift.threshold_w_paper(w, triad=triad)
        assert isinstance(ours, np.ndarray) and ours.shape == w.shape
        np.testing.assert_allclose(ours, paper, rtol=1e-12)
    t = poresift.threshold_triads(0.2)
    assert t["SSS"] > t["SSL"] > t["SLL"] > t["LLL"]  # smaller spheres, narrower throats


def test_threshold_overlap_is_eq7_and_seals():
    d = np.array([0.0, 0.01, 0.05])
    expected = math.sqrt(3) / ((2 - math.sqrt(3)) - 2 * d)
    np.testing.assert_allclose(poresift.threshold_overlap(d), expected, rtol=1e-13)
    assert math.isinf(poresift.threshold_overlap(poresift.SEALING_OVERLAP))
    assert poresift.overlap_for_rt(poresift.threshold_overlap(0.03)) == pytest.approx(0.03, rel=1e-12)


def test_threshold_force_goes_through_hertz():
    # Hertz (Eq. 8): delta = (9 F^2 / (16 r* E*^2))^(1/3), r* = D/4, E* = E / (2 (1 - nu^2)).
    F, E, nu, D = 1.0, 1e7, 0.3, 0.004
    e_star = E / (2 * (1 - nu * nu))
    delta = (9 * F * F / (16 * (D / 4) * e_star * e_star)) ** (1 / 3)
    assert poresift.overlap_from_force(F, E, nu, D) == pytest.approx(delta / D, rel=1e-12)
    assert poresift.threshold_force(F, E, nu, D) == pytest.approx(poresift.threshold_overlap(delta / D), rel=1e-12)
    assert poresift.threshold_force(F, E, nu, D) == pytest.approx(12.792526936393743, rel=1e-12)  # poresift threshold --force 1 --youngs 1e7
    assert poresift.force_for_rt(poresift.threshold_force(2.0, E), E) == pytest.approx(2.0, rel=1e-9)


def test_triad_throat_of_three_touching_spheres_is_apollonius():
    r = 1.0
    h = math.sqrt(3)
    centers = np.array([[0, 0, 0], [2, 0, 0], [1, h, 0]], dtype=float)
    one = poresift.triad_throat(centers, [r, r, r])
    assert one["status"] == "open"
    assert one["radius"] == pytest.approx(2 / math.sqrt(3) - 1, rel=1e-14)
    # Many triads in one call: the same triad, shifted and scaled, gives the scaled radius.
    m = 1000
    scale = np.linspace(0.5, 2.0, m)
    many_c = centers[None, :, :] * scale[:, None, None] + np.arange(m)[:, None, None]
    many_r = np.ones((m, 3)) * scale[:, None]
    out = poresift.triad_throat(many_c, many_r)
    np.testing.assert_allclose(out["radius"], (2 / math.sqrt(3) - 1) * scale, rtol=1e-12)
    assert out["status"].shape == (m,) and set(out["status"]) == {"open"}
    assert out["center"].shape == (m, 3)


def test_triad_threshold_equals_the_closed_form_for_identical_spheres():
    D = 0.004
    overlap = 0.02 * D
    rt = poresift.triad_threshold([D / 2] * 3, [overlap] * 3, D)
    assert rt == pytest.approx(poresift.threshold_overlap(0.02), rel=1e-12)


@pytest.mark.parametrize("call, message", [
    (lambda: poresift.threshold_w(1.2), "w: 1.2 is outside [0, 1)"),
    (lambda: poresift.threshold_w(0.1, triad="XYZ"), "triad: 'XYZ'; allowed: SSS, LLL, SLL, SSL"),
    (lambda: poresift.threshold_force(-1.0, 1e7), "F: -1 must be finite and >= 0"),
    (lambda: poresift.threshold_force(1.0, 1e7, nu=0.7), "nu: 0.7 is outside (-1, 0.5)"),
    (lambda: poresift.triad_throat(np.zeros((4, 3)), np.zeros(3)), "triad_throat: centers must be"),
])
def test_bad_input_raises_input_error(call, message):
    with pytest.raises(poresift.InputError) as e:
        call()
    assert message in str(e.value)
    assert isinstance(e.value, ValueError)
