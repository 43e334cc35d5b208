"""Beds from arrays and files, their views, and their refusals."""
import numpy as np
import pytest

import poresift


def small_bed(**kw):
    centers = np.array([[0.001, 0.001, 0.001], [0.003, 0.001, 0.001], [0.002, 0.003, 0.0015]])
    return poresift.Bed(centers, [0.001, 0.001, 0.0012], [[0, 0, 0], [0.004, 0.004, 0.004]], **kw)


def test_bed_from_arrays_keeps_them_and_shows_read_only_views():
    b = small_bed()
    assert len(b) == 3
    np.testing.assert_array_equal(b.centers[1], [0.003, 0.001, 0.001])
    np.testing.assert_array_equal(b.radii, [0.001, 0.001, 0.0012])
    np.testing.assert_array_equal(b.ids, [1, 2, 3])
    assert b.periodic == "xy"
    assert b.reference_diameter == pytest.approx(0.0022)  # midpoint of 2 and 2.4 mm
    assert b.velocities is None
    with pytest.raises(ValueError):
        b.centers[0, 0] = 1.0  # a view of the Bed's own storage: read-only
    np.testing.assert_array_equal(b.box, [[0, 0, 0], [0.004, 0.004, 0.004]])


def test_periodic_axes_wrap_and_bounded_axes_refuse():
    b = poresift.Bed([[0.005, -0.001, 0.002]], [0.001], [[0, 0, 0], [0.004, 0.004, 0.004]], periodic="xy")
    np.testing.assert_allclose(b.centers[0], [0.001, 0.003, 0.002], rtol=1e-12)
    with pytest.raises(poresift.InputError, match="row 0 of centers: sphere 1 has z = 0.005, outside the box"):
        poresift.Bed([[0.001, 0.001, 0.005]], [0.001], [[0, 0, 0], [0.004, 0.004, 0.004]])


@pytest.mark.parametrize("kwargs, message", [
    (dict(radii=[0.001, -1.0, 0.001]), "radii: row 1 is -1; expected a finite radius > 0 m"),
    (dict(radii=[0.001, 0.001]), "radii: 2 values for 3 centers"),
    (dict(box=[[0, 0, 0], [0.004, 0.004, 0.0]]), "box: axis z has lo = 0, hi = 0"),
    (dict(periodic="xq"), "periodic: 'xq' is not a set of axes"),
    (dict(ids=[1, 1, 2]), "duplicate id 1"),
])
def test_bad_arrays_raise_input_error(kwargs, message):
    args = dict(centers=[[0.001, 0.001, 0.001], [0.003, 0.001, 0.001], [0.002, 0.003, 0.0015]],
                radii=[0.001, 0.001, 0.001], box=[[0, 0, 0], [0.004, 0.004, 0.004]])
    args.update(kwargs)
    with pytest.raises(poresift.InputError, match=None) as e:
        poresift.Bed(**args)
    assert message in str(e.value)


def test_write_read_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(4)
    centers = rng.uniform(0, 0.01, (50, 3))
    radii = rng.uniform(0.0004, 0.0006, 50)
    b = poresift.Bed(centers, radii, [[0, 0, 0], [0.01, 0.01, 0.01]], periodic="xyz", reference_diameter=0.001)
    poresift.write_bed(b, tmp_path / "bed.csv")
    back = poresift.read_bed(tmp_path / "bed.csv")
    np.testing.assert_array_equal(back.centers, b.centers)
    np.testing.assert_array_equal(back.radii, b.radii)
    assert back.periodic == "xyz" and back.reference_diameter == 0.001
    poresift.to_vtk(b, tmp_path / "bed.vtp")
    assert (tmp_path / "bed.vtp").read_text().startswith("<?xml")


def test_every_cli_format_reads(settled_bed_path):
    from conftest import SOURCE
    data = SOURCE / "tests" / "data"
    for path, fmt in ((settled_bed_path, "csv"), (data / "small.dump", "dump"), (data / "small.data", "data")):
        b = poresift.read_bed(path, format=fmt)
        assert len(b) > 0
        assert len(poresift.read_bed(path)) == len(b)  # detected


def test_a_bad_file_names_file_and_line(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("# poresift bed v1\n# box_lo: 0 0 0\n# box_hi: 1 1 1\n# periodic: xy\nid,type,x,y,z,r\n1,1,0.5,0.5,0.5,-2\n")
    with pytest.raises(poresift.InputError) as e:
        poresift.read_bed(p)
    assert e.value.file == str(p) and e.value.line == 6
    assert str(e.value).startswith(f"{p}:6:")
    with pytest.raises(poresift.InputError, match="no such file"):
        poresift.read_bed(tmp_path / "missing.csv")
