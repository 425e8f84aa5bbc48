"""The stimulus a free surface senses: nodal values averaged over a fixed length of surface.

The nodal stimulus of a surface is recovered from the element stresses node by node, so
where the outline has a corner (the calcar's edges, the lateral upper corner) it grows
without bound as the mesh is refined, and with it the remodeling rate there: a pointwise
surface law has no mesh-converged answer at a stress singularity. Averaging over a length
of surface that is fixed in millimetres (an osteocyte's sensing range, of the order of
1 mm; Mullender & Huiskes 1995 use an influence distance of that size) makes the rate a
mesh-converged quantity, since the corner singularity is integrable. ``[remodeling]
stimulus_length_mm`` sets it; 0 (the default) keeps the nodal stimulus.
"""

from __future__ import annotations

import numpy as np


def node_lengths(xy: np.ndarray) -> np.ndarray:
    """Length of surface (k,) mm each node of a quad8 surface chain ``xy`` (k, 2; corner,
    mid, …, corner) stands for: Simpson's weights on each edge's chord length (1/6 to each
    corner, 2/3 to the mid node), exact for a quantity quadratic along a straight edge.

    >>> node_lengths(np.array([[0., 0.], [1., 0.], [2., 0.], [3., 0.], [4., 0.]])).round(4).tolist()
    [0.3333, 1.3333, 0.6667, 1.3333, 0.3333]
    """
    xy = np.asarray(xy, float)
    out = np.zeros(len(xy))
    edge = np.linalg.norm(xy[2::2] - xy[0:-2:2], axis=1)
    out[0:-2:2] += edge / 6.0
    out[2::2] += edge / 6.0
    out[1::2] += 2.0 * edge / 3.0
    return out


def sensed(values: np.ndarray, xy: np.ndarray, length_mm: float) -> np.ndarray:
    """``values`` (k,) at the nodes of a surface chain ``xy`` (k, 2), each replaced by its
    average over the surface within ``length_mm`` of arc length (a hat kernel, weight
    1 − d/length at arc distance d, times each node's :func:`node_lengths`; the window is cut
    at the chain's ends). ``length_mm`` ≤ 0 returns ``values`` unchanged.

    A constant stays constant, and a quantity linear in arc length stays linear away from the
    ends:

    >>> xy = np.column_stack([np.linspace(0, 8, 9), np.zeros(9)])
    >>> sensed(2.0 * xy[:, 0], xy, 2.0)[2:7].round(12).tolist()
    [4.0, 6.0, 8.0, 10.0, 12.0]
    """
    values = np.asarray(values, float)
    if length_mm <= 0 or len(values) < 3:
        return values
    xy = np.asarray(xy, float)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    w = np.clip(1.0 - np.abs(s[:, None] - s[None, :]) / length_mm, 0.0, None) * node_lengths(xy)
    return (w @ values) / w.sum(axis=1)
