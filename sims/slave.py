"""The slave side of one tick: tissue force -> physics step -> exact and sensed tip/handle forces."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sims.robots import SlaveRobot
from sims.sensor import SensorModel
from sims.tissue import Tissue, Vec3
from sims.world import World

# PyBullet's (Bullet's) collision filter groups of a loaded body: moving links in the default
# group, colliding with all; a fixed base in the static group, colliding with all but static.
DYNAMIC_GROUP, STATIC_GROUP, ALL_GROUPS = 1, 2, -1


class SlaveSide:
    """Steps the world with the tissue's force on the tip and reads both sensors.

    Order within `step()`: tip pose -> tip velocity (finite difference over the last step) ->
    tissues' force (their sum: layers, docs/tissue.md) -> operator wrench on the handle (if
    any) -> the servo setpoint's next interpolation step (if one runs) -> physics step -> exact
    sensor wrenches -> sensor models, each reading in its own link's frame (the tool frame: z
    along the shaft; sims/sensor.py) and reported in the world frame. `tissue_force` is the true
    force ON the tissue (= -force on the tool), `tip_force_sensed` the corrupted tip reading,
    `handle_force_sensed` the handle's, `tip_wrench` the exact tip wrench (6), all world frame,
    N (N m), and all tuples of floats:
    this runs at every physics step, where a small numpy array costs more to build than the
    arithmetic done on it. `tissues` are the session's tissues (a single one or None are taken as
    a tuple of it or of none). `step(handle_wrench)` takes the operator's wrench on the handle (an
    array or 6 floats; None when no hand holds the tool) for this step. `robot` is a
    `SlaveRobot` or, in freehand mode, a `sims.freehand_tool.FreehandTool` (the same interface).
    """

    def __init__(
        self,
        world: World,
        robot: SlaveRobot,
        tissues: Sequence[Tissue] | Tissue | None,
        tip_sensor: SensorModel,
        handle_sensor: SensorModel,
    ) -> None:
        if tissues is None or isinstance(tissues, Tissue):
            tissues = () if tissues is None else (tissues,)
        self.world, self.robot, self.tissues = world, robot, tuple(tissues)
        # One tissue's force is applied as it comes (the bits of a single-tissue session's trace
        # do not depend on the layers' sum); several are summed.
        self._single = self.tissues[0] if len(self.tissues) == 1 else None
        self.tip_sensor, self.handle_sensor = tip_sensor, handle_sensor
        self._previous_tip = robot.tip_xyz()
        self.tissue_force: Vec3 = (0.0, 0.0, 0.0)
        self.tip_wrench: tuple[float, ...] = (0.0,) * 6
        self.tip_force_sensed: Vec3 = (0.0, 0.0, 0.0)
        self.handle_force_sensed: Vec3 = (0.0, 0.0, 0.0)
        self._dt = world.timestep
        self._rate = 1.0 / world.timestep
        self._phantom_body: int | None = None
        self._collisions_off = False  # the tool's links out of the collision detection
        self.phantom_peak = [0.0, 0.0]  # N: the largest `phantom_contact()` read, per part

    @property
    def phantom_body(self) -> int | None:
        """The phantom loaded into the physics (SimConfig.build sets it), None without one."""
        return self._phantom_body

    @phantom_body.setter
    def phantom_body(self, body: int | None) -> None:
        """Without a phantom the tool has nothing in the physics to touch (tissues are forces
        computed here, the robot's links never collide with each other): its links are taken
        out of PyBullet's collision detection, whose broadphase then pairs nothing (~6 % of a
        step; no contact, so the same dynamics)."""
        self._phantom_body = body
        if (body is None) == self._collisions_off:
            return
        self._collisions_off = body is None
        client, tool = self.world.client, self.robot.body
        for link in range(-1, client.getNumJoints(tool)):
            if body is None:
                client.setCollisionFilterGroupMask(tool, link, 0, 0)
            elif link == -1 and self.robot.fixed_base:  # back to PyBullet's own: a static base
                client.setCollisionFilterGroupMask(tool, link, STATIC_GROUP, ~STATIC_GROUP)
            else:  # a moving link
                client.setCollisionFilterGroupMask(tool, link, DYNAMIC_GROUP, ALL_GROUPS)

    def phantom_contact(self) -> tuple[float, float]:
        """The phantom's contact forces on the tool now (N, the normal forces' sums): on the tip
        bead, which the tip sensor (the joint between shaft and bead) measures, and on the shaft
        and handle, which only the handle sensor sees. (0, 0) without a colliding phantom."""
        if self.phantom_body is None:
            return (0.0, 0.0)
        robot, tip_link = self.robot, self.robot.tip_link
        on_tip = on_rest = 0.0
        for point in self.world.client.getContactPoints(robot.body, self.phantom_body):
            if point[3] == tip_link:  # linkIndexA: the robot's link
                on_tip += point[9]  # normalForce
            else:
                on_rest += point[9]
        peak = self.phantom_peak
        peak[0], peak[1] = max(peak[0], on_tip), max(peak[1], on_rest)
        return (on_tip, on_rest)

    def step(self, handle_wrench: np.ndarray | tuple[float, ...] | None = None) -> None:
        robot = self.robot
        tip = robot.tip_xyz()
        if self.tissues:
            (x, y, z), (px, py, pz), rate = tip, self._previous_tip, self._rate
            velocity = ((x - px) * rate, (y - py) * rate, (z - pz) * rate)
            single = self._single
            on_tool = single.force_at(tip, velocity, self._dt) if single else self._sum(tip, velocity)
            self.tissue_force = (-on_tool[0], -on_tool[1], -on_tool[2])
            robot.apply_tip_force(on_tool)
        self._previous_tip = tip
        if handle_wrench is not None:
            robot.apply_handle_wrench(handle_wrench)
        robot.advance_servo()
        self.world.step()
        tip_wrench, handle_force = robot.tip_and_handle_force()
        tip_rows, handle_rows = robot.sensor_rotations()
        self.tip_wrench = tip_wrench
        self.tip_force_sensed = self.tip_sensor.read(tip_wrench, tip_rows)
        self.handle_force_sensed = self.handle_sensor.read(handle_force, handle_rows)

    def _sum(self, tip: Vec3, velocity: Vec3) -> Vec3:
        """The layers' forces on the tool (N, world), each tissue stepped once, summed."""
        tissues, dt = self.tissues, self._dt
        fx, fy, fz = tissues[0].force_at(tip, velocity, dt)
        for tissue in tissues[1:]:
            gx, gy, gz = tissue.force_at(tip, velocity, dt)
            fx, fy, fz = fx + gx, fy + gy, fz + gz
        return (fx, fy, fz)

    @property
    def tissue(self) -> Tissue | None:
        """The session's one tissue (None: none); refused with several (read `tissues`), so no
        caller reads one layer as if it were all of them."""
        if len(self.tissues) > 1:
            raise AttributeError(f"{len(self.tissues)} tissues: read SlaveSide.tissues")
        return self.tissues[0] if self.tissues else None

    @property
    def handle_wrench(self) -> np.ndarray:
        """The exact operator wrench on the handle after the last step (robot.handle_cf())."""
        return self.robot.handle_cf()
