"""The slave side of one tick: tissue force -> physics step -> exact and sensed tip/handle forces."""

from __future__ import annotations

import numpy as np

from sims.robots import SlaveRobot
from sims.sensor import SensorModel
from sims.tissue import Tissue, Vec3
from sims.world import World


class SlaveSide:
    """Steps the world with the tissue's force on the tip and reads both sensors.

    Order within `step()`: tip pose -> tip velocity (finite difference over the last step) ->
    tissue force -> operator wrench on the handle (if any) -> the servo setpoint's next
    interpolation step (if one runs) -> physics step -> exact sensor
    wrenches -> sensor models, each reading in its own link's frame (the tool frame: z along the
    shaft; sims/sensor.py) and reported in the world frame. `tissue_force` is the true force ON
    the tissue (= -force on the tool), `tip_force_sensed` the corrupted tip reading,
    `handle_force_sensed` the handle's, `tip_wrench` the exact tip wrench (6), all world frame,
    N (N m), and all tuples of floats:
    this runs at every physics step, where a small numpy array costs more to build than the
    arithmetic done on it. `step(handle_wrench)` takes the operator's wrench on the handle (an
    array or 6 floats; None when no hand holds the tool) for this step.
    """

    def __init__(
        self,
        world: World,
        robot: SlaveRobot,
        tissue: Tissue | None,
        tip_sensor: SensorModel,
        handle_sensor: SensorModel,
    ) -> None:
        self.world, self.robot, self.tissue = world, robot, tissue
        self.tip_sensor, self.handle_sensor = tip_sensor, handle_sensor
        self._previous_tip = robot.tip_xyz()
        self.tissue_force: Vec3 = (0.0, 0.0, 0.0)
        self.tip_wrench: tuple[float, ...] = (0.0,) * 6
        self.tip_force_sensed: Vec3 = (0.0, 0.0, 0.0)
        self.handle_force_sensed: Vec3 = (0.0, 0.0, 0.0)
        self._dt = world.timestep
        self._rate = 1.0 / world.timestep

    def step(self, handle_wrench: np.ndarray | tuple[float, ...] | None = None) -> None:
        robot = self.robot
        tip = robot.tip_xyz()
        if self.tissue is not None:
            (x, y, z), (px, py, pz), rate = tip, self._previous_tip, self._rate
            velocity = ((x - px) * rate, (y - py) * rate, (z - pz) * rate)
            on_tool = self.tissue.force_at(tip, velocity, self._dt)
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

    @property
    def handle_wrench(self) -> np.ndarray:
        """The exact operator wrench on the handle after the last step (robot.handle_cf())."""
        return self.robot.handle_cf()
