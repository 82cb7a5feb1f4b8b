"""Episode storage: transitions of whole episodes in one setting, as one .npz file.

Fields (T transitions in all):
    observations, actions, rewards, next_observations   (T, obs_dim) / (T, act_dim) / (T,)
    episode    (T,) episode index within the file
    timestep   (T,) step within the episode
    setting_names, setting_factors   the setting, as parallel arrays
    env, split, setting_id, seed     where the data came from
"""

from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hpm import artifacts
from hpm.io import atomic_path
from hpm.settings import setting_id

ARRAY_FIELDS = ("observations", "actions", "rewards", "next_observations", "episode", "timestep")


class DataFileError(ValueError):
    """A data file that is missing, unreadable, or inconsistent."""


@dataclass(frozen=True)
class Episodes:
    env: str
    split: str
    setting: dict[str, float]
    seed: int
    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_observations: np.ndarray
    episode: np.ndarray
    timestep: np.ndarray

    @property
    def num_episodes(self) -> int:
        return int(np.unique(self.episode).size)

    def save(self, path: str | Path) -> None:
        with atomic_path(path) as tmp:
            np.savez_compressed(
                tmp,
                env=np.array(self.env),
                split=np.array(self.split),
                setting_id=np.array(setting_id(self.setting)),
                setting_names=np.array(list(self.setting)),
                setting_factors=np.array(list(self.setting.values()), dtype=np.float64),
                seed=np.array(self.seed, dtype=np.int64),
                **{name: getattr(self, name) for name in ARRAY_FIELDS},
            )

    @classmethod
    def load(cls, path: str | Path) -> Episodes:
        path = Path(path)
        if not path.is_file():
            raise DataFileError(f"data file {path} does not exist")
        try:
            with np.load(path, allow_pickle=False) as data:
                fields = {name: data[name] for name in data.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError, zlib.error) as error:
            # zlib.error: a damaged compressed member inside an intact zip directory
            raise DataFileError(f"data file {path} is unreadable ({error}); "
                                f"delete it and rerun its collect job") from error
        required = ARRAY_FIELDS + ("env", "split", "setting_names", "setting_factors", "seed")
        missing = [name for name in required if name not in fields]
        if missing:
            raise DataFileError(f"data file {path} lacks the field(s) {', '.join(missing)}")
        n = len(fields["observations"])
        for name in ARRAY_FIELDS:
            if len(fields[name]) != n:
                raise DataFileError(f"data file {path}: {name} has {len(fields[name])} rows, observations {n}")
        for name in ("observations", "actions", "rewards", "next_observations"):
            if not np.isfinite(fields[name]).all():
                raise DataFileError(f"data file {path}: {name} holds non-finite values")
        _check_layout(path, fields)
        episodes = cls(
            env=str(fields["env"]),
            split=str(fields["split"]),
            setting=dict(zip(map(str, fields["setting_names"]), map(float, fields["setting_factors"]), strict=True)),
            seed=int(fields["seed"]),
            **{name: fields[name] for name in ARRAY_FIELDS},
        )
        _check_place(path, episodes)
        return episodes


def steps_in_episode(episode: np.ndarray) -> np.ndarray:
    """Each row's step within its episode, counted from the row where the episode index changes."""
    start = np.r_[True, episode[1:] != episode[:-1]]
    rows = np.arange(len(episode))
    return rows - np.maximum.accumulate(np.where(start, rows, 0))


def _check_layout(path: Path, fields: dict[str, np.ndarray]) -> None:
    """The shapes and episode layout the transitions and histories rely on (hpm/data/transitions.py):
    whole episodes one after another, each counting its steps from 0."""
    shapes = {name: fields[name].shape for name in ("observations", "actions", "rewards", "next_observations")}
    if len(shapes["observations"]) != 2 or len(shapes["actions"]) != 2 or len(shapes["rewards"]) != 1:
        raise DataFileError(f"data file {path}: observations, actions and rewards have shapes "
                            f"{shapes['observations']}, {shapes['actions']}, {shapes['rewards']}; "
                            f"expected (T, obs_dim), (T, act_dim), (T,)")
    if shapes["next_observations"] != shapes["observations"]:
        raise DataFileError(f"data file {path}: next_observations {shapes['next_observations']} and "
                            f"observations {shapes['observations']} differ in shape")
    if fields["setting_names"].shape != fields["setting_factors"].shape:
        raise DataFileError(f"data file {path}: {fields['setting_names'].size} setting name(s) for "
                            f"{fields['setting_factors'].size} factor(s)")
    episode, timestep = fields["episode"], fields["timestep"]
    if len(timestep):
        runs = 1 + int(np.count_nonzero(episode[1:] != episode[:-1]))  # one per episode if each is whole
        if np.unique(episode).size != runs or not np.array_equal(timestep, steps_in_episode(episode)):
            raise DataFileError(f"data file {path}: its episodes are not whole, one after another, "
                                f"each counting its timesteps from 0")


def _check_place(path: Path, episodes: Episodes) -> None:
    """A file under a data path (artifacts.DATA) holds that env, split and setting: a file copied
    or moved to another's place would be read as the other's data."""
    try:
        place = artifacts.parse(artifacts.DATA, path)
    except ValueError:
        return  # a file outside the results layout (a test's, a benchmark's)
    held = {"env": episodes.env, "split": episodes.split, "setting": setting_id(episodes.setting)}
    if held != place:
        raise DataFileError(f"data file {path} holds {held['env']}/{held['split']}/{held['setting']}, not what its "
                            f"path names; delete it and rerun its collect job")
