"""LeRobot datasets (LeRobot's dataset format, codebase version v3.0) both ways.

:func:`export_lerobot` writes our demo or clip files (``glovla.datafile``) as a LeRobot dataset
that LeRobot's own ``LeRobotDataset(repo_id, root=DIR)`` loads; :func:`import_lerobot` turns a
v3.0 LeRobot dataset (ours, or another project's LIBERO dataset) back into our HDF5 layout, so
``glovla train`` and ``glovla extract`` read either. The layout, as LeRobot 0.4.4 writes it::

    meta/info.json                           version, fps, features, path patterns, totals
    meta/stats.json                          per feature: min, max, mean, std, count, q01 .. q99
    meta/tasks.parquet                       task string (pandas index) -> task_index
    meta/episodes/chunk-000/file-000.parquet one row per episode: tasks, length, its rows in the
                                             data file, its span in each video file
    data/chunk-000/file-000.parquet          one row per frame
    videos/<key>/chunk-000/file-000.mp4      one video per camera, the episodes one after another

LeRobot does not install beside this project's torch (LeRobot 0.4.4 needs torch < 2.11, the
newest LeRobot that runs on Python 3.11), so its writer cannot be used here: the files are written
with pyarrow (parquet) and imageio-ffmpeg's ffmpeg (AV1 through libsvtav1, yuv420p, GOP 2, CRF 30:
LeRobot's defaults) and checked against LeRobot's reader in its own environment
(``make test-lerobot``). What is hand-written is the layout above: its JSON and parquet columns.

Features (:data:`FEATURES`): the two cameras (``observation.images.image`` = agentview,
``observation.images.image2`` = wrist, LeRobot's LIBERO names, in our 180 deg-rotated orientation,
which is also LeRobot's LIBERO datasets'), ``observation.state`` (8: end-effector position m,
axis-angle rad, the two finger joints m; LeRobot's LIBERO state), ``action`` (7, LIBERO's OSC
delta action), both float32 as LeRobot stores them; plus what glovla needs and LeRobot has no name
for, in float64: ``glovla.sim_state`` (the MuJoCo state, for replay), ``glovla.object_center`` and
``glovla.basket_center`` (c_o, c_b, m; the extraction rules of Sec. III-B read them) and
``glovla.joint_states`` (rad). Each episode's attributes (init state, seed, success; a clip's
phase, source demo and span) ride in an extra episode column ``glovla/attrs`` (JSON), and the
source files' attributes (simulator, BDDL) in ``info.json`` under ``glovla``.

A round trip keeps the MuJoCo states, centers and joint states exactly, the actions and the 8D
state to float32 (what LeRobot's float32 features hold: a relative error below 6e-8), and the
frames to the codec's tolerance.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import glovla
from glovla import constants as K
from glovla.errors import UserError
from glovla.extras import require

CODEBASE_VERSION = "v3.0"
CHUNK = "chunk-{chunk_index:03d}/file-{file_index:03d}"
INFO_PATH, STATS_PATH, TASKS_PATH = "meta/info.json", "meta/stats.json", "meta/tasks.parquet"
EPISODES_PATH = "meta/episodes/" + CHUNK + ".parquet"
DATA_PATH = "data/" + CHUNK + ".parquet"
VIDEO_PATH = "videos/{video_key}/" + CHUNK + ".mp4"
ATTRS_COLUMN = "glovla/attrs"
QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)

#: our key (``obs/...`` of a demo file, or ``actions`` / ``states``) -> (LeRobot feature, dtype, names);
#: a ``video`` feature is an image, the others (T, n) arrays. ``state`` is the 8D policy state.
FEATURES: dict[str, tuple[str, str, list[str] | None]] = {
    "agentview_rgb": ("observation.images.image", "video", ["height", "width", "channels"]),
    "eye_in_hand_rgb": ("observation.images.image2", "video", ["height", "width", "channels"]),
    "state": ("observation.state", "float32", ["x", "y", "z", "axis_angle_x", "axis_angle_y", "axis_angle_z",
                                               "finger_left", "finger_right"]),
    "actions": ("action", "float32", ["x", "y", "z", "roll", "pitch", "yaw", "gripper"]),
    "states": ("glovla.sim_state", "float64", None),
    "object_center": ("glovla.object_center", "float64", ["x", "y", "z"]),
    "basket_center": ("glovla.basket_center", "float64", ["x", "y", "z"]),
    "joint_states": ("glovla.joint_states", "float64", None),
}
#: the 8D state's parts, in order, with their widths
STATE_PARTS = (("ee_pos", 3), ("ee_ori", 3), ("gripper_states", 2))
#: features every exported episode has (the optional ones must be in all episodes or in none)
REQUIRED = ("agentview_rgb", "eye_in_hand_rgb", "state", "actions", "states")
#: other projects' names for our inputs, tried in order when reading a dataset
ALIASES: dict[str, tuple[str, ...]] = {
    "agentview_rgb": ("observation.images.image", "observation.images.agentview", "observation.images.front",
                      "image"),
    "eye_in_hand_rgb": ("observation.images.image2", "observation.images.wrist_image", "observation.images.wrist",
                        "wrist_image"),
    "state": ("observation.state", "state"),
    "actions": ("action", "actions"),
}
INDEX_FEATURES = {"timestamp": "float32", "frame_index": "int64", "episode_index": "int64", "index": "int64",
                  "task_index": "int64"}
SCALAR_FEATURES = {"next.reward": "float32", "next.done": "bool"}


class LeRobotFormatError(UserError, ValueError):
    """A dataset or input file this module cannot convert; the message names the file and key."""


# ----------------------------------------------------------------------------- small helpers
def _arrow():
    pa = require("pyarrow")
    require("pyarrow.parquet")
    return pa


def _py(v):
    """An HDF5 attribute value -> a JSON value."""
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return v


def _stats(x: np.ndarray) -> dict:
    """LeRobot's statistics of ``x`` ((N, ...) along axis 0): min, max, mean, std, count, q01 .. q99."""
    x = np.asarray(x, np.float64)
    out = {"min": x.min(0), "max": x.max(0), "mean": x.mean(0), "std": x.std(0), "count": np.array([len(x)])}
    for q in QUANTILES:
        out[f"q{round(100 * q):02d}"] = np.quantile(x, q, axis=0)
    return {k: v.tolist() for k, v in out.items()}


def _image_stats(samples: np.ndarray, count: int) -> dict:
    """Per-channel statistics of (N, H, W, 3) uint8 frames in [0, 1], shaped (3, 1, 1) as LeRobot's."""
    px = samples.reshape(-1, 3).astype(np.float64) / 255.0
    s = _stats(px)
    s = {k: [[[c]] for c in v] for k, v in s.items() if k != "count"}
    s["count"] = [int(count)]
    return s


def _hf_feature(dtype: str, n: int | None) -> dict:
    value = {"dtype": dtype, "_type": "Value"}
    return value if n is None else {"feature": value, "length": n, "_type": "List"}


def _column(pa, x: np.ndarray, dtype: str):
    """A (T,) or (T, n) array -> a pyarrow column (fixed-size lists for vectors)."""
    if x.ndim == 1:
        return pa.array(x.astype(dtype))
    flat = pa.array(np.ascontiguousarray(x.astype(dtype)).reshape(-1))
    return pa.FixedSizeListArray.from_arrays(flat, x.shape[1])


def _write_parquet(table, path: Path) -> None:
    import pyarrow.parquet as pq

    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, path)


@contextlib.contextmanager
def _atomic_dir(out: Path) -> Iterator[Path]:
    """Build a directory beside ``out`` and rename it to ``out`` at the end (nothing half-written
    at ``out`` if the export dies); ``out`` must not exist or be an empty directory."""
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise LeRobotFormatError(f"{out} exists and is not an empty directory (choose a new --out)")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.tmp-{uuid.uuid4().hex[:8]}"
    tmp.mkdir()
    try:
        yield tmp
        if out.exists():
            out.rmdir()
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


class _VideoWriter:
    """Frames of one camera, all episodes in a row, into one MP4 (LeRobot's AV1 settings)."""

    def __init__(self, path: Path, size: int, fps: int, codec: str, crf: int):
        ffmpeg = require("imageio_ffmpeg")
        path.parent.mkdir(parents=True, exist_ok=True)
        params = ["-g", "2", "-crf", str(crf)]
        self.gen = ffmpeg.write_frames(str(path), (size, size), fps=fps, codec=codec, pix_fmt_in="rgb24",
                                       pix_fmt_out="yuv420p", macro_block_size=1, quality=None,
                                       output_params=params, ffmpeg_log_level="error")
        quiet = "SVT_LOG" not in os.environ  # SVT-AV1 prints its configuration unless told not to
        if quiet:
            os.environ["SVT_LOG"] = "1"
        try:
            self.gen.send(None)  # starts ffmpeg, which inherits the environment
        finally:
            if quiet:
                del os.environ["SVT_LOG"]
        self.frames = 0

    def add(self, frames: np.ndarray) -> None:
        for f in frames:
            self.gen.send(np.ascontiguousarray(f).tobytes())
        self.frames += len(frames)

    def close(self) -> None:
        self.gen.close()


# ----------------------------------------------------------------------------- export
@dataclass(frozen=True)
class ExportConfig:
    """How :func:`export_lerobot` writes.

    Attributes:
        fps: frames per second of the recording (LIBERO's control rate, 20 Hz).
        codec: ffmpeg video encoder (``libsvtav1``: AV1, LeRobot's default; ``libx264``: H.264).
        crf: the encoder's constant rate factor (LeRobot: 30; lower is closer to the frames).
        image_stats_every: every k-th frame enters the image statistics (all frames for the others).
        robot_type: ``robot_type`` in ``info.json``.
    """

    fps: int = 20
    codec: str = "libsvtav1"
    crf: int = 30
    image_stats_every: int = 10
    robot_type: str = "panda"

    def __post_init__(self):
        if self.fps <= 0 or self.image_stats_every <= 0:
            raise ValueError("fps and image_stats_every must be positive")
        if not 0 <= self.crf <= 63:
            raise ValueError(f"crf {self.crf}: give 0 .. 63")


def _kind_of(paths) -> str:
    from glovla.datafile import CLIP_ATTRS, open_demos

    kinds = {}
    for p in paths:
        with open_demos(p) as f:
            kinds[p] = "clips" if all(k in f["data"].attrs for k in CLIP_ATTRS) else "demos"
    if len(set(kinds.values())) > 1:
        raise LeRobotFormatError("the files mix demo files and clip files: " + ", ".join(
            f"{p} ({k})" for p, k in kinds.items()) + "; export them as two datasets")
    return next(iter(kinds.values()))


def _episode_arrays(f, name: str, optional: tuple[str, ...]) -> dict[str, np.ndarray]:
    from glovla.datafile import read_demo

    keys = ("agentview_rgb", "eye_in_hand_rgb") + tuple(p for p, _ in STATE_PARTS) + optional
    d = read_demo(f, name, keys=keys)
    d["state"] = np.concatenate([d.pop(p) for p, _ in STATE_PARTS], axis=1)
    return d


def export_lerobot(files, out, config: ExportConfig = ExportConfig(), progress: bool = True) -> dict:
    """Write demo or clip files as one LeRobot v3.0 dataset at ``out`` (a new directory).

    Returns a summary: ``out``, ``kind`` (demos | clips), ``episodes``, ``frames``, ``tasks``,
    ``image_size`` (px), ``features``.
    """
    from tqdm import tqdm

    from glovla.datafile import demo_names, open_demos, task_of_file

    pa = _arrow()
    files = [Path(p) for p in files]
    if not files:
        raise LeRobotFormatError("no input files")
    kind = _kind_of(files)
    out = Path(out)
    with open_demos(files[0]) as f:
        first = demo_names(f)
        if not first:
            raise LeRobotFormatError(f"{files[0]}: holds no demos")
        obs = f["data"][first[0]]["obs"]
        optional = tuple(k for k in ("object_center", "basket_center", "joint_states") if k in obs)
    names = {k: FEATURES[k][0] for k in REQUIRED + optional}

    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("state", "actions", "states") + optional}
    index_cols: dict[str, list[np.ndarray]] = {k: [] for k in (*INDEX_FEATURES, *SCALAR_FEATURES)}
    episodes, tasks, file_meta = [], {}, []
    image_samples: dict[str, list[np.ndarray]] = {"agentview_rgb": [], "eye_in_hand_rgb": []}
    size = dim = None
    with _atomic_dir(out) as root:
        writers: dict[str, _VideoWriter] = {}
        try:
            frame0 = 0
            for fi, path in enumerate(files):
                with open_demos(path) as f:
                    attrs = {k: _py(v) for k, v in f["data"].attrs.items()}
                    file_meta.append({"name": path.name, "attrs": attrs})
                    task = task_of_file(f) if kind == "demos" else None
                    for name in tqdm(demo_names(f), desc=f"export {path.name}", unit="demo", disable=not progress):
                        try:
                            d = _episode_arrays(f, name, optional)
                        except KeyError as exc:
                            raise LeRobotFormatError(f"{path}: {name}: {exc}") from None
                        g = f["data"][name]
                        T, img = len(d["actions"]), d["agentview_rgb"]
                        if size is None:
                            size, dim = int(img.shape[1]), int(d["states"].shape[1])
                            if img.shape[1] != img.shape[2] or size % 2:
                                raise LeRobotFormatError(f"{path}: {name}: images {img.shape[1:3]}: the videos "
                                                         f"need square images with even sides")
                            for cam in image_samples:
                                writers[cam] = _VideoWriter(root / VIDEO_PATH.format(
                                    video_key=FEATURES[cam][0], chunk_index=0, file_index=0), size,
                                    config.fps, config.codec, config.crf)
                        for cam in image_samples:
                            if d[cam].shape[1:] != (size, size, 3):
                                raise LeRobotFormatError(f"{path}: {name}/obs/{cam}: frames {d[cam].shape[1:]}, "
                                                         f"the dataset's are ({size}, {size}, 3)")
                        if d["states"].shape[1] != dim:
                            raise LeRobotFormatError(f"{path}: {name}/states: {d['states'].shape[1]} values per "
                                                     f"step, the dataset's have {dim} (one LIBERO suite per dataset)")
                        gattrs = {k: _py(v) for k, v in g.attrs.items()}
                        instruction = str(gattrs.get("instruction") or attrs.get("instruction")
                                          or (task.instruction if task else ""))
                        ti = tasks.setdefault(instruction, len(tasks))
                        e = len(episodes)
                        for cam in image_samples:
                            writers[cam].add(d[cam])
                            image_samples[cam].append(d[cam][::config.image_stats_every])
                        for k in cols:
                            cols[k].append(d[k])
                        t = np.arange(T)
                        index_cols["timestamp"].append(t / config.fps)
                        index_cols["frame_index"].append(t)
                        index_cols["episode_index"].append(np.full(T, e))
                        index_cols["index"].append(frame0 + t)
                        index_cols["task_index"].append(np.full(T, ti))
                        reward = np.zeros(T)
                        reward[-1] = float(bool(gattrs.get("success", kind == "clips")))
                        done = np.zeros(T, bool)
                        done[-1] = True
                        index_cols["next.reward"].append(reward)
                        index_cols["next.done"].append(done)
                        episodes.append({"episode_index": e, "tasks": [instruction], "length": T,
                                         "from": frame0, "to": frame0 + T,
                                         "attrs": json.dumps({**gattrs, "source": name, "file": fi})})
                        frame0 += T
        finally:
            for w in writers.values():
                w.close()
        n = len(episodes)
        if n == 0:
            raise LeRobotFormatError("the files hold no demos")

        # data/: one row per frame
        arrays = {k: np.concatenate(v) for k, v in cols.items()}
        fields, schema_features = {}, {}
        for k, v in arrays.items():
            key, dtype, _ = FEATURES[k]
            fields[key] = _column(pa, v, dtype)
            schema_features[key] = _hf_feature(dtype, v.shape[1])
        for k, dtype in {**SCALAR_FEATURES, **INDEX_FEATURES}.items():
            fields[k] = _column(pa, np.concatenate(index_cols[k]), dtype)
            schema_features[k] = _hf_feature(dtype, None)
        table = pa.table(fields).replace_schema_metadata(
            {"huggingface": json.dumps({"info": {"features": schema_features}})})
        _write_parquet(table, root / DATA_PATH.format(chunk_index=0, file_index=0))

        # meta/episodes: where each episode's rows and frames are
        ep = {"episode_index": pa.array([x["episode_index"] for x in episodes], pa.int64()),
              "tasks": pa.array([x["tasks"] for x in episodes], pa.list_(pa.string())),
              "length": pa.array([x["length"] for x in episodes], pa.int64()),
              "data/chunk_index": pa.array([0] * n, pa.int64()), "data/file_index": pa.array([0] * n, pa.int64()),
              "dataset_from_index": pa.array([x["from"] for x in episodes], pa.int64()),
              "dataset_to_index": pa.array([x["to"] for x in episodes], pa.int64())}
        for cam in image_samples:
            vk = FEATURES[cam][0]
            ep[f"videos/{vk}/chunk_index"] = pa.array([0] * n, pa.int64())
            ep[f"videos/{vk}/file_index"] = pa.array([0] * n, pa.int64())
            ep[f"videos/{vk}/from_timestamp"] = pa.array([x["from"] / config.fps for x in episodes], pa.float64())
            ep[f"videos/{vk}/to_timestamp"] = pa.array([x["to"] / config.fps for x in episodes], pa.float64())
        ep["meta/episodes/chunk_index"] = pa.array([0] * n, pa.int64())
        ep["meta/episodes/file_index"] = pa.array([0] * n, pa.int64())
        ep[ATTRS_COLUMN] = pa.array([x["attrs"] for x in episodes], pa.string())
        _write_parquet(pa.table(ep), root / EPISODES_PATH.format(chunk_index=0, file_index=0))

        # meta/tasks.parquet: the task strings are the pandas index, as LeRobot writes them
        pandas_meta = {"index_columns": ["__index_level_0__"],
                       "column_indexes": [{"name": None, "field_name": None, "pandas_type": "unicode",
                                           "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
                       "columns": [{"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
                                    "numpy_type": "int64", "metadata": None},
                                   {"name": None, "field_name": "__index_level_0__", "pandas_type": "unicode",
                                    "numpy_type": "object", "metadata": None}],
                       "attributes": {}, "creator": {"library": "pyarrow", "version": pa.__version__}}
        tt = pa.table({"task_index": pa.array(list(tasks.values()), pa.int64()),
                       "__index_level_0__": pa.array(list(tasks), pa.string())})
        _write_parquet(tt.replace_schema_metadata({"pandas": json.dumps(pandas_meta)}), root / TASKS_PATH)

        # meta/stats.json and meta/info.json
        stats = {FEATURES[k][0]: _stats(v) for k, v in arrays.items()}
        for k in (*SCALAR_FEATURES, *INDEX_FEATURES):
            stats[k] = _stats(np.concatenate(index_cols[k]))
        for cam, samples in image_samples.items():
            stats[FEATURES[cam][0]] = _image_stats(np.concatenate(samples), frame0)
        features = {}
        for k in names:
            key, dtype, fnames = FEATURES[k]
            if dtype == "video":
                features[key] = {"dtype": "video", "shape": [size, size, 3], "names": fnames, "info": {
                    "video.height": size, "video.width": size,
                    "video.codec": {"libsvtav1": "av1", "libx264": "h264"}.get(config.codec, config.codec),
                    "video.pix_fmt": "yuv420p", "video.is_depth_map": False, "video.fps": config.fps,
                    "video.channels": 3, "has_audio": False}}
            else:
                features[key] = {"dtype": dtype, "shape": [int(arrays[k].shape[1])], "names": fnames}
        for k, dtype in {**SCALAR_FEATURES, **INDEX_FEATURES}.items():
            features[k] = {"dtype": dtype, "shape": [1], "names": None}
        info = {"codebase_version": CODEBASE_VERSION, "robot_type": config.robot_type, "total_episodes": n,
                "total_frames": frame0, "total_tasks": len(tasks), "chunks_size": 1000,
                "data_files_size_in_mb": 100, "video_files_size_in_mb": 200, "fps": config.fps,
                "splits": {"train": f"0:{n}"}, "data_path": DATA_PATH, "video_path": VIDEO_PATH,
                "features": features,
                "glovla": {"kind": kind, "version": glovla.__version__, "image_convention": "rotated_180_openpi",
                           "files": file_meta}}
        (root / STATS_PATH).write_text(json.dumps(stats, indent=2) + "\n")
        (root / INFO_PATH).write_text(json.dumps(info, indent=4) + "\n")
    return {"out": str(out), "kind": kind, "episodes": n, "frames": frame0, "tasks": list(tasks),
            "image_size": size, "features": sorted(features)}


# ----------------------------------------------------------------------------- reading
def is_lerobot_dataset(path) -> bool:
    """Whether ``path`` is a LeRobot dataset directory (it has ``meta/info.json``)."""
    p = Path(path)
    return p.is_dir() and (p / INFO_PATH).is_file()


@dataclass
class Episode:
    """One episode of a LeRobot dataset, in our terms.

    Attributes:
        index: its ``episode_index``.
        task: its task string (the instruction).
        arrays: our keys (:data:`FEATURES`, the 8D state split into ``ee_pos``, ``ee_ori``,
            ``gripper_states``) -> (T, ...) arrays; images (T, S, S, 3) uint8.
        attrs: the glovla attributes it was exported with (``{}`` for another project's dataset).
    """

    index: int
    task: str
    arrays: dict[str, np.ndarray]
    attrs: dict


class _VideoReader:
    """Sequential frames of one MP4 (decoding restarts only when asked to go back)."""

    def __init__(self, path: Path):
        if not path.is_file():
            raise LeRobotFormatError(f"{path}: missing video file")
        self.path, self.gen, self.pos, self.size = path, None, 0, None

    def _open(self):
        ffmpeg = require("imageio_ffmpeg")
        self.gen = ffmpeg.read_frames(str(self.path), pix_fmt="rgb24")
        meta = next(self.gen)
        self.size = tuple(int(x) for x in meta["size"])  # (width, height)
        self.pos = 0

    def frames(self, start: int, count: int) -> np.ndarray:
        if self.gen is None or start < self.pos:
            self.close()
            self._open()
        w, h = self.size
        out = np.empty((count, h, w, 3), np.uint8)
        got = 0
        for raw in self.gen:
            if self.pos >= start:
                out[got] = np.frombuffer(raw, np.uint8).reshape(h, w, 3)
                got += 1
            self.pos += 1
            if got == count:
                break
        if got < count:
            raise LeRobotFormatError(f"{self.path}: ends at frame {self.pos}; an episode needs frames "
                                     f"{start} .. {start + count - 1}")
        return out

    def close(self):
        if self.gen is not None:
            self.gen.close()
            self.gen = None


class LeRobotDatasetReader:
    """A LeRobot v3.0 dataset on disk, read episode by episode without LeRobot itself.

    Args:
        root: the dataset directory (``meta/info.json`` inside).
    """

    def __init__(self, root):
        import pyarrow.parquet as pq

        _arrow()
        self.root = Path(root)
        if not is_lerobot_dataset(self.root):
            raise LeRobotFormatError(f"{self.root}: not a LeRobot dataset (no {INFO_PATH})")
        self.info = json.loads((self.root / INFO_PATH).read_text())
        version = str(self.info.get("codebase_version", "?"))
        if not version.startswith("v3"):
            raise LeRobotFormatError(f"{self.root}: LeRobot dataset version {version}; this reader takes v3.0 "
                                     f"(convert with LeRobot's lerobot.datasets.v30.convert_dataset_v21_to_v30)")
        self.fps = int(self.info["fps"])
        self.features = self.info["features"]
        self.glovla = self.info.get("glovla") or {}
        self.kind = self.glovla.get("kind", "demos")
        self.keys = {ours: self._resolve(ours) for ours in ALIASES}
        self.extra = {ours: FEATURES[ours][0] for ours in ("states", "object_center", "basket_center",
                                                            "joint_states") if FEATURES[ours][0] in self.features}
        files = sorted((self.root / "meta" / "episodes").glob("chunk-*/file-*.parquet"))
        if not files:
            raise LeRobotFormatError(f"{self.root}: no meta/episodes/chunk-*/file-*.parquet")
        rows = []
        for f in files:
            t = pq.read_table(f)
            keep = [c for c in t.column_names if not c.startswith("stats/")]
            rows += t.select(keep).to_pylist()
        self.episodes = sorted(rows, key=lambda r: r["episode_index"])
        self._data: dict[Path, dict[str, np.ndarray]] = {}
        self._videos: dict[Path, _VideoReader] = {}

    def _resolve(self, ours: str) -> str:
        for name in ALIASES[ours]:
            if name in self.features:
                return name
        raise LeRobotFormatError(f"{self.root}: no feature for {ours} (tried {', '.join(ALIASES[ours])}); "
                                 f"its features are {', '.join(sorted(self.features))}")

    def __len__(self) -> int:
        return len(self.episodes)

    def _table(self, chunk: int, file: int) -> dict[str, np.ndarray]:
        import pyarrow.parquet as pq

        pa = _arrow()
        path = self.root / self.info.get("data_path", DATA_PATH).format(chunk_index=chunk, file_index=file)
        if path not in self._data:
            if not path.is_file():
                raise LeRobotFormatError(f"{path}: missing data file")
            t = pq.read_table(path)
            cols = {}
            for name in t.column_names:
                col = t.column(name).combine_chunks()
                ft = self.features.get(name, {})
                if ft.get("dtype") == "image":
                    cols[name] = np.array(col.to_pylist(), dtype=object)
                elif pa.types.is_fixed_size_list(col.type) or pa.types.is_list(col.type):
                    flat = col.flatten().to_numpy(zero_copy_only=False)
                    cols[name] = flat.reshape(len(col), len(flat) // max(1, len(col)))
                else:
                    cols[name] = col.to_numpy(zero_copy_only=False)
            self._data = {path: cols}  # one data file in memory at a time
        return self._data[path]

    def _frames(self, key: str, row: dict, rows: dict, sel: np.ndarray) -> np.ndarray:
        ft = self.features[key]
        if ft["dtype"] == "image":  # PNG bytes in the parquet column
            from io import BytesIO

            from PIL import Image

            return np.stack([np.asarray(Image.open(BytesIO(x["bytes"])).convert("RGB")) for x in rows[key][sel]])
        if ft["dtype"] != "video":
            raise LeRobotFormatError(f"{self.root}: feature {key} is {ft['dtype']}, not an image or video")
        path = self.root / self.info["video_path"].format(video_key=key, chunk_index=row[f"videos/{key}/chunk_index"],
                                                          file_index=row[f"videos/{key}/file_index"])
        if path not in self._videos:
            self._videos[path] = _VideoReader(path)
        start = int(round(row[f"videos/{key}/from_timestamp"] * self.fps))
        return self._videos[path].frames(start, int(row["length"]))

    def episode(self, i: int) -> Episode:
        """The ``i``-th episode (in ``episode_index`` order)."""
        row = self.episodes[i]
        rows = self._table(int(row.get("data/chunk_index", 0)), int(row.get("data/file_index", 0)))
        sel = np.flatnonzero(rows["episode_index"] == row["episode_index"])
        if len(sel) != row["length"]:
            raise LeRobotFormatError(f"{self.root}: episode {row['episode_index']}: {len(sel)} data rows, its "
                                     f"length is {row['length']}")
        sel = sel[np.argsort(rows["frame_index"][sel])]
        arrays: dict[str, np.ndarray] = {}
        for ours in ("agentview_rgb", "eye_in_hand_rgb"):
            arrays[ours] = self._frames(self.keys[ours], row, rows, sel)
        state = np.asarray(rows[self.keys["state"]][sel], np.float64)
        if state.shape[1] != 8:
            raise LeRobotFormatError(f"{self.root}: {self.keys['state']} has {state.shape[1]} values per step; "
                                     f"ours is 8 (end-effector position, axis-angle, two finger joints)")
        at = 0
        for part, width in STATE_PARTS:
            arrays[part] = state[:, at:at + width]
            at += width
        arrays["actions"] = np.asarray(rows[self.keys["actions"]][sel], np.float64)
        if arrays["actions"].shape[1] != K.ACTION_DIM:
            raise LeRobotFormatError(f"{self.root}: {self.keys['actions']} has {arrays['actions'].shape[1]} values "
                                     f"per step; LIBERO's OSC action has {K.ACTION_DIM}")
        for ours, key in self.extra.items():
            arrays[ours] = np.asarray(rows[key][sel], np.float64)
        for ours, key in (("rewards", "next.reward"), ("dones", "next.done")):
            if key in rows:
                arrays[ours] = np.asarray(rows[key][sel])
        tasks = row.get("tasks") or []
        if not tasks and "task_index" in rows:
            tasks = [self.task_names().get(int(rows["task_index"][sel[0]]), "")]
        attrs = json.loads(row[ATTRS_COLUMN]) if row.get(ATTRS_COLUMN) else {}
        return Episode(int(row["episode_index"]), str(tasks[0]) if tasks else "", arrays, attrs)

    def task_names(self) -> dict[int, str]:
        """task_index -> task string (``meta/tasks.parquet``)."""
        import pyarrow.parquet as pq

        t = pq.read_table(self.root / TASKS_PATH)
        meta = json.loads((t.schema.metadata or {}).get(b"pandas", b"{}"))
        idx = (meta.get("index_columns") or ["__index_level_0__"])[0]
        names = t.column(idx if idx in t.column_names else "task").to_pylist()
        return dict(zip(t.column("task_index").to_pylist(), names, strict=True))

    def __iter__(self) -> Iterator[Episode]:
        for i in range(len(self)):
            yield self.episode(i)

    def close(self) -> None:
        for v in self._videos.values():
            v.close()
        self._videos = {}


# ----------------------------------------------------------------------------- import
def _obs_datasets(og, arrays: dict[str, np.ndarray]) -> None:
    for k in ("agentview_rgb", "eye_in_hand_rgb"):
        v = arrays[k]
        og.create_dataset(k, data=v, compression="gzip", compression_opts=4, chunks=(1,) + v.shape[1:])
    for k in ("ee_pos", "ee_ori", "gripper_states", "object_center", "basket_center", "joint_states"):
        if k in arrays:
            og.create_dataset(k, data=arrays[k])
    og.create_dataset("ee_states", data=np.concatenate([arrays["ee_pos"], arrays["ee_ori"]], 1))


def import_lerobot(root, out_dir, progress: bool = True) -> dict:
    """Write a LeRobot v3.0 dataset as our HDF5 files in ``out_dir``.

    A demo dataset becomes one ``<task>_demo.hdf5`` per LIBERO-Object task (for a dataset
    exported by glovla: one file per exported file, under its name); a clip dataset (exported from
    ``glovla extract``'s files) becomes its clip files again. A dataset without ``glovla.sim_state``
    (another project's) gives files without ``states``: they train, but cannot be replayed.

    Returns ``{"kind", "outputs" (paths), "episodes", "frames"}``.
    """
    from tqdm import tqdm

    from glovla.datafile import file_attrs
    from glovla.io import atomic_hdf5
    from glovla.sim.tasks import TASKS

    reader = LeRobotDatasetReader(root)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = reader.glovla.get("files") or []
    by_instruction = {t.instruction: t for t in TASKS}
    groups: dict[str, list[int]] = {}
    target: dict[str, dict] = {}
    for i, row in enumerate(reader.episodes):
        attrs = json.loads(row.get(ATTRS_COLUMN) or "{}")
        if files and "file" in attrs:
            meta = files[int(attrs["file"])]
            name, fattrs = meta["name"], meta["attrs"]
        else:
            task_str = str((row.get("tasks") or [""])[0]).strip().lower()
            task = by_instruction.get(task_str)
            if task is None:
                raise LeRobotFormatError(f"{reader.root}: episode {row['episode_index']}: task {task_str!r} is not a "
                                         f"LIBERO-Object instruction (glovla's demo files hold one of its 10 tasks)")
            name, fattrs = f"{task.short_name}_demo.hdf5", None
            target.setdefault(name, {"task": task})
        groups.setdefault(name, []).append(i)
        target.setdefault(name, {})["attrs"] = fattrs
    frames = 0
    with contextlib.ExitStack() as stack:
        handles = {}
        for name in groups:
            f = stack.enter_context(atomic_hdf5(out_dir / name))
            data = f.create_group("data")
            handles[name] = data
        size = None
        for name, idxs in groups.items():
            data = handles[name]
            for j, i in enumerate(tqdm(idxs, desc=f"import {name}", unit="episode", disable=not progress)):
                ep = reader.episode(i)
                a = ep.arrays
                if size is None:
                    size = int(a["agentview_rgb"].shape[1])
                g = data.create_group(f"demo_{j}")
                T = len(a["actions"])
                frames += T
                for k, v in ep.attrs.items():
                    if k not in ("source", "file") and v is not None:
                        g.attrs[k] = v
                g.attrs["num_samples"] = T
                g.create_dataset("actions", data=a["actions"])
                if "states" in a:
                    g.create_dataset("states", data=a["states"])
                success = bool(ep.attrs.get("success", True))
                rewards = np.asarray(a.get("rewards", np.eye(1, T, T - 1)[0] * success), np.float32)
                dones = np.asarray(a.get("dones", np.eye(1, T, T - 1)[0]), np.uint8)
                g.create_dataset("rewards", data=rewards)
                g.create_dataset("dones", data=dones)
                _obs_datasets(g.create_group("obs"), a)
            fattrs = target[name].get("attrs")
            if fattrs is None:
                fattrs = file_attrs(target[name]["task"], size)
            for k, v in fattrs.items():
                if k != "total":
                    data.attrs[k] = v
            data.attrs["total"] = sum(int(data[k]["actions"].shape[0]) for k in data)
            data.attrs["imported_from"] = str(reader.root)
    reader.close()
    return {"kind": reader.kind, "outputs": [str(out_dir / n) for n in groups], "episodes": len(reader),
            "frames": frames}


def hdf5_inputs(paths, work_dir, kind: str | None = None, progress: bool = True) -> list[str]:
    """``paths`` with each LeRobot dataset directory among them replaced by its HDF5 files,
    imported once into ``work_dir/<dataset name>`` (reused while the dataset's ``info.json`` is
    unchanged). ``kind`` (demos | clips) refuses a dataset of the other kind."""
    import hashlib

    out: list[str] = []
    for p in paths:
        if not is_lerobot_dataset(p):
            out.append(str(p))
            continue
        root = Path(p)
        digest = hashlib.sha256((root / INFO_PATH).read_bytes()).hexdigest()[:16]
        dest = Path(work_dir) / f"{root.resolve().name}-{digest}"
        stamp = dest / "imported.json"
        if stamp.is_file():
            done = json.loads(stamp.read_text())
        else:
            done = import_lerobot(root, dest, progress=progress)
            from glovla.io import write_json_atomic

            write_json_atomic(stamp, done)
        if kind is not None and done["kind"] != kind:
            raise LeRobotFormatError(f"{root}: a LeRobot dataset of {done['kind']}; this command takes {kind}")
        out += done["outputs"]
    return out
