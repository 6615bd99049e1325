"""pathlab from Python: renders, scenes, the registries and experiments, with images as numpy arrays.

    import pathlab
    scene = pathlab.Scene.load("configs/scenes/cornell-box.json")
    r = pathlab.render(scene, "v1.1", 64, width=128)
    r.image            # H x W x 3 float32, linear radiance
    pathlab.algorithms(), pathlab.samplers(), pathlab.scenes(), pathlab.scene_path("cornell-box")

Renders go through the same code as `pathlab render` (the same arguments give the same pixels, bit for bit);
the registries' facts are those of `pathlab catalog --json`. Bad arguments raise pathlab.ConfigError, a
ValueError, with the command line's one-line message. Rendering releases the GIL; Ctrl-C stops a render within
a fraction of a second. docs/python.md has a worked example.
"""
from __future__ import annotations

import os as _os
import sys as _sys
from typing import TYPE_CHECKING, Any, Mapping, Optional, Sequence, SupportsFloat, SupportsIndex, Union

from ._pathlab import ConfigError, Scene, read_exr, renderer_version, write_exr  # noqa: F401
from . import _pathlab

from ._build import PATHLAB_EXE as _EXE, SOURCE_DIR as _REPO

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

__all__ = ["ConfigError", "Scene", "Render", "Results", "Verdict", "SCENES", "algorithms", "samplers", "scenes",
           "scene_path", "catalog",
           "render", "run_experiment", "read_exr", "write_exr", "renderer_version", "__version__"]

# The renderer's version: it changes whenever rendered values do (CHANGELOG.md).
__version__: str = renderer_version
ConfigError.__module__ = "pathlab"  # raised as pathlab.ConfigError, the name users catch it by
Scene.__module__ = "pathlab"

# A path as the functions take it; a number as they take it (numpy's scalars included).
_Path = Union[str, "_os.PathLike[str]"]
_Int = SupportsIndex
_Number = Union[SupportsFloat, SupportsIndex]


def catalog() -> dict[str, Any]:
    """Every fact `pathlab catalog --json` prints: algorithms, samplers, pixel groups, check defaults, columns."""
    return _pathlab.catalog()


def algorithms() -> list[dict[str, Any]]:
    """The registered algorithms: [{name, description, unbiased, samples_lights, light_tracing, rung, required,
    params}], params with every default filled in (a required one shown as "required"), rung the algorithm's
    place on the ladder (1 for v0 ... 6 for v1.1; 0 off it)."""
    out: list[dict[str, Any]] = _pathlab.catalog()["algorithms"]
    return out


def samplers() -> list[dict[str, Any]]:
    """The registered samplers: [{name, description, independent, independent_pixels}]."""
    out: list[dict[str, Any]] = _pathlab.catalog()["samplers"]
    return out


# The bundled scenes' folder, an absolute path, so that a script finds them from any working directory.
SCENES: str = _os.path.join(_REPO, "configs", "scenes")


def scene_path(name: str) -> str:
    """The bundled scene file called `name` (cornell-box, veach-mis, ...), an absolute path; ConfigError naming
    the scenes there when there is none."""
    path = _os.path.join(SCENES, f"{name}.json")
    if not _os.path.isfile(path):
        known = ", ".join(sorted(f[:-5] for f in _os.listdir(SCENES) if f.endswith(".json")))
        raise ConfigError(f"pathlab.scene_path: {name!r}: expected one of {known}")
    return path


def scenes(dir: _Path = SCENES) -> list[dict[str, Any]]:
    """The scene files of a folder (default: the bundled ones, SCENES): [{name, path, width, height, purpose}],
    by name."""
    return _pathlab.scenes(_os.fspath(dir))


def _native(value: Any) -> Any:
    """numpy scalars and arrays as the Python values they hold (np.int64(16) is 16, np.bool_(True) is True, an
    array is a nested list), inside dicts, lists and tuples too; anything else unchanged. numpy is looked up,
    not imported: without it nothing can be a numpy value."""
    np = _sys.modules.get("numpy")
    if np is None:
        return value
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {_native(k): _native(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_native(v) for v in value)
    return value


class Render:
    """One render's outputs: image (H x W x 3 float32), variance (the same, or None), layers ({name: image}),
    spp_map (with adaptive sampling, each pixel's valid samples, H x W uint32; else None), stats (rays by kind,
    path lengths, times; with adaptive sampling its settings and outcome under "adaptive"), params (the
    algorithm's effective parameters), sampler."""

    image: npt.NDArray[np.float32]
    variance: Optional[npt.NDArray[np.float32]]
    layers: dict[str, npt.NDArray[np.float32]]
    spp_map: Optional[npt.NDArray[np.uint32]]
    stats: dict[str, Any]
    params: dict[str, Any]
    sampler: dict[str, Any]

    def __init__(self, d: dict[str, Any]) -> None:
        self.image, self.variance, self.layers, self.spp_map = d["image"], d["variance"], d["layers"], d["spp_map"]
        self.stats, self.params, self.sampler = d["stats"], d["params"], d["sampler"]

    def __repr__(self) -> str:
        h, w, _ = self.image.shape
        return f"<pathlab.Render {w}x{h}, {self.stats.get('samples', '?')} samples>"


def render(scene: Union[Scene, _Path], algorithm: str, spp: _Int, *, params: Optional[Mapping[str, Any]] = None,
           sampler: str = "independent", sampler_params: Optional[Mapping[str, Any]] = None, seed: _Int = 0,
           threads: _Int = 0, width: Optional[_Int] = None, height: Optional[_Int] = None,
           crop: Optional[Sequence[_Number]] = None, pixel_filter: str = "box", variance: Any = False,
           progress: Optional[bool] = None, adaptive: Optional[Mapping[str, Any]] = None) -> Render:
    """Renders `scene` (a Scene, or a scene file's path) with `algorithm` at `spp` samples per pixel.

    params and sampler_params are dicts of the parameters `pathlab algorithms --params` lists; width, height and
    crop ([x0, x1, y0, y1], fractions) override the scene's (a width alone keeps the scene's aspect ratio);
    pixel_filter "point" sends every camera ray through the pixel centre. variance=True also returns the
    per-pixel variance of the mean, which only independent samples give (refused otherwise, as on the command
    line). progress: True draws a progress bar on stderr, False none; None (the default) draws it when stderr
    is a terminal. adaptive, a dict {"mode": "cycles" or "two_stage", "threshold", "min_spp", "step"} (each
    optional; docs/adaptive.md), renders each pixel until its noise estimate is below the threshold, spp being
    the maximum; the result's spp_map then holds each pixel's samples."""
    # numpy values are accepted wherever a number, a bool or a list is (a sweep over 2 ** np.arange(7)).
    spp, params, sampler_params, seed, threads = (_native(x) for x in (spp, params, sampler_params, seed, threads))
    width, height, crop, variance, progress = (_native(x) for x in (width, height, crop, variance, progress))
    adaptive = _native(adaptive)
    if isinstance(scene, (str, _os.PathLike)):
        scene = Scene.load(_os.fspath(scene))
    if not isinstance(scene, Scene):
        raise ConfigError(f"pathlab.render: scene: expected a pathlab.Scene or a scene file's path, got {scene!r}")
    if not isinstance(variance, bool):
        raise ConfigError(f"pathlab.render: variance: expected True or False, got {variance!r}")
    if progress is not None and not isinstance(progress, bool):
        raise ConfigError(f"pathlab.render: progress: expected True, False or None, got {progress!r}")
    return Render(_pathlab.render(scene, algorithm, spp, params, sampler, sampler_params, seed, threads, width,
                                  height, crop, pixel_filter, variance, progress, adaptive))


def _analysis(name: str) -> Any:
    """A module of the source tree's analysis package (the code behind `pathlab check`, `plot`, ...)."""
    import importlib
    if _REPO not in _sys.path:
        _sys.path.insert(0, _REPO)
    _os.environ.setdefault("PATHLAB_EXE", _EXE)  # the facts an old manifest lacks (analysis/catalog.py)
    return importlib.import_module("analysis." + name)


class Verdict:
    """One expectation's verdict as `pathlab check` reports it: scene, expectation (as configured), status
    ("confirmatory" or "post hoc"), what (the claim), statistic with value and interval (the effect as numbers;
    interval (None, None) where the test has none), effect (the same as text), p (family-adjusted: Holm, or
    Bonferroni for the unbiasedness nulls), p_raw, verdict ("holds", "FAILED", "uninformative", "duplicate") and
    holds."""

    scene: str
    expectation: dict[str, Any]
    status: str
    what: str
    statistic: Optional[str]
    value: Optional[float]
    interval: tuple[Optional[float], Optional[float]]
    effect: str
    p: float
    p_raw: float
    verdict: str
    holds: bool

    def __init__(self, test: Any) -> None:
        t = test  # analysis/verdict.py's Test, judged
        self.scene, self.expectation, self.status, self.what = t.scene, t.expectation, t.status, t.what
        self.statistic, self.value, lo, hi = t.estimate or (None, None, None, None)
        self.interval = (lo, hi)
        self.effect, self.p, self.p_raw, self.verdict = t.effect, t.p_adjusted, t.p, t.verdict
        self.holds = t.holds

    def __repr__(self) -> str:
        return f"<pathlab.Verdict {self.verdict} [{self.status}]: {self.what}>"


# summary.csv's whole-number columns (its statistics, *_mean and *_ci95, are floats).
_SUMMARY_INTEGERS = ("point_spp", "trials")


class Results:
    """An experiment's output folder: runs and summary (lists of dicts), manifest, and check() (the verdicts of
    `pathlab check`). A runs row carries the types its folder's columns.json declares: str for text, int for
    integer (spp, trial, seed, width, height, counts), float for number; a summary row str for its text
    columns, int for point_spp and trials, float for the rest. to_pandas() gives either as a DataFrame."""

    folder: str
    runs: list[dict[str, Any]]
    summary: list[dict[str, Any]]
    manifest: dict[str, Any]
    complete: bool
    check_report: str

    def __init__(self, folder: _Path, complete: Optional[bool] = None) -> None:
        results = _analysis("results")  # the reader pathlab check and plot use
        self.folder = _os.fspath(folder)
        text = results.text_columns(self.folder)
        integers = results.integer_columns(self.folder)
        self.runs = results.read_table(_os.path.join(self.folder, "runs.csv"), text, integers)
        summary = _os.path.join(self.folder, "summary.csv")
        self.summary = results.read_table(summary, text, _SUMMARY_INTEGERS) if _os.path.isfile(summary) else []
        self.manifest = results.load_json(_os.path.join(self.folder, "manifest.json"))
        self.complete = self.manifest.get("complete", False) if complete is None else complete

    def check(self, include_post_hoc: bool = False) -> list[Verdict]:
        """The check's verdicts, as `pathlab check DIR` computes them (its report goes to a string, not stdout)."""
        import contextlib
        import io
        _check = _analysis("check")
        buf = io.StringIO()
        try:
            with contextlib.redirect_stdout(buf):
                status, tests, summary = _check.report(self.folder, include_post_hoc)
        except _check.TooFewPoints as e:
            raise ConfigError(f"pathlab check: {self.folder}: {e}") from None
        self.check_report = buf.getvalue()
        return [Verdict(t) for t in tests]

    def to_pandas(self, table: str = "runs") -> Any:
        """runs (or table="summary") as a pandas DataFrame, columns in the file's order; ConfigError when pandas
        cannot be imported (it is not a dependency: .runs and .summary are plain lists of dicts)."""
        if table not in ("runs", "summary"):
            raise ConfigError(f"pathlab.Results.to_pandas: table: expected \"runs\" or \"summary\", got {table!r}")
        import importlib
        try:
            pandas = importlib.import_module("pandas")
        except ImportError:
            raise ConfigError("pathlab.Results.to_pandas: pandas cannot be imported (python3-pandas, or pip install"
                              " pandas); .runs and .summary are lists of dicts") from None
        rows = getattr(self, table)
        return pandas.DataFrame(rows, columns=list(rows[0]) if rows else None)

    def __repr__(self) -> str:
        return f"<pathlab.Results {self.folder}: {len(self.runs)} runs{'' if self.complete else ', incomplete'}>"


def run_experiment(config: Union[_Path, Mapping[str, Any]], out: Optional[_Path] = None, *,
                   cache: Optional[_Path] = None, fresh: bool = False, threads: Optional[_Int] = None,
                   progress: bool = True) -> Results:
    """Runs an experiment (a config file's path, or a dict in that file's format whose relative scene paths are
    relative to the current folder; its name defaults to out's folder name) into `out` (default
    results/<name>) and returns its Results. Finished runs
    are reused unless fresh; Ctrl-C abandons the run in progress (nothing of it is written) and keeps the
    finished ones."""
    doc: Any = _native(config)
    if isinstance(doc, dict):
        config_file = _os.path.join(_os.getcwd(), "<dict>.json")
        if "name" not in doc:  # a file's name defaults to its stem; a dict's to the output folder's name
            doc = {**doc, "name": _os.path.basename(_os.path.normpath(_os.fspath(out))) if out else "python"}
    else:
        doc, config_file = _os.fspath(doc), ""
    r = _pathlab.run_experiment(doc, config_file, _os.fspath(out) if out else "",
                                _os.fspath(cache) if cache else "", fresh, _native(threads), progress)
    return Results(r["out"], r["complete"])
