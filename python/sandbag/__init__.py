"""sandbag from Python: the DEM of granular impact of Ji, Fan & Liang (2016).

The same engine as the ``sandbag`` command line, called in-process: a run from Python writes
the same run folder, to the bit, as ``sandbag run`` with the same scenario. Functions return
objects that read those folders; units are SI and are part of every column's name, as in the
CSV files (``bottom_force_N``, ``time_s``, ``projectile_z_m``).

    >>> import sandbag
    >>> r = sandbag.run(set={"bed.thickness": 0.0})       # the bare plate
    >>> r.peak_bottom_force_N                             # N
    >>> t, f = r.timeseries["time_s"], r.timeseries["bottom_force_N"]

A run releases the GIL while it computes; Ctrl-C stops it as on the command line (its
checkpoint is written, then ``KeyboardInterrupt`` is raised; ``sandbag.resume(path)``
continues it). A bad key or value raises ``ValueError`` naming the key and what is valid.
"""

from __future__ import annotations

import csv
import json
import os
import pathlib
import re
import sys
from typing import Any, Callable, Dict, List, Mapping, Optional, Union

import numpy as np

from . import _sandbag
from ._sandbag import DivergedError

__version__ = _sandbag.__version__

__all__ = [
    "DivergedError",
    "Run",
    "Study",
    "run",
    "resume",
    "load_run",
    "study",
    "load_study",
    "collect",
    "show",
    "derived",
    "calibrate",
    "keys",
    "cache_dir",
]

PathLike = Union[str, "os.PathLike[str]"]
Progress = Union[None, bool, Callable[[str, Dict[str, Any]], None]]

_INT = re.compile(r"^[+-]?\d+$")


def _column(values: List[str]) -> np.ndarray:
    """A CSV column as the array it holds: int64 for whole numbers, float64 for numbers
    (an empty cell is NaN), bool for true/false, else an array of str."""
    if values and all(_INT.match(v) for v in values):
        ints = [int(v) for v in values]
        if all(-(2**63) <= i < 2**63 for i in ints):
            return np.array(ints, dtype=np.int64)
        return np.array(ints, dtype=object)
    try:
        return np.array([float(v) if v != "" else np.nan for v in values], dtype=np.float64)
    except ValueError:
        pass
    if values and all(v in ("true", "false") for v in values):
        return np.array([v == "true" for v in values], dtype=bool)
    return np.array(values, dtype=object)


def _read_csv(path: pathlib.Path) -> Dict[str, np.ndarray]:
    """A CSV file with a header row as {column name: array}."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    return {
        name: _column([r[j] if j < len(r) else "" for r in body])
        for j, name in enumerate(header)
    }


def _pandas(columns: Mapping[str, np.ndarray]):
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_pandas() needs pandas: pip install pandas") from e
    return pandas.DataFrame(dict(columns))


class Run:
    """A run folder: what ``sandbag run`` or :func:`run` wrote.

    Attributes:
        path: the folder.
        timeseries: {column: array}, one entry per column of ``timeseries.csv``: ``time_s``
            (s since release), ``bottom_force_N`` (vertical force on the bottom plate, N),
            ``projectile_force_N`` (N), ``projectile_z_m`` (projectile centre height above
            the plate, m), ``projectile_vz_m_s`` (m/s), ``kinetic_energy_J`` (J),
            ``container_force_N`` (plate plus cylinder wall, N); with ``output.energy_budget``
            the budget's columns too (``damping_J``, ``friction_J``, ``residual_J``, ...:
            docs/usage.md); then the projectile's lowest point ``projectile_bottom_m`` (m),
            its orientation ``projectile_qw`` ... ``projectile_qz`` (a quaternion from its own
            frame to the world's) and spin ``projectile_wx_rad_s`` ... (rad/s).
        summary: ``summary.json`` as a dict (peak force in N, times in s, lengths in m, the
            bed's statistics, the stage times).
        scenario: the run's resolved scenario (``scenario.toml``) as a dict of sections.
    """

    def __init__(self, path: PathLike):
        self.path = pathlib.Path(path)
        if not (self.path / "summary.json").is_file():
            raise FileNotFoundError(f"{self.path}: not a finished run folder (no summary.json)")
        self.summary: Dict[str, Any] = _read_json(self.path / "summary.json")
        self.timeseries: Dict[str, np.ndarray] = _read_csv(self.path / "timeseries.csv")
        self.scenario: Dict[str, Any] = json.loads(
            _sandbag.show(scenario=str(self.path / "scenario.toml"))
        )

    @property
    def peaks(self) -> List[Dict[str, Any]]:
        """The bottom-force peaks: ``label`` ("P_b": the stress wave with the projectile
        above the plate, "P_a": the projectile within one grain of the plate), ``force_n``
        (N), ``time_s`` (s), ``projectile_bottom_m`` (m above the plate)."""
        return list(self.summary.get("peaks", []))

    @property
    def peak_bottom_force_N(self) -> float:
        """The largest bottom-plate force (N)."""
        return float(self.summary["peak_bottom_force_N"])

    @property
    def snapshots(self) -> List[str]:
        """The labels of the run's contact snapshots (``output.snapshots``), by time."""
        d = self.path / "snapshots"
        metas = [_read_json(p) for p in d.glob("*.json")] if d.is_dir() else []
        return [m["label"] for m in sorted(metas, key=lambda m: m["time_s"])]

    def _snapshot_stem(self, name: str) -> pathlib.Path:
        stem = self.path / "snapshots" / re.sub(r"[=.]", "_", name)
        if not pathlib.Path(f"{stem}.json").is_file():
            raise KeyError(f"{self.path}: no snapshot {name!r} (there are {self.snapshots})")
        return stem

    def snapshot(self, name: str) -> Dict[str, Any]:
        """A snapshot (``peak``, ``P_b``, ``P_a`` or ``t=<seconds>``) as arrays: its
        ``snapshots/<label>.json`` (``time_s``, ``bottom_force_N``, ``projectile``, ...) and
        under ``contacts`` its every contact, ``{column: array}`` of
        ``snapshots/<label>_contacts.csv`` (``kind``, ``id_a``, ``id_b``, ``x_m`` ...,
        ``normal_force_N``, ...)."""
        stem = self._snapshot_stem(name)
        out = dict(_read_json(pathlib.Path(f"{stem}.json")))
        out["contacts"] = _read_csv(pathlib.Path(f"{stem}_contacts.csv"))
        return out

    def fields(self, name: str) -> Dict[str, np.ndarray]:
        """A snapshot's coarse-grained fields on the (r, z) plane as 2D arrays indexed
        [z, r]: ``r_m``, ``z_m``, ``density_kg_m3``, ``v_r_m_s``, ``v_z_m_s``, ``sigma_rr_Pa``,
        ``sigma_zz_Pa``, ``sigma_rz_Pa``, ``sigma_tt_Pa`` and the kinetic stress
        (``kinetic_zz_Pa``, ...): ``snapshots/<label>_fields.csv`` reshaped."""
        cols = _read_csv(pathlib.Path(f"{self._snapshot_stem(name)}_fields.csv"))
        nr = len(np.unique(cols["r_m"]))
        return {k: v.reshape(-1, nr) for k, v in cols.items()}

    @property
    def energy_budget(self) -> Optional[Dict[str, float]]:
        """Where the energy brought in went (``summary.json``'s ``energy_budget``: fractions
        of ``energy_in_J`` for ``damping``, ``friction``, ``rolling``, ``kinetic``, ``stored``,
        ``residual``, ...), or None for a run without ``output.energy_budget``."""
        e = self.summary.get("energy_budget")
        return dict(e) if e is not None else None

    @property
    def end_reason(self) -> str:
        return str(self.summary.get("end_reason", ""))

    def to_pandas(self):
        """The time series as a pandas DataFrame (needs pandas)."""
        return _pandas(self.timeseries)

    def __repr__(self) -> str:
        return (
            f"Run({str(self.path)!r}: peak {self.peak_bottom_force_N / 1e3:.3f} kN, "
            f"{len(self.timeseries.get('time_s', []))} samples, {self.end_reason})"
        )


class Study:
    """A study folder: what ``sandbag study`` or :func:`study` wrote.

    Attributes:
        path: the folder.
        table: ``study.csv``, one row per run (case, realisation, seed, the swept keys, the
            peaks P_b/P_a in N with their times in s, lambda, crater depth in m, ...).
        summary: ``summary.csv``, one row per case over its realisations: for each quantity
            ``<q>_n``, ``<q>_mean``, ``<q>_sd``, ``<q>_ci_low``/``<q>_ci_high`` (Student-t 95 %
            interval) and ``<q>_min``/``<q>_max``; None for a study without it.
        results: ``study.json`` as a dict (case means, the analysis, the comparison with the
            paper), None before the study is collected.
        report: the path of ``report.html``.
    """

    def __init__(self, path: PathLike):
        self.path = pathlib.Path(path)
        if not (self.path / "study.csv").is_file():
            raise FileNotFoundError(
                f"{self.path}: no study.csv (not a study folder, or not collected yet: "
                f"sandbag.collect({str(self.path)!r}))"
            )
        self.table: Dict[str, np.ndarray] = _read_csv(self.path / "study.csv")
        s = self.path / "summary.csv"
        self.summary: Optional[Dict[str, np.ndarray]] = _read_csv(s) if s.is_file() else None
        j = self.path / "study.json"
        self.results: Optional[Dict[str, Any]] = None
        if j.is_file():
            self.results = _read_json(j)
        self.report = self.path / "report.html"

    @property
    def runs(self) -> List[Run]:
        """Every finished run of the study, in case order."""
        cases = self.path / "cases"
        if not cases.is_dir():
            return []
        return [Run(d) for d in sorted(cases.iterdir()) if (d / "summary.json").is_file()]

    def to_pandas(self, which: str = "table"):
        """``study.csv`` (``which="table"``) or ``summary.csv`` (``"summary"``) as a
        DataFrame (needs pandas)."""
        if which == "table":
            return _pandas(self.table)
        if which == "summary":
            if self.summary is None:
                raise ValueError(f"{self.path}: no summary.csv")
            return _pandas(self.summary)
        raise ValueError(f"which = {which!r}: must be 'table' or 'summary'")

    def __repr__(self) -> str:
        n = len(next(iter(self.table.values()), []))
        return f"Study({str(self.path)!r}: {n} runs)"


def _events(progress: Progress, quiet: bool):
    """The callback the native module calls with (kind, info): kind "say" (a line for the
    user), "bed" (the bed's preparation: stage, time_s), "drop" (time_s, bottom_force_N,
    projectile_z_m, fraction of run.duration done) or "case" (a study's case finished)."""
    if callable(progress):
        return progress
    if progress:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            tqdm = None
        if tqdm is not None:
            # No total: a run may end long before run.duration (the rebound, rest), so a
            # share of it would promise an ETA the run does not keep. Elapsed time and what
            # the simulation is at, as the command line's bar.
            bar = tqdm(total=None, bar_format="{desc} [{elapsed}]", leave=False)

            def on_event(kind: str, info: Dict[str, Any]) -> None:
                if kind == "say":
                    if not quiet:
                        bar.write(info["message"])
                elif kind == "bed":
                    bar.set_description(f"bed: {info.get('stage', '')} t = {info['time_s']:.4f} s")
                elif kind == "drop":
                    bar.set_description(
                        f"drop: t = {info['time_s'] * 1e3:.2f} ms, bottom force "
                        f"{info['bottom_force_N'] / 1e3:.3f} kN"
                    )
                elif kind == "case":
                    bar.write(
                        f"{info['id']} [{info['label']}]: peak "
                        f"{info['peak_bottom_force_N'] / 1e3:.3f} kN ({info['wall_s']:.1f} s)"
                    )

            return on_event
    if quiet:
        return lambda kind, info: None

    def lines(kind: str, info: Dict[str, Any]) -> None:
        if kind == "say":
            print(info["message"], file=sys.stderr)
        elif kind == "case":
            print(
                f"{info['id']} [{info['label']}]: peak "
                f"{info['peak_bottom_force_N'] / 1e3:.3f} kN ({info['wall_s']:.1f} s)",
                file=sys.stderr,
            )

    return lines


def _raise_if_diverged(path: str, diverged: Optional[str]) -> None:
    if diverged is not None:
        raise DivergedError(f"the run diverged: {diverged}; what it did is in {path}")


def _path(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


def _count(name: str, value: Any, lo: int, hi: int) -> Optional[int]:
    """``value`` as a whole number in [lo, hi], or None; else a ValueError naming the
    argument (not Python's OverflowError or TypeError from deep inside)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} = {value!r}: expected a whole number from {lo} to {hi}")
    if not lo <= int(value) <= hi:
        raise ValueError(f"{name} = {value}: must be {lo} to {hi}")
    return int(value)


# As the command line's bounds (`sandbag::setup::scenario::MAX_THREADS` and the study's).
_MAX_THREADS = 1024
_MAX_COUNT = 1_000_000


def _read_json(path: pathlib.Path) -> Any:
    """A JSON file of a folder sandbag wrote; damaged, a ValueError naming it."""
    try:
        with open(path) as f:
            return json.load(f)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: not readable JSON ({e}); the folder is damaged: "
                         "run it again") from None


def run(
    scenario: Optional[PathLike] = None,
    preset: Optional[str] = None,
    set: Optional[Mapping[str, Any]] = None,
    out: Optional[PathLike] = None,
    threads: Optional[int] = None,
    realisations: Optional[int] = None,
    *,
    force: bool = False,
    no_cache: bool = False,
    progress: Progress = None,
    quiet: bool = False,
) -> Union[Run, Study]:
    """Run one impact: prepare (or reuse from the bed cache) the bed, drop the projectile,
    write the run folder, as ``sandbag run`` does.

    Args:
        scenario: a scenario file (TOML); its keys override the preset's.
        preset: ``"paper"`` (§3-5, the default) or ``"paper-validation"`` (§2.2).
        set: overrides, {dotted key: value}, e.g. ``{"bed.thickness": 0.02}`` (m). Every key
            is listed by :func:`keys`; values are SI.
        out: the run folder (default: a fresh ``runs/<preset>-NNN``); a non-empty one only
            with ``force=True``.
        threads: worker threads (default: all cores); results do not depend on it.
        realisations: run the scenario on this many bed realisations (seeds derived from
            ``run.seed``) as a study of one case in ``out``; returns a :class:`Study`.
        no_cache: prepare the bed afresh instead of using the bed cache (:func:`cache_dir`).
        progress: ``True`` for a tqdm bar (when tqdm is installed), or a callable
            ``f(kind, info)`` (see the module's docs), or None for lines on stderr.
        quiet: no lines on stderr.

    Returns:
        a :class:`Run` (a :class:`Study` with ``realisations`` > 1).

    Raises:
        ValueError: a bad key or value (the message names it and what is valid).
        KeyboardInterrupt: Ctrl-C; the checkpoint is written (:func:`resume` continues).
        DivergedError: the simulation blew up; the folder holds what it did up to there.
    """
    threads = _count("threads", threads, 1, _MAX_THREADS)
    n = _count("realisations", realisations, 1, _MAX_COUNT) or 1
    path, diverged = _sandbag.run(
        scenario=_path(scenario),
        preset=preset,
        set=dict(set) if set is not None else None,
        out=_path(out),
        force=force,
        no_cache=no_cache,
        threads=threads,
        realisations=n,
        on_event=_events(progress, quiet),
    )
    _raise_if_diverged(path, diverged)
    return Study(path) if n > 1 else Run(path)


def resume(path: PathLike, threads: Optional[int] = None, *, progress: Progress = None,
           quiet: bool = False) -> Run:
    """Continue an interrupted run from its folder's checkpoint; the result is bit-identical
    to an uninterrupted run. Raises as :func:`run`."""
    threads = _count("threads", threads, 1, _MAX_THREADS)
    p, diverged = _sandbag.resume(os.fspath(path), threads=threads,
                                  on_event=_events(progress, quiet))
    _raise_if_diverged(p, diverged)
    return Run(p)


def load_run(path: PathLike) -> Run:
    """A run folder written earlier (by Python or the command line)."""
    return Run(path)


def study(
    spec_or_name: Union[str, PathLike, Mapping[str, Any]],
    out: Optional[PathLike] = None,
    realisations: Union[int, str, None] = None,
    jobs: Optional[int] = None,
    threads: Optional[int] = None,
    *,
    case: Union[int, str, None] = None,
    no_cache: bool = False,
    progress: Progress = None,
    quiet: bool = False,
) -> Optional[Study]:
    """Run a study, as ``sandbag study`` does: its cases (resumed where a folder holds some),
    then ``study.csv``, ``summary.csv``, ``study.json``, the figures and ``report.html``.

    Args:
        spec_or_name: a built-in study (``"thickness"``, ``"friction"``, ``"packing"``,
            ``"chains"``, ``"sensitivity"``), a study file (TOML), or the study file's
            contents as a dict (``{"name": ..., "base": "paper", "sweep": {...}}``).
        out: the study folder (default ``studies/<name>``).
        realisations: bed realisations of every case (instead of the study's own), or
            ``"auto"``: more for the cases an undecided comparison reads, round by round, up
            to the study's ``max_realisations`` (as ``sandbag study --realisations auto``).
        jobs: cases run at once, the threads shared among them (default: one per thread).
        threads: worker threads (default: all cores).
        case: run only this run (one task of a Slurm array): its index, or its folder's
            name (``"case-002-r1"``: point 2, realisation 1); returns None.

    Returns:
        the :class:`Study`, or None when only ``case`` was run.
    """
    if realisations != "auto":
        realisations = _count("realisations", realisations, 1, _MAX_COUNT)
    kw = dict(out=_path(out), realisations=realisations,
              jobs=_count("jobs", jobs, 1, _MAX_THREADS),
              case=case if isinstance(case, str) or case is None
              else str(_count("case", case, 0, _MAX_COUNT)),
              no_cache=no_cache, threads=_count("threads", threads, 1, _MAX_THREADS),
              on_event=_events(progress, quiet))
    if isinstance(spec_or_name, Mapping):
        path = _sandbag.study(spec_json=json.dumps(dict(spec_or_name)), **kw)
    else:
        path = _sandbag.study(os.fspath(spec_or_name), **kw)
    return None if case is not None else Study(path)


def load_study(path: PathLike) -> Study:
    """A study folder written earlier (collected: it holds ``study.csv``)."""
    return Study(path)


def collect(path: PathLike) -> Study:
    """Merge a study folder's finished cases (say, from a Slurm array) into ``study.csv``,
    ``summary.csv`` and the report, as ``sandbag study collect`` does. Warns of cases that
    have not finished."""
    _, missing = _sandbag.collect(os.fspath(path))
    if missing:
        import warnings

        warnings.warn(f"{path}: {len(missing)} cases have not finished: {missing}", stacklevel=2)
    return Study(path)


def show(scenario: Optional[PathLike] = None, preset: Optional[str] = None,
         set: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
    """The fully resolved scenario as a dict of sections (``{"bed": {"thickness": 0.02,
    ...}, ...}``): the preset, the scenario file over it, then ``set``. Raises ValueError as
    :func:`run`."""
    return json.loads(_sandbag.show(scenario=_path(scenario), preset=preset,
                                    set=dict(set) if set is not None else None))


def derived(scenario: Optional[PathLike] = None, preset: Optional[str] = None,
            set: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
    """What the scenario derives, by name in SI units (``sandbag show``'s second part):
    ``dt_s``, ``t_max_s``, ``grains_estimate``, ``impact_speed_m_s``, ``contacts`` (by kind,
    ``grain-grain``, ``grain-plate``, ``grain-cylinder``, ``projectile-grain``,
    ``projectile-plate``: ``E_star_Pa``, ``stiffness``, ``friction``, ``damping``),
    ``projectile`` (``young_Pa``, ``poisson``, ``density_kg_m3``) and ``cost`` (estimates)."""
    return json.loads(_sandbag.derived(scenario=_path(scenario), preset=preset,
                                       set=dict(set) if set is not None else None))


def calibrate(restitution: float = 0.8, diameter: float = 4.5e-3, speed: float = 0.5,
              alpha: float = 0.2) -> Dict[str, float]:
    """The damping A (paper eq. 1) giving a pair of grains of ``diameter`` (m) colliding at
    ``speed`` (m/s) the ``restitution``, with the time step of eq. (6) at fraction ``alpha``.

    Returns {``damping_a_s`` (s, paper's convention), ``damping_brilliantov_s`` (A/1.5, s),
    ``dt_s`` (s), ``restitution_simulated``, ``restitution_pade`` (closed form),
    ``contact_time_s`` (s), ``peak_force_n`` (N)}.
    """
    return json.loads(_sandbag.calibrate(float(restitution), float(diameter), float(speed),
                                         float(alpha)))


def keys() -> List[str]:
    """Every scenario key (dotted), for ``set``."""
    return list(_sandbag.keys())


def cache_dir() -> pathlib.Path:
    """The bed cache's folder: ``$SANDBAG_CACHE``, else ``$XDG_CACHE_HOME/sandbag``, else
    ``~/.cache/sandbag``."""
    return pathlib.Path(_sandbag.cache_dir())
