"""Tests of the hydrogas Python package against the command line and itself.

Run from the repository root:  python3 -m pytest python/tests -q
"""

from __future__ import annotations

import json
import math
import os
import pickle
import re
import subprocess
import sys
import threading
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest

import hydrogas

from conftest import (
    PAPER,
    ROOT,
    STUDIES,
    arrow_batch_rows,
    assert_identical,
    assert_same_schema,
    read_arrow,
    run_cli,
    table_batch_rows,
)

CSKY = "control.csky_ns_per_m"
LAW = "control.law"
ID_COLUMNS = {"run_id", "design_id", "terrain_id"}


def paper_text() -> str:
    return PAPER.read_text()


def points_study_text() -> str:
    """The paper sweep without its Csky axis and at 10 and 20 km/h only."""
    text = paper_text()
    text, n = re.subn(r'^"control\.csky_ns_per_m" = \{[^}]*\}\n', "", text, flags=re.M)
    assert n == 1
    text, n = re.subn(r"^speed_kmh = \[[^\]]*\]$", "speed_kmh = [10, 20]", text, flags=re.M)
    assert n == 1
    return text


CSKY_POINTS = [float(c) for c in range(0, 30001, 5000)]
LAW_POINTS = ["skyhook-on-off" if i % 2 == 0 else "passive" for i in range(len(CSKY_POINTS))]


def metric_columns(table: pa.Table) -> list[str]:
    """The per-run result columns (everything after `status`)."""
    names = table.column_names
    return names[names.index("status") :]


@pytest.fixture(scope="module")
def points_study(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("points") / "points_study.toml"
    path.write_text(points_study_text())
    return path


# --- 1. run equals the command line's Arrow file --------------------------------------------------


def test_run_equals_cli_arrow_file_byte_for_byte(paper_table, paper_cli_arrow):
    cli = read_arrow(paper_cli_arrow)
    assert paper_table.num_rows == 186 == cli.num_rows
    assert paper_table.schema.metadata, "the rows carry the study's metadata"
    assert_identical(paper_table, cli)
    # Record batches: the file's batch sizes are those of the returned table.
    assert table_batch_rows(paper_table) == arrow_batch_rows(paper_cli_arrow)
    assert paper_table["run_id"].to_pylist() == list(range(186))
    assert paper_table.schema.metadata[b"hydrogas.backend"] == b"cpu"


def test_run_on_a_gpu_equals_the_cli_gpu_file(tmp_path):
    """The GPU engine through the package: the rows the CLI's `--backend gpu` file holds.
    Skips without an adapter (lavapipe counts), unless HYDROGAS_REQUIRE_GPU=1."""
    study = STUDIES / "passive_vs_semiactive.toml"
    try:
        table = hydrogas.run(study, backend="gpu", progress=False)
    except hydrogas.RunError as e:
        if os.environ.get("HYDROGAS_REQUIRE_GPU") == "1":
            raise
        pytest.skip(f"no GPU adapter: {e}")
    out = tmp_path / "gpu.arrow"
    run_cli("run", study, "-o", out, "--backend", "gpu", "-q")
    cli = read_arrow(out)
    assert table.schema.metadata[b"hydrogas.backend"] == b"gpu"
    assert_identical(table, cli)


def test_run_with_small_batches_equals_cli(tmp_path, paper_table):
    out = tmp_path / "batches.arrow"
    run_cli("run", PAPER, "-o", out, "--backend", "cpu", "-q", "--batch-runs", 50)
    py = hydrogas.run(str(PAPER), backend="cpu", progress=False, batch_runs=50)
    assert_identical(py, read_arrow(out))
    assert table_batch_rows(py) == arrow_batch_rows(out)
    assert_identical(py, paper_table, check_batches=False)


def test_run_with_null_rows_equals_cli_byte_for_byte(tmp_path, points_study):
    """Designs without a static equilibrium give null metrics: the bytes agree there too."""
    points = pa.table({"suspension.precharge_pa": [5.0e5, 2.0e6, 3.0e7, 7.0e6]})
    parquet = tmp_path / "precharge.parquet"
    pq.write_table(points, parquet)
    out = tmp_path / "out.arrow"
    run_cli("run", points_study, "--points", parquet, "-o", out, "--backend", "cpu", "-q")
    cli = read_arrow(out)
    py = hydrogas.run(points_study, points=points, backend="cpu", progress=False)
    statuses = py["status"].to_pylist()
    assert "ok" in statuses and any(s != "ok" for s in statuses)
    assert py["accel_rms_mps2"].null_count > 0
    # The points are described by their content: the metadata too is the same.
    assert_identical(py, cli)


def test_batch_runs_and_threads_do_not_change_rows(paper_table):
    for kwargs in ({"batch_runs": 7}, {"threads": 1}, {"batch_runs": 50, "threads": 2}):
        t = hydrogas.run(str(PAPER), backend="cpu", progress=False, **kwargs)
        assert_identical(t, paper_table, check_batches=False)


def test_precision_f64_is_recorded(paper_table):
    t = hydrogas.run(str(PAPER), backend="cpu", precision="f64", progress=False)
    assert t.schema.metadata[b"hydrogas.precision"] == b"f64"
    assert t.num_rows == paper_table.num_rows
    assert t.select(["run_id", "design_id", CSKY, "speed_kmh"]).equals(
        paper_table.select(["run_id", "design_id", CSKY, "speed_kmh"])
    )
    # Same physics in another precision: close, not necessarily equal.
    np.testing.assert_allclose(
        t["accel_rms_mps2"].to_numpy(), paper_table["accel_rms_mps2"].to_numpy(), rtol=1e-3
    )


# --- 2. design points from pyarrow, polars and pandas, and as files for the CLI --------------------


def _points_tables():
    import pandas as pd
    import polars as pl

    data = {CSKY: CSKY_POINTS, LAW: LAW_POINTS}
    return {
        "pyarrow": pa.table(data),
        "polars": pl.DataFrame(data),
        "pandas": pd.DataFrame(data),
    }


@pytest.fixture(scope="module")
def points_result(points_study) -> pa.Table:
    return hydrogas.run(points_study, points=pa.table({CSKY: CSKY_POINTS, LAW: LAW_POINTS}),
                        backend="cpu", progress=False)


def test_points_from_pyarrow_polars_pandas_are_identical(points_study, points_result):
    tables = {
        name: hydrogas.run(points_study, points=p, backend="cpu", progress=False)
        for name, p in _points_tables().items()
    }
    reference = tables["pyarrow"]
    assert reference.num_rows == len(CSKY_POINTS) * 2
    described = reference.schema.metadata[b"hydrogas.points"].decode()
    assert described.startswith(f"{len(CSKY_POINTS)} rows of {CSKY}, {LAW}; SHA-256 "), described
    for name, t in tables.items():
        assert_identical(t, reference)  # metadata included
    assert_identical(points_result, reference)
    # The points become the design columns, one design per row of the points, in order.
    assert reference["design_id"].to_pylist() == [i // 2 for i in range(14)]
    assert reference[CSKY].to_pylist() == [c for c in CSKY_POINTS for _ in (10, 20)]
    assert reference[LAW].to_pylist() == [law for law in LAW_POINTS for _ in (10, 20)]
    assert reference["speed_kmh"].to_pylist() == [10.0, 20.0] * 7
    assert reference.schema.field(LAW).type == pa.string()


def test_points_table_equals_cli_points_csv_and_parquet(tmp_path, points_study, points_result):
    points = pa.table({CSKY: CSKY_POINTS, LAW: LAW_POINTS})
    files = {"csv": tmp_path / "points.csv", "parquet": tmp_path / "points.parquet"}
    pacsv.write_csv(points, files["csv"])
    pq.write_table(points, files["parquet"])
    for kind, path in files.items():
        out = tmp_path / f"out_{kind}.arrow"
        run_cli("run", points_study, "--points", path, "-o", out, "--backend", "cpu", "-q")
        cli = read_arrow(out)
        # The run log names the file; the rows (metadata included) are the table's.
        log = json.loads(Path(f"{out}.run.json").read_text())
        assert log["points"] == str(path)
        assert_identical(points_result, cli)
        assert table_batch_rows(points_result) == arrow_batch_rows(out)


def test_points_metrics_equal_paper_sweep_rows(points_result, paper_table):
    sky = points_result.filter(pc.equal(points_result[LAW], "skyhook-on-off"))
    assert sky.num_rows == 8  # csky 0, 10000, 20000, 30000 at 10 and 20 km/h
    metrics = [m for m in metric_columns(paper_table)]
    paper = {
        (r[CSKY], r["speed_kmh"]): r
        for r in paper_table.select([CSKY, "speed_kmh", "terrain_id", *metrics]).to_pylist()
    }
    for row in sky.select([CSKY, "speed_kmh", "terrain_id", *metrics]).to_pylist():
        ref = paper[(row[CSKY], row["speed_kmh"])]
        assert row == ref, (row[CSKY], row["speed_kmh"])
    # A passive damper has no sky-hook: its rows do not depend on Csky.
    passive = points_result.filter(pc.equal(points_result[LAW], "passive"))
    assert passive.num_rows == 6
    by_speed = {}
    for row in passive.select(["speed_kmh", *metrics]).to_pylist():
        by_speed.setdefault(row["speed_kmh"], []).append(row)
    for rows in by_speed.values():
        assert all(r == rows[0] for r in rows)


def test_check_with_points(points_study):
    plan = hydrogas.check(points_study, points=pa.table({CSKY: CSKY_POINTS, LAW: LAW_POINTS}))
    assert plan["designs"] == 7
    assert plan["runs"] == 14
    assert plan["speeds_kmh"] == [10.0, 20.0]


# --- 3. bad input -------------------------------------------------------------------------------


def test_exception_classes():
    assert issubclass(hydrogas.InputError, ValueError)
    assert issubclass(hydrogas.RunError, RuntimeError)
    assert hydrogas.InputError is hydrogas._native.InputError


def test_input_error_pickles():
    try:
        hydrogas.check({"study": {"name": "x"}, "vehicle": {"sprung_mass_kg": -1}})
    except hydrogas.InputError as e:
        again = pickle.loads(pickle.dumps(e))
        assert type(again) is hydrogas.InputError and str(again) == str(e)


def test_bad_dict_study_names_the_key():
    with pytest.raises(hydrogas.InputError, match=r"vehicle\.sprung_mass_kg") as e:
        hydrogas.run({"study": {"name": "x"}, "vehicle": {"sprung_mass_kg": -1}},
                     backend="cpu", progress=False)
    assert "<study dict>" in str(e.value)
    assert isinstance(e.value, ValueError)
    with pytest.raises(hydrogas.InputError, match=r"vehicle\.sprung_mass_kg"):
        hydrogas.check({"study": {"name": "x"}, "vehicle": {"sprung_mass_kg": -1}})


def test_bad_toml_text_study_names_the_key():
    text = '[study]\nname = "x"\n[vehicle]\nsprung_mass_kg = -1\n'
    with pytest.raises(hydrogas.InputError, match=r"vehicle\.sprung_mass_kg") as e:
        hydrogas.run(text, backend="cpu", progress=False)
    assert "<study text>" in str(e.value)
    with pytest.raises(hydrogas.InputError, match="TOML parse error"):
        hydrogas.check('[study\nname = "x"\n')


def test_bad_study_file_names_file_and_key_as_cli_does(tmp_path):
    path = tmp_path / "bad_mass.toml"
    path.write_text('[study]\nname = "x"\n[vehicle]\nsprung_mass_kg = -1\n')
    with pytest.raises(hydrogas.InputError) as e:
        hydrogas.run(path, backend="cpu", progress=False)
    message = str(e.value)
    assert "bad_mass.toml" in message and "vehicle.sprung_mass_kg" in message
    with pytest.raises(hydrogas.InputError) as e2:
        hydrogas.check(str(path))
    assert str(e2.value) == message
    cli = run_cli("check", path, check=False)
    assert cli.returncode != 0
    assert f"error: {message}" in cli.stderr


def test_unknown_key():
    with pytest.raises(hydrogas.InputError, match=r"vehicle\.sprung_masss_kg") as e:
        hydrogas.check({"study": {"name": "x"}, "vehicle": {"sprung_masss_kg": 4000.0}})
    assert "unknown field" in str(e.value)
    with pytest.raises(hydrogas.InputError, match=r"study\.model"):
        hydrogas.check('[study]\nname = "x"\nmodel = "hexacopter"\n')


def test_bad_points(points_study):
    def run(points):
        return hydrogas.run(points_study, points=points, backend="cpu", progress=False)

    with pytest.raises(hydrogas.InputError, match=r"control\.cskyy") as e:
        run(pa.table({"control.cskyy": [1.0]}))
    assert "not a parameter" in str(e.value)
    with pytest.raises(hydrogas.InputError) as e:
        run(pa.table({CSKY: [1000.0, -5.0]}))
    assert "row 1" in str(e.value) and CSKY in str(e.value)
    with pytest.raises(hydrogas.InputError) as e:
        run(pa.table({CSKY: [1000.0, None]}))
    assert "row 1" in str(e.value) and CSKY in str(e.value) and "null" in str(e.value)
    with pytest.raises(hydrogas.InputError) as e:
        run(pa.table({CSKY: [math.nan]}))
    assert "row 0" in str(e.value) and "NaN" in str(e.value)
    with pytest.raises(hydrogas.InputError, match=r"terrain\.amplitude_m") as e:
        run(pa.table({"terrain.amplitude_m": [0.1]}))
    assert "[sweep]" in str(e.value)
    with pytest.raises(hydrogas.InputError, match="speed_kmh"):
        run(pa.table({CSKY: [1.0], "speed_kmh": [3.0]}))
    with pytest.raises(hydrogas.InputError, match=r"control\.law") as e:
        run(pa.table({LAW: ["nonsense"]}))
    assert "skyhook-on-off" in str(e.value)
    with pytest.raises(hydrogas.InputError, match="at least one row"):
        run(pa.table({CSKY: pa.array([], pa.float64())}))
    with pytest.raises((hydrogas.InputError, TypeError)) as e:
        run([1, 2])
    assert "points" in str(e.value) and "list" in str(e.value)
    assert "__arrow_c_stream__" in str(e.value)


def test_bad_string_in_points_names_row_and_column(points_study):
    with pytest.raises(hydrogas.InputError) as e:
        hydrogas.run(points_study, points=pa.table({LAW: ["passive", "nonsense"]}),
                     backend="cpu", progress=False)
    assert "row 1" in str(e.value) and LAW in str(e.value) and "nonsense" in str(e.value)


def test_bad_string_in_first_points_row_names_the_row(points_study):
    with pytest.raises(hydrogas.InputError) as e:
        hydrogas.run(points_study, points=pa.table({LAW: ["nonsense", "passive"]}),
                     backend="cpu", progress=False)
    assert "row 0" in str(e.value) and LAW in str(e.value)


def test_points_conflicts_with_the_study():
    # The paper sweep already sweeps Csky.
    with pytest.raises(hydrogas.InputError, match=r"control\.csky_ns_per_m") as e:
        hydrogas.run(str(PAPER), points=pa.table({CSKY: [1.0]}), backend="cpu", progress=False)
    assert "[sweep]" in str(e.value)
    # A study with a [sample] has its own design points.
    with pytest.raises(hydrogas.InputError, match=r"\[sample\]"):
        hydrogas.check(str(STUDIES / "optimize_skyhook.toml"), points=pa.table({CSKY: [1.0]}))


def test_bad_arguments_name_the_argument():
    with pytest.raises(hydrogas.InputError, match="backend") as e:
        hydrogas.run(str(PAPER), backend="tpu", progress=False)
    assert "tpu" in str(e.value) and '"cpu"' in str(e.value)
    with pytest.raises(hydrogas.InputError, match="precision"):
        hydrogas.run(str(PAPER), backend="cpu", precision="f16", progress=False)
    with pytest.raises(hydrogas.InputError, match="batch_runs"):
        hydrogas.run(str(PAPER), backend="cpu", batch_runs=0, progress=False)
    with pytest.raises(hydrogas.InputError, match="thread"):
        hydrogas.run(str(PAPER), backend="cpu", threads=0, progress=False)
    with pytest.raises(TypeError, match="study"):
        hydrogas.run(12, progress=False)


def test_bad_pareto_arguments(paper_table):
    with pytest.raises(hydrogas.InputError, match="at least two objectives"):
        hydrogas.pareto(paper_table, minimize=["accel_rms_mps2"])
    with pytest.raises(hydrogas.InputError, match="at least two objectives"):
        hydrogas.pareto(paper_table, minimize="accel_rms_mps2")
    with pytest.raises(hydrogas.InputError, match="nope_column"):
        hydrogas.pareto(paper_table, minimize=["accel_rms_mps2", "nope_column"])
    with pytest.raises(hydrogas.InputError, match="where") as e:
        hydrogas.pareto(paper_table, minimize=["accel_rms_mps2", "sws_range_m"],
                        where="speed_kmh >>= 3")
    assert "speed_kmh" in str(e.value)
    with pytest.raises(hydrogas.InputError, match="no_such_column"):
        hydrogas.pareto(paper_table, minimize=["accel_rms_mps2", "sws_range_m"],
                        where="no_such_column > 3")
    with pytest.raises(hydrogas.InputError, match="robust") as e:
        hydrogas.pareto(paper_table, minimize=["accel_rms_mps2", "sws_range_m"], robust="median")
    assert "median" in str(e.value) and '"mean"' in str(e.value)
    with pytest.raises(hydrogas.InputError, match="reference"):
        hydrogas.pareto(paper_table, minimize=["accel_rms_mps2", "sws_range_m"], reference=[1.0])
    with pytest.raises(hydrogas.InputError, match="by"):
        hydrogas.pareto(paper_table, minimize=["accel_rms_mps2", "sws_range_m"], by="nope")
    with pytest.raises(TypeError, match="minimize"):
        hydrogas.pareto(paper_table, minimize=["accel_rms_mps2", 3])
    with pytest.raises(hydrogas.InputError, match="table"):
        hydrogas.pareto([1, 2], minimize=["accel_rms_mps2", "sws_range_m"])


def test_bad_trace_and_summarize(paper_table):
    with pytest.raises(hydrogas.InputError, match="run") as e:
        hydrogas.trace(str(PAPER), run=186)
    assert "186" in str(e.value) and "0 to 185" in str(e.value)
    with pytest.raises(hydrogas.InputError, match="every"):
        hydrogas.trace(str(PAPER), run=1, every=0)
    with pytest.raises(hydrogas.InputError, match="no_such_column"):
        hydrogas.summarize(paper_table, by=["no_such_column"])


def test_argument_errors_use_python_names(paper_table):
    with pytest.raises(hydrogas.InputError) as e1:
        hydrogas.summarize(paper_table, by=["no_such_column"])
    with pytest.raises(hydrogas.InputError) as e2:
        hydrogas.run(str(PAPER), backend="cpu", threads=0, progress=False)
    for e in (e1, e2):
        assert "command line" not in str(e.value) and "`--" not in str(e.value), str(e.value)


def test_missing_study(tmp_path):
    missing = tmp_path / "no_such_study.toml"
    for call in (
        lambda: hydrogas.run(missing, backend="cpu", progress=False),
        lambda: hydrogas.check(str(missing)),
        lambda: hydrogas.trace(missing, run=0),
    ):
        with pytest.raises(hydrogas.InputError, match="no_such_study.toml") as e:
            call()
        assert "cannot read" in str(e.value)


# --- 4. Ctrl-C ------------------------------------------------------------------------------------

INTERRUPT_SCRIPT = r"""
import os, signal, sys, threading, time, _thread
import hydrogas
how, study, small = sys.argv[1], sys.argv[2], sys.argv[3]
fired = []
def fire():
    fired.append(time.monotonic())
    if how == "interrupt_main":
        _thread.interrupt_main()
    else:
        os.kill(os.getpid(), signal.SIGINT)
threading.Timer(1.0, fire).start()
start = time.monotonic()
try:
    hydrogas.run(study, backend="cpu", threads=1, progress=False)
except KeyboardInterrupt:
    end = time.monotonic()
    print(f"interrupted {end - fired[0]:.3f} s after the signal, {end - start:.3f} s after the start",
          flush=True)
else:
    print(f"not interrupted: the run finished after {time.monotonic() - start:.3f} s", flush=True)
    sys.exit(3)
# The engine has stopped: no CPU time is spent while this thread sleeps.
cpu = time.process_time()
time.sleep(0.5)
print(f"cpu while idle {time.process_time() - cpu:.3f} s", flush=True)
t = hydrogas.run(small, backend="cpu", progress=False)
print(f"rows after the interrupt {t.num_rows}", flush=True)
"""


@pytest.mark.parametrize("how", ["interrupt_main", "sigint"])
def test_keyboard_interrupt_stops_a_long_run(how):
    study = STUDIES / "precharge_robustness.toml"  # 4608 runs, about 30 s or more on one thread
    proc = subprocess.run(
        [sys.executable, "-c", INTERRUPT_SCRIPT, how, str(study), str(PAPER)],
        capture_output=True, text=True, timeout=240, cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    m = re.search(r"interrupted ([\d.]+) s after the signal, ([\d.]+) s after the start", proc.stdout)
    assert m, proc.stdout + proc.stderr
    after_signal, after_start = float(m.group(1)), float(m.group(2))
    assert after_signal < 5.0, proc.stdout
    assert after_start >= 1.0, proc.stdout
    idle = re.search(r"cpu while idle ([\d.]+) s", proc.stdout)
    assert idle and float(idle.group(1)) < 0.25, proc.stdout
    assert "rows after the interrupt 186" in proc.stdout, proc.stdout + proc.stderr


# --- 5. the GIL is released ---------------------------------------------------------------------


def test_gil_released_during_run():
    text = (STUDIES / "precharge_robustness.toml").read_text()
    text, n = re.subn(r"\{ from = 0, to = 31, steps = 32 \}", "{ from = 0, to = 1, steps = 2 }", text)
    assert n == 1  # 288 runs: a few seconds on one thread
    stop = threading.Event()
    beats: list[float] = []

    def spin():
        n = 0
        while not stop.is_set():
            n += 1
            if n % 2000 == 0:
                beats.append(time.monotonic())

    worker = threading.Thread(target=spin, daemon=True)
    worker.start()
    try:
        time.sleep(0.05)
        idle_start = len(beats)
        time.sleep(0.5)  # the counter's rate with the main thread idle
        idle_rate = (len(beats) - idle_start) / 0.5
        start = time.monotonic()
        table = hydrogas.run(text, backend="cpu", threads=1, progress=False)
        end = time.monotonic()
    finally:
        stop.set()
        worker.join()
    assert table.num_rows == 288
    during = [b for b in beats if start <= b <= end]
    elapsed = end - start
    assert elapsed > 0.5, "the run is too short to judge"
    rate = len(during) / elapsed
    gaps = np.diff([start, *during, end])
    assert idle_rate > 0
    # Held by the engines, the GIL would stop the counter for the whole run (a rate near 0 and
    # one gap as long as the run); released, it counts on, at a rate that other load on the
    # machine (two cores) may halve.
    assert rate > 0.15 * idle_rate, (rate, idle_rate, elapsed)
    assert gaps.max() < 0.5, (gaps.max(), elapsed)


# --- 6. an optimiser driving hydrogas (pymoo) --------------------------------------------------


def optimisation_study() -> str:
    """optimize_skyhook.toml without its [sample]: designs come from the optimiser."""
    text = (STUDIES / "optimize_skyhook.toml").read_text()
    text, n = re.subn(r"^\[sample\]\n.*?(?=^\[sweep\])", "", text, flags=re.S | re.M)
    assert n == 1
    assert "[sample" not in text
    return text


FACTORS = ("control.csky_ns_per_m", "suspension.precharge_pa")
LOWER = np.array([2000.0, 5.0e6])
UPPER = np.array([40000.0, 9.0e6])


def design_objectives(table: pa.Table, X: np.ndarray):
    """Mean accel and working space of each design over its terrain cases; the constraint
    (max travel used fraction - 1, every run ok)."""
    n = len(X)
    design = table["design_id"].to_numpy()
    assert set(design) == set(range(n))
    for j, name in enumerate(FACTORS):
        values = table[name].to_numpy()
        np.testing.assert_array_equal(values, X[design, j])
    accel = table["accel_rms_mps2"].to_numpy(zero_copy_only=False)
    sws = table["sws_range_m"].to_numpy(zero_copy_only=False)
    used = table["sws_used_fraction"].to_numpy(zero_copy_only=False)
    ok = (table["status"].to_numpy(zero_copy_only=False) == "ok")
    F = np.zeros((n, 2))
    G = np.zeros((n, 1))
    for i in range(n):
        rows = design == i
        if not ok[rows].all():
            F[i] = [1e9, 1e9]
            G[i] = 1e9
            continue
        F[i] = [accel[rows].mean(), sws[rows].mean()]
        G[i] = used[rows].max() - 1.0
    return F, G


def test_pymoo_optimisation_through_points():
    from pymoo.config import Config

    Config.warnings["not_compiled"] = False
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    study = optimisation_study()
    assert hydrogas.check(study)["runs"] == 3  # one design over three road classes

    class Skyhook(Problem):
        def __init__(self):
            super().__init__(n_var=2, n_obj=2, n_ieq_constr=1, xl=LOWER, xu=UPPER)
            self.evaluations = 0

        def _evaluate(self, X, out, *args, **kwargs):
            points = pa.table({name: X[:, j] for j, name in enumerate(FACTORS)})
            table = hydrogas.run(study, points=points, backend="cpu", progress=False)
            assert table.num_rows == 3 * len(X)
            out["F"], out["G"] = design_objectives(table, X)
            self.evaluations += len(X)

    problem = Skyhook()
    res = minimize(problem, NSGA2(pop_size=10), ("n_gen", 4), seed=1, verbose=False)
    assert problem.evaluations >= 30
    assert res.X is not None and len(res.X) > 0
    X = np.atleast_2d(res.X)
    F = np.atleast_2d(res.F)
    assert np.all(np.atleast_2d(res.G) <= 0), "every front member is feasible"
    assert np.all((X >= LOWER) & (X <= UPPER))
    # The front's objectives are those of a direct run of its points.
    direct = hydrogas.run(study, points=pa.table({n: X[:, j] for j, n in enumerate(FACTORS)}),
                          backend="cpu", progress=False)
    assert set(direct["status"].to_pylist()) == {"ok"}
    F2, G2 = design_objectives(direct, X)
    np.testing.assert_array_equal(F2, F)
    assert np.all(G2 <= 0)
    # ... and pareto agrees that none of them dominates another.
    means = pa.table({"accel": F2[:, 0], "sws": F2[:, 1]})
    ranked = hydrogas.pareto(means, minimize=["accel", "sws"])
    assert set(ranked["pareto_rank"].to_pylist()) == {1}


# --- 7. check, pareto, summarize and trace against the CLI ---------------------------------------

ALL_STUDIES = sorted(STUDIES.glob("*.toml"))


def _number(text: str) -> float:
    return float(text)


@pytest.mark.parametrize("study", ALL_STUDIES, ids=[p.stem for p in ALL_STUDIES])
def test_check_equals_cli(study):
    plan = hydrogas.check(str(study))
    out = run_cli("check", study).stdout
    m = re.search(r"^runs\s+(\d+)$", out, flags=re.M)
    assert m, out
    assert plan["runs"] == int(m.group(1))
    m = re.search(r"^designs\s+(\d+)$", out, flags=re.M)
    assert plan["designs"] == int(m.group(1))
    m = re.search(r"^steps\s+(\d+) run-steps", out, flags=re.M)
    assert plan["run_steps"] == int(m.group(1))
    # The design axes, as the CLI lists them under `designs`.
    block = out.split("\ndesigns", 1)[1].split("\nterrains", 1)[0]
    axes = re.findall(r"^  (\S+)\s+(\d+) values\s+(.*?)\s+\((.*)\)$", block, flags=re.M)
    assert [a["name"] for a in plan["design_axes"]] == [a[0] for a in axes]
    for axis, (name, count, shown, origin) in zip(plan["design_axes"], axes):
        assert axis["distinct"] == int(count), name
        assert axis["origin"] == origin, name
        if "names" in axis:
            assert ", ".join(axis["names"]) == shown, name
        else:
            lo, hi = shown.split(" to ")
            assert math.isclose(axis["min"], _number(lo), rel_tol=1e-4, abs_tol=1e-12), name
            assert math.isclose(axis["max"], _number(hi), rel_tol=1e-4, abs_tol=1e-12), name


def test_check_paper_sweep_axes():
    plan = hydrogas.check(str(PAPER))
    assert plan["runs"] == 186 and plan["designs"] == 31
    assert plan["design_axes"] == [
        {"distinct": 31, "max": 30000.0, "min": 0.0, "name": CSKY, "origin": "sweep", "values": 31}
    ]
    assert plan["speeds_kmh"] == [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
    assert plan["study"] == "paper-csky-sweep"


def test_pareto_equals_cli(tmp_path, paper_table, paper_cli_arrow):
    fronts_file = tmp_path / "fronts.arrow"
    out = run_cli("pareto", paper_cli_arrow, "--minimize", "accel_rms_mps2", "--minimize",
                  "sws_range_m", "--by", "speed_kmh", "-o", fronts_file).stdout
    cli = read_arrow(fronts_file)
    py = hydrogas.pareto(paper_table, minimize=["accel_rms_mps2", "sws_range_m"], by="speed_kmh")
    assert py.num_rows == cli.num_rows == 186
    # Every column the CLI writes is in the Python table, with the same values.
    for name in cli.column_names:
        assert py.schema.field(name).type == cli.schema.field(name).type, name
    key = "run_id"
    py_rows = {r[key]: r for r in py.select(cli.column_names).to_pylist()}
    cli_rows = {r[key]: r for r in cli.to_pylist()}
    assert py_rows.keys() == cli_rows.keys() == set(range(186))
    for run_id in cli_rows:
        for name in ("pareto_rank", "crowding_distance", "knee", "accel_rms_mps2", "sws_range_m",
                     "speed_kmh", "design_id"):
            assert py_rows[run_id][name] == cli_rows[run_id][name], (run_id, name)
    # The Python table keeps every column of the input.
    assert py.column_names[: paper_table.num_columns] == paper_table.column_names
    # The fronts, one per speed.
    groups = json.loads(py.schema.metadata[b"hydrogas.fronts"])
    assert [g["group"] for g in groups] == ["10", "20", "30", "40", "50", "60"]
    rank = py["pareto_rank"].to_numpy()
    speed = py["speed_kmh"].to_numpy()
    knee = py["knee"].to_numpy(zero_copy_only=False)
    for g in groups:
        in_group = speed == float(g["group"])
        assert g["rows"] == g["ranked"] == int(in_group.sum()) == 31
        assert g["front"] == int(((rank == 1) & in_group).sum())
        knees = np.flatnonzero(knee & in_group)
        assert list(knees) == ([] if g["knee_row"] is None else [g["knee_row"]])
        m = re.search(
            rf"^speed_kmh = {g['group']}: front of (\d+) .*hypervolume ([0-9.e+-]+) ", out, re.M)
        assert m, out
        assert int(m.group(1)) == g["front"]
        assert math.isclose(float(m.group(2)), g["hypervolume"], rel_tol=1e-6)
    # The base metadata is the input's.
    assert_same_schema(cli.select([]), py.select([]), ignore_metadata={"hydrogas.fronts"})


def test_pareto_robust_mean_and_where(paper_table):
    ranked = hydrogas.pareto(paper_table, minimize=["accel_rms_mps2", "sws_range_m"],
                             where='status == "ok" and speed_kmh >= 30', robust="mean")
    assert ranked.num_rows == 31  # one row per design
    assert "accel_rms_mps2_mean" in ranked.column_names
    sel = paper_table.filter(pc.greater_equal(paper_table["speed_kmh"], 30))
    expect = {}
    for r in sel.select(["design_id", "accel_rms_mps2"]).to_pylist():
        expect.setdefault(r["design_id"], []).append(r["accel_rms_mps2"])
    for r in ranked.select(["design_id", "accel_rms_mps2_mean"]).to_pylist():
        assert math.isclose(r["accel_rms_mps2_mean"], float(np.mean(expect[r["design_id"]])),
                            rel_tol=1e-12)


def test_summarize_equals_cli(tmp_path, paper_table, paper_cli_arrow):
    out = tmp_path / "summary.arrow"
    run_cli("summarize", paper_cli_arrow, "--by", "speed_kmh", "-o", out)
    cli = read_arrow(out)
    py = hydrogas.summarize(paper_table, by=["speed_kmh"])
    assert py.num_rows == 6
    assert_identical(py, cli, check_batches=False)
    assert py["speed_kmh"].to_pylist() == [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
    # The default groups are the designs.
    out2 = tmp_path / "summary_designs.arrow"
    run_cli("summarize", paper_cli_arrow, "-o", out2)
    py2 = hydrogas.summarize(paper_table)
    assert py2.num_rows == 31
    assert_identical(py2, read_arrow(out2), check_batches=False)
    # Also from a polars frame of the same rows.
    import polars as pl

    assert_identical(hydrogas.summarize(pl.from_arrow(paper_table), by="speed_kmh"), py,
                     ignore_metadata=set(k.decode() for k in (py.schema.metadata or {})),
                     check_batches=False)


def test_trace_equals_cli(tmp_path):
    out = tmp_path / "trace.arrow"
    run_cli("trace", PAPER, "--run", 5, "--every", 10, "-o", out)
    cli = read_arrow(out)
    py = hydrogas.trace(str(PAPER), run=5, every=10)
    assert py.column_names == cli.column_names
    assert py.num_rows == cli.num_rows == 696
    assert_identical(py, cli, check_batches=False)
    assert py.schema.metadata[b"hydrogas.run_id"] == b"5"
    t = py["t_s"].to_numpy()
    assert np.all(np.diff(t) > 0)
    full = hydrogas.trace(PAPER, run=5)
    assert full.num_rows == 6960
    assert full.slice(0, 1)["t_s"].equals(py.slice(0, 1)["t_s"])


# --- 8. a study as a path, TOML text or dict ------------------------------------------------------


def test_study_as_text_and_dict_equal_path(paper_table):
    text = paper_text()
    from_text = hydrogas.run(text, backend="cpu", progress=False)
    assert_identical(from_text, paper_table)  # the same text: the same metadata
    from_pathlike = hydrogas.run(PAPER, backend="cpu", progress=False)
    assert_identical(from_pathlike, paper_table)
    tree = tomllib.loads(text)
    from_dict = hydrogas.run(tree, backend="cpu", progress=False)
    assert_identical(from_dict, paper_table,
                     ignore_metadata={"hydrogas.study", "hydrogas.identity"})
    # The identity differs only in the study text's hash.
    a = json.loads(from_dict.schema.metadata[b"hydrogas.identity"])
    b = json.loads(paper_table.schema.metadata[b"hydrogas.identity"])
    assert a.pop("study_sha256") != b.pop("study_sha256")
    assert a == b
    # The dict's study text is a TOML rendering of the same tables.
    assert tomllib.loads(from_dict.schema.metadata[b"hydrogas.study"].decode()) == tree
    assert hydrogas.check(tree)["runs"] == hydrogas.check(text)["runs"] == 186


# --- 9. progress and warnings -------------------------------------------------------------------


def test_progress_goes_to_stderr(capsys):
    hydrogas.run(str(PAPER), backend="cpu", progress=True)
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "hydrogas:" in captured.err
    assert "186/186 runs (100.0 % of the run-steps)" in captured.err
    assert captured.err.endswith("\n")


def test_no_progress_writes_nothing(capfd):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hydrogas.run(str(PAPER), backend="cpu", progress=False)
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err == ""


def test_warnings_go_through_warnings_module(capfd, paper_table):
    too_many = 4 * (os.cpu_count() or 1) + 1
    with pytest.warns(UserWarning, match=r"hydrogas: .*threads") as record:
        t = hydrogas.run(str(PAPER), backend="cpu", threads=too_many, progress=False)
    assert len(record) >= 1
    assert_identical(t, paper_table, check_batches=False)
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == ""


# --- What a review found ---------------------------------------------------------------------


def test_integer_points_are_the_points_of_their_floats(points_study, points_result):
    """Integer columns (a pandas or polars frame of ints) are the same points as floats: the
    same rows, metadata and dataset identity included."""
    import pandas as pd

    ints = pa.table({CSKY: pa.array([int(c) for c in CSKY_POINTS], pa.int64()), LAW: LAW_POINTS})
    frame = pd.DataFrame({CSKY: [int(c) for c in CSKY_POINTS], LAW: LAW_POINTS})
    for points in (ints, frame):
        t = hydrogas.run(points_study, points=points, backend="cpu", progress=False)
        assert_identical(t, points_result)


def test_a_pandas_index_is_not_a_parameter(points_study, points_result):
    import pandas as pd

    frame = pd.DataFrame({CSKY: CSKY_POINTS, LAW: LAW_POINTS},
                         index=pd.Index(range(100, 100 + len(CSKY_POINTS)), name="trial"))
    assert_identical(hydrogas.run(points_study, points=frame, backend="cpu", progress=False),
                     points_result)


def test_a_path_with_an_equals_sign_is_a_path(tmp_path):
    d = tmp_path / "gain=15000"
    d.mkdir()
    study = d / "study.toml"
    study.write_text(PAPER.read_text())
    assert hydrogas.check(str(study))["runs"] == 186
    # One-line TOML naming no file is text (and is missing its [study] name here).
    with pytest.raises(hydrogas.InputError, match="study"):
        hydrogas.check('vehicle = { sprung_mass_kg = 4100.0 }')


def test_trace_of_a_points_row_is_that_design(points_study, points_result):
    points = pa.table({CSKY: CSKY_POINTS, LAW: LAW_POINTS})
    run = 7  # design 3 at 20 km/h
    tr = hydrogas.trace(points_study, run=run, every=1, points=points)
    assert tr.schema.metadata[b"hydrogas.design_id"] == b"3"
    a = tr["hull_accel_mps2"].to_numpy()
    traced = float(np.sqrt(np.mean(a * a)))
    ran = points_result["accel_rms_mps2"][run].as_py()
    assert abs(traced / ran - 1) < 5e-3, (traced, ran)
    with pytest.raises(hydrogas.InputError, match="run"):
        hydrogas.trace(points_study, run=run)  # 2 runs without the points


def test_numpy_integers_are_integer_arguments(points_study):
    t = hydrogas.run(points_study, points=pa.table({CSKY: [1000.0]}), backend="cpu",
                     progress=False, threads=np.int64(1), batch_runs=np.int32(1))
    assert t.num_rows == 2
    with pytest.raises(hydrogas.InputError, match="threads"):
        hydrogas.run(points_study, backend="cpu", threads=np.int64(0), progress=False)


def test_an_interrupt_inside_the_points_producer_is_not_an_input_error(points_study):
    class Interrupting:
        def __arrow_c_stream__(self, requested_schema=None):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        hydrogas.run(points_study, points=Interrupting(), backend="cpu", progress=False)


def test_study_level_keys_are_refused_as_points(points_study):
    for column, values in (("simulation.speed_kmh", [10.0, 60.0]),
                           ("simulation.terrain_spacing_m", [0.02, 0.04])):
        with pytest.raises(hydrogas.InputError, match=re.escape(column)):
            hydrogas.run(points_study, points=pa.table({column: values}), backend="cpu",
                         progress=False)
