"""The batch runner: resume, its refusal, a killed run, bad items, chains, Ctrl-C and a
2-worker Dask cluster giving the same rows as in-process."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from seacam.errors import BadInputError
from seacam.io.batch import (BatchInterrupted, BatchOptions, Item, Table, journal_path, run_batch)
from seacam.io.manifest import Manifest, manifest_path, settings_fingerprint

SRC = Path(__file__).resolve().parents[2] / "src"
HEADER = ["item", "k", "value"]


def square_rows(context, payload, previous):
    """A cheap pure function: ``payload`` rows of (item, k, scale * sqrt(payload + k))."""
    from seacam.errors import BadInputError

    name, count = payload
    if count < 0:
        raise BadInputError("image", "negative count", name)
    return ([[name, k, context["scale"] * math.sqrt(count + k)] for k in range(count)],)


def running_sum(context, payload, previous):
    """A chained function: the previous item's value plus this payload (a tracker's shape)."""
    start = 0.0 if previous is None else float(previous[0][-1][2])
    return ([[payload[0], 0, start + payload[1]]],)


def items(n=6):
    return [Item(f"frame{i:02d}", (f"frame{i:02d}", 1 + i % 3)) for i in range(n)]


def batch(tmp_path, **settings):
    out = tmp_path / "rows.csv"
    manifest = Manifest("seacam test batch", {"--scale": settings.get("scale", 2.0)})
    return out, [Table(out, HEADER)], manifest


def read(path):
    with open(path, newline="") as stream:
        return list(csv.reader(stream))


def test_rows_in_item_order_and_manifest(tmp_path):
    out, tables, manifest = batch(tmp_path)
    result = run_batch(items(), square_rows, {"scale": 2.0}, tables, manifest, BatchOptions(progress=False))
    table = read(out)
    assert table[0] == HEADER
    expected = [[f"frame{i:02d}", str(k), repr(2.0 * math.sqrt(1 + i % 3 + k))] for i in range(6)
                for k in range(1 + i % 3)]
    assert table[1:] == expected
    assert [r["value"] for r in result.records()] == [row[2] for row in expected]
    written = json.loads(manifest_path(out).read_text())
    assert written["status"] == "done" and written["n_done"] == 6 and written["n_items"] == 6
    assert written["settings"] == {"--scale": 2.0}
    assert written["fingerprint"] == settings_fingerprint({"--scale": 2.0})
    assert written["versions"]["numpy"] and written["inputs"][0] == "frame00"


def test_resume_with_other_settings_is_refused(tmp_path):
    out, tables, manifest = batch(tmp_path)
    run_batch(items(3), square_rows, {"scale": 2.0}, tables, manifest, BatchOptions(progress=False))
    before = out.read_text()
    _, tables, other = batch(tmp_path, scale=3.0)
    with pytest.raises(BadInputError) as refused:
        run_batch(items(4), square_rows, {"scale": 3.0}, tables, other, BatchOptions(progress=False))
    assert refused.value.field == "--scale" and "2.0" in str(refused.value) and "3.0" in str(refused.value)
    assert out.read_text() == before  # nothing touched
    result = run_batch(items(4), square_rows, {"scale": 3.0}, tables, other,
                       BatchOptions(force=True, progress=False))
    assert result.resumed == 0 and len(result.new) == 4
    assert read(out)[1][2] == repr(3.0 * math.sqrt(1))


def test_refusal_names_the_users_flag(tmp_path):
    out = tmp_path / "rows.csv"
    first = Manifest("seacam test batch", {"dsm_sigma_cells": 1.0}, flags={"dsm_sigma_cells": "--equal-weights"})
    run_batch(items(1), square_rows, {"scale": 1.0}, [Table(out, HEADER)], first, BatchOptions(progress=False))
    second = Manifest("seacam test batch", {"dsm_sigma_cells": 0.0}, flags={"dsm_sigma_cells": "--equal-weights"})
    with pytest.raises(BadInputError) as refused:
        run_batch(items(1), square_rows, {"scale": 1.0}, [Table(out, HEADER)], second,
                  BatchOptions(progress=False))
    assert refused.value.field == "--equal-weights" and "dsm_sigma_cells" in str(refused.value)


def test_foreign_output_needs_force(tmp_path):
    out, tables, manifest = batch(tmp_path)
    out.write_text("a,b\n1,2\n")
    with pytest.raises(BadInputError) as refused:
        run_batch(items(2), square_rows, {"scale": 2.0}, tables, manifest, BatchOptions(progress=False))
    assert refused.value.field == "--out" and "--force" in str(refused.value)
    assert out.read_text() == "a,b\n1,2\n"
    run_batch(items(2), square_rows, {"scale": 2.0}, tables, manifest, BatchOptions(force=True, progress=False))
    assert read(out)[0] == HEADER
    folder = tmp_path / "folder.csv"
    folder.mkdir()
    with pytest.raises(BadInputError, match="folder"):
        run_batch(items(2), square_rows, {"scale": 2.0}, [Table(folder, HEADER)],
                  Manifest("seacam test batch", {}), BatchOptions(progress=False))


def test_bad_item_is_reported_and_skipped(tmp_path, capsys):
    out, tables, manifest = batch(tmp_path)
    work = items(4)
    work[1] = Item("frame01", ("frame01", -1))
    result = run_batch(work, square_rows, {"scale": 2.0}, tables, manifest, BatchOptions(progress=False))
    assert [f["file"] for f in result.failed] == ["frame01"] and "negative count" in result.failed[0]["error"]
    assert "seacam: skipped frame01: " in capsys.readouterr().err
    assert sorted({row[0] for row in read(out)[1:]}) == ["frame00", "frame02", "frame03"]
    assert json.loads(manifest_path(out).read_text())["failed"][0]["file"] == "frame01"
    # the rerun tries the bad item again (it may have been fixed), and only it
    fixed = items(4)
    result = run_batch(fixed, square_rows, {"scale": 2.0}, tables, manifest, BatchOptions(progress=False))
    assert result.new == ["frame01"] and result.resumed == 3
    reference = tmp_path / "ref"
    reference.mkdir()
    r_out, r_tables, r_manifest = batch(reference)
    run_batch(fixed, square_rows, {"scale": 2.0}, r_tables, r_manifest, BatchOptions(progress=False))
    assert out.read_text() == r_out.read_text()


def test_chain_gets_the_previous_items_rows(tmp_path):
    out, tables, manifest = batch(tmp_path)
    chain = [Item(f"f{i}", (f"f{i}", float(i)), chain="sequence") for i in range(5)]
    run_batch(chain, running_sum, None, tables, manifest, BatchOptions(progress=False))
    assert [float(r[2]) for r in read(out)[1:]] == [0.0, 1.0, 3.0, 6.0, 10.0]
    # resumed after the third: the fourth still starts from the third's rows
    journal = journal_path(out)
    journal.write_text("".join(journal.read_text().splitlines(keepends=True)[:3]))
    result = run_batch(chain, running_sum, None, tables, manifest, BatchOptions(progress=False))
    assert result.new == ["f3", "f4"]
    assert [float(r[2]) for r in read(out)[1:]] == [0.0, 1.0, 3.0, 6.0, 10.0]


def interrupt_at_third(context, payload, previous):
    if payload[0] == "frame02":
        raise KeyboardInterrupt
    return square_rows(context, payload, previous)


def test_ctrl_c_keeps_what_is_done(tmp_path):
    out, tables, manifest = batch(tmp_path)
    with pytest.raises(BatchInterrupted) as stopped:
        run_batch(items(5), interrupt_at_third, {"scale": 2.0}, tables, manifest, BatchOptions(progress=False))
    assert isinstance(stopped.value, KeyboardInterrupt)
    assert str(stopped.value) == "interrupted; 2 of 5 items done, rerun to resume"
    assert json.loads(manifest_path(out).read_text())["status"] == "interrupted"
    assert sorted({row[0] for row in read(out)[1:]}) == ["frame00", "frame01"]
    result = run_batch(items(5), square_rows, {"scale": 2.0}, tables, manifest, BatchOptions(progress=False))
    assert result.resumed == 2 and result.new == ["frame02", "frame03", "frame04"]


KILLED_RUN = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, sys.argv[2])
    from pathlib import Path
    from seacam.io.batch import BatchOptions, Item, Table, run_batch
    from seacam.io.manifest import Manifest

    def slow(context, payload, previous):
        time.sleep(0.25)
        return ([[payload, k, float(len(payload) + k)] for k in range(3)],)

    out = Path(sys.argv[1])
    run_batch([Item(f"frame{i:02d}", f"frame{i:02d}") for i in range(12)], slow, None,
              [Table(out, ["item", "k", "value"])], Manifest("seacam test batch", {"--delay-s": 0.25}),
              BatchOptions(progress=False))
""")


def slow_reference(context, payload, previous):
    return ([[payload, k, float(len(payload) + k)] for k in range(3)],)


def test_killed_run_resumes_without_losing_or_repeating(tmp_path):
    script = tmp_path / "killed.py"
    script.write_text(KILLED_RUN)
    out = tmp_path / "rows.csv"
    process = subprocess.Popen([sys.executable, str(script), str(out), str(SRC)], env={**os.environ})
    journal = journal_path(out)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not journal.is_file() or journal.read_text().count("\n") < 3):
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    finished = journal.read_text().count("\n")
    assert 3 <= finished < 12, "the run was not killed mid-way"
    calls = []

    def counted(context, payload, previous):
        calls.append(payload)
        return slow_reference(context, payload, previous)

    names = [f"frame{i:02d}" for i in range(12)]
    result = run_batch([Item(n, n) for n in names], counted, None, [Table(out, ["item", "k", "value"])],
                       Manifest("seacam test batch", {"--delay-s": 0.25}), BatchOptions(progress=False))
    assert result.resumed >= finished and calls == names[result.resumed:]   # nothing done twice
    reference = tmp_path / "reference.csv"
    run_batch([Item(n, n) for n in names], slow_reference, None, [Table(reference, ["item", "k", "value"])],
              Manifest("seacam test batch", {"--delay-s": 0.25}), BatchOptions(progress=False))
    assert out.read_text() == reference.read_text()     # nothing lost, nothing repeated


def test_two_worker_dask_cluster_gives_the_same_rows(tmp_path):
    work = items(6)
    work[3] = Item("frame03", ("frame03", -1))  # a bad item on a worker is reported too
    chain = [Item(f"c{i}", (f"c{i}", float(i)), chain="sequence") for i in range(4)]
    local = tmp_path / "local"
    local.mkdir()
    out_a, tables_a, manifest_a = batch(local)
    in_process = run_batch(work, square_rows, {"scale": 2.0}, tables_a, manifest_a, BatchOptions(progress=False))
    chain_a = run_batch(chain, running_sum, None, [Table(local / "chain.csv", HEADER)],
                        Manifest("seacam test chain", {}), BatchOptions(progress=False))
    cluster = tmp_path / "cluster"
    cluster.mkdir()
    out_b, tables_b, manifest_b = batch(cluster)
    on_dask = run_batch(work, square_rows, {"scale": 2.0}, tables_b, manifest_b,
                        BatchOptions(workers=2, progress=False))
    assert out_a.read_text() == out_b.read_text()
    assert on_dask.rows == in_process.rows and on_dask.failed == in_process.failed
    chain_b = run_batch(chain, running_sum, None, [Table(cluster / "chain.csv", HEADER)],
                        Manifest("seacam test chain", {}), BatchOptions(workers=2, progress=False))
    assert chain_b.rows == chain_a.rows
    assert (local / "chain.csv").read_text() == (cluster / "chain.csv").read_text()


@pytest.mark.parametrize("options, flag", [(BatchOptions(workers=0), "--workers"),
                                           (BatchOptions(workers=2, scheduler="tcp://x:1"), "--workers"),
                                           (BatchOptions(scheduler=" "), "--scheduler")])
def test_bad_options(tmp_path, options, flag):
    out, tables, manifest = batch(tmp_path)
    with pytest.raises(BadInputError) as refused:
        run_batch(items(1), square_rows, {"scale": 1.0}, tables, manifest, options)
    assert refused.value.field == flag
    assert not out.exists()


def test_existing_scheduler_gives_the_same_rows(tmp_path):
    """--scheduler ADDRESS: a cluster started elsewhere (here an in-process one) runs the items."""
    from distributed import LocalCluster

    out_a, tables_a, manifest_a = batch(tmp_path)
    in_process = run_batch(items(4), square_rows, {"scale": 2.0}, tables_a, manifest_a, BatchOptions(progress=False))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out_b, tables_b, manifest_b = batch(elsewhere)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        on_cluster = run_batch(items(4), square_rows, {"scale": 2.0}, tables_b, manifest_b,
                               BatchOptions(scheduler=cluster.scheduler_address, progress=False))
    assert on_cluster.rows == in_process.rows and out_a.read_text() == out_b.read_text()
    before = out_b.read_text()
    with pytest.raises(BadInputError) as refused:
        run_batch(items(1), square_rows, {"scale": 2.0}, tables_b, manifest_b,
                  BatchOptions(scheduler="tcp://127.0.0.1:9", progress=False, force=True))
    assert refused.value.field == "--scheduler"
    assert out_b.read_text() == before and journal_path(out_b).is_file()   # nothing started over


CTRL_C_RUN = KILLED_RUN.replace("run_batch(", "try:\n    run_batch(").replace(
    "BatchOptions(progress=False))", "BatchOptions(progress=False))\n"
    "except KeyboardInterrupt as stop:\n    print(stop, file=sys.stderr)\n    sys.exit(130)")


def test_real_ctrl_c_keeps_the_manifest(tmp_path):
    """SIGINT (Ctrl-C) to a running batch: it says how far it got, the manifest stays."""
    script = tmp_path / "interrupted.py"
    script.write_text(CTRL_C_RUN)
    out = tmp_path / "rows.csv"
    process = subprocess.Popen([sys.executable, str(script), str(out), str(SRC)], stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    journal = journal_path(out)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not journal.is_file() or journal.read_text().count("\n") < 2):
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130
    done = journal.read_text().count("\n")
    assert err == f"interrupted; {done} of 12 items done, rerun to resume\n" and 2 <= done < 12
    manifest = json.loads(manifest_path(out).read_text())
    assert manifest["status"] == "interrupted" and manifest["n_done"] == done
    assert len({row[0] for row in read(out)[1:]}) == done   # the table was written on the way out
