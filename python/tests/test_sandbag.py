"""The Python package as a researcher uses it: runs, studies, errors, Ctrl-C, and the same
bits as the command line."""

import json
import os
import re
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import sandbag
from conftest import from_bed

# The paper's bare-plate peak (§3.1, Fig. 4): 13.46 kN.
PAPER_BARE_PLATE_N = 13.46e3


def test_the_bare_plate_peaks_at_the_papers_value_with_the_same_bits_as_the_command_line(
    tmp_path, cli
):
    r = sandbag.run(set={"bed.thickness": 0.0}, out=tmp_path / "py", quiet=True)
    assert abs(r.peak_bottom_force_N - PAPER_BARE_PLATE_N) / PAPER_BARE_PLATE_N < 0.01
    assert r.peaks[0]["label"] == "P_a"
    ts = r.timeseries
    assert ts["time_s"].dtype == np.float64 and len(ts["time_s"]) > 10
    # The peak in the summary is the largest force of the time series.
    assert ts["bottom_force_N"].max() == pytest.approx(r.peak_bottom_force_N, rel=1e-6)
    subprocess.run(
        [cli, "run", "--quiet", "--set", "bed.thickness=0", "--out", tmp_path / "cli"],
        check=True,
        capture_output=True,
    )
    assert (tmp_path / "py" / "timeseries.csv").read_bytes() == (
        tmp_path / "cli" / "timeseries.csv"
    ).read_bytes()
    assert (tmp_path / "py" / "scenario.toml").read_bytes() == (
        tmp_path / "cli" / "scenario.toml"
    ).read_bytes()


def test_a_bed_run_gives_the_same_bits_on_one_and_two_threads_and_from_the_cli(
    tmp_path, thin, cli
):
    a = sandbag.run(set=from_bed(thin), out=tmp_path / "t1", threads=1, quiet=True)
    b = sandbag.run(set=from_bed(thin), out=tmp_path / "t2", threads=2, quiet=True)
    subprocess.run(
        [cli, "--threads", "2", "run", "--quiet", "--set", f'bed.from="{thin}"',
         "--out", tmp_path / "cli"],
        check=True,
        capture_output=True,
    )
    one = (a.path / "timeseries.csv").read_bytes()
    assert one == (b.path / "timeseries.csv").read_bytes()
    assert one == (tmp_path / "cli" / "timeseries.csv").read_bytes()
    assert a.summary["particles"] == 578
    # The grains cushion: the peak is below the bare plate's.
    assert a.peak_bottom_force_N < 0.8 * PAPER_BARE_PLATE_N


def test_the_energy_budget_reads_back_and_closes(tmp_path, thin):
    r = sandbag.run(
        set={**from_bed(thin), "output.energy_budget": True}, out=tmp_path / "e", quiet=True
    )
    e = r.energy_budget
    assert e is not None and 4.0 < e["energy_in_J"] < 5.0
    shares = e["damping"] + e["friction"] + e["rolling"] + e["kinetic"] + e["stored"]
    assert shares == pytest.approx(1.0 + e["stiffening"] + e["residual"], abs=1e-9)
    ts = r.timeseries
    assert np.abs(ts["residual_J"]).max() < 0.03 * e["energy_in_J"]
    assert ts["damping_J"][-1] == pytest.approx(e["damping"] * e["energy_in_J"], rel=1e-6)
    plain = sandbag.run(set=from_bed(thin), out=tmp_path / "p", quiet=True)
    assert plain.energy_budget is None and "damping_J" not in plain.timeseries
    # The budget reads the dynamics and changes none of it.
    assert np.array_equal(plain.timeseries["bottom_force_N"], ts["bottom_force_N"])


def test_a_snapshot_and_its_fields_come_as_arrays(tmp_path, thin):
    r = sandbag.run(
        set={**from_bed(thin), "output.snapshots": ["peak"]}, out=tmp_path / "s", quiet=True
    )
    assert r.snapshots == ["peak"]
    snap = r.snapshot("peak")
    c = snap["contacts"]
    assert len(c["normal_force_N"]) == snap["contacts"]["normal_force_N"].size > 0
    assert (c["normal_force_N"] >= 0).all()
    f = r.fields("peak")
    assert f["density_kg_m3"].ndim == 2 and f["density_kg_m3"].shape == f["r_m"].shape
    assert (f["density_kg_m3"] >= 0).all() and f["density_kg_m3"].max() > 500
    # Rows share a height, columns a radius.
    assert np.all(f["z_m"][:, 0:1] == f["z_m"]) and np.all(f["r_m"][0:1, :] == f["r_m"])
    with pytest.raises(KeyError, match="P_a"):
        r.fields("P_a")


def test_load_run_reads_a_folder_back_and_to_pandas(tmp_path, thin):
    r = sandbag.run(set=from_bed(thin), out=tmp_path / "r", quiet=True)
    again = sandbag.load_run(r.path)
    assert again.summary == r.summary
    for k, v in r.timeseries.items():
        np.testing.assert_array_equal(v, again.timeseries[k])
    assert again.scenario["bed"]["from"] == str(thin)
    assert "Run(" in repr(again) and "kN" in repr(again)
    pandas = pytest.importorskip("pandas")
    df = again.to_pandas()
    assert isinstance(df, pandas.DataFrame)
    assert list(df.columns) == list(r.timeseries)
    assert len(df) == len(r.timeseries["time_s"])


@pytest.mark.parametrize(
    "bad, needles",
    [
        ({"bed.thickness": -1}, ["bed.thickness", ">= 0"]),
        ({"bed.nonsense": 1}, ["bed.nonsense"]),
        ({"projectile.speed": "fast"}, ["projectile.speed"]),
        ({"run.duration": 1e9}, ["run.duration"]),
        ({"bed.thickness": object()}, ["bed.thickness", "not a bool, number"]),
    ],
)
def test_a_bad_key_or_value_raises_value_error_naming_it(tmp_path, bad, needles):
    with pytest.raises(ValueError) as e:
        sandbag.run(set=bad, out=tmp_path / "x", quiet=True)
    for n in needles:
        assert n in str(e.value), str(e.value)
    assert not (tmp_path / "x").exists(), "a refused run leaves no folder"
    with pytest.raises(ValueError):
        sandbag.show(set=bad)


def test_bad_arguments_raise_value_error_and_nothing_written_is_lost(tmp_path, thin):
    with pytest.raises(ValueError, match="threads = 0"):
        sandbag.run(set=from_bed(thin), out=tmp_path / "a", threads=0, quiet=True)
    with pytest.raises(ValueError, match="realisations = 0"):
        sandbag.run(set=from_bed(thin), out=tmp_path / "a", realisations=0, quiet=True)
    with pytest.raises(ValueError, match="restitution"):
        sandbag.calibrate(restitution=1.5)
    with pytest.raises(ValueError, match="unknown preset|preset"):
        sandbag.show(preset="nope")
    keep = tmp_path / "keep"
    keep.mkdir()
    (keep / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="not empty"):
        sandbag.run(set=from_bed(thin), out=keep, quiet=True)
    assert (keep / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in keep.iterdir()) == ["notes.txt"]
    with pytest.raises(FileNotFoundError):
        sandbag.load_run(tmp_path / "nowhere")
    # Numbers beyond what the argument or key holds: a ValueError naming it, not Python's
    # OverflowError from deep inside.
    for kw, needle in [
        (dict(threads=2**70), "threads = "),
        (dict(threads=-1), "threads = -1"),
        (dict(realisations=1.5), "realisations = 1.5"),
        (dict(set={"run.seed": 2**70}), "run.seed = "),
    ]:
        with pytest.raises(ValueError, match=needle):
            sandbag.run(out=tmp_path / "big", quiet=True, **{"set": from_bed(thin), **kw})
    assert not (tmp_path / "big").exists()
    # A damaged summary.json: a ValueError naming the file.
    bad = tmp_path / "damaged"
    bad.mkdir()
    (bad / "summary.json").write_text('{"peak_bottom_force_N": ')
    with pytest.raises(ValueError, match="summary.json: not readable JSON"):
        sandbag.load_run(bad)


def test_show_derived_keys_and_calibrate():
    s = sandbag.show(set={"bed.thickness": 0.03})
    assert s["bed"]["thickness"] == 0.03
    assert s["projectile"]["mass"] == 0.3  # the paper's 0.3 kg
    assert "bed.thickness" in sandbag.keys()
    d = sandbag.derived(set={"bed.thickness": 0.03})
    assert d["dt_s"] == pytest.approx(0.2 * d["t_max_s"])
    assert d["grains_estimate"] > 1000 and d["impact_speed_m_s"] > 5.0
    assert d["contacts"]["grain-grain"]["friction"] == 0.5
    assert "damping A" in d["contacts"]["grain-grain"]["damping"]
    c = sandbag.calibrate()
    # The calibration hits its target restitution; the closed form agrees to < 0.5 %.
    assert c["restitution_simulated"] == pytest.approx(0.8, abs=1e-6)
    assert c["restitution_pade"] == pytest.approx(0.8, rel=5e-3)
    assert c["damping_a_s"] > 0 and c["dt_s"] > 0
    assert str(sandbag.cache_dir()).endswith("cache")


def test_progress_reaches_the_callback(tmp_path, thin):
    seen = {}

    def on_event(kind, info):
        seen.setdefault(kind, []).append(info)

    sandbag.run(set=from_bed(thin), out=tmp_path / "p", progress=on_event)
    assert any("grains" in i["message"] for i in seen["say"])
    fr = [i["fraction"] for i in seen.get("drop", [])]
    assert fr and all(0 <= f <= 1 for f in fr)


def test_an_exception_in_the_callback_stops_the_run_and_is_raised(tmp_path, deep):
    def on_event(kind, info):
        if kind == "drop":
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        sandbag.run(set=from_bed(deep), out=tmp_path / "s", progress=on_event, threads=1)
    # Stopped as by Ctrl-C: the checkpoint is there to resume from.
    assert (tmp_path / "s" / "checkpoint.bin").is_file()


def test_a_blown_up_run_raises_diverged_error_and_keeps_its_series(tmp_path, thin):
    with pytest.raises(sandbag.DivergedError, match="diverged"):
        sandbag.run(
            set={**from_bed(thin), "run.alpha": 3, "run.allow_unstable_dt": True,
                 "output.sample_interval": 1e-4},
            out=tmp_path / "d",
            quiet=True,
        )
    r = sandbag.load_run(tmp_path / "d")
    assert r.end_reason.startswith("diverged")
    assert len(r.timeseries["time_s"]) >= 1


CHILD = textwrap.dedent(
    """
    import signal, sys, sandbag
    # Ctrl-C as KeyboardInterrupt even where the child was started with SIGINT ignored (a job
    # started in the background by a non-interactive shell): Python then installs no handler.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    def on_event(kind, info):
        if kind == "drop":
            print("DROP", flush=True)
        elif kind == "say":
            print(info["message"], file=sys.stderr, flush=True)
    try:
        sandbag.run(set={"bed.from": sys.argv[1]}, out=sys.argv[2], threads=1,
                    progress=on_event)
    except KeyboardInterrupt:
        print("KeyboardInterrupt", flush=True)
        sys.exit(130)
    print("FINISHED", flush=True)
    """
)


def test_ctrl_c_writes_the_checkpoint_raises_keyboard_interrupt_and_resume_gives_the_same_bits(
    tmp_path, deep
):
    whole = sandbag.run(set=from_bed(deep), out=tmp_path / "whole", quiet=True)
    cut = tmp_path / "cut"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    p = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(deep), str(cut)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert p.stdout.readline().strip() == "DROP"
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, f"{out}\n{err}"
    assert "KeyboardInterrupt" in out
    assert "interrupted" in err and "resume" in err, err
    assert (cut / "checkpoint.bin").is_file()
    partial = (cut / "timeseries.csv").read_text().count("\n")
    assert 1 < partial < (whole.path / "timeseries.csv").read_text().count("\n")
    r = sandbag.resume(cut, quiet=True)
    assert (r.path / "timeseries.csv").read_bytes() == (
        whole.path / "timeseries.csv"
    ).read_bytes()
    assert not (cut / "checkpoint.bin").exists()


def test_realisations_give_a_study_whose_summary_is_the_mean_of_its_runs(tmp_path, thin):
    s = sandbag.run(set=from_bed(thin), out=tmp_path / "real", realisations=2, quiet=True)
    assert isinstance(s, sandbag.Study)
    assert list(s.table["realisation"]) == [0, 1]
    assert s.summary is not None
    peaks = s.table["max_peak_N"]
    assert s.summary["max_peak_N_n"][0] == 2
    # The table holds 7 significant digits; the summary's mean is of the full values.
    assert s.summary["max_peak_N_mean"][0] == pytest.approx(peaks.mean(), rel=1e-6)
    assert len(s.runs) == 2 and s.report.is_file()


def test_a_study_from_a_dict_runs_collects_and_loads(tmp_path, thin):
    spec = {
        "name": "speeds",
        "base": "paper",
        "realisations": 1,
        "set": {"bed.from": str(thin)},
        "sweep": {"projectile.speed": [3.0, 5.0]},
    }
    cases = []
    st = sandbag.study(spec, out=tmp_path / "st", progress=lambda k, i: cases.append(i)
                       if k == "case" else None)
    assert len(cases) == 2
    assert list(st.table["projectile.speed"]) == [3.0, 5.0]
    p = st.table["max_peak_N"]
    assert p[1] > p[0], "a faster projectile hits harder"
    assert st.results is not None and st.report.is_file()
    again = sandbag.collect(tmp_path / "st")
    np.testing.assert_array_equal(again.table["max_peak_N"], p)
    assert json.loads((tmp_path / "st" / "study.json").read_text())
    with pytest.raises(ValueError, match="sweep|key"):
        sandbag.study({"name": "bad", "base": "paper", "sweep": {"bed.nonsense": [1]}},
                      out=tmp_path / "bad")
    with pytest.raises(ValueError, match="not a built-in study"):
        sandbag.study("no-such-study", out=tmp_path / "none")


def test_a_study_with_realisations_gives_the_command_lines_bytes(tmp_path, thin, cli):
    # The same request through Python and through the command line (`sandbag::app`): the
    # study's tables, every run's series and the report's figures' data are the same bytes.
    text = textwrap.dedent(f"""\
        name = "speeds"
        base = "paper"
        realisations = 2
        [set]
        "bed.from" = "{thin}"
        [sweep]
        "projectile.speed" = [3.0, 5.0]
        """)
    (tmp_path / "speeds.toml").write_text(text)
    sandbag.study(tmp_path / "speeds.toml", out=tmp_path / "py", quiet=True)
    subprocess.run([cli, "study", tmp_path / "speeds.toml", "--quiet", "--out", tmp_path / "cli"],
                   check=True, capture_output=True)
    files = ["study.csv", "summary.csv", "study.toml"]
    files += [str(p.relative_to(tmp_path / "cli"))
              for p in sorted((tmp_path / "cli" / "cases").glob("*/timeseries.csv"))]
    assert len(files) == 3 + 4
    for f in files:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    # The report, but for the wall times it states.
    strip = lambda p: re.sub(r"[0-9.]+ s\b", "", (p / "report.html").read_text())
    assert strip(tmp_path / "py") == strip(tmp_path / "cli")


def test_a_study_takes_realisations_auto_as_the_command_line_does(tmp_path, thin):
    spec = {
        "name": "auto",
        "base": "paper",
        "max_realisations": 3,
        "set": {"bed.from": str(thin)},
        "sweep": {"projectile.speed": [3.0, 5.0]},
    }
    st = sandbag.study(spec, out=tmp_path / "auto", realisations="auto", quiet=True)
    # No comparison with the paper reads a speed sweep: the first round (3) stands.
    assert sorted(st.table["realisation"]) == [0, 0, 1, 1, 2, 2]
    for bad in ["some", 0, 1.5]:
        with pytest.raises(ValueError, match="realisations = "):
            sandbag.study(spec, out=tmp_path / "bad", realisations=bad, quiet=True)
    assert not (tmp_path / "bad").exists()


def test_a_progress_bar_when_tqdm_is_installed(tmp_path, thin, capsys):
    pytest.importorskip("tqdm")
    r = sandbag.run(set=from_bed(thin), out=tmp_path / "bar", progress=True)
    assert r.peak_bottom_force_N > 0
    assert "drop" in capsys.readouterr().err


def test_hostile_inputs_are_refused_through_python_as_on_the_command_line(tmp_path, thin):
    """Issue 57's classes through the package: a pipe as an input, an absurd preparation, a
    projectile through the plate, --force into a folder that never held a run."""
    fifo = tmp_path / "pipe.data"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="regular files only"):
        sandbag.run(set={"bed.from": str(fifo)}, out=tmp_path / "a", quiet=True)
    with pytest.raises((ValueError, OSError), match="regular files only"):
        sandbag.show(scenario=fifo)
    with pytest.raises(ValueError, match="bed.generation_fraction = 1e-9"):
        sandbag.run(set={"bed.thickness": 0.01, "bed.generation_fraction": 1e-9},
                    out=tmp_path / "b", quiet=True)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    with pytest.raises(sandbag.DivergedError, match="overlapped the plate"):
        sandbag.run(set={"bed.thickness": 0, "projectile.speed": 1000,
                         "run.allow_unstable_dt": True},
                    out=tmp_path / "fast", quiet=True)
    with pytest.raises(ValueError, match="projectile.speed = 1000"):
        sandbag.run(set={"bed.thickness": 0, "projectile.speed": 1000},
                    out=tmp_path / "refused", quiet=True)
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="never held a run"):
        sandbag.run(set=from_bed(thin), out=theirs, force=True, quiet=True)
    assert sorted(p.name for p in theirs.iterdir()) == ["notes.txt"]
