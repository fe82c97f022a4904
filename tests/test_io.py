"""netCDF I/O: exact round trips, encodings, unit conversion on load, atomic writes."""

from __future__ import annotations

import netCDF4
import numpy as np
import pytest
import xarray as xr

import ndt_xr
from ndt_xr import ProfileIOError, ProfileSchemaError


@pytest.fixture
def profiles() -> xr.Dataset:
    rng = np.random.default_rng(1)
    h = rng.uniform(0.5, 10.0, (3, 4, 6))
    h[1, 2, 3] = np.nan
    return ndt_xr.make_profiles(
        h, r=np.linspace(0, 40, 6), time=[0, 0.1, 0.2, 0.5], amplitude=[0.04, 0.04, 0.1],
        frequency=[200, 200, 100], mu=[0.45, 0.45, 0.65], run=["r1", "r2", "r3"],
        material=["alumina", "alumina", "sand"], h0=1.0, attrs={"title": "test"},
    )


def test_round_trip_is_exact(tmp_path, profiles):
    path = ndt_xr.save_profiles(profiles, tmp_path / "p.nc")
    back = ndt_xr.open_profiles(path)
    xr.testing.assert_identical(back.load(), profiles)
    back.close()


def test_encodings_on_disk(tmp_path, profiles):
    path = ndt_xr.save_profiles(profiles, tmp_path / "p.nc")
    with netCDF4.Dataset(path) as nc:
        for coord in ("r", "time"):
            assert "_FillValue" not in nc[coord].ncattrs()
        assert nc["h"].filters()["zlib"] is True
        assert nc["h"].chunking() == [1, 4, 6]
        assert nc["h"].dimensions == ("run", "time", "r")
        # labels as character arrays, not variable-length strings (netCDF4 crash)
        assert nc["run"].dtype == "S1" and nc["material"].dtype == "S1"


def test_open_converts_units_and_dim_order(tmp_path, profiles):
    stored = profiles.copy(deep=True)
    stored = stored.assign_coords(r=("r", stored.r.values / 1000, {"units": "m"}),
                                  time=("time", stored.time.values * 1000, {"units": "ms"}))
    stored["h"] = stored.h.transpose("r", "run", "time")
    path = tmp_path / "si.nc"
    stored.to_netcdf(path, engine="netcdf4")
    back = ndt_xr.open_profiles(path).load()
    assert back.h.dims == ("run", "time", "r")
    np.testing.assert_allclose(back.r, profiles.r)
    np.testing.assert_allclose(back.time, profiles.time)
    np.testing.assert_array_equal(back.h.values, profiles.h.values)


def test_open_with_chunks_is_lazy(tmp_path, profiles):
    path = ndt_xr.save_profiles(profiles, tmp_path / "p.nc")
    lazy = ndt_xr.open_profiles(path, chunks={"run": 1})
    assert lazy.h.chunks == ((1, 1, 1), (4,), (6,))
    np.testing.assert_array_equal(lazy.h.values, profiles.h.values)
    lazy.close()


def test_missing_and_not_netcdf(tmp_path):
    with pytest.raises(ProfileIOError, match="no such file"):
        ndt_xr.open_profiles(tmp_path / "absent.nc")
    text = tmp_path / "notes.nc"
    text.write_text("this is not netCDF\n")
    with pytest.raises(ProfileIOError, match="not a readable netCDF file"):
        ndt_xr.open_profiles(text)


def test_netcdf_without_profiles_is_a_schema_error(tmp_path):
    path = tmp_path / "other.nc"
    xr.Dataset({"x": ("a", [1.0, 2.0])}).to_netcdf(path, engine="netcdf4")
    with pytest.raises(ProfileSchemaError, match="h: missing"):
        ndt_xr.open_profiles(path)


def test_existing_file_is_not_replaced_without_overwrite(tmp_path, profiles):
    path = tmp_path / "p.nc"
    path.write_bytes(b"keep me")
    with pytest.raises(ProfileIOError, match="exists already"):
        ndt_xr.save_profiles(profiles, path)
    assert path.read_bytes() == b"keep me"
    ndt_xr.save_profiles(profiles, path, overwrite=True)
    xr.testing.assert_identical(ndt_xr.open_profiles(path).load(), profiles)


def test_failed_write_leaves_nothing_behind(tmp_path, profiles, monkeypatch):
    path = tmp_path / "p.nc"
    path.write_bytes(b"old")

    def broken(self, target, *args, **kwargs):
        with open(target, "wb") as f:
            f.write(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", broken)
    with pytest.raises(OSError, match="disk full"):
        ndt_xr.save_profiles(profiles, path, overwrite=True)
    assert path.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.nc"]


def test_invalid_dataset_is_not_written(tmp_path, profiles):
    bad = profiles.drop_vars("mu")
    with pytest.raises(ProfileSchemaError):
        ndt_xr.save_profiles(bad, tmp_path / "bad.nc")
    assert not (tmp_path / "bad.nc").exists()


def test_overwrite_a_file_that_is_open_lazily(tmp_path, profiles):
    path = ndt_xr.save_profiles(profiles, tmp_path / "p.nc")
    lazy = ndt_xr.open_profiles(path)
    changed = lazy.copy()
    changed["h"] = lazy.h * 2  # still lazy: reads the file being replaced
    ndt_xr.save_profiles(changed, path, overwrite=True)
    lazy.close()
    np.testing.assert_array_equal(ndt_xr.open_profiles(path).h.values, profiles.h.values * 2)


def test_written_files_have_ordinary_permissions(tmp_path, profiles):
    import os

    mask = os.umask(0o022)
    try:
        path = ndt_xr.save_profiles(profiles, tmp_path / "p.nc")
    finally:
        os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o644


def test_close_releases_the_file(tmp_path, profiles):
    path = ndt_xr.save_profiles(profiles, tmp_path / "p.nc")
    from xarray.backends.file_manager import FILE_CACHE

    def handles() -> int:
        return sum(str(path) in str(key) for key in list(FILE_CACHE.keys()))

    ds = ndt_xr.open_profiles(path)
    assert handles() == 1
    ds.close()
    assert handles() == 0


def test_many_opens_without_closing_do_not_crash(tmp_path, profiles):
    path = ndt_xr.save_profiles(profiles, tmp_path / "p.nc")
    for _ in range(30):
        ds = ndt_xr.open_profiles(path, chunks={"run": 1})
        float(ds.h.sum())
    np.testing.assert_allclose(float(ds.h.sum()), float(profiles.h.sum()))
