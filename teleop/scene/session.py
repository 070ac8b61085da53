"""A session's scene, declared once as it is set up: its static entities (encoded here, sent to
the writer once) and its time-varying ones (`moving.Moving`, turned into columns by the writer),
with the few channels at the scene's rate the loop writes for them."""

from __future__ import annotations

import math

import numpy as np

from teleop.scene import static
from teleop.scene.encode import ipc_stream, static_batch
from teleop.scene.moving import SCENE_EVERY, Moving, front_params

JOINTS = "scene/joint_positions"  # the robot's commanded joint positions (m, rad), at the scene's rate
MASTER_ROTATION = "scene/master_rotation"  # the master's rotation mapped to the slave's, row-major
MASTER_MAP = "scene/master_map"  # master -> world: translation (m) and scale


def send_static(trace, items: list[static.Item], moving: list[Moving] = ()) -> None:
    batch = static_batch(items)
    trace.scene(None if batch is None else ipc_stream(batch), moving)


class SessionScene:
    """The scene of a session (a `teleop.session.build.Session`): `every`, its rate in ticks;
    `joints`, the ring of the robot's joint positions the pipeline writes on those ticks (None
    without a robot: freehand, the tool's pose alone)."""

    def __init__(self, session) -> None:
        trace, config = session.trace, session.config
        self.trace = trace
        self.every = math.gcd(SCENE_EVERY, trace.chunk_ticks)
        robot = session.robot if session.model is not None else None
        self.joints = None if robot is None else trace.channel(JOINTS, robot.dof, every=self.every)
        items = static.frame_items(config.sim.tool.shaft_length)
        items += static.phantom_items(session.phantom)
        for spec in config.sim.tissues:
            items += static.tissue_items(spec)
        if session.controller is not None:
            items += static.constraint_items(session.controller.constraints, session.phantom)
        send_static(trace, items, self.moving(session))

    def moving(self, session) -> list[Moving]:
        from sims.membrane import PeelableMembrane
        from sims.robots import urdf_file

        every = self.every
        robot = session.robot
        entities = [
            Moving("world/tool", "pose", ("tip/position", "tip/rotation_xyzw"), every),
            Moving("world/tip/trail", "trail", ("tip/position",), every),
        ]
        if self.joints is not None:
            meta = {"urdf": str(urdf_file(robot.urdf)), "joints": list(robot.joint_names)}
            entities.append(Moving("world/robot", "joints", (JOINTS,), every, meta))
        if session.tissues:  # the sum of the layers' forces
            entities.append(Moving("world/tissue/force", "arrow", ("tip/position", "tissue/force"), every))
        for tissue in session.tissues:
            if isinstance(tissue, PeelableMembrane):
                path, where = front_params(tissue.path), static.tissue_entity(tissue.name, "membrane")
                channels = ("tip/position", tissue.channel)
                entities.append(Moving(f"{where}/flap", "flap", channels, every, path))
                entities.append(Moving(f"{where}/peeled", "peeled", (tissue.channel,), every, path))
        return entities

    def record(self, k: int, row: int, q: np.ndarray) -> None:
        """On the scene's ticks: the robot's commanded joint positions `q`, the servos' setpoint
        (`row`: the tick's row of an every-tick ring). Reading the measured ones from PyBullet
        costs 6 us (0.6 us a tick on average), for a robot drawn within micrometres of them."""
        if k % self.every == 0 and self.joints is not None:
            self.joints[row // self.every] = q


class MasterScene:
    """Teleoperation's part: the master's pose mapped into the slave's frame (`world/master_pose`:
    the desired tip position and the master's rotation mapped), and the master's frame placed in
    the world by the mapping (`world/master`: translation and scale, re-anchored at each
    engage), which carries the master-side fixtures, static, in the master's own coordinates."""

    def __init__(self, trace, every: int, fixtures) -> None:
        self.every = every
        self.rotation = trace.channel(MASTER_ROTATION, 9, every=every)
        self.placement = trace.channel(MASTER_MAP, 4, every=every)
        moving = [
            Moving("world/master_pose", "pose", ("slave/desired_position", MASTER_ROTATION), every),
            Moving("world/master", "placement", (MASTER_MAP,), every),
        ]
        items = [("world/master_pose", (static.rr.TransformAxes3D(axis_length=static.TOOL_AXES),))]
        send_static(trace, items + static.fixture_items(fixtures), moving)

    def record(self, k: int, row: int, mapping) -> None:
        """On the scene's ticks: the mapped rotation and the master frame's placement: world =
        scale * master + t, t = -scale * (the world's origin in the master's frame)."""
        if k % self.every:
            return
        row //= self.every
        self.rotation[row] = mapping.desired_rotation.reshape(-1)
        scale = mapping.scale
        origin = np.asarray(mapping.slave_in_master((0.0, 0.0, 0.0)))
        self.placement[row, :3] = -scale * origin
        self.placement[row, 3] = scale
