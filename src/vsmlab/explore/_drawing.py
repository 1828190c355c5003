"""The shapes of the page's drawing, as coordinate arrays (no Bokeh here): the mechanism at a pose, with the
SEA and VIA marks of the paper's figures, and stiffness ellipses.

The marks follow :func:`vsmlab.viz.draw_mechanism`: a single curved arrow around an SEA joint (blue), two
opposed concentric ones around a VIA joint (red), each in the largest gap between the links at the joint.
"""

from __future__ import annotations

import math

import numpy as np

from .._shared import free_direction

from ..analysis import eig_2x2, leg_forward_kinematics
from ..model import SEA, VIA

__all__ = ["SEA_COLOUR", "VIA_COLOUR", "ELLIPSE_COLOURS", "mechanism_shapes", "ellipse_outlines", "ellipse_scale",
           "drawing_unit"]

SEA_COLOUR = "#1f77b4"
VIA_COLOUR = "#d62728"
#: Colours of the ellipses at the pose (as :data:`vsmlab.viz.POSE_ELLIPSE_COLOURS`).
ELLIPSE_COLOURS = {"min": "white", "max": "red", "current": "#ff7f0e"}


def drawing_unit(mech) -> float:
    """The size of the marks: a twentieth of the mechanism's extent (as :func:`vsmlab.viz.draw_mechanism`)."""
    size = float(np.max(np.linalg.norm(mech.bases - mech.centroid, axis=1) + mech.r + mech.l))
    return 0.05 * 0.6 * max(size, 1e-9)


def _arrow(c, radius, a0, a1, u):
    """An arc around ``c`` from angle ``a0`` to ``a1`` and the triangle of its head at ``a1``."""
    t = np.linspace(a0, a1, 24)
    pts = np.asarray(c) + radius * np.stack([np.cos(t), np.sin(t)], axis=-1)
    tip = pts[-1]
    tangent = np.sign(a1 - a0) * np.array([-math.sin(a1), math.cos(a1)])
    normal = np.array([math.cos(a1), math.sin(a1)])
    back = tip - 0.9 * u * tangent
    head = np.stack([tip + 0.35 * u * tangent, back + 0.45 * u * normal, back - 0.45 * u * normal])
    return pts[:-2], head


def mechanism_shapes(config, index: int = 0) -> dict:
    """The mechanism of a configuration at one of its poses, as lists of coordinates.

    Parameters
    ----------
    config : Configuration
    index : int
        The pose.

    Returns
    -------
    dict
        ``links``: ``(xs, ys)`` lists, one polyline per leg (base, elbow, end-effector); ``joints``: ``(x, y)``
        of the bases and elbows; ``ground``: ``(xs, ys)`` triangles under the bases; ``arcs``: ``(xs, ys,
        colours)`` of the SEA and VIA arrows; ``heads``: ``(xs, ys, colours)`` of their heads; ``ee``: the
        end-effector ``(x, y)``; ``unit``: the size of the marks.
    """
    mech = config.mechanism
    x = config.x[index]
    th, ph = config.theta[index], config.phi[index]
    bases = mech.bases
    _, elbows = leg_forward_kinematics(bases, mech.r, mech.l, th, ph)
    u = drawing_unit(mech)
    links_x, links_y, arcs_x, arcs_y, arcs_c, heads_x, heads_y, heads_c = [], [], [], [], [], [], [], []
    ground_x, ground_y = [], []
    span = math.radians(60)
    for i, leg in enumerate(mech.legs):
        B, E = bases[i], elbows[i]
        links_x.append([B[0], E[0], x[0]])
        links_y.append([B[1], E[1], x[1]])
        t, tp = float(th[i]), float(th[i] + ph[i])
        out = B - mech.centroid
        out_angle = math.atan2(out[1], out[0]) if np.hypot(*out) > 1e-12 else -math.pi / 2
        d = -np.array([math.cos(t), math.sin(t)])  # ground opposite the proximal link
        n = np.array([-d[1], d[0]])
        foot = B + 1.5 * u * d
        tri = np.stack([B, foot + 0.8 * u * n, foot - 0.8 * u * n])
        ground_x.append(list(tri[:, 0]))
        ground_y.append(list(tri[:, 1]))
        joints = ((B, leg.base_joint, [t], out_angle), (E, leg.elbow_joint, [t + math.pi, tp], None))
        for pos, joint, links, prefer in joints:
            if not isinstance(joint, (SEA, VIA)):
                continue
            alpha = free_direction(links, prefer)
            colour = VIA_COLOUR if isinstance(joint, VIA) else SEA_COLOUR
            arrows = [(1.6 * u, alpha - span, alpha + span)]
            if isinstance(joint, VIA):
                arrows.append((1.6 * 1.55 * u, alpha + span, alpha - span))
            for radius, a0, a1 in arrows:
                arc, head = _arrow(pos, radius, a0, a1, u)
                arcs_x.append(list(arc[:, 0]))
                arcs_y.append(list(arc[:, 1]))
                arcs_c.append(colour)
                heads_x.append(list(head[:, 0]))
                heads_y.append(list(head[:, 1]))
                heads_c.append(colour)
    joints = np.concatenate([bases, elbows])
    return {"links": (links_x, links_y), "joints": (list(joints[:, 0]), list(joints[:, 1])),
            "ground": (ground_x, ground_y), "arcs": (arcs_x, arcs_y, arcs_c),
            "heads": (heads_x, heads_y, heads_c), "ee": (float(x[0]), float(x[1])), "unit": u}


def ellipse_scale(K_max, span: float, fill: float = 0.2, percentile: float = 90.0) -> float:
    """One length per ``sqrt(stiffness)`` for the ellipses of a map, so that poses compare.

    The ``percentile`` of the semi-major axes ``sqrt(lambda_max)`` of the maximised ``K_x`` over the map is
    drawn as ``fill`` times the workspace's extent ``span``.

    Parameters
    ----------
    K_max : ndarray, shape (M, 2, 2)
    span : float

    Returns
    -------
    float
        0 if no ``K`` is finite and positive definite.
    """
    K = np.asarray(K_max, dtype=float).reshape(-1, 2, 2)
    ok = np.all(np.isfinite(K), axis=(1, 2))
    if not np.any(ok):
        return 0.0
    w = eig_2x2(K[ok])[0][:, 1]
    w = w[w > 0]
    if w.size == 0:
        return 0.0
    return fill * span / float(np.percentile(np.sqrt(w), percentile))


def ellipse_outlines(Ks: dict, centre, scale: float, cap: float, n: int = 73):
    """Outlines of stiffness ellipses at ``centre``, semi-axes ``scale * sqrt(eigenvalue)``.

    Parameters
    ----------
    Ks : dict
        ``name -> K`` (2x2); non-finite or not positive definite ones are left out.
    centre : pair
    scale : float
        Length per ``sqrt(stiffness)`` (:func:`ellipse_scale`).
    cap : float
        Largest semi-major axis drawn: if one is bigger, all are shrunk by the same factor.
    n : int
        Points per outline.

    Returns
    -------
    names : list of str
    xs, ys : list of list of float
    scale : float
        The scale used (smaller than ``scale`` if shrunk to ``cap``).
    """
    good = {k: np.asarray(K, dtype=float) for k, K in Ks.items() if K is not None and np.all(np.isfinite(K))}
    eig = {k: eig_2x2(K[None]) for k, K in good.items()}
    eig = {k: (w[0], v[0]) for k, (w, v) in eig.items() if w[0, 0] > 0}
    if not eig or scale <= 0:
        return [], [], [], 0.0
    big = max(math.sqrt(w[1]) for w, _ in eig.values())
    scale = min(scale, cap / big)
    t = np.linspace(0, 2 * math.pi, n)
    names, xs, ys = [], [], []
    c = np.asarray(centre, dtype=float)
    for k, (w, v) in eig.items():
        pts = c + scale * (np.sqrt(w[1]) * np.cos(t)[:, None] * v[:, 1] + np.sqrt(w[0]) * np.sin(t)[:, None] * v[:, 0])
        names.append(k)
        xs.append(list(pts[:, 0]))
        ys.append(list(pts[:, 1]))
    return names, xs, ys, scale
