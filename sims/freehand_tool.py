"""The instrument held freehand: a free rigid body in PyBullet, with no robot (docs/freehand.md).

The robots' tool from its handle on (sims/urdf.py `freehand_tool_urdf`: handle, shaft, tip bead,
the same fixed tip-sensor joint between shaft and bead, the same geometry), its handle the base
link. The hand holds it at the grip point, the handle's centre of mass (its middle): the
operator's force acts there, the grip's rotational impedance and the weight it carries
(sims/grip.py) with it. Tissue forces act on the tip as on a robot's tool (`apply_tip_force`),
and tremor and drift reach the tip through nothing but the hand's own impedance.

It has the interface `sims.slave.SlaveSide` steps: `tip_xyz`, `apply_tip_force`,
`apply_handle_wrench` (the operator's wrench, world, N and N m: the grip's is added at each
physics step), `advance_servo` (no servo: nothing), `tip_and_handle_force` (the exact tip
wrench on the environment, tared for the bead's weight as the robots' is; and the hand's force
on the handle less the weight it carries: its intent, as a robot's handle sensor, tared, reads
it). Sign conventions as sims/robots.py.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from core.so3 import Rows, rotation_rows
from sims.grip import Grip, GripParams
from sims.robots import urdf_file
from sims.urdf import DEFAULT_TOOL, TOOL_HEIGHT, ToolParams, freehand_tool_urdf
from sims.world import GRAVITY, World

Vector = tuple[float, float, float]
pybullet: ModuleType  # imported with the first tool (reading configs needs no physics)

# Where the hand takes the tool: as the steady-hand robot holds it at home (sims/urdf.py), the
# handle's top TOOL_HEIGHT above the origin, pointing down (pi about x), so that the tissues and
# phantoms placed for the robot's sessions sit under the freehand tip too.
HELD_TOP = (0.0, 0.0, TOOL_HEIGHT)
HELD_DOWN = (1.0, 0.0, 0.0, 0.0)  # xyzw: pi about x, the tool z axis along world -z
_TIP, _SHAFT = 1, 0  # link indices: the tip sensor joint's child, the shaft


def grip_inertia(tool: ToolParams) -> tuple[float, float]:
    """The tool's moments of inertia about the grip point (kg m^2): about a transverse axis
    (handle, shaft and bead, each about its centre plus its mass times its arm squared), and
    about the shaft's axis (solid cylinders m r^2 / 2, the bead 2/5 m r^2)."""
    handle_r, shaft_r = tool.handle_diameter / 2, tool.shaft_diameter / 2
    arm_shaft = tool.handle_length / 2 + tool.shaft_length / 2
    arm_tip = tool.handle_length / 2 + tool.shaft_length
    transverse = (
        tool.handle_mass * (3 * handle_r**2 + tool.handle_length**2) / 12
        + tool.shaft_mass * ((3 * shaft_r**2 + tool.shaft_length**2) / 12 + arm_shaft**2)
        + tool.tip_mass * (0.4 * shaft_r**2 + arm_tip**2)
    )
    axial = (
        tool.handle_mass * handle_r**2 + tool.shaft_mass * shaft_r**2
    ) / 2 + 0.4 * tool.tip_mass * shaft_r**2
    return transverse, axial


def tool_mass(tool: ToolParams) -> float:
    return tool.handle_mass + tool.shaft_mass + tool.tip_mass


class FreehandTool:
    """The free instrument in the hand; `grip` holds its orientation and carries its weight."""

    fixed_base = False  # its base link (-1) is the handle, free in the hand

    def __init__(self, world: World, tool: ToolParams = DEFAULT_TOOL, grip: GripParams | None = None) -> None:
        global pybullet
        import pybullet

        self.world, self.tool = world, tool
        self.urdf = freehand_tool_urdf(tool)
        client = world.client
        self.body = client.loadURDF(
            str(urdf_file(self.urdf)),
            basePosition=HELD_TOP,
            baseOrientation=HELD_DOWN,
            useFixedBase=False,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
        )
        client.enableJointForceTorqueSensor(self.body, _TIP, True)
        self.tip_link = _TIP  # a link's index is its parent joint's (contacts on the bead)
        self.mass = tool_mass(tool)
        self.grip = Grip(grip or GripParams(), self.mass, -GRAVITY[2], HELD_DOWN)
        # The tool's centre of mass below the grip (the handle's), along the tool z axis.
        centre = (
            tool.handle_mass * tool.handle_length / 2
            + tool.shaft_mass * (tool.handle_length + tool.shaft_length / 2)
            + tool.tip_mass * (tool.handle_length + tool.shaft_length)
        ) / self.mass
        self._centre_below_grip = centre - tool.handle_length / 2
        self._tip_weight_z = tool.tip_mass * GRAVITY[2]
        self._cache_step = -1
        self._operator = (0.0,) * 6
        self.hand_wrench: tuple[float, ...] = (0.0,) * 6  # the whole hand's, last applied
        self._refresh()

    def _refresh(self) -> None:
        """The grip's and the tip's state and the tip's reaction, once per physics step, floats."""
        if self._cache_step == self.world.steps:
            return
        client_id = self.world.client_id
        self._grip_position, self._grip_quaternion = pybullet.getBasePositionAndOrientation(
            self.body, physicsClientId=client_id
        )
        self._grip_velocity, self._grip_angular = pybullet.getBaseVelocity(
            self.body, physicsClientId=client_id
        )
        tip_state = pybullet.getLinkState(
            self.body, _TIP, computeForwardKinematics=True, physicsClientId=client_id
        )
        # the grip's rotation: the handle sensor's frame after a step, the weight's arm before the next
        self._grip_rows = rotation_rows(*self._grip_quaternion)
        self._tip_position, self._tip_quaternion = tip_state[0], tip_state[1]
        # As sims/robots.py: the reaction in the bead's frame is minus its load (its weight and
        # the environment's push): to the world, less the weight.
        self._tip_rows = (a, b, c), (d, e, f), (g, h, i) = rotation_rows(*tip_state[1])
        x, y, z, u, v, w = pybullet.getJointState(self.body, _TIP, physicsClientId=client_id)[2]
        self._tip_wrench = (
            a * x + b * y + c * z,
            d * x + e * y + f * z,
            g * x + h * y + i * z + self._tip_weight_z,
            a * u + b * v + c * w,
            d * u + e * v + f * w,
            g * u + h * v + i * w,
        )
        self._cache_step = self.world.steps

    def grip_xyz(self) -> Vector:
        """The grip point (the handle's centre of mass), m, world."""
        self._refresh()
        return self._grip_position

    def grip_velocity(self) -> Vector:
        """The grip point's velocity, m/s, world."""
        self._refresh()
        return self._grip_velocity

    def grip_quaternion(self) -> tuple[float, float, float, float]:
        self._refresh()
        return self._grip_quaternion

    def tip_xyz(self) -> Vector:
        """The tip point (the bead's centre), m, world."""
        self._refresh()
        return self._tip_position

    def tip_point(self) -> np.ndarray:
        return np.array(self.tip_xyz())

    def tip_quaternion(self) -> tuple[float, float, float, float]:
        """The tip's orientation (x, y, z, w), world; tool z along the shaft."""
        self._refresh()
        return self._tip_quaternion

    def measured_cp(self) -> tuple[np.ndarray, np.ndarray]:
        self._refresh()
        return np.array(self._tip_position), np.array(rotation_rows(*self._tip_quaternion))

    def measured_cf(self) -> np.ndarray:
        """The exact tip wrench on the environment (world, about the tip point), weight tared."""
        self._refresh()
        return np.array(self._tip_wrench)

    def sensor_rotations(self) -> tuple[Rows, Rows]:
        """The tip's and the grip's world_R_link as rows of floats (the sensors' frames, z along
        the shaft: sims/sensor.py), from the same refresh as the forces."""
        self._refresh()
        return self._tip_rows, self._grip_rows

    def tip_and_handle_force(self) -> tuple[tuple[float, ...], Vector]:
        self._refresh()
        fx, fy, fz = self._operator[:3]
        return self._tip_wrench, (fx, fy, fz)

    def apply_tip_force(self, force_on_tool: Vector) -> None:
        """A world force (N) at the tip point for the next step (the tissue's)."""
        self._refresh()
        force = force_on_tool.tolist() if isinstance(force_on_tool, np.ndarray) else force_on_tool
        pybullet.applyExternalForce(
            self.body,
            _TIP,
            force,
            self._tip_position,
            pybullet.WORLD_FRAME,
            physicsClientId=self.world.client_id,
        )

    def apply_handle_wrench(self, wrench: tuple[float, ...]) -> None:
        """The operator's wrench (N, N m; 6) at the grip for the next step, with the grip's
        torque and the weight the hand carries (at the centre of mass: its moment about the
        grip is added to the torque)."""
        self._refresh()
        values = wrench.tolist() if isinstance(wrench, np.ndarray) else wrench
        self._operator = values
        support = self.grip.support
        gx, gy, gz = self.grip.torque(self._grip_quaternion, self._grip_angular)
        (_, _, c), (_, _, f), _ = self._grip_rows
        arm = self._centre_below_grip  # (c, f, .) * arm: the centre's offset; x (0, 0, support)
        force = (values[0], values[1], values[2] + support)
        torque = (values[3] + gx + f * arm * support, values[4] + gy - c * arm * support, values[5] + gz)
        self.hand_wrench = (*force, *torque)
        client_id = self.world.client_id
        pybullet.applyExternalForce(
            self.body, -1, force, self._grip_position, pybullet.WORLD_FRAME, physicsClientId=client_id
        )
        pybullet.applyExternalTorque(self.body, -1, torque, pybullet.WORLD_FRAME, physicsClientId=client_id)

    def advance_servo(self) -> None:
        """No servo: the hand alone moves the tool."""
