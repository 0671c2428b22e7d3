#!/usr/bin/env python3
"""3DPW's sequence files (Python 2 pickles, sequenceFiles/<split>/*.pkl) -> one float64 .npz per
sequence that `nrmf benchmark fit2d --3dpw` reads (docs/benchmarks.md "3DPW"). The benchmark runs it
itself; by hand: scripts/convert_3dpw.py SRC_DIR OUT_DIR.

The unpickler is restricted: it builds numpy arrays, lists, dicts, tuples, strings and numbers
only, and refuses every other global a pickle names, so a hostile file cannot run code. Errors
are one line on stderr ("nrmf: error: ...") and exit code 1; no partial .npz is left.
"""
import io
import os
import pickle
import sys
from pathlib import Path

# What numpy's own array pickling names (numpy 1.x and 2.x), and Python 3's spelling of bytes in
# protocol-2 pickles; nothing else is ever looked up.
ALLOWED = {
    ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"),
    ("numpy._core.multiarray", "scalar"),
    ("numpy", "ndarray"),
    ("numpy", "dtype"),
    ("_codecs", "encode"),
}
KEYS = ["poses", "trans", "betas", "poses2d", "campose_valid", "cam_poses", "cam_intrinsics", "genders"]


class Refused(Exception):
    pass


class RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) not in ALLOWED:
            raise Refused(f"the pickle names {module}.{name}, which is not a numpy array part (refused)")
        return super().find_class(module, name)


def fail(msg):
    sys.stderr.write(f"nrmf: error: {msg}\n")
    sys.exit(1)


def array(np, value, what, source, shape_tail=None):
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{source}: '{what}' is not numeric")
    if shape_tail is not None and (a.ndim != len(shape_tail) + 1 or any(t is not None and a.shape[1 + i] != t for i, t in enumerate(shape_tail))):
        raise ValueError(f"{source}: '{what}' has shape {a.shape}, expected (N, {', '.join('*' if t is None else str(t) for t in shape_tail)})")
    return a


def convert(np, src, dst):
    with open(src, "rb") as f:
        data = f.read()
    try:
        seq = RestrictedUnpickler(io.BytesIO(data), encoding="latin1").load()
    except Refused as e:
        raise ValueError(f"{src}: {e}")
    except Exception as e:  # a truncated or malformed pickle
        raise ValueError(f"{src}: not a readable pickle ({type(e).__name__}: {e})")
    if not isinstance(seq, dict):
        raise ValueError(f"{src}: not a 3DPW sequence file (a {type(seq).__name__}, not a dict)")
    for k in KEYS:
        if k not in seq:
            raise ValueError(f"{src}: no '{k}' (not a 3DPW sequence file)")
    persons = len(seq["poses"])
    for k in ["trans", "betas", "poses2d", "campose_valid", "genders"]:
        if len(seq[k]) != persons:
            raise ValueError(f"{src}: '{k}' has {len(seq[k])} entries for {persons} people")
    out = {"persons": np.float64(persons)}
    cam_poses = array(np, seq["cam_poses"], "cam_poses", src, (4, 4))
    out["cam_poses"] = cam_poses
    K = np.asarray(seq["cam_intrinsics"], dtype=np.float64)
    if K.shape != (3, 3):
        raise ValueError(f"{src}: 'cam_intrinsics' has shape {K.shape}, expected (3, 3)")
    out["cam_intrinsics"] = K
    N = cam_poses.shape[0]
    for p in range(persons):
        poses = array(np, seq["poses"][p], "poses", src, (72,))
        trans = array(np, seq["trans"][p], "trans", src, (3,))
        kp = array(np, seq["poses2d"][p], "poses2d", src, (3, 18))
        valid = np.asarray(seq["campose_valid"][p]).astype(np.float64).reshape(-1)
        betas = np.asarray(seq["betas"][p], dtype=np.float64).reshape(-1)
        for name, a in [("poses", poses), ("trans", trans), ("poses2d", kp), ("campose_valid", valid)]:
            if a.shape[0] != N:
                raise ValueError(f"{src}: person {p}'s '{name}' has {a.shape[0]} frames, the cameras {N}")
        gender = seq["genders"][p]
        gender = gender.decode("latin1") if isinstance(gender, bytes) else str(gender)
        out.update({f"poses_{p}": poses, f"trans_{p}": trans, f"poses2d_{p}": kp, f"campose_valid_{p}": valid,
                    f"betas_{p}": betas, f"gender_{p}": np.float64({"m": 1, "f": 2}.get(gender[:1].lower(), 0))})
    tmp = dst.with_name(dst.name + ".tmp.npz")
    np.savez_compressed(tmp, **out)
    os.replace(tmp, dst)


def main(argv):
    if len(argv) != 3:
        fail("usage: convert_3dpw.py SRC_DIR OUT_DIR (SRC_DIR: sequenceFiles/<split> of 3DPW)")
    src, dst = Path(argv[1]), Path(argv[2])
    try:
        import numpy as np
    except ImportError:
        fail("reading 3DPW's pickles needs Python 3 with numpy (Debian: apt-get install python3-numpy)")
    files = sorted(src.glob("*.pkl")) if src.is_dir() else []
    if not files:
        fail(f"{src}: no 3DPW sequence file (*.pkl)")
    dst.mkdir(parents=True, exist_ok=True)
    for f in files:
        target = dst / (f.stem + ".npz")
        if target.exists() and target.stat().st_mtime >= f.stat().st_mtime:
            continue
        try:
            convert(np, f, target)
        except ValueError as e:
            fail(str(e).replace("\n", " "))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
