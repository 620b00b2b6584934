"""Coarser meshes for drawing only: vertex clustering of the GL copies of a model's meshes.

A LIBERO-Object frame costs what its triangles cost on Mesa's software rasterizer: alphabet
soup's scene draws ~309 k visual triangles, of which the 16 meshes with more than 5 000 faces
(the arm's links, the basket's scan, the scanned groceries) hold 278 k; hiding those 16 took an
agentview frame at 64 px from 92.7 to 10.0 ms, a wrist frame from 46.0 to 4.1 ms
(``docs/results/rendering/lod/heavy_meshes.py``, with a demo generation on the other core). At 64
or 128 px most of those triangles are smaller than a pixel. Clustering a mesh's vertices on a
grid of cell ``c`` and keeping one original vertex per cell (the one nearest the cell's mean;
Rossignac and Borrel's vertex clustering) leaves a mesh whose corners lie within
``c * sqrt(3)`` of where they were, with far fewer faces.

Only what the renderer draws changes. The coarse faces are written into the model for the time
of ``mjr_uploadMesh`` and the model's arrays are put back right after, so physics (collision
hulls, inertias, the stored states) and everything else that reads the model see the original
meshes; a simulator test checks the arrays and a rollout's states. Each kept face keeps its
corners' normals and texture coordinates, now at the cell's vertex (at most a cell's diagonal away).

Frames change: a profile with coarse meshes (``lod`` in :data:`glovla.sim.render.PROFILES`) is a
pixel class of its own, and numbers made with it are not comparable with ``faithful`` ones until
both policies are re-evaluated under it.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict

import numpy as np

#: Meshes whose clustering a process keeps (least recently used dropped first): a worker meets
#: the same arm, basket and groceries in every scene; clustering them took ~2 s of a build.
COARSE_CACHE_SIZE = 64
_COARSE: OrderedDict[bytes, tuple[np.ndarray, np.ndarray]] = OrderedDict()


def coarse_faces(vert: np.ndarray, face: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`cluster_faces`, remembered per (vertices, faces, cell) in this process (bounded by
    :data:`COARSE_CACHE_SIZE`); returns copies, so callers may write to them."""
    vert, face = np.ascontiguousarray(vert), np.ascontiguousarray(face)
    h = hashlib.blake2b(digest_size=16)
    for part in (vert.dtype.str.encode(), str(vert.shape).encode(), vert.tobytes(),
                 face.dtype.str.encode(), str(face.shape).encode(), face.tobytes(), repr(float(cell)).encode()):
        h.update(part)
    key = h.digest()
    hit = _COARSE.get(key)
    if hit is None:
        hit = cluster_faces(vert, face, cell)
        _COARSE[key] = hit
        while len(_COARSE) > COARSE_CACHE_SIZE:
            _COARSE.popitem(last=False)
    else:
        _COARSE.move_to_end(key)
    return hit[0].copy(), hit[1].copy()


def cluster_faces(vert: np.ndarray, face: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertex clustering of one triangle mesh.

    Args:
        vert: (V, 3) float vertex positions, m.
        face: (F, 3) int vertex indices into ``vert``.
        cell: the grid's cell side, m (> 0).
    Returns:
        ``(kept, faces)``: ``kept`` (K,) indices of the original faces that survive, in order;
        ``faces`` (K, 3) their corners moved to their cells' representative vertices (indices into
        the same ``vert``). Faces that collapse (two corners in one cell) and repeats of a face
        already kept (same corners, same winding) are dropped.
    """
    if not cell > 0:
        raise ValueError(f"cell must be > 0, got {cell}")
    vert = np.asarray(vert, dtype=np.float64)
    face = np.asarray(face, dtype=np.int64)
    if len(face) == 0:
        return np.zeros(0, np.int64), np.zeros((0, 3), np.int64)
    _, inv = np.unique(np.floor(vert / cell).astype(np.int64), axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    n_cells = int(inv.max()) + 1
    counts = np.bincount(inv, minlength=n_cells).astype(np.float64)
    mean = np.stack([np.bincount(inv, weights=vert[:, k], minlength=n_cells) for k in range(3)], 1) / counts[:, None]
    dist = ((vert - mean[inv]) ** 2).sum(1)
    order = np.lexsort((np.arange(len(vert)), dist, inv))  # by cell, then nearest its mean, then index
    rep = order[np.searchsorted(inv[order], np.arange(n_cells))]
    moved = rep[inv][face]
    alive = (moved[:, 0] != moved[:, 1]) & (moved[:, 1] != moved[:, 2]) & (moved[:, 0] != moved[:, 2])
    kept = np.flatnonzero(alive)
    tri = moved[kept]
    # one winding-preserving rotation per face (smallest index first) so repeats compare equal
    shift = np.argmin(tri, axis=1)
    rolled = np.stack([tri[np.arange(len(tri)), (shift + j) % 3] for j in range(3)], 1)
    _, first = np.unique(rolled, axis=0, return_index=True)
    first = np.sort(first)
    return kept[first], tri[first]


def upload_coarse_meshes(model, con, cell: float, min_faces: int) -> dict:
    """Send coarse copies of ``model``'s meshes with more than ``min_faces`` faces to the GL
    context ``con`` (``mujoco.MjrContext``), leaving ``model`` as it was.

    Returns ``meshes`` (how many were coarsened), ``faces_before`` and ``faces_after`` (over
    those meshes).
    """
    import mujoco

    stats = {"meshes": 0, "faces_before": 0, "faces_after": 0}
    for i in range(model.nmesh):
        nf = int(model.mesh_facenum[i])
        if nf <= min_faces:
            continue
        fa, va, nv = int(model.mesh_faceadr[i]), int(model.mesh_vertadr[i]), int(model.mesh_vertnum[i])
        sl = slice(fa, fa + nf)
        saved = (model.mesh_face[sl].copy(), model.mesh_facenormal[sl].copy(), model.mesh_facetexcoord[sl].copy())
        kept, tri = coarse_faces(model.mesh_vert[va:va + nv], saved[0], cell)
        k = len(kept)
        try:
            model.mesh_face[fa:fa + k] = tri
            model.mesh_facenormal[fa:fa + k] = saved[1][kept]
            model.mesh_facetexcoord[fa:fa + k] = saved[2][kept]
            model.mesh_facenum[i] = k
            mujoco.mjr_uploadMesh(model, con, i)
        finally:  # the model the physics reads is the one it was
            model.mesh_facenum[i] = nf
            model.mesh_face[sl], model.mesh_facenormal[sl], model.mesh_facetexcoord[sl] = saved
        stats["meshes"] += 1
        stats["faces_before"] += nf
        stats["faces_after"] += k
    return stats
