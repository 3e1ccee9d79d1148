"""Free-swimming equations of motion: the base frame's six degrees of freedom under fluid forces and gravity.

Formulation (Nakashima et al. 2007's SWUM as a Newton-Euler tree; our statement of it). The base frame has position
r_b, Euler parameters p_b (body-to-global A_b, Eq. 4-1), velocity v_b and angular velocity w_b (GLOBAL components in
the state). Every body i moves relative to the base as prescribed (:class:`swimlib.simulation.bodies.ConeTree`):
COM d_i = A_b p_i, rotation A_i = A_b R_i. Its COM acceleration and angular acceleration are affine in the base
acceleration (a_b, alpha_b):

    a_i     = a_b + alpha_b x d_i + c_i,     c_i = w_b x (w_b x d_i) + 2 w_b x (A_b p_dot_i) + A_b p_ddot_i
    alpha_i = alpha_b + e_i,                 e_i = w_b x (A_b w_i) + A_b w_dot_i

and so is every plate centre k of body i (arm s_k = A_i s'_k, rho_k = d_i + s_k from the base origin):
a_k = a_b + alpha_b x rho_k + c_k, c_k = c_i + e_i x s_k + W_i x (W_i x s_k) with W_i = w_b + A_b w_i.

The Newton-Euler equations of all bodies, projected on the base's six velocities (the total force and the total
moment about the base origin), give

    (M_bb + M_added) [a_b; alpha_b] = Q_fluid(no added mass) + Q_added(c_k) + Q_gravity - sum_i J_i^T (M_i c_i + h_i)

with M_bb = sum_i J_i^T diag(m_i I, I_i) J_i, J_i = [[I, -[d_i x]], [0, I]], h_i = [0; W_i x I_i W_i] and I_i the
global inertia. The engine's added-mass force F_a,k = -M_k a_k (:func:`swimlib.swum.forces.added_mass_tensors`) is
linear in the acceleration, so its part in the unknown base acceleration goes to the left,
M_added = sum_k G_k^T M_k G_k, G_k = [I, -[rho_k x]] (implicit, never lagged by a step), and its part from c_k stays on
the right. Drag uses each plate's velocity relative to still water, buoyancy the submerged closed surface, the water
surface Z = 0, exactly as :func:`swimlib.swum.forces.fluid_forces` (one vectorised call over all plates per
right-hand side). Gravity acts on the bodies' COMs. Integration: classical fixed-step RK4 over the stroke cycle's
steps (the prescribed relative motion is tabulated at the half steps); the Euler parameters are renormalised after
every step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgesv as _gesv

from swimlib.errors import ConvergenceError, TrialError
from swimlib.multibody import euler
from swimlib.multibody.euler import skew
from swimlib.multibody.linalg import cross
from swimlib.swum.forces import COMPONENTS, PlateKernel, added_mass_tensors

#: stop when the base speed exceeds this (m/s): no human swims that fast; the simulation has diverged
MAX_SPEED_M_S = 5.0


@dataclass(frozen=True)
class Fluid:
    """Fluid and gravity parameters: rho = 0 switches the water off (no engine call), g = 0 gravity."""

    Cn: float = 1.077
    Ct: float = 0.036
    Ca: float = 0.651
    rho: float = 1000.0
    g: float = 9.81
    buoyancy: bool = True
    #: False removes the buoyancy's moment about the base origin along the base's head-ward long axis (the roll
    #: moment; SWUM: the whole-body COM and z_b) from the equations, keeping its force and its other moments - a
    #: numerical experiment (the recorded plate buoyancy is then not what the equations used)
    buoyancy_roll: bool = True


def _rot(p):
    """A(p) of one unit quaternion (3, 3), Eq. (4-1) (Python floats: 13 numbers, no array arithmetic)."""
    e0, e1, e2, e3 = p.tolist()
    return 2.0 * np.array([[e0 * e0 + e1 * e1 - 0.5, e1 * e2 - e0 * e3, e1 * e3 + e0 * e2],
                           [e1 * e2 + e0 * e3, e0 * e0 + e2 * e2 - 0.5, e2 * e3 - e0 * e1],
                           [e1 * e3 - e0 * e2, e2 * e3 + e0 * e1, e0 * e0 + e3 * e3 - 0.5]])


def _rows(arrays: dict) -> dict:
    """The same arrays with the vector components last: (3, P) -> (P, 3) views; (3, 3, P) axes -> e_depth,
    e_width, e_axis (P, 3)."""
    out = {}
    for key, value in arrays.items():
        if key == "axes":
            out["e_depth"], out["e_width"], out["e_axis"] = value[:, 0].T, value[:, 1].T, value[:, 2].T
        else:
            out[key] = value.T
    return out


def _skew3(v) -> np.ndarray:
    """[v x] of one 3-vector (3, 3)."""
    x, y, z = v.tolist()
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


class Equations:
    """Right-hand side of the free-swimming equations for one :class:`ConeTree` and :class:`Fluid`.

    ``evaluate(phase, y)`` -> (dy/dt, details). ``y`` = [r_b (3), p_b (4), v_b (3), w_b (3) global]; ``phase`` is the
    index into the tree's relative-motion tables.

    Fast path (``evaluate``): everything the prescribed relative motion fixes is tabulated per phase in the BASE
    frame when the equations are built, so a right-hand side rotates tables instead of looping over bodies:

    - per plate k: rho'_k (arm from the base origin), its base-frame rate u'_k and acceleration q'_k
      (u' = p_dot_i + w_i x s'_k, q' = p_ddot_i + w_dot_i x s'_k + w_i x (w_i x s'_k), s'_k = R_i s_k) and the
      axes e'_d, e'_w, e'_l. Globally rho_k = A_b rho'_k, v_k = v_b + w_b x rho_k + A_b u'_k and
      c_k = w_b x (w_b x rho_k) + 2 w_b x (A_b u'_k) + A_b q'_k (the c_k of the module notes).
    - the tree's mass matrix about the base origin in base axes, [[m I, -[m_p x]], [[m_p x], J]] with
      m_p = sum m_i p_i and J = sum (R_i I_i R_i^T + m_i (|p_i|^2 I - p_i p_i^T)) (the M_bb of the notes, rotated
      into the base frame, where it depends on the phase only);
    - the known inertial terms: sum_i m_i c'_i = w' x (w' x m_p) + 2 w' x sum m_i p_dot_i + sum m_i p_ddot_i and
      sum_i [p_i x m_i c'_i + I'_i e'_i + W'_i x I'_i W'_i] = w' x (Psi w' + k) + Lambda w' + kappa, w' = A_b^T w_b,
      W'_i = w' + w_i, e'_i = w' x w_i + w_dot_i, with the phase tables Psi = sum I'_i - sum m_i p_i p_i^T,
      k = sum I'_i w_i, Lambda = 2 (sum m_i p_i . p_dot_i) I - 2 sum m_i p_dot_i p_i^T - sum I'_i [w_i x]
      + sum [w_i x] I'_i and kappa = sum (m_i p_i x p_ddot_i + I'_i w_dot_i + w_i x I'_i w_i);
    - the added mass: G_k^T M_k G_k = s_k (U_k U_k^T + V_k V_k^T) with U_k = [b e_d; rho_k x b e_d],
      V_k = [a e_w; rho_k x a e_w], s_k = f_k Ca rho pi dl (the tensors of
      :func:`swimlib.swum.forces.added_mass_tensors`), so M_added = sum_k s_k T'_k with the 6 x 6 T'_k = U'_k U'_k^T
      + V'_k V'_k^T tabulated in base axes (with Ca rho pi dl: M_added is the fractions times one table).

    The right-hand side in base axes is then two products per stage: ``load_map f'`` (sum f' and sum rho' x f' of
    the plate forces f' in base axes) plus ``known_map [w' w'^T, w', g', 1]`` (the known inertial terms above with
    their sign, quadratic in w', and gravity's force and moment), both tables per phase. The 6 x 6 system is solved
    in base axes. ``evaluate_reference`` is the body-by-body formulation of the module
    notes (the same equations; the fast path equals it to round-off, see the tests).
    """

    def __init__(self, tree, fluid: Fluid):
        self.tree = tree
        self.fluid = fluid
        self.gravity = np.array([0.0, 0.0, -fluid.g])
        P = tree.plates
        self.host = P.host
        self.mass = tree.mass
        self.water = fluid.rho > 0
        self.roll_axis = 1 if tree.lhbm else 2                          # head-ward base axis: pelvis eta, SWUM z_b
        self.eye_mass = tree.mass.sum() * np.eye(3)
        self.G = np.zeros((P.n_plates, 3, 6))
        self.G[:, :, :3] = np.eye(3)
        self.relative = np.stack([tree.p, tree.p_dot, tree.p_ddot, tree.w, tree.w_dot], axis=1)   # (N, 5, B, 3)
        self.local = np.stack([P.centre_local, P.e_depth_local, P.e_width_local, P.e_axis_local], axis=-1)
        self._tabulate()
        if self.water:
            self.kernel = PlateKernel(P, Cn=fluid.Cn, Ct=fluid.Ct, Ca=fluid.Ca, rho=fluid.rho, g=fluid.g)

    def _tabulate(self):
        """The phase tables of the fast path (see the class notes)."""
        t, P, h = self.tree, self.tree.plates, self.tree.plates.host
        m = t.mass
        turned = t.R[:, h] @ self.local                                  # (N, P, 3, 4): s'_k and the axes, base
        s = turned[..., 0]
        wh, wdh = t.w[:, h], t.w_dot[:, h]
        rho = t.p[:, h] + s
        u = t.p_dot[:, h] + cross(wh, s)
        q = t.p_ddot[:, h] + cross(wdh, s) + cross(wh, cross(wh, s))
        ed, ew, el = turned[..., 1], turned[..., 2], turned[..., 3]
        # (N, 3, 6 P): components first, then rho, e_d, e_w, e_l, u, q of every plate
        self.plate_columns = np.ascontiguousarray(np.stack([rho, ed, ew, el, u, q], axis=1).transpose(0, 3, 1, 2)
                                                  ).reshape(t.n_phases, 3, -1)
        ue, we = P.semi_width[:, None] * ed, P.semi_depth[:, None] * ew                      # b e_d, a e_w
        Z = np.concatenate([np.concatenate([ue, cross(rho, ue)], axis=-1),
                            np.concatenate([we, cross(rho, we)], axis=-1)], axis=1)          # (N, 2P, 6)
        # per plate Ca rho pi dl (U U^T + V V^T) (N, P, 36): M_added = sum_k f_k (...)_k, one (P) x (P, 36) product
        outer = Z[..., :, None] * Z[..., None, :]
        scale = self.fluid.Ca * self.fluid.rho * np.pi * P.thickness
        self.added_outer = np.ascontiguousarray(((outer[:, :P.n_plates] + outer[:, P.n_plates:])
                                                 * scale[None, :, None, None]).reshape(t.n_phases, P.n_plates, 36))
        p, pd, pdd, w, wd = t.p, t.p_dot, t.p_ddot, t.w, t.w_dot
        I = t.R @ t.inertia_local[None] @ np.swapaxes(t.R, -1, -2)                           # (N, B, 3, 3) base
        eye = np.eye(3)
        self.m_p = np.einsum("b,nbk->nk", m, p)
        self.m_p_cross = skew(self.m_p)                                  # [m_p x] (N, 3, 3)
        self.m_pd = np.einsum("b,nbk->nk", m, pd)
        self.m_pdd = np.einsum("b,nbk->nk", m, pdd)
        S = np.einsum("b,nbi,nbj->nij", m, p, p)
        J = I.sum(axis=1) + np.einsum("b,nbk,nbk->n", m, p, p)[:, None, None] * eye - S
        mbb = np.zeros((t.n_phases, 6, 6))
        mbb[:, :3, :3] = m.sum() * eye
        mbb[:, :3, 3:] = -skew(self.m_p)
        mbb[:, 3:, :3] = skew(self.m_p)
        mbb[:, 3:, 3:] = J
        self.mbb = mbb
        Iw = np.einsum("nbij,nbj->nbi", I, w)
        W = skew(w)
        self.psi = I.sum(axis=1) - S
        self.k_iw = Iw.sum(axis=1)
        sigma = np.einsum("b,nbk,nbk->n", m, p, pd)
        self.lam = (2.0 * sigma[:, None, None] * eye - 2.0 * np.einsum("b,nbi,nbj->nij", m, pd, p)
                    - (I @ W).sum(axis=1) + (W @ I).sum(axis=1))
        self.kappa = (np.einsum("b,nbk->nk", m, cross(p, pdd)) + np.einsum("nbij,nbj->ni", I, wd)
                      + cross(w, Iw).sum(axis=1))
        # the base-axes right-hand side as two products per stage: rhs = load_map f' + known_map [w' w'^T, w', g', 1]
        # (f' (3, P) the plate forces in base axes; known_map holds -(inertial terms) and gravity's force and moment)
        n_p = P.n_plates
        load_map = np.zeros((t.n_phases, 6, 3, n_p))
        load_map[:, :3] = np.eye(3)[None, :, :, None]                                      # sum f'
        load_map[:, 3:] = np.transpose(skew(rho), (0, 2, 3, 1))                            # sum rho' x f'
        self.load_map = load_map.reshape(t.n_phases, 6, 3 * n_p)
        lc = np.zeros((3, 3, 3))                                         # Levi-Civita: (a x b)_i = lc_ijk a_j b_k
        lc[0, 1, 2] = lc[1, 2, 0] = lc[2, 0, 1] = 1.0
        lc[0, 2, 1] = lc[2, 1, 0] = lc[1, 0, 2] = -1.0
        known = np.zeros((t.n_phases, 6, 16))
        # linear: -(w' x (w' x m_p) + 2 w' x m_pd + m_pdd) + M g', with w' x (w' x m) = w' (w'.m) - m |w'|^2
        known[:, :3, :9] = -(np.einsum("ij,nk->nijk", eye, self.m_p) - np.einsum("ni,jk->nijk", self.m_p, eye)
                             ).reshape(t.n_phases, 3, 9)
        known[:, :3, 9:12] = 2.0 * skew(self.m_pd)                       # -(2 w' x m_pd) = 2 [m_pd x] w'
        known[:, :3, 12:15] = m.sum() * eye
        known[:, :3, 15] = -self.m_pdd
        # angular: -(w' x (Psi w' + k) + Lambda w' + kappa) + [m_p x] g'
        known[:, 3:, :9] = -np.einsum("ijl,nlk->nijk", lc, self.psi).reshape(t.n_phases, 3, 9)
        known[:, 3:, 9:12] = skew(self.k_iw) - self.lam
        known[:, 3:, 12:15] = self.m_p_cross
        known[:, 3:, 15] = -self.kappa
        self.known_map = known

    # ------------------------------------------------------------------------------------------------ fast path
    def plate_kinematics(self, phase, y):
        """Global plate kinematics from the tables, vector components first (3, P): centres, arms rho_k, the axes
        (3, 3, P) (``axes[:, k]`` = e_d, e_w, e_l), velocities and known acceleration parts c_k; and A_b."""
        A = _rot(y[3:7])
        table = (A @ self.plate_columns[phase]).reshape(3, 6, -1)        # one (3 x 3) (3 x 6 P) product
        rho, u = table[:, 0], table[:, 4]
        W = _skew3(y[10:13])
        wr = W @ rho                                                      # w_b x rho_k
        return A, {"centre": y[0:3, None] + rho, "rho": rho, "axes": table[:, 1:4],
                   "velocity": y[7:10, None] + wr + u, "c": W @ (wr + 2.0 * u) + table[:, 5]}

    def evaluate(self, phase, y, details: bool = True):
        """(dy/dt, details) at ``phase`` and state ``y``; ``details`` (what :meth:`full_record` needs: the plate
        kinematics and forces (P, 3), fractions, the base acceleration, the base-axes system) only when asked."""
        if not np.isfinite(y).all():                                    # the engine gets no PlateMotion checks
            raise TrialError("the base state is not finite")
        A, pl = self.plate_kinematics(phase, y)
        forces, fraction = self.plate_fluid_components(pl)
        AT = A.T
        wp = AT @ y[10:13]                                               # base angular velocity in base axes
        known = np.empty(16)                                             # [w' w'^T, w', g' (gravity), 1]
        known[:9] = np.outer(wp, wp).ravel()
        known[9:12] = wp
        known[12:15] = -self.fluid.g * AT[:, 2]
        known[15] = 1.0
        rhs = self.known_map[phase] @ known
        system = self.mbb[phase]
        if fraction is not None:
            f_plate = forces["normal"] + forces["tangential"] + forces["added_mass"] + forces["buoyancy"]
            rhs += self.load_map[phase] @ (AT @ f_plate).ravel()          # sum f', sum rho' x f' (base axes)
            if not self.fluid.buoyancy_roll:
                rhs[3 + self.roll_axis] -= A[:, self.roll_axis] @ cross(pl["rho"].T, forces["buoyancy"].T).sum(axis=0)
            system = system + (fraction @ self.added_outer[phase]).reshape(6, 6)
        _, _, acc_base, info = _gesv(system, rhs)                       # LAPACK directly: 6 x 6, no wrapper cost
        if info != 0:
            raise ConvergenceError(f"free-swimming equations: the 6 x 6 mass matrix is singular (LAPACK info {info})")
        acc = (A @ acc_base.reshape(2, 3).T).T.reshape(6)               # linear, angular: global
        if not details:
            return self._derivative(y, acc), None
        return self._derivative(y, acc), {"phase": phase, "y": y, "plates": _rows(pl), "forces": _rows(forces),
                                           "fraction": fraction, "acc": acc, "system_base": system,
                                           "rhs_base": rhs}

    def plate_fluid_components(self, pl):
        """Engine forces per plate (3, P) on the known accelerations c_k (added mass of c_k only) and the
        submerged fractions (P,), components first; ``(zero forces, None)`` without water."""
        if not self.water:
            zero = np.zeros_like(pl["centre"])
            return {c: zero for c in COMPONENTS}, None
        forces, fraction = self.kernel.components(pl["centre"], pl["axes"], pl["velocity"], pl["c"])
        if not self.fluid.buoyancy:
            forces["buoyancy"] = np.zeros_like(forces["buoyancy"])
        return forces, fraction

    def plate_fluid(self, pl):
        """:meth:`plate_fluid_components` for plate kinematics with the components last (P, 3) (the
        body-by-body reference): forces (P, 3) and fractions (P,)."""
        axes = np.stack([pl["e_depth"].T, pl["e_width"].T, pl["e_axis"].T], axis=1)
        forces, fraction = self.plate_fluid_components({"centre": pl["centre"].T, "axes": axes,
                                                        "velocity": pl["velocity"].T, "c": pl["c"].T})
        return _rows(forces), fraction

    @staticmethod
    def _derivative(y, acc):
        e0, e1, e2, e3 = y[3:7].tolist()
        w0, w1, w2 = y[10:13].tolist()
        dy = np.empty(13)
        dy[0:3] = y[7:10]
        dy[3:7] = (-0.5 * (w0 * e1 + w1 * e2 + w2 * e3),                # p_dot = 1/2 (0, w) * p (w global)
                   0.5 * (w0 * e0 + w1 * e3 - w2 * e2),
                   0.5 * (w1 * e0 + w2 * e1 - w0 * e3),
                   0.5 * (w2 * e0 + w0 * e2 - w1 * e1))
        dy[7:13] = acc
        return dy

    def full_record(self, details):
        """Everything recorded at an output step once the base acceleration is known: body COM ``x``, rotation
        ``A``, velocity ``v``, angular velocity ``w``, COM acceleration ``a`` and angular acceleration ``alpha``
        (B, ...) global; plate ``centre``, ``velocity`` (P, 3), ``fraction`` (P,) and the fluid ``forces`` with the
        complete added-mass force -M_k a_k (P, 3)."""
        full = self.full_records([details])
        return {k: ({c: f[0] for c, f in v.items()} if k == "forces" else v[0]) for k, v in full.items()}

    def full_records(self, steps):
        """:meth:`full_record` of many output steps (their ``details`` from :meth:`evaluate`) in one batch: the
        same keys with a leading axis over the steps."""
        b = self.bodies(np.array([s["phase"] for s in steps]), np.array([s["y"] for s in steps]))
        # the (P, 3) arrays of the details are transposed views of (3, P) ones: stack those, transpose once
        stack = lambda arrays: np.ascontiguousarray(np.stack([a.T for a in arrays]).transpose(0, 2, 1))  # noqa: E731
        plates = {k: stack([s["plates"][k] for s in steps])
                  for k in ("centre", "rho", "e_depth", "e_width", "velocity", "c")}
        water = steps[0]["fraction"] is not None
        forces = {c: stack([s["forces"][c] for s in steps]) for c in COMPONENTS if c != "added_mass" or not water}
        acc = np.array([s["acc"] for s in steps])
        a_lin, alpha = acc[:, None, :3], acc[:, None, 3:]
        rho = plates["rho"]
        a_body = a_lin + cross(np.broadcast_to(alpha, b["d"].shape), b["d"]) + b["c"]
        if water:
            fraction = np.array([s["fraction"] for s in steps])
            # -M_k a_k with the complete plate acceleration a_k (added_mass_tensors' M_k, applied without forming it)
            a_plate = a_lin + cross(np.broadcast_to(alpha, rho.shape), rho) + plates["c"]
            first = lambda x: np.moveaxis(x, -1, 0)                              # noqa: E731  (n, P, 3) -> (3, n, P)
            axes = np.stack([first(plates["e_depth"]), first(plates["e_width"])], axis=1)
            forces["added_mass"] = np.moveaxis(self.kernel.added_mass(axes, first(a_plate), fraction), 0, -1)
        else:
            fraction = np.zeros(rho.shape[:2])
        return {"x": b["x"], "A": b["A"], "v": b["v"], "w": b["w"], "a": a_body, "alpha": alpha + b["e"],
                "centre": plates["centre"], "velocity": plates["velocity"], "fraction": fraction, "forces": forces}

    # ------------------------------------------------------------------------------------ body-by-body reference
    def bodies(self, phase, y):
        """Global body COMs x_i, rotations A_i, velocities, angular velocities, and the known parts c_i, e_i: of one
        state (``phase``, ``y`` (13,)) as (B, ...) arrays, or of many (``phase`` (n,), ``y`` (n, 13)) as (n, B, ...)."""
        t = self.tree
        y = np.asarray(y, float)
        r, p, v, w = y[..., None, 0:3], y[..., 3:7], y[..., None, 7:10], y[..., None, 10:13]
        A = _rot(p) if y.ndim == 1 else euler.rotation_matrix(p)
        # (..., 5, B, 3): p, p_dot, p_ddot, w, w_dot in global axes
        rel = self.relative[phase] @ np.swapaxes(A, -1, -2)[..., None, :, :]
        d, u, acc, wr, wdr = np.moveaxis(rel, -3, 0)
        Ai = A[..., None, :, :] @ t.R[phase]
        wb = np.broadcast_to(w, d.shape)
        wi = w + wr
        w_d = cross(wb, d)
        vi = v + w_d + u
        c = cross(wb, w_d + 2.0 * u) + acc
        e = cross(wb, wr) + wdr
        return {"A_base": A, "x": r + d, "d": d, "A": Ai, "v": vi, "w": wi, "c": c, "e": e}

    def plates(self, b):
        """Plate centres, axes, velocities and known acceleration parts c_k (global), arms rho_k from the base."""
        h = self.host
        turned = b["A"][h] @ self.local                                 # (P, 3, 4): arm s_k and the three axes
        s = turned[..., 0]
        wh = b["w"][h]
        w_s = cross(wh, s)
        return {"centre": b["x"][h] + s, "rho": b["d"][h] + s, "e_depth": turned[..., 1],
                "e_width": turned[..., 2], "e_axis": turned[..., 3], "velocity": b["v"][h] + w_s,
                "c": b["c"][h] + cross(b["e"][h], s) + cross(wh, w_s)}

    def evaluate_reference(self, phase, y):
        """The right-hand side body by body, as the module notes write it (per-body Newton-Euler terms, the
        added-mass tensors M_k assembled plate by plate): the oracle of the fast :meth:`evaluate`."""
        b = self.bodies(phase, y)
        pl = self.plates(b)
        forces, fraction = self.plate_fluid(pl)
        if fraction is None:
            M = np.zeros((len(pl["rho"]), 3, 3))
        else:
            M = added_mass_tensors(self.tree.plates, pl["e_depth"][None], pl["e_width"][None], fraction[None],
                                   Ca=self.fluid.Ca, rho=self.fluid.rho)[0]
        m = self.mass
        d, A = b["d"], b["A"]
        I_global = A @ self.tree.inertia_local @ np.swapaxes(A, -1, -2)
        # mass matrix of the tree projected on the base: sum_i J_i^T diag(m_i, I_i) J_i
        mbb = np.zeros((6, 6))
        mbb[:3, :3] = self.eye_mass
        md = m @ d
        mbb[:3, 3:] = -skew(md)
        mbb[3:, :3] = -mbb[:3, 3:]
        mbb[3:, 3:] = I_global.sum(axis=0) + (m @ (d * d).sum(axis=1)) * np.eye(3) - (m[:, None] * d).T @ d
        # added mass: sum_k G_k^T M_k G_k, G_k = [I, -[rho_k x]] (one matrix product over all plates)
        G = self.G
        G[:, :, 3:] = -skew(pl["rho"])
        flat = G.reshape(-1, 6)
        madd = flat.T @ (M @ G).reshape(-1, 6)
        # right-hand side: external forces and the known (prescribed + velocity) inertial terms
        f_plate = forces["normal"] + forces["tangential"] + forces["added_mass"] + forces["buoyancy"]
        f_body = m[:, None] * self.gravity[None]
        inertial = m[:, None] * b["c"]
        gyro = (I_global @ b["e"][..., None])[..., 0] + cross(b["w"], (I_global @ b["w"][..., None])[..., 0])
        rhs = np.empty(6)
        rhs[:3] = f_plate.sum(axis=0) + f_body.sum(axis=0) - inertial.sum(axis=0)
        rhs[3:] = (cross(pl["rho"], f_plate).sum(axis=0) + cross(d, f_body - inertial).sum(axis=0)
                   - gyro.sum(axis=0))
        if not self.fluid.buoyancy_roll and fraction is not None:
            head = b["A_base"][:, self.roll_axis]
            rhs[3:] -= head * (head @ cross(pl["rho"], forces["buoyancy"]).sum(axis=0))
        acc = np.linalg.solve(mbb + madd, rhs)
        return self._derivative(y, acc), {"phase": phase, "y": y, "plates": pl, "forces": forces,
                                           "fraction": fraction, "acc": acc}


def initial_state(position, rotation, velocity, angular_velocity_local) -> np.ndarray:
    """State vector from the base origin (global), rotation (body-to-global 3x3), velocity (global) and angular
    velocity in the BASE frame (Swumsuit's iniavel is given in the body frame, Table C-4)."""
    rotation = np.asarray(rotation, float)
    y = np.empty(13)
    y[0:3] = position
    y[3:7] = euler.from_matrix(rotation[None])[0]
    y[7:10] = velocity
    y[10:13] = rotation @ np.asarray(angular_velocity_local, float)
    return y


def zero_momentum_state(tree, y, phase: int = 0) -> np.ndarray:
    """``y`` with the base velocity and angular velocity that make the whole tree's linear and angular momentum zero
    at ``phase`` (the prescribed relative motion carries momentum; the base twist cancels it):
    M_bb [v_b; w_b] = -sum_i J_i^T diag(m_i, I_i) [A_b p_dot_i; A_b w_i]."""
    eq = Equations(tree, Fluid(rho=0.0, g=0.0))
    y = np.asarray(y, float).copy()
    y[7:13] = 0.0
    b = eq.bodies(phase, y)
    m, d, A = tree.mass, b["d"], b["A"]
    I = A @ tree.inertia_local @ np.swapaxes(A, -1, -2)
    mbb = np.zeros((6, 6))
    mbb[:3, :3] = m.sum() * np.eye(3)
    md = (m[:, None] * d).sum(axis=0)
    mbb[:3, 3:], mbb[3:, :3] = -skew(md), skew(md)
    D = skew(d)
    mbb[3:, 3:] = I.sum(axis=0) - np.einsum("b,bij,bjk->ik", m, D, D)
    lin = m[:, None] * b["v"]                                       # v_i = A_b p_dot_i with the base at rest
    ang = cross(d, lin) + (I @ b["w"][..., None])[..., 0]
    y[7:13] = -np.linalg.solve(mbb, np.concatenate([lin.sum(axis=0), ang.sum(axis=0)]))
    return y


def check_state(y, step: int, time_s: float, height_m: float, lowest_z: float):
    """ConvergenceError naming the step and time when the state is not finite, the base speed exceeds
    :data:`MAX_SPEED_M_S` or the whole body is above the water by more than its height."""
    where = f"at step {step} (t = {time_s:.4f} s)"
    if not np.all(np.isfinite(y)):
        raise ConvergenceError(f"free-swimming simulation diverged {where}: the state is not finite")
    speed = float(np.linalg.norm(y[7:10]))
    if speed > MAX_SPEED_M_S:
        raise ConvergenceError(f"free-swimming simulation diverged {where}: base speed {speed:.2f} m/s exceeds "
                               f"{MAX_SPEED_M_S} m/s")
    if lowest_z > height_m:
        raise ConvergenceError(f"free-swimming simulation diverged {where}: the whole body is {lowest_z:.2f} m above "
                               f"the water surface, more than its height {height_m:.2f} m")
