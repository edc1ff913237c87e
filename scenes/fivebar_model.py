"""The pinocchio model of the five-bar: two RZ-RZ branches with a tool frame at each tip.

Joint order (q1, q3, q2, q4): the left base and elbow, then the right ones
(angles as in `scenes.fivebar_kinematics`). Links are uniform rods, the grip a
point mass at the left tip, the reflected motor inertia the armature of the
base joints. The loop is not closed in the model: it closes where the two tip
frames coincide.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .fivebar_config import FiveBarConfig


def _rod(mass: float, length: float) -> pin.Inertia:
    """Uniform rod along local x from the joint: COM at length/2."""
    izz = mass * length * length / 12.0
    return pin.Inertia(mass, np.array([0.5 * length, 0.0, 0.0]), np.diag([0.0, izz, izz]))


def build_model(c: FiveBarConfig) -> tuple[pin.Model, tuple[int, int]]:
    """The open tree of both branches and the frame ids of the left and right tip."""
    model = pin.Model()
    tips = []
    for side, bx in (("left", -0.5 * c.base_spacing), ("right", 0.5 * c.base_spacing)):
        base = pin.SE3(np.eye(3), np.array([bx, c.base_y, 0.0]))
        ja = model.addJoint(0, pin.JointModelRZ(), base, f"{side}_base")
        model.appendBodyToJoint(ja, _rod(c.proximal_mass, c.proximal_length), pin.SE3.Identity())
        elbow = pin.SE3(np.eye(3), np.array([c.proximal_length, 0.0, 0.0]))
        jp = model.addJoint(ja, pin.JointModelRZ(), elbow, f"{side}_elbow")
        model.appendBodyToJoint(jp, _rod(c.distal_mass, c.distal_length), pin.SE3.Identity())
        tip = pin.SE3(np.eye(3), np.array([c.distal_length, 0.0, 0.0]))
        if side == "left" and c.tool_mass > 0.0:
            grip = pin.Inertia(c.tool_mass, tip.translation, np.zeros((3, 3)))
            model.appendBodyToJoint(jp, grip, pin.SE3.Identity())
        tips.append(model.addFrame(pin.Frame(f"{side}_tip", jp, tip, pin.FrameType.OP_FRAME)))
    # Reflected motor inertia on the actuated joints (q index 0 and 2).
    model.armature = np.array([c.motor_inertia, 0.0, c.motor_inertia, 0.0])
    return model, (tips[0], tips[1])
