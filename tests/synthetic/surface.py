"""Independent samplers of the actor's body: points on and inside its solids (for the mask checks)."""

from __future__ import annotations

import numpy as np

from bodypad.synthetic.actor import ActorGeometry


def _unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def surface_points(geom: ActorGeometry, rng: np.random.Generator,
                   per_ellipsoid: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Points on or inside the body: on the surface of every ellipsoid and on straight lines between a
    solid's ellipsoids (which lie inside their convex hull). Returns ((N, 3) metres world, (N,) solid index)."""
    out, owner = [], []
    for s, idx in enumerate(geom.groups):
        for e in idx:
            u = _unit_vectors(rng, per_ellipsoid)
            out.append(geom.centres[e] + u @ geom.axes[e].T)
            owner.append(np.full(per_ellipsoid, s))
        for a, b in zip(idx[:-1], idx[1:]):
            u = _unit_vectors(rng, per_ellipsoid)
            w = rng.uniform(size=(per_ellipsoid, 1))
            pa = geom.centres[a] + u @ geom.axes[a].T
            pb = geom.centres[b] + u @ geom.axes[b].T
            out.append((1 - w) * pa + w * pb)
            owner.append(np.full(per_ellipsoid, s))
    return np.concatenate(out), np.concatenate(owner)
