"""Motion.vertices and body_faces (issue 39): an SMPL-family model file written here in the real
keys, shapes and integer dtypes, skinned by the module and by smplx's lbs() written here in numpy
from its equations; a file that is not a body model is one nrmf.Error line."""
import numpy as np
import pytest

import nrmf


def synthetic_body(path, motion, per_joint=4, shape_dims=10, seed=2):
    rng = np.random.default_rng(seed)
    parents = list(motion.parents) + [20, 21]  # SMPL: the hands under the wrists
    J = len(parents)
    rest = np.zeros((J, 3))
    offsets = np.vstack([motion.offsets, [[0.08, 0, 0], [-0.08, 0, 0]]])
    for j in range(J):
        rest[j] = (rest[parents[j]] if j else np.array([0, 0.9, 0])) + offsets[j]
    V = J * per_joint
    owner = np.repeat(np.arange(J), per_joint)
    v_template = rest[owner] + 0.04 * rng.standard_normal((V, 3))
    weights = np.zeros((V, J))
    a = rng.uniform(0.5, 1.0, V)
    weights[np.arange(V), owner] = np.where(owner == 0, 1.0, a)
    child = owner > 0
    weights[np.arange(V)[child], np.array(parents)[owner[child]]] += 1 - a[child]
    regressor = np.zeros((J, V))
    regressor[owner, np.arange(V)] = 1.0 / per_joint
    kintree = np.array([[4294967295] + parents[1:], list(range(J))], dtype=np.int64)
    faces = np.array([[v, v + 1, v + 2] for v in range(V - 2)], dtype=np.uint32)
    model = dict(v_template=v_template, shapedirs=0.01 * rng.standard_normal((V, 3, shape_dims)),
                 posedirs=0.002 * rng.standard_normal((V, 3, 9 * (J - 1))), J_regressor=regressor, weights=weights,
                 kintree_table=kintree, f=faces)
    np.savez(path, **model)
    return model


def rotation_matrices(q):
    w, x, y, z = np.moveaxis(q / np.linalg.norm(q, axis=-1, keepdims=True), -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def smplx_lbs(model, betas, rotations, pelvis):
    """smplx's lbs(): v_shaped, J from it, pose feature (R - I) of joints 1.., posedirs as (P, 3V), the chain, weights."""
    parents = model["kintree_table"][0].copy()
    J = len(parents)
    v_shaped = model["v_template"] + model["shapedirs"][:, :, :len(betas)] @ np.asarray(betas)
    joints = model["J_regressor"] @ v_shaped
    R = np.tile(np.eye(3), (J, 1, 1))
    R[:rotations.shape[0]] = rotation_matrices(rotations)
    posedirs = model["posedirs"].reshape(-1, 9 * (J - 1)).T
    v_posed = v_shaped + ((R[1:] - np.eye(3)).reshape(-1) @ posedirs).reshape(-1, 3)
    G = np.zeros((J, 4, 4))
    for j in range(J):
        local = np.eye(4)
        local[:3, :3] = R[j]
        local[:3, 3] = joints[j] - (joints[parents[j]] if j else 0)
        G[j] = G[parents[j]] @ local if j else local
    A = G.copy()
    A[:, :3, 3] -= np.einsum("jab,jb->ja", G[:, :3, :3], joints)
    T = np.einsum("vj,jab->vab", model["weights"], A)
    v = np.einsum("vab,vb->va", T[:, :3, :3], v_posed) + T[:, :3, 3]
    return v + (pelvis - joints[0])


def test_vertices_equal_smplx_lbs_in_numpy(walk, tmp_path):
    motion = walk[:6]
    model = synthetic_body(tmp_path / "body.npz", motion)
    betas = [0.7, -1.2, 0.4]
    got = motion.vertices(tmp_path / "body.npz", betas=betas)
    assert got.shape == (6, model["v_template"].shape[0], 3)
    pelvis = motion.joints()[:, 0]
    for t in range(6):
        want = smplx_lbs(model, betas, motion.rotations[t], pelvis[t])
        np.testing.assert_allclose(got[t], want, atol=1e-9)
    # No betas: the template's shape; the faces as stored.
    rest = motion.vertices(tmp_path / "body.npz")
    np.testing.assert_allclose(rest[0], smplx_lbs(model, [], motion.rotations[0], pelvis[0]), atol=1e-9)
    np.testing.assert_array_equal(nrmf.body_faces(tmp_path / "body.npz"), model["f"].astype(np.int64))


def test_a_file_that_is_not_a_body_model_is_one_line(walk, tmp_path):
    np.savez(tmp_path / "not_a_body.npz", poses=np.zeros((3, 66)))
    with pytest.raises(nrmf.Error, match="not an SMPL-family model: it has no 'v_template'") as e:
        walk[:2].vertices(tmp_path / "not_a_body.npz")
    assert "\n" not in str(e.value)
    with pytest.raises(nrmf.Error):
        nrmf.body_faces(tmp_path / "missing.npz")
