"""The validation split as the task experiments deal it (experiments/experiment_support.hpp,
validation_trials): per folder of BVH files, sorted, every file whose index is 3 modulo 8; clips
dealt round-robin over the sorted folders."""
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
