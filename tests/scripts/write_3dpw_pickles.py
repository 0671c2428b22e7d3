#!/usr/bin/env python3
"""Test fixture: each RAW.npz written by tests/support/threedpw_fixture.hpp -> a 3DPW sequence file
RAW.pkl in 3DPW's dict layout (lists per person, the readme's keys with the code's spellings
`genders` and `poses2d`), pickled with protocol 2 as the dataset's Python 2 files are.
Usage: write_3dpw_pickles.py RAW_DIR OUT_DIR"""
import pickle
import sys
from pathlib import Path

import numpy as np

src, dst = Path(sys.argv[1]), Path(sys.argv[2])
dst.mkdir(parents=True, exist_ok=True)
for f in sorted(src.glob("*.npz")):
    z = np.load(f)
    P = int(z["persons"])
    N = z["cam_poses"].shape[0]
    # Python 2 wrote genders as str; here one as text and one as bytes (latin-1 through _codecs).
    genders = ["m" if z[f"gender_{p}"] == 1 else b"f" for p in range(P)]
    seq = {
        "sequence": f.stem,
        "betas": [z[f"betas_{p}"] for p in range(P)],
        "poses": [z[f"poses_{p}"] for p in range(P)],
        "trans": [z[f"trans_{p}"] for p in range(P)],
        "poses2d": [z[f"poses2d_{p}"] for p in range(P)],
        "campose_valid": [z[f"campose_valid_{p}"].astype(bool) for p in range(P)],
        "genders": genders,
        "cam_poses": z["cam_poses"],
        "cam_intrinsics": z["cam_intrinsics"],
        "img_frame_ids": np.arange(N),
        "jointPositions": [np.zeros((N, 72)) for _ in range(P)],
        "poses_60Hz": [np.repeat(z[f"poses_{p}"], 2, axis=0) for p in range(P)],
    }
    with open(dst / (f.stem + ".pkl"), "wb") as out:
        pickle.dump(seq, out, protocol=2)
