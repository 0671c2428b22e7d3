"""The splits as the task experiments deal them (experiments/experiment_support.hpp,
validation_trials): per folder of BVH files, sorted, every file whose index is 3 modulo 8 is
validation (the trials split), or, in the disjoint split, the held-out subjects and styles are the
test part and that rule on the rest the tuning part; clips dealt round-robin over the sorted folders."""
import glob
import os


def bvh_folders(data):
    """Folder -> its BVH files, sorted, over the whole data tree."""
    folders = {}
    for p in sorted(glob.glob(os.path.join(data, "**", "*.bvh"), recursive=True)):
        folders.setdefault(os.path.dirname(p), []).append(p)
    return folders


def is_validation(index):
    return index % 8 == 3


def is_disjoint_test(path):
    """The disjoint split's test part by file name, as host/dataset/dataset.cpp decides it: CMU
    subject 06, Bandai dataset-1 styles childish and giant, dataset-2 style exhausted."""
    stem = os.path.splitext(os.path.basename(path))[0]
    if os.path.basename(os.path.dirname(path)) == "cmu":
        return stem.startswith("06_")
    words = stem.split("_")
    if len(words) < 3:
        return False
    style = words[-2]
    if stem.startswith("dataset-1_"):
        return style in ("childish", "giant")
    if stem.startswith("dataset-2_"):
        return style == "exhausted"
    return False


def part_of(path, index, split="trials"):
    """The part of the index-th file (sorted) of its folder: "train", "validation" (trials split),
    or "train", "tune", "test" (disjoint split), as `nrmf dataset --split` writes it."""
    if split == "disjoint" and is_disjoint_test(path):
        return "test"
    if is_validation(index):
        return "validation" if split == "trials" else "tune"
    return "train"


def joints_by_split(data):
    """Every trial's joints (T, 22, 3) as `nrmf convert` imports them: the training trials as
    (folder name, joints) and the validation trials per folder (folder path -> list of joints)."""
    import numpy as np
    import nrmf
    train, val = [], {}
    for k, paths in bvh_folders(data).items():
        val[k] = []
        for i, p in enumerate(paths):
            m, _ = nrmf.convert(p)
            y = np.asarray(m.joints(), dtype=np.float64)
            if is_validation(i):
                val[k].append(y)
            else:
                train.append((os.path.basename(k), y))
    return train, val


def deal(per_folder, count, clip_of):
    """Up to `count` clips taken round-robin over the sorted folders of per_folder (folder -> items,
    each list used in order); clip_of(folder, item) gives the clip, or None to pass the item over."""
    left = {k: list(v) for k, v in per_folder.items()}
    keys, clips, i = sorted(left), [], 0
    while len(clips) < count and any(left.values()):
        k = keys[i % len(keys)]
        i += 1
        if not left[k]:
            continue
        clip = clip_of(k, left[k].pop(0))
        if clip is not None:
            clips.append(clip)
    return clips
