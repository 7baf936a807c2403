"""A study distributed point by point over a local dask.distributed cluster (two worker
processes), merged into the very files `gaitlab study` writes (the README's example)."""

import json
import pathlib
import shutil

import pytest

import gaitlab

distributed = pytest.importorskip("dask.distributed")

STUDY = """\
# Tiny: three points in blocks of two (the second point warm-starts from the first, as in the
# unsharded run), two half steps replayed each.
name = "tiny"
description = "The sole's length at 100, 90 and 80 %: plan and replay two half steps."
action = "plan_and_validate"
block = 2

[sim]
half_steps = 2

[[vary]]
path = "foot.length"
scale = [1.0, 0.9, 0.8]
"""


def without_seconds(o):
    if isinstance(o, dict):
        return {k: without_seconds(v) for k, v in o.items() if k != "seconds"}
    if isinstance(o, list):
        return [without_seconds(v) for v in o]
    return o


def test_dask_study_point_by_point_merges_into_the_clis_files(tmp_path, cli):
    study = tmp_path / "tiny.toml"
    study.write_text(STUDY)
    points = gaitlab.study_points(study)
    assert [p["index"] for p in points] == [0, 1, 2] and [p["block"] for p in points] == [0, 0, 1]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        futures = [client.submit(gaitlab.run_point, str(study), p["index"], pure=False) for p in points]
        results = client.gather(futures)
        workers = {w for fut in futures for w in client.who_has(fut).get(fut.key, ())}
    files = gaitlab.study_merge(study, results=results, out=tmp_path / "merged")
    assert {f.name for f in files} >= {"study.json", "study.csv", "summary.md"}
    cli("study", study, "-o", tmp_path / "cli", "--threads", "1")
    # study.csv holds no wall-clock value: identical bytes; study.json equal but for `seconds`.
    assert (tmp_path / "merged" / "study.csv").read_bytes() == (tmp_path / "cli" / "study.csv").read_bytes()
    a = json.loads((tmp_path / "merged" / "study.json").read_text())
    b = json.loads((tmp_path / "cli" / "study.json").read_text())
    assert without_seconds(a) == without_seconds(b)
    assert len(workers) >= 1
    with pytest.raises(gaitlab.InputError, match="point 2 is missing"):
        gaitlab.study_merge(study, results=results[:2], out=tmp_path / "bad")
    assert not (tmp_path / "bad").exists()
