"""The 3-D scene model: plain dataclasses shared by the layout and the renderers.

Units are millimetres. The world frame has the table top at ``z = 0`` with ``z`` up.
Every part has a triangle mesh in its own frame and a pose (4×4, part → world).

Examples
--------
>>> import numpy as np
>>> tri = Mesh(np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
>>> part = Part3D(1, "BOLT1", "BOLT", "red", tri, np.eye(4))
>>> part.world_vertices().shape
(3, 3)
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """A closed triangle mesh: ``vertices`` (N, 3) float, ``faces`` (M, 3) int, counter-
    clockwise seen from outside (outward normals)."""
    vertices: np.ndarray
    faces: np.ndarray


@dataclass
class Part3D:
    """One part placed in the world.

    ``id`` is the part's value in an instance mask (1, 2, ...; 0 is the table); ``name`` its
    plan name (``BOLT1``) or a loose name (``CUBE-loose-2``); ``label`` one of BOLT, CUBE,
    BAR, RNUT, RING, FELLY, SOCKET; ``color`` a kit colour (red, yellow, blue, green,
    orange, purple, wood, ivory); ``assembly`` the index of its assembly or None when loose;
    ``material`` "plastic" or "wood"; ``features`` mating features as world points
    (e.g. ``hole0`` … for bars and cubes, ``head``/``tip`` for bolts); ``info`` the rest the
    truth needs (``holes`` of a bar, ``length_mm`` and ``hex_head`` of a bolt).
    """
    id: int
    name: str
    label: str
    color: str
    mesh: Mesh
    pose: np.ndarray
    assembly: int | None = None
    material: str = "plastic"
    features: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    def world_vertices(self) -> np.ndarray:
        """The mesh's vertices in world coordinates."""
        v = np.asarray(self.mesh.vertices, dtype=float)
        return v @ self.pose[:3, :3].T + self.pose[:3, 3]

    def center(self) -> np.ndarray:
        """The part frame's origin in the world (the part's 3-D centre)."""
        return np.asarray(self.pose[:3, 3], dtype=float)


@dataclass
class Scene3D:
    """Parts on a table. ``assemblies`` holds one dict per assembly (``index``, ``plan`` text,
    ``parts``: plan names), ``loose`` one per loose part (``name``, ``label``, ``color``,
    ``holes`` for bars); ``table`` names the table's material."""
    parts: list
    assemblies: list = field(default_factory=list)
    loose: list = field(default_factory=list)
    table: str = "grey cloth"
