"""The tree solve of Eq. (4-25) with vector components first: the fast path of :mod:`swimlib.multibody.dynamics`.

Arrays are laid out (component, body or joint, frame), e.g. ``(3, n_bodies, n)``, so that every 3 x 3 product is
three elementwise terms over long contiguous rows (numpy is slow on the (n, bodies, 3) layout when it broadcasts:
the innermost loop is then 3 long). The kinematics-only half of the solve (the plan, the inverses of the distal
rotational blocks W, the Jacobian blocks reordered, the relative rotations and torque axes) is computed on the first
solve of a :class:`~swimlib.multibody.kinematics.SystemBlocks` and kept on it: every later inverse dynamics on the
same kinematics (a sweep or an uncertainty study over the fluid coefficients) reuses it.

Block layout built by :func:`swimlib.multibody.kinematics.system_blocks`: ``J_dist = [[-I, Q], [0, W]]``,
``J_prox = [[I, P], [0, V]]`` per joint (3 position rows first, rotational rows without rdot terms) and
``[[I, 0], [0, B]]`` for the prescribed base. From the extremities, a joint's multipliers follow from its distal
body's 6 equations once its children's reactions are added: ``lambda_pos = -f_r``,
``lambda_rot = W^-T (f_omega + Q^T f_r)``; then ``f_prox += [f_r; -(V^T lambda_rot - P^T f_r)]``; the base last,
``lambda_base = [f_r; B^-T f_omega]``. The moment of a joint's reaction on its distal body about the body's COM (local)
is ``-f_omega``, the subtree's accumulated rotational load.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from swimlib.multibody import euler
from swimlib.multibody.linalg import inv3


# ------------------------------------------------------------------------------------------- layout and kernels
def first(x):
    """(n, m, k) -> (k, m, n) contiguous: components first, frames last."""
    return np.ascontiguousarray(np.transpose(x, (2, 1, 0)))


#: (k, m, n) -> (n, m, k) contiguous: the inverse of :func:`first`, which is its own inverse
last = first


def mtv(m, v):
    """``m^T v`` for components-first 3x3 blocks m (3, 3, ...) and vectors v (3, ...)."""
    return m[0] * v[0] + m[1] * v[1] + m[2] * v[2]


def mv(m, v):
    """``m v`` for components-first 3x3 blocks m (3, 3, ...) and vectors v (3, ...)."""
    return m[:, 0] * v[0] + m[:, 1] * v[1] + m[:, 2] * v[2]


def cross(a, b):
    """``a x b`` of components-first vectors (3, ...)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


def blocks_first(m, order=None):
    """(n, joints, 3, 3) -> (3, 3, joints, n) contiguous, the joints in ``order`` (all when None)."""
    t = np.transpose(m, (2, 3, 1, 0))
    return np.ascontiguousarray(t if order is None else t[:, :, order])


def inv3_first(c):
    """Inverse of components-first 3x3 blocks (3, 3, ...) by the adjugate (non-finite where singular)."""
    a, b, cc, d, e, f, g, h, i = c[0, 0], c[0, 1], c[0, 2], c[1, 0], c[1, 1], c[1, 2], c[2, 0], c[2, 1], c[2, 2]
    A_, B_, C_ = e * i - f * h, f * g - d * i, d * h - e * g
    out = np.empty(c.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = 1.0 / (a * A_ + b * B_ + cc * C_)
        out[0, 0], out[0, 1], out[0, 2] = A_ * r, (cc * h - b * i) * r, (b * f - cc * e) * r
        out[1, 0], out[1, 1], out[1, 2] = B_ * r, (a * i - cc * g) * r, (cc * d - a * f) * r
        out[2, 0], out[2, 1], out[2, 2] = C_ * r, (b * g - a * h) * r, (a * e - b * d) * r
    return out


# ------------------------------------------------------------------------------------- per-kinematics factors
@lru_cache(maxsize=32)
def tree_plan(proximal, distal, levels, n_bodies):
    """Joints in level order (deepest first): per level the slice into that order, the distal bodies' slice and the
    proximal bodies (positions in the same body order); ``position`` of every joint in that order (cached per model
    layout). None when the joints are not a tree rooted at body 0."""
    order = np.concatenate([np.array(lev, dtype=int) for lev in levels])
    # bodies in the same order (base first, then each joint's distal body): a level's distal bodies are a slice
    body_order = np.array([0] + [distal[k] for k in order])
    if sorted(body_order.tolist()) != list(range(n_bodies)):
        return None
    body_position = np.empty(n_bodies, dtype=int)
    body_position[body_order] = np.arange(n_bodies)
    out, start = [], 0
    for lev in levels:
        sl = slice(start, start + len(lev))
        out.append((sl, slice(start + 1, start + 1 + len(lev)), [int(body_position[proximal[k]]) for k in lev]))
        start += len(lev)
    position = np.empty(len(order), dtype=int)
    position[order] = np.arange(len(order))
    return {"order": order, "position": position, "body_order": body_order, "levels": out}


def factors(blocks, levels, structured):
    """The kinematics-only half of the solve, kept on ``blocks``: ``plan``, ``W_inv``, ``Q``, ``P``, ``V``
    (3, 3, joints, n) in level order, ``B_inv`` (3, 3, n) of the base or None; None when ``structured`` is False,
    the joints are not a tree from body 0 or a W is singular (the caller's generic solve then). ``levels``:
    :func:`swimlib.multibody.kinematics.tree_levels` (joint indices per depth, deepest first)."""
    cached = getattr(blocks, "_tree_factors", None)
    if cached is not None:
        return cached or None
    out = False
    plan = None
    if structured:
        plan = tree_plan(tuple(int(b) for b in blocks.proximal), tuple(int(b) for b in blocks.distal),
                         tuple(tuple(int(k) for k in lev) for lev in levels), len(blocks.proximal) + 1)
    if plan is not None:
        order = plan["order"]
        W_inv = inv3_first(blocks_first(blocks.dist_rot_w, order))
        if np.all(np.isfinite(W_inv)):
            out = {"plan": plan, "W_inv": W_inv, "Q": blocks_first(blocks.dist_pos_w, order),
                   "P": blocks_first(blocks.prox_pos_w, order), "V": blocks_first(blocks.prox_rot_w, order),
                   "B_inv": _base_inverse(blocks.base.jac_j)}
    blocks._tree_factors = out
    return out or None


def _base_inverse(J):
    """``B^-1`` components first (3, 3, n) when the base block (n, 6, 6) is ``[[I, 0], [0, B]]``, else None."""
    if not (np.any(J[:, :3, 3:]) or np.any(J[:, 3:, :3])) and np.all(J[:, :3, :3] == np.eye(3)):
        B_inv, _ = inv3(J[:, 3:, 3:])
        if np.all(np.isfinite(B_inv)):
            return np.ascontiguousarray(np.transpose(B_inv, (1, 2, 0)))
    return None


@lru_cache(maxsize=32)
def torque_layout(sequences):
    """For a tuple of joint sequences: the index of each joint's first and last axis, the spherical joints, the
    sign of their middle axis and their last unit axis (cached per model layout)."""
    first_axis = np.array(["xyz".index(s[0]) for s in sequences])
    last_axis = np.array(["xyz".index(s[-1]) for s in sequences])
    sph = np.array([k for k, s in enumerate(sequences) if len(s) == 3], dtype=int)
    sign = np.array([np.dot(np.cross(euler.unit_axis(sequences[k][2]), euler.unit_axis(sequences[k][0])),
                            euler.unit_axis(sequences[k][1])) for k in sph])
    return first_axis, last_axis, sph, sign, np.eye(3)[last_axis[sph]] if sph.size else np.zeros((0, 3))


def load_geometry(blocks, A, sequences):
    """What the joint loads need from the kinematics alone, kept on ``blocks`` for ``sequences``: ``A_j``
    (3, 3, joints, n) the distal rotations, ``R_rel = A_i^T A_j`` and, for the spherical joints, the middle axis of
    the sequence in distal coordinates ``mid`` (3, n_spherical, n) (unit, signed as
    ``euler.sequence_axes_from_rotation``), all components first in ``system.joints`` order."""
    cached = getattr(blocks, "_load_geometry", None)
    n = A.shape[0]
    if cached is not None and cached[0] == sequences and cached[1]["A_j"].shape[-1] == n:
        return cached[1]
    A_i, A_j = blocks_first(A[:, blocks.proximal]), blocks_first(A[:, blocks.distal])
    R_rel = np.empty(A_j.shape)
    for k in range(3):
        R_rel[:, k] = mtv(A_i, A_j[:, k])                   # column k: A_i^T (column k of A_j)
    first_axis, _, sph, sign, e_last = torque_layout(sequences)
    geometry = {"A_j": A_j, "R_rel": R_rel, "mid": None}
    if sph.size:
        axis_first = R_rel[first_axis[sph], :, sph].transpose(1, 0, 2)   # (3, n_sph, n): the proximal first axis
        mid = cross(e_last.T[:, :, None], axis_first)
        mid *= sign[:, None] / np.sqrt((mid * mid).sum(axis=0))
        geometry["mid"] = mid
    blocks._load_geometry = (sequences, geometry)
    return geometry


# ------------------------------------------------------------------------------------------------- the solve
def solve(f, fac, moments: bool):
    """Multipliers from the generalised loads ``f`` (6, n_bodies, n) (``g - M qddot``, components first):
    ``(lam_joints, moment_com, base_rhs)``: (6, joints, n) and (3, joints, n) in ``system.joints`` order (the
    reaction moment on each distal body about its COM, local; None unless ``moments``) and the base body's
    accumulated load (6, n), the right-hand side of its rows ``J_base^T lambda_base = base_rhs``."""
    plan, W_inv, Qc, Pc, Vc = fac["plan"], fac["W_inv"], fac["Q"], fac["P"], fac["V"]
    body_order = plan["body_order"]
    f_r, f_w = f[:3, body_order], f[3:, body_order]                 # copies: the loads accumulate in them
    nj, n = Qc.shape[2], f.shape[-1]
    lam = np.empty((6, nj, n))                                      # joints in level order
    for sl, dist, proximal in plan["levels"]:
        fr, fw = f_r[:, dist], f_w[:, dist]                          # views (dist is a slice)
        lam_rot = mtv(W_inv[:, :, sl], fw + mtv(Qc[:, :, sl], fr))
        lam[:3, sl] = -fr
        lam[3:, sl] = lam_rot
        contrib_w = mtv(Vc[:, :, sl], lam_rot) - mtv(Pc[:, :, sl], fr)
        for col, body in enumerate(proximal):   # each joint's subtree load onto its proximal body
            f_r[:, body] += fr[:, col]
            f_w[:, body] -= contrib_w[:, col]
    position = plan["position"]
    moment_com = -f_w[:, 1:][:, position] if moments else None     # distal bodies follow the joints' order
    return lam[:, position], moment_com, np.concatenate([f_r[:, 0], f_w[:, 0]])


def joint_loads(geometry, layout, force, moment_com, s_distal):
    """``(moment_proximal, tau)`` (3, joints, n): the net moment of each joint about its centre in the proximal
    frame, and the projections of the distal-frame moment on the axes of the joint's sequence (first, middle, last)
    from the distal body's reaction ``force`` (global) and ``moment_com`` (local, about its COM) (3, joints, n);
    ``s_distal`` (3, joints) the joint centres in the distal frames. ``layout``: :func:`torque_layout`."""
    m_distal = moment_com - cross(s_distal[:, :, None], mtv(geometry["A_j"], force))
    moment_prox = mv(geometry["R_rel"], m_distal)
    first_axis, last_axis, sph, _, _ = layout
    cols = np.arange(force.shape[1])
    tau = np.empty(force.shape)
    tau[0] = moment_prox[first_axis, cols]
    tau[2] = m_distal[last_axis, cols]
    if sph.size:
        tau[1, sph] = (geometry["mid"] * m_distal[:, sph]).sum(axis=0)
    return moment_prox, tau
