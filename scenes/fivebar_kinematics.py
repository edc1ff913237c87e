"""Kinematics of device A, the five-bar linkage: assembly, IK, Jacobian and inertia.

World frame (m, rad, counter-clockwise positive): x to the right, y away
from the bases. The two actuated base joints sit *behind* the workspace at
`(-d/2, y_b)` and `(+d/2, y_b)` with `y_b < 0`; the workspace origin (0, 0)
is where the paper quotes inertia and friction, so the spec's coordinates
(P_c = (0, -0.05) m, the Lissajous centred at (0, -0.06) m) are used as is.

Joint angles:
    q1, q2   absolute angles of the left / right proximal link from +x (actuated)
    q3, q4   angles of the left / right distal link relative to its proximal
             link (passive elbows)
Working mode: elbows out (left elbow left of the left base, right elbow
right of the right base) and the tool on the far side of the elbows
(larger y). The pinocchio model (`scenes.fivebar_model`) is two RZ-RZ
branches, joint order (q1, q3, q2, q4), with one tool frame at the tip of
each branch; the loop closes where the two tips coincide. The numbers are
`scenes.fivebar_config.FiveBarConfig`.

The hot path (`fk`, `jacobian`) uses pure-Python floats plus two pinocchio
frame Jacobians: numpy on 2-vectors costs microseconds per call.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .fivebar_config import FiveBarConfig, Mat2, Vec2
from .fivebar_model import build_model


class FiveBarKinematics:
    """Closed-form assembly + pinocchio Jacobians and inertia of the five-bar."""

    def __init__(self, config: FiveBarConfig | None = None) -> None:
        self.config = c = config or FiveBarConfig()
        self._l1 = c.proximal_length
        self._l2 = c.distal_length
        self._ax1 = -0.5 * c.base_spacing
        self._ax2 = 0.5 * c.base_spacing
        self._ay = c.base_y
        self.model, self.tip_frames = build_model(c)
        self.data = self.model.createData()
        self._world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    # -- positions ---------------------------------------------------------
    def base_points(self) -> tuple[Vec2, Vec2]:
        """Left and right base joint (m)."""
        return (self._ax1, self._ay), (self._ax2, self._ay)

    def elbows(self, q1: float, q2: float) -> tuple[Vec2, Vec2]:
        """Left and right elbow (m) for base angles q1, q2 (rad)."""
        l1 = self._l1
        return (
            (self._ax1 + l1 * math.cos(q1), self._ay + l1 * math.sin(q1)),
            (self._ax2 + l1 * math.cos(q2), self._ay + l1 * math.sin(q2)),
        )

    def assemble(self, q1: float, q2: float) -> tuple[float, float, float, float]:
        """Close the loop for base angles q1, q2 (rad) in the working mode.

        Returns (x, y, q3, q4): tool position (m) and elbow angles in
        (-pi, pi] (rad). ValueError if the linkage cannot assemble.
        """
        l1, l2 = self._l1, self._l2
        c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
        e1x, e1y = self._ax1 + l1 * c1, self._ay + l1 * s1
        e2x, e2y = self._ax2 + l1 * c2, self._ay + l1 * s2
        vx, vy = e2x - e1x, e2y - e1y
        h2 = l2 * l2 / (vx * vx + vy * vy) - 0.25
        if not h2 > 0.0:
            raise ValueError(f"five-bar cannot assemble at q = ({q1!r}, {q2!r})")
        h = math.sqrt(h2)  # height over |E1E2|; the tool is on the left normal of E1->E2
        x = 0.5 * (e1x + e2x) - h * vy
        y = 0.5 * (e1y + e2y) + h * vx
        # distal angle minus proximal angle, via atan2 of (cross, dot)
        d1x, d1y, d2x, d2y = x - e1x, y - e1y, x - e2x, y - e2y
        q3 = math.atan2(c1 * d1y - s1 * d1x, c1 * d1x + s1 * d1y)
        q4 = math.atan2(c2 * d2y - s2 * d2x, c2 * d2x + s2 * d2y)
        return x, y, q3, q4

    def fk(self, q1: float, q2: float) -> Vec2:
        """Tool position (m) in the working mode; ValueError if it cannot assemble."""
        x, y, _, _ = self.assemble(q1, q2)
        return (x, y)

    def passive(self, q1: float, q2: float) -> Vec2:
        """Elbow angles (q3, q4) in (-pi, pi] that close the loop (rad)."""
        _, _, q3, q4 = self.assemble(q1, q2)
        return (q3, q4)

    def full_q(self, q1: float, q2: float) -> np.ndarray:
        """Pinocchio configuration (q1, q3, q2, q4) of the closed loop."""
        q3, q4 = self.passive(q1, q2)
        return np.array((q1, q3, q2, q4))

    def ik(self, x: float, y: float) -> Vec2:
        """Base angles (q1, q2) putting the tool at (x, y) in the working mode."""
        l1, l2 = self._l1, self._l2
        out = []
        for ax, sign in ((self._ax1, 1.0), (self._ax2, -1.0)):
            dx, dy = x - ax, y - self._ay
            r = math.hypot(dx, dy)
            c = (l1 * l1 + r * r - l2 * l2) / (2.0 * l1 * r) if r > 0.0 else 2.0
            if not -1.0 <= c <= 1.0:
                raise ValueError(f"({x!r}, {y!r}) m is out of reach of the five-bar")
            out.append(math.atan2(dy, dx) + sign * math.acos(c))
        return out[0], out[1]

    def within_limits(self, q1: float, q2: float) -> bool:
        """True when (q1, q2) and the elbows it implies are inside the end stops."""
        c = self.config
        try:
            q3, q4 = self.passive(q1, q2)
        except ValueError:
            return False
        return all(
            lo <= v <= hi
            for v, (lo, hi) in (
                (q1, c.q1_limits),
                (q2, c.q2_limits),
                (q3, c.q3_limits),
                (q4, c.q4_limits),
            )
        )

    # -- pinocchio ---------------------------------------------------------
    def branch_tips(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tips of the left and right branch (x, y) for a full configuration q."""
        pin.framesForwardKinematics(self.model, self.data, q)
        f1, f2 = self.tip_frames
        return (
            self.data.oMf[f1].translation[:2].copy(),
            self.data.oMf[f2].translation[:2].copy(),
        )

    def closure_residual(self, q: np.ndarray) -> np.ndarray:
        """Left tip minus right tip (m): zero when the loop is closed."""
        t1, t2 = self.branch_tips(q)
        return t1 - t2

    def solve_passive(
        self, q1: float, q2: float, guess: Vec2 | None = None, tol: float = 1e-13
    ) -> Vec2:
        """Elbow angles (q3, q4) closing the loop, by Newton on the pinocchio model.

        The general-purpose counterpart of `assemble` (which is closed form):
        r(q_p) = tip1 - tip2, dq_p = -Jc_p^-1 r. `guess` defaults to the
        elbows at the workspace origin, which selects the working mode.
        """
        m, d = self.model, self.data
        f1, f2 = self.tip_frames
        q3, q4 = guess if guess is not None else self.passive(*self.ik(0.0, 0.0))
        for _ in range(50):
            q = np.array((q1, q3, q2, q4))
            pin.computeJointJacobians(m, d, q)
            pin.updateFramePlacements(m, d)
            r = d.oMf[f1].translation[:2] - d.oMf[f2].translation[:2]
            if float(np.hypot(*r)) < tol:
                return (_wrap(q3), _wrap(q4))
            j1 = pin.getFrameJacobian(m, d, f1, self._world)
            j2 = pin.getFrameJacobian(m, d, f2, self._world)
            jc_p = np.column_stack((j1[:2, 1], -j2[:2, 3]))
            dq = -np.linalg.solve(jc_p, r)
            q3, q4 = q3 + float(dq[0]), q4 + float(dq[1])
        raise ValueError(f"loop closure did not converge at q = ({q1!r}, {q2!r})")

    def _s_and_j1(
        self, q1: float, q2: float, q3: float, q4: float
    ) -> tuple[tuple[tuple[float, float], tuple[float, float]], list[list[float]]]:
        """Passive-joint map S (dq_p = S dq_a) and the left tip Jacobian rows."""
        m, d = self.model, self.data
        f1, f2 = self.tip_frames
        pin.computeJointJacobians(m, d, np.array((q1, q3, q2, q4)))
        pin.updateFramePlacements(m, d)
        j1 = pin.getFrameJacobian(m, d, f1, self._world)[:2].tolist()
        j2 = pin.getFrameJacobian(m, d, f2, self._world)[:2].tolist()
        # Jc = J_tip1 - J_tip2, columns (q1, q3, q2, q4); split actuated / passive.
        ca00, ca01 = j1[0][0], -j2[0][2]
        ca10, ca11 = j1[1][0], -j2[1][2]
        cp00, cp01 = j1[0][1], -j2[0][3]
        cp10, cp11 = j1[1][1], -j2[1][3]
        det = cp00 * cp11 - cp01 * cp10
        if det == 0.0:
            raise ValueError(f"five-bar is singular at q = ({q1!r}, {q2!r})")
        # S = -Jc_p^-1 Jc_a
        i00, i01, i10, i11 = cp11 / det, -cp01 / det, -cp10 / det, cp00 / det
        s = (
            (-(i00 * ca00 + i01 * ca10), -(i00 * ca01 + i01 * ca11)),
            (-(i10 * ca00 + i11 * ca10), -(i10 * ca01 + i11 * ca11)),
        )
        return s, j1

    def measure(self, q1: float, q2: float) -> tuple[Vec2, Mat2]:
        """Tool position (m) and actuated-joint Jacobian (m/rad) at base angles q1, q2.

        J = J1_a + J1_p S, S = -Jc_p^-1 Jc_a, Jc = J_tip1 - J_tip2 (pinocchio,
        LOCAL_WORLD_ALIGNED), J1 the left branch's tip Jacobian; tool
        velocity = J (q1', q2'). One loop closure and one pinocchio pass.
        """
        x, y, q3, q4 = self.assemble(q1, q2)
        s, j1 = self._s_and_j1(q1, q2, q3, q4)
        # J1_a = [[j1[.][0], 0]], J1_p = [[j1[.][1], 0]] (left branch only)
        (s00, s01), _ = s
        r0, r1 = j1
        return (x, y), (
            (r0[0] + r0[1] * s00, r0[1] * s01),
            (r1[0] + r1[1] * s00, r1[1] * s01),
        )

    def jacobian(self, q1: float, q2: float) -> Mat2:
        """2x2 actuated-joint Jacobian (tool velocity = J (q1', q2')), m/rad; see `measure`."""
        return self.measure(q1, q2)[1]

    def joint_inertia(self, q1: float, q2: float) -> np.ndarray:
        """2x2 inertia of the closed chain in the actuated joints, kg m^2.

        W^T M W with M the pinocchio CRBA of the open tree (reflected motor
        inertia as armature) and W = d(q1, q3, q2, q4)/d(q1, q2).
        """
        qf = self.full_q(q1, q2)
        s, _ = self._s_and_j1(*qf[[0, 2, 1, 3]])
        mm = pin.crba(self.model, self.data, qf)
        mm = np.triu(mm) + np.triu(mm, 1).T
        w = np.array([[1.0, 0.0], s[0], [0.0, 1.0], s[1]])
        return w.T @ mm @ w

    def tool_inertia(self, q1: float, q2: float) -> np.ndarray:
        """2x2 operational-space inertia at the tool, kg: J^-T (W^T M W) J^-1."""
        j_inv = np.linalg.inv(np.array(self.jacobian(q1, q2)))
        return j_inv.T @ self.joint_inertia(q1, q2) @ j_inv

    def tool_inertia_at(self, x: float, y: float) -> np.ndarray:
        """`tool_inertia` with the tool at (x, y) m."""
        return self.tool_inertia(*self.ik(x, y))


def _wrap(a: float) -> float:
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))
