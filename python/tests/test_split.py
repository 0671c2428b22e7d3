"""The Python experiments' split rule (experiments/validation_split.py) equals the one `nrmf dataset
--split` writes (host/dataset/dataset.cpp), trial for trial, on both splits of the shared data."""
import os
import sys

import h5py
import pytest

from conftest import SOURCE, run_cli

sys.path.insert(0, os.path.join(SOURCE, "experiments"))
from validation_split import bvh_folders, part_of  # noqa: E402

DATA = os.environ.get("NRMF_DATA") or os.environ.get("NRMF_TEST_DATA") or os.path.join(SOURCE, "..", "shared", "data")


@pytest.mark.parametrize("split", ["trials", "disjoint"])
def test_python_split_matches_the_data_set_file(tmp_path, split):
    if not os.path.isdir(os.path.join(DATA, "cmu")):
        if os.environ.get("CI"):
            pytest.fail(f"data not found under {DATA}")
        pytest.skip(f"data not found under {DATA}")
    out = tmp_path / "set.h5"
    run_cli("dataset", "--data", DATA, "--split", split, "--out", out)
    expected = {}
    for paths in bvh_folders(DATA).values():
        for i, p in enumerate(paths):
            expected[os.path.realpath(p)] = part_of(p, i, split)
    def text(v):
        return v.decode() if isinstance(v, bytes) else str(v)

    with h5py.File(out) as h:
        written = {os.path.realpath(text(g.attrs["source"])): text(g.attrs["split"]) for g in h["trials"].values()}
    assert written == expected
    parts = set(written.values())
    assert parts == ({"train", "validation"} if split == "trials" else {"train", "tune", "test"})
