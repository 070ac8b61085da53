"""Slave robots in PyBullet with CRTK-named access, and their pinocchio twins.

Both robots carry the same tool: handle F/T sensor -> handle -> shaft -> tip F/T sensor -> tip.
Sign convention (the one of `scaling`): `measured_cf()` is the wrench the tool tip exerts ON the
environment; `handle_cf()` is the wrench the operator exerts ON the handle. Both world frame,
[N, N, N, N m, N m, N m], tared for the weight of the links beyond each sensor.
"""

from __future__ import annotations

import hashlib
import tempfile
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np
import pinocchio as pin

from core.so3 import Rows, rotation_rows
from sims.errors import SimError
from sims.urdf import (
    DEFAULT_TOOL,
    ROTARY_SPEED,
    STAGE_SPEED,
    ToolParams,
    iiwa_tool_urdf,
    steady_hand_urdf,
)
from sims.world import GRAVITY, World

Vector = tuple[float, float, float]
pybullet: ModuleType  # imported by the first robot: reading configs needs no physics (nor its banner)


def _within(low: float, value: float, high: float) -> bool:
    return low <= value <= high


def urdf_file(text: str) -> Path:
    """Write a generated URDF once per content to the temp directory (PyBullet reads files)."""
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = Path(tempfile.gettempdir()) / f"vfteleop_{digest}.urdf"
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    return path


@dataclass(frozen=True)
class Kinematics:
    """The pinocchio model of a robot and the frame id of its tool tip."""

    model: pin.Model
    tip_frame: int


class SlaveRobot:
    """A position-controlled robot holding the tool.

    `servo_jp(q)` sets stiff joint position servos (PyBullet POSITION_CONTROL with unit gains,
    the URDF's effort limits); targets outside the URDF limits raise SimError.
    """

    fixed_base = True  # its base link (-1) never moves: what it touches is no contact

    def __init__(self, world: World, urdf: str, initial_q: np.ndarray, tool: ToolParams) -> None:
        global pybullet
        import pybullet

        self.world = world
        self.urdf = urdf
        self.tool = tool
        client = world.client
        self._client = client
        self.body = client.loadURDF(
            str(urdf_file(urdf)), useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE
        )
        joints = [client.getJointInfo(self.body, j) for j in range(client.getNumJoints(self.body))]
        self.joint_indices = [info[0] for info in joints if info[2] != pybullet.JOINT_FIXED]
        self.joint_names = [joints[j][1].decode() for j in self.joint_indices]
        links = {info[12].decode(): info[0] for info in joints}
        self.tip_link, self.handle_link = links["tool_tip"], links["handle"]
        self.tip_sensor = self.tip_link  # a link's index is its parent joint's
        self.handle_sensor = self.handle_link
        self._sensor_links = [self.tip_link, self.handle_link]
        self.lower = np.array([joints[j][8] for j in self.joint_indices])
        self.upper = np.array([joints[j][9] for j in self.joint_indices])
        self.velocity_limit = np.array([joints[j][11] for j in self.joint_indices])
        self._effort = [joints[j][10] for j in self.joint_indices]
        self._shape = (len(self.joint_indices),)
        self._lower_list = (self.lower - 1e-12).tolist()
        self._upper_list = (self.upper + 1e-12).tolist()
        self._unit_gains = [1.0] * len(self.joint_indices)
        for sensor in (self.tip_sensor, self.handle_sensor):
            client.enableJointForceTorqueSensor(self.body, sensor, True)
        self._cache_step = -1
        self._ramp: tuple[np.ndarray, np.ndarray, int, int] | None = None
        self._setpoint = np.asarray(initial_q, dtype=float)

        # Weight beyond each sensor, and where it acts in the sensor's (child link) frame.
        tip_mass = tool.tip_mass
        distal = tool.handle_mass + tool.shaft_mass + tool.tip_mass
        centre = (
            tool.handle_mass * tool.handle_length / 2
            + tool.shaft_mass * (tool.handle_length + tool.shaft_length / 2)
            + tool.tip_mass * (tool.handle_length + tool.shaft_length)
        ) / distal
        self._tip_weight_z = tip_mass * GRAVITY[2]
        self._handle_weight_z = distal * GRAVITY[2]
        self._handle_weight_arm = (0.0, 0.0, centre)
        self.reset(np.asarray(initial_q, dtype=float))

    @property
    def dof(self) -> int:
        return len(self.joint_indices)

    def reset(self, q: np.ndarray) -> None:
        """Teleport to q at rest and hold it there (not for use inside a running session)."""
        self._check(q)
        for index, value in zip(self.joint_indices, q.tolist(), strict=True):
            self._client.resetJointState(self.body, index, value, 0.0)
        self._cache_step = -1
        self.servo_jp(q)

    def _check(self, q: np.ndarray) -> list[float]:
        """q as floats, if within the limits (to 1e-12); raises SimError otherwise."""
        if q.shape == self._shape:
            values = q.tolist()
            # NaN fails every comparison, so it is caught here too.
            if all(map(_within, self._lower_list, values, self._upper_list)):
                return values
        if q.shape != self._shape or not np.all(np.isfinite(q)):
            raise SimError(f"joint positions: expected {self.dof} finite values, got {q!r}")
        raise SimError(
            f"joint positions {q.tolist()} outside the limits [{self.lower.tolist()}, {self.upper.tolist()}]"
        )

    def servo_jp(self, q: np.ndarray) -> None:
        """Command joint positions (rad or m) now; checked against the URDF's limits."""
        self._ramp = None
        self._servo(q)

    def interpolate_jp(self, q: np.ndarray, steps: int) -> None:
        """Move the joint setpoint to q linearly over the next `steps` physics steps (CRTK's
        interpolate_jp; `advance_servo` before each step moves it on). A controller slower than
        the physics needs this: a setpoint that jumps once per cycle and then holds drives the
        tool in stop-and-go, whose accelerations the F/T sensors read as force (a stage moving at
        3 mm/s with 2 physics steps per 1 kHz cycle: 1.1 mN on the tip sensor, against 1e-5 mN
        interpolated; tests/test_sims_sensing.py)."""
        if steps <= 1:
            self.servo_jp(q)
            return
        self._check(q)
        self._ramp = (self._setpoint, q, steps, 0)

    def advance_servo(self) -> None:
        if self._ramp is None:
            return
        start, goal, steps, done = self._ramp
        done += 1
        if done == steps:
            self._ramp = None
            self._servo(goal)
        else:
            self._ramp = (start, goal, steps, done)
            self._servo(start + (goal - start) * (done / steps))

    def _servo(self, q: np.ndarray) -> None:
        self._setpoint = q
        pybullet.setJointMotorControlArray(
            self.body,
            self.joint_indices,
            pybullet.POSITION_CONTROL,
            targetPositions=self._check(q),
            forces=self._effort,
            positionGains=self._unit_gains,
            velocityGains=self._unit_gains,
            physicsClientId=self.world.client_id,
        )

    def measured_jp(self) -> np.ndarray:
        states = pybullet.getJointStates(self.body, self.joint_indices, physicsClientId=self.world.client_id)
        return np.array([s[0] for s in states])

    def measured_jv(self) -> np.ndarray:
        states = pybullet.getJointStates(self.body, self.joint_indices, physicsClientId=self.world.client_id)
        return np.array([s[1] for s in states])

    def _refresh(self) -> None:
        """Read both sensor links and joints once per physics step, in plain floats."""
        if self._cache_step == self.world.steps:
            return
        # Straight to pybullet with the client id: BulletClient's wrapper costs a few us a call.
        client_id = self.world.client_id
        tip_state, handle_state = pybullet.getLinkStates(
            self.body, self._sensor_links, computeForwardKinematics=True, physicsClientId=client_id
        )
        tip_joint, handle_joint = pybullet.getJointStates(
            self.body, self._sensor_links, physicsClientId=client_id
        )
        tip_raw, handle_raw = tip_joint[2], handle_joint[2]  # the reaction wrenches
        # PyBullet rounds the link frame (index 4/5) to single precision, but gives the inertial
        # frame (0/1) and its offset in the link (2) in double: our URDFs never rotate an
        # inertial frame, so the link frame is the inertial one moved back by that offset.
        # Plain floats, inlined: this runs every physics step.
        tip_rows = rotation_rows(*tip_state[1])
        self._tip_position = tip_state[0]
        self._tip_rows = tip_rows
        self._tip_quaternion = tip_state[1]
        (a, b, c), (d, e, f), (g, h, i) = tip_rows
        # PyBullet reports, in the child link's frame, minus the loads the distal links put on
        # the joint (gravity included), the moment about the child's centre of mass. The tip's
        # load is its weight plus the environment's push, -F_t: remove the weight.
        x, y, z, u, v, w = tip_raw
        tip_fx = a * x + b * y + c * z
        tip_fy = d * x + e * y + f * z
        tip_fz = g * x + h * y + i * z + self._tip_weight_z
        tip_mx = a * u + b * v + c * w
        tip_my = d * u + e * v + f * w
        tip_mz = g * u + h * v + i * w
        self._tip_wrench = (tip_fx, tip_fy, tip_fz, tip_mx, tip_my, tip_mz)

        handle_rows = rotation_rows(*handle_state[1])
        self._handle_rows = handle_rows
        (a, b, c), (d, e, f), (g, h, i) = handle_rows
        ox, oy, oz = handle_state[2]  # sensor point -> handle's centre of mass, in the link
        cx, cy, cz = a * ox + b * oy + c * oz, d * ox + e * oy + f * oz, g * ox + h * oy + i * oz
        hx, hy, hz = handle_state[0]
        sx, sy, sz = hx - cx, hy - cy, hz - cz  # the sensor point
        self._handle_point = (sx, sy, sz)
        x, y, z = handle_raw[:3]
        nx, ny, nz = -(a * x + b * y + c * z), -(d * x + e * y + f * z), -(g * x + h * y + i * z)
        # Remove the tool's weight (at its centre) and the tip's load (at the tip point).
        self._handle_force = (nx + tip_fx, ny + tip_fy, nz - self._handle_weight_z + tip_fz)
        # The moment needs more work and only handle_cf() reads it: computed there, on demand.
        self._handle_moment_inputs = (
            ((a, b, c), (d, e, f), (g, h, i)),
            (cx, cy, cz),
            (nx, ny, nz),
            handle_raw[3:],
        )
        self._handle_wrench: tuple[float, ...] | None = None  # built by handle_cf()
        self._cache_step = self.world.steps

    def measured_cp(self) -> tuple[np.ndarray, np.ndarray]:
        """Tip pose in the world: (position (3,) m, rotation (3, 3)); tool z along the shaft."""
        self._refresh()
        return np.array(self._tip_position), np.array(self._tip_rows)

    def tip_quaternion(self) -> tuple[float, float, float, float]:
        """Tip orientation as a unit quaternion (x, y, z, w), world frame."""
        self._refresh()
        return self._tip_quaternion

    def tip_point(self) -> np.ndarray:
        """Tip position (3,) in the world, m (measured_cp without the rotation)."""
        self._refresh()
        return np.array(self._tip_position)

    def tip_xyz(self) -> Vector:
        """`tip_point()` as 3 floats (the per-step path: no array to build)."""
        self._refresh()
        return self._tip_position

    def measured_cf(self) -> np.ndarray:
        """Exact tip wrench on the environment (world, about the tip point), weight tared."""
        self._refresh()
        return np.array(self._tip_wrench)

    def handle_cf(self) -> np.ndarray:
        """Exact operator wrench on the handle (world, about the handle sensor point), tared for
        the tool's weight and for the tip load carried through the tool."""
        self._refresh()
        if self._handle_wrench is None:
            self._handle_wrench = (*self._handle_force, *self._handle_moment())
        return np.array(self._handle_wrench)

    def _handle_moment(self) -> tuple[float, float, float]:
        rows, (cx, cy, cz), (nx, ny, nz), (u, v, w) = self._handle_moment_inputs
        (a, b, c), (d, e, f), (g, h, i) = rows  # the handle's rotation; n = -R f_raw
        # moment about the sensor point: -R m_raw + centre x on_handle
        mx = -(a * u + b * v + c * w) + (cy * nz - cz * ny)
        my = -(d * u + e * v + f * w) + (cz * nx - cx * nz)
        mz = -(g * u + h * v + i * w) + (cx * ny - cy * nx)
        # Remove the tool's weight (at its centre) and the tip's load (at the tip point):
        # moment - weight_arm x (0, 0, weight) - (tip_arm x (-tip_force) - tip_moment).
        _, _, arm = self._handle_weight_arm
        wx, wy = c * arm, f * arm  # the weight arm (its z part has no moment with a vertical weight)
        weight = self._handle_weight_z
        sx, sy, sz = self._handle_point
        px, py, pz = self._tip_position
        tx, ty, tz = px - sx, py - sy, pz - sz  # tip arm
        tip_fx, tip_fy, tip_fz, tip_mx, tip_my, tip_mz = self._tip_wrench
        return (
            mx - wy * weight + (ty * tip_fz - tz * tip_fy) + tip_mx,
            my + wx * weight + (tz * tip_fx - tx * tip_fz) + tip_my,
            mz + (tx * tip_fy - ty * tip_fx) + tip_mz,
        )

    def sensor_rotations(self) -> tuple[Rows, Rows]:
        """The tip's and the handle's world_R_link as rows of floats (each sensor's frame: z
        along the shaft), from the same refresh as the forces (the slave side's hot path)."""
        self._refresh()
        return self._tip_rows, self._handle_rows

    def tip_and_handle_force(self) -> tuple[tuple[float, ...], tuple[float, float, float]]:
        """`measured_cf()` and the force part of `handle_cf()` as floats (the slave side's hot
        path: the sensors read forces only)."""
        self._refresh()
        return self._tip_wrench, self._handle_force

    def apply_tip_force(self, force_on_tool: np.ndarray | Vector) -> None:
        """Apply a world force (N) at the tip point for the next step (tissue models use this)."""
        self._refresh()
        pybullet.applyExternalForce(
            self.body,
            self.tip_link,
            force_on_tool.tolist() if isinstance(force_on_tool, np.ndarray) else force_on_tool,
            self._tip_position,
            pybullet.WORLD_FRAME,
            physicsClientId=self.world.client_id,
        )

    def apply_handle_wrench(self, wrench: np.ndarray | tuple[float, ...]) -> None:
        """Apply the operator's world wrench (N, N m; 6 values) on the handle (at its sensor
        point) for the next step."""
        self._refresh()
        values = wrench.tolist() if isinstance(wrench, np.ndarray) else wrench
        client_id = self.world.client_id
        pybullet.applyExternalForce(
            self.body,
            self.handle_link,
            values[:3],
            self._handle_point,
            pybullet.WORLD_FRAME,
            physicsClientId=client_id,
        )
        if values[3] or values[4] or values[5]:  # a hand's push often carries no torque
            pybullet.applyExternalTorque(
                self.body, self.handle_link, values[3:], pybullet.WORLD_FRAME, physicsClientId=client_id
            )

    def kinematics(self) -> Kinematics:
        """The pinocchio model built from the same URDF, and the tip frame id."""
        model = pin.buildModelFromXML(self.urdf)
        names = [model.names[i] for i in range(1, model.njoints)]
        if names != self.joint_names:
            raise SimError(f"pinocchio joint order {names} differs from PyBullet's {self.joint_names}")
        return Kinematics(model, model.getFrameId("tool_tip"))


ARM_HOME = np.array([0.0, 0.6, 0.0, -1.4, 0.0, 1.1, 0.0])  # tool pointing down, tip ~0.6 m out
STEADY_HAND_HOME = np.zeros(5)


@dataclass(frozen=True)
class TipSpeedSpec:
    """A robot's tip speed bounds (docs/safety.md): max_speed (m/s), max_angular_speed (rad/s)."""

    max_speed: float
    max_angular_speed: float


# The arm: ISO 10218-1's reduced speed at the tool centre point, and the dVRK PSM's trajectory
# limit on its rotations (90 deg/s). The steady hand: its own stage and rotary speeds (sims.urdf).
TIP_SPEEDS = {
    "arm": TipSpeedSpec(0.25, 1.5707963267948966),
    "steady_hand": TipSpeedSpec(STAGE_SPEED, ROTARY_SPEED),
}


def reachable_tip_speed(urdf: str, q: np.ndarray) -> tuple[float, float]:
    """The linear (m/s) and angular (rad/s) tip speeds reachable in EVERY direction at q within
    the joint speed limits: the smallest singular value of J diag(q_dot_max), linear rows, and
    the smallest nonzero one of the angular rows (a 5-DOF tool cannot spin about its shaft, and
    no speed bound asks it to). {J z : |z| <= 1} lies inside the reachable box of joint speeds,
    so a ball of that radius is reachable: a lower bound on the true reach."""
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    frame = model.getFrameId("tool_tip")
    q = np.asarray(q, dtype=float)
    jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED) * model.velocityLimit
    linear = np.linalg.svd(jacobian[:3], compute_uv=False)
    angular = np.linalg.svd(jacobian[3:], compute_uv=False)
    nonzero = angular[angular > 1e-9 * max(angular.max(), 1e-300)]
    return float(linear.min()), float(nonzero.min()) if len(nonzero) else 0.0


def make_arm(world: World, tool: ToolParams = DEFAULT_TOOL, q: np.ndarray | None = None) -> SlaveRobot:
    """The 7-DOF arm (KUKA LBR iiwa) with the instrument on its flange."""
    return SlaveRobot(world, iiwa_tool_urdf(tool), ARM_HOME if q is None else q, tool)


def make_steady_hand(
    world: World, tool: ToolParams = DEFAULT_TOOL, q: np.ndarray | None = None
) -> SlaveRobot:
    """The steady-hand eye robot: XYZ stages, roll and tilt, tool pointing down."""
    return SlaveRobot(world, steady_hand_urdf(tool), STEADY_HAND_HOME if q is None else q, tool)
