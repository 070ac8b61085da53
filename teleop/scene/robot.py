"""The robot in the scene, on the writer's side: its links from the session's URDF (rerun's
own loader, `rerun.urdf.UrdfTree`; the visual geometries only, the collision ones repeat
them), tied to the world (the robots are loaded at its origin), and its joint transforms over
time from the joint positions the loop records at the scene's rate (`robot/joint_positions`).

Each movable joint's transform is a Transform3D between its parent and child links' frames
(rerun 0.41's named frames), all of them on one entity, `world/<robot>/joints`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

WORLD_FRAME = "tf#/world"  # the frame of the `world` entity, the scene's root


class Robot:
    """A URDF logged once (static) and its joints' columns for each chunk."""

    def __init__(self, recording, urdf: str | Path, joints: list[str], root: str = "world") -> None:
        import rerun as rr
        from rerun.urdf import UrdfTree

        # its static joint transforms under the root too (rerun puts them at /tf_static)
        tree = UrdfTree.from_file_path(
            str(urdf), entity_path_prefix=root, static_transform_entity_path=f"{root}/urdf_static"
        )
        chunks = [chunk for chunk in tree.stream() if "/collision_geometries/" not in chunk.entity_path]
        recording.send_chunks(chunks)
        self.entity = f"{root}/{tree.name}"
        base = tree.root_link().name
        recording.log(
            f"{self.entity}/base_in_world",
            rr.Transform3D(parent_frame=WORLD_FRAME, child_frame=base),
            static=True,
        )
        by_name = {joint.name: joint for joint in tree.joints()}
        missing = [name for name in joints if name not in by_name]
        if missing:
            raise ValueError(f"trace scene: joints {missing} are not in the URDF {urdf}")
        self.joints = [by_name[name] for name in joints]
        unknown = [j.name for j in self.joints if j.joint_type not in ("revolute", "continuous", "prismatic")]
        if unknown:
            raise ValueError(f"trace scene: joints {unknown}: expected revolute or prismatic joints")
        self.rr = rr
        self.origins = np.array([joint.origin_xyz for joint in self.joints])
        self.rotations = np.array([quaternion_rpy(*joint.origin_rpy) for joint in self.joints])
        self.axes = np.array([joint.axis for joint in self.joints], dtype=float)
        self.prismatic = np.array([joint.joint_type == "prismatic" for joint in self.joints])
        self.parents = [joint.parent_link for joint in self.joints]
        self.children = [joint.child_link for joint in self.joints]

    def columns(self, positions: np.ndarray):
        """For one entity, `<robot>/joints`, a row a joint a tick (the joints of a tick
        share its time, in the order of `joints`): the Transform3D of each joint at the rows'
        joint positions (n, dof). In numpy: rerun's per-joint `compute_transform_columns` took
        0.7 ms a joint a chunk."""
        rows = len(positions)
        q = positions.reshape(-1)  # row-major: tick by tick, the joints of a tick together
        axes = np.tile(self.axes, (rows, 1))
        origins = np.tile(self.origins, (rows, 1))
        rotations = np.tile(self.rotations, (rows, 1))
        prismatic = np.tile(self.prismatic, rows)
        slide = np.where(prismatic[:, None], axes * q[:, None], 0.0)
        translation = origins + rotate(rotations, slide)
        angle = np.where(prismatic, 0.0, q)
        turn = np.hstack((axes * np.sin(angle / 2)[:, None], np.cos(angle / 2)[:, None]))
        columns = self.rr.Transform3D.columns(
            translation=translation,
            quaternion=multiply(rotations, turn),
            parent_frame=self.parents * rows,
            child_frame=self.children * rows,
        )
        return columns


def quaternion_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The xyzw quaternion of URDF's rpy: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    about = [
        np.array([*(np.sin(a / 2) * e), np.cos(a / 2)])
        for a, e in zip((yaw, pitch, roll), np.eye(3)[::-1], strict=True)
    ]
    return multiply(multiply(about[0][None], about[1][None]), about[2][None])[0]


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of xyzw quaternions, row by row."""
    ax, ay, az, aw = a.T
    bx, by, bz, bw = b.T
    return np.stack(
        (
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ),
        axis=1,
    )


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Each vector rotated by its xyzw quaternion."""
    u, w = q[:, :3], q[:, 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)
