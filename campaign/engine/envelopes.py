"""Per-node moment envelopes of one analysis (static or one crossing), and their tables.

All moments in kN m/m (plate) or kN m (beam), sagging positive.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

COMPONENTS = ("mx", "my", "mxy")
"""Moment components of a plate node, in the order of the bridge's outputs."""


@dataclass(frozen=True, eq=False)
class Envelopes:
    """Max and min over the analysis of every moment at every node.

    Attributes
    ----------
    node_x, node_y : ndarray (n_nodes,)
        Node coordinates (m).
    extremes : dict[str, tuple[ndarray, ndarray]]
        Component name ('mx', 'my', 'mxy') -> (max, min) over time, each (n_nodes,), kN m/m.
    theta_deg : ndarray (n_theta,)
        Plane orientations (degrees, 0..179); empty for a beam.
    mn_max, mn_min, mnt_max, mnt_min : ndarray (n_theta, n_nodes)
        Envelopes of the bending m_n and twisting m_nt moments on each plane (kN m/m).
    wood_armer : dict[str, ndarray]
        Envelopes over time of the Wood-Armer design moments for orthogonal x/y reinforcement:
        'mx_bottom', 'my_bottom' (max, >= 0) and 'mx_top', 'my_top' (min, <= 0), kN m/m,
        computed from the simultaneous m_x, m_y, m_xy of every instant (exact); empty for a
        beam.
    """

    node_x: np.ndarray
    node_y: np.ndarray
    extremes: dict[str, tuple[np.ndarray, np.ndarray]]
    theta_deg: np.ndarray
    mn_max: np.ndarray
    mn_min: np.ndarray
    mnt_max: np.ndarray
    mnt_min: np.ndarray
    wood_armer: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.node_x.shape[0])

    def nodes_only(self) -> Envelopes:
        """These envelopes with the node coordinates only (no moment values): what a result
        whose files are already encoded still says of its mesh, at a few kB instead of the
        planes' 2 MB (180 orientations x 361 nodes x 4 float64 arrays)."""
        none = np.empty((0, self.n_nodes))
        return Envelopes(self.node_x, self.node_y, {}, self.theta_deg[:0], none, none, none,
                         none)

    def nodes_frame(self) -> pd.DataFrame:
        """One row per node: x, y (m), ``<component>_max``/``_min`` and ``wa_*`` (kN m/m)."""
        return pd.DataFrame(self.nodes_columns())

    def nodes_columns(self) -> dict[str, np.ndarray]:
        """The columns of :meth:`nodes_frame`, as arrays (no copy)."""
        cols: dict[str, np.ndarray] = {"x": self.node_x, "y": self.node_y}
        for name in COMPONENTS:
            if name in self.extremes:
                hi, lo = self.extremes[name]
                cols[f"{name}_max"] = hi
                cols[f"{name}_min"] = lo
        for name, values in self.wood_armer.items():
            cols[f"wa_{name}"] = values
        return cols

    def planes_frame(self) -> pd.DataFrame:
        """One row per (node, theta): x, y (m), theta (deg), mn/mnt max/min (kN m/m)."""
        return pd.DataFrame(self.planes_columns())

    def planes_columns(self) -> dict[str, np.ndarray]:
        """The columns of :meth:`planes_frame`, as arrays (theta-major rows)."""
        n_t = self.theta_deg.shape[0]
        return {
            "x": np.tile(self.node_x, n_t),
            "y": np.tile(self.node_y, n_t),
            "theta": np.repeat(self.theta_deg.astype(np.int16), self.n_nodes),
            "mn_max": self.mn_max.ravel(),
            "mn_min": self.mn_min.ravel(),
            "mnt_max": self.mnt_max.ravel(),
            "mnt_min": self.mnt_min.ravel(),
        }
