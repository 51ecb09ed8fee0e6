"""The body for one β in numpy: skeleton, LBS of chosen vertices, and the sole height."""
from __future__ import annotations

import numpy as np

from .skeleton import JOINTS, Skeleton


class BodyArrays:
    """The arrays of `toho body --npz`, loaded once."""

    def __init__(self, path):
        with np.load(path, allow_pickle=False) as d:
            self.v_template = d["v_template"].astype(np.float64)
            self.shapedirs = d["shapedirs"].astype(np.float64)
            self.weights = d["weights"].astype(np.float64)
            self.joint_template = d["joint_template"].astype(np.float64)
            self.joint_shapedirs = d["joint_shapedirs"].astype(np.float64)
            self.parents = [int(p) for p in d["parents"]]
            self.markers = d["marker_vertices"].astype(np.int64)
            self.has_posedirs = "posedirs" in d
        if self.has_posedirs:
            raise ValueError(f"{path}: the procedural generator expects a body without pose correctives")


class PosedBody:
    """One β: FK (Skeleton) and LBS of any vertex subset."""

    def __init__(self, arrays: BodyArrays, betas: np.ndarray):
        self.arrays = arrays
        self.betas = betas
        self.skeleton = Skeleton(arrays.joint_template, arrays.joint_shapedirs, arrays.parents, betas)

    def shaped(self, ids) -> np.ndarray:
        a = self.arrays
        return a.v_template[ids] + np.einsum("vcs,s->vc", a.shapedirs[ids], self.betas)

    def vertices(self, local: np.ndarray, transl: np.ndarray, ids=None) -> np.ndarray:
        """local [F, 55, 3, 3], transl [F, 3] -> [F, n, 3]."""
        a = self.arrays
        ids = np.arange(a.v_template.shape[0]) if ids is None else np.asarray(ids)
        v = self.shaped(ids)
        P, G = self.skeleton.fk(local, np.zeros_like(transl))
        offset = P - np.einsum("fjcd,jd->fjc", G, self.skeleton.rest)
        w = a.weights[ids]
        out = np.einsum("vj,fjcd,vd->fvc", w, G, v) + np.einsum("vj,fjc->fvc", w, offset)
        return out + transl[:, None, :]

    def sole_transl_y(self, local: np.ndarray) -> float:
        """SMPL-X transl y that puts the lowest vertex of this pose on the ground."""
        v = self.vertices(local[None], np.zeros((1, 3)))
        return float(-v[0, :, 1].min())
