"""Settings, seeds, and the episode files the collect stage writes."""

import struct
import zipfile

import numpy as np
import pytest

from hpm.data.episodes import DataFileError, Episodes
from hpm.interaction import collect_random_episodes
from hpm.seeding import derive_seed
from hpm.settings import combine_factors, parse_setting_id, setting_id


def test_together_and_grid():
    together = combine_factors(("mass", "damping"), [0.5, 1.5], "together")
    assert together == [{"mass": 0.5, "damping": 0.5}, {"mass": 1.5, "damping": 1.5}]
    grid = combine_factors(("mass", "damping"), [0.5, 1.5], "grid")
    assert len(grid) == 4 and {"mass": 0.5, "damping": 1.5} in grid
    assert combine_factors(("mass",), [0.5, 1.5], "grid") == [{"mass": 0.5}, {"mass": 1.5}]
    with pytest.raises(ValueError, match="unknown combine mode 'zip'"):
        combine_factors(("mass",), [1.0], "zip")


def test_setting_id_round_trip():
    setting = {"mass": 0.75, "damping": 1.0}
    assert setting_id(setting) == "mass0.75_damping1"
    assert parse_setting_id(setting_id(setting)) == setting
    with pytest.raises(ValueError, match="malformed setting id"):
        parse_setting_id("mass_0.75")


def test_derived_seeds_depend_on_every_part():
    assert derive_seed(0, "collect", "ant") == derive_seed(0, "collect", "ant")
    assert len({derive_seed(0, "collect", "ant"), derive_seed(1, "collect", "ant"),
                derive_seed(0, "collect", "hopper")}) == 3


def collect(setting=None, split="train", base_seed=0):
    return collect_random_episodes("hopper", split, setting or {"mass": 1.2}, 3, 25, base_seed)


def test_collected_episodes_are_complete_and_consistent():
    data = collect()
    assert data.observations.shape == (75, 12) and data.actions.shape == (75, 3)
    assert data.num_episodes == 3
    np.testing.assert_array_equal(data.timestep[:26], list(range(25)) + [0])
    assert np.abs(data.actions).max() <= 1.0
    # within an episode, each next observation is the following observation
    same_episode = data.episode[1:] == data.episode[:-1]
    np.testing.assert_array_equal(data.next_observations[:-1][same_episode], data.observations[1:][same_episode])
    assert data.setting == {"mass": 1.2}


def test_collection_is_seeded_by_setting_split_and_base_seed():
    first, again = collect(), collect()
    np.testing.assert_array_equal(first.next_observations, again.next_observations)
    for other in (collect(setting={"mass": 0.8}), collect(split="test"), collect(base_seed=1)):
        assert not np.allclose(first.actions, other.actions)


def test_save_load_round_trip_is_atomic(tmp_path):
    data = collect()
    path = tmp_path / "deep" / "mass1.2.npz"
    data.save(path)
    assert [p.name for p in path.parent.iterdir()] == ["mass1.2.npz"]  # no temporary left behind
    loaded = Episodes.load(path)
    assert loaded.env == "hopper" and loaded.split == "train" and loaded.setting == {"mass": 1.2}
    np.testing.assert_array_equal(loaded.observations, data.observations)
    assert loaded.seed == data.seed


def test_failed_save_leaves_nothing(tmp_path, monkeypatch):
    path = tmp_path / "x.npz"

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError, match="disk full"):
        collect().save(path)
    assert list(tmp_path.iterdir()) == []


def test_corrupt_or_missing_file_is_named(tmp_path):
    path = tmp_path / "mass1.2.npz"
    collect().save(path)
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(DataFileError, match="mass1.2.npz is unreadable"):
        Episodes.load(path)
    with pytest.raises(DataFileError, match="does not exist"):
        Episodes.load(tmp_path / "absent.npz")


def test_a_damaged_compressed_member_is_named(tmp_path):
    """Bytes flipped at the start of a member's deflate stream (the zip directory intact) raise
    zlib.error rather than BadZipFile."""
    path = tmp_path / "mass1.2.npz"
    collect().save(path)
    with zipfile.ZipFile(path) as archive:
        offset = archive.getinfo("observations.npy").header_offset
    raw = bytearray(path.read_bytes())
    name_length, extra_length = struct.unpack("<HH", raw[offset + 26:offset + 30])  # the local header's
    start = offset + 30 + name_length + extra_length
    raw[start:start + 16] = bytes(b ^ 0xFF for b in raw[start:start + 16])
    path.write_bytes(bytes(raw))
    with pytest.raises(DataFileError, match="mass1.2.npz is unreadable"):
        Episodes.load(path)


@pytest.mark.parametrize(("field", "change", "message"), [
    ("setting_factors", lambda a: np.r_[a, 1.0], "1 setting name"),
    ("next_observations", lambda a: a[:, :-1], "differ in shape"),
    ("timestep", lambda a: np.where(np.arange(a.size) == 30, 7, a), "not whole"),
    ("episode", lambda a: np.where((np.arange(a.size) >= 10) & (np.arange(a.size) < 12), 1, a), "not whole"),
])
def test_a_file_laid_out_otherwise_is_named(tmp_path, field, change, message):
    path = tmp_path / "mass1.2.npz"
    collect().save(path)
    with np.load(path) as data:
        fields = {name: data[name] for name in data.files}
    fields[field] = change(fields[field])
    np.savez_compressed(path, **fields)
    with pytest.raises(DataFileError, match=f"mass1.2.npz.*{message}"):
        Episodes.load(path)


def test_a_data_file_in_another_files_place_is_named(tmp_path):
    data = collect()
    data.save(tmp_path / "results" / "data" / "hopper" / "train" / "mass1.2.npz")
    assert Episodes.load(tmp_path / "results" / "data" / "hopper" / "train" / "mass1.2.npz").setting == {"mass": 1.2}
    for place in ("hopper/test/mass1.2", "hopper/train/mass0.8", "swimmer/train/mass1.2"):
        path = tmp_path / "results" / "data" / f"{place}.npz"
        data.save(path)
        with pytest.raises(DataFileError, match=f"{place}.npz holds hopper/train/mass1.2, not what its path names"):
            Episodes.load(path)
