"""The slave side of one tick: tissue force -> physics step -> exact and sensed tip/handle forces."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from sims.robots import SlaveRobot
from sims.sensor import SensorModel
from sims.world import World


class Tissue(Protocol):
    def force_on_tool(self, tip: np.ndarray, tip_velocity: np.ndarray, dt: float) -> np.ndarray:
        """World force (N) the tissue exerts on the tool tip this step."""
        ...


class SlaveSide:
    """Steps the world with the tissue's force on the tip and reads both sensors.

    Order within `step()`: tip pose -> tip velocity (finite difference over the last step) ->
    tissue force -> operator wrench on the handle (if any) -> the servo setpoint's next
    interpolation step (if one runs) -> physics step -> exact sensor
    wrenches -> sensor models. `tissue_force` is the true force ON the tissue (= -force on the
    tool), `tip_force_sensed` the corrupted tip reading, both world frame, N.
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
        self._previous_tip = robot.tip_point()
        self.tissue_force = np.zeros(3)
        self.tip_wrench = np.zeros(6)
        self.tip_force_sensed = np.zeros(3)
        self.handle_force_sensed = np.zeros(3)
        self.handle_wrench_command: np.ndarray | None = None
        self._dt = world.timestep
        self._rate = 1.0 / world.timestep

    def step(self) -> None:
        robot = self.robot
        tip = robot.tip_point()
        if self.tissue is not None:
            velocity = (tip - self._previous_tip) * self._rate
            on_tool = self.tissue.force_on_tool(tip, velocity, self._dt)
            self.tissue_force = -on_tool
            robot.apply_tip_force(on_tool)
        self._previous_tip = tip
        if self.handle_wrench_command is not None:
            robot.apply_handle_wrench(self.handle_wrench_command)
        robot.advance_servo()
        self.world.step()
        tip_wrench, handle_force = robot.tip_and_handle_force()
        self.tip_wrench = np.array(tip_wrench)
        self.tip_force_sensed = self.tip_sensor.read(tip_wrench[:3])
        self.handle_force_sensed = self.handle_sensor.read(handle_force)

    @property
    def handle_wrench(self) -> np.ndarray:
        """The exact operator wrench on the handle after the last step (robot.handle_cf())."""
        return self.robot.handle_cf()
