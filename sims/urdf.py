"""URDFs of the two slave robots with our tool, and of the tool alone (freehand), generated from a
few parameters.

The same text builds the PyBullet body and the pinocchio model, so the two agree by
construction. Link frames follow the tool convention: the tool z axis runs along the shaft
toward the tip; the `tool_tip` link frame sits at the tip point.

The 7-DOF arm uses the KUKA LBR iiwa kinematics and inertias of pybullet_data's
`kuka_iiwa/model.urdf`, with primitive shapes instead of meshes and the real LBR iiwa 7 R800
joint speed limits (98, 98, 100, 130, 140, 180, 180 deg/s) instead of that file's 10 rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass

from core.checks import bounded, check_bounds
from sims.errors import SimError


@dataclass(frozen=True)
class ToolParams:
    """A straight instrument: handle, shaft and tip. SI units.

    Default shaft: 20 G (0.9 mm diameter), 30 mm long; tip: a 0.1 g bead (0.98 mN of weight,
    tared away by the sensor model)."""

    shaft_length: float = bounded(0.03, low=0.0, strict=True, unit="m")
    shaft_diameter: float = bounded(0.0009, low=0.0, strict=True, unit="m")
    handle_length: float = bounded(0.08, low=0.0, strict=True, unit="m")
    handle_diameter: float = bounded(0.012, low=0.0, strict=True, unit="m")
    handle_mass: float = bounded(0.05, low=0.0, strict=True, unit="kg")
    shaft_mass: float = bounded(0.001, low=0.0, strict=True, unit="kg")
    tip_mass: float = bounded(0.0001, low=0.0, strict=True, unit="kg")

    def __post_init__(self) -> None:
        names = (
            "shaft_length",
            "shaft_diameter",
            "handle_length",
            "handle_diameter",
            "handle_mass",
            "shaft_mass",
            "tip_mass",
        )
        check_bounds(self, "tool", names, error=SimError)

    @property
    def bead_radius(self) -> float:
        """The tip bead's radius (m): the shaft's (the bead is as wide as the shaft)."""
        return self.shaft_diameter / 2


DEFAULT_TOOL = ToolParams()

# name, parent origin xyz, rpy, lower, upper, velocity (rad/s), mass, com xyz, inertia diag
_IIWA_JOINTS = (
    ((0, 0, 0.1575), (0, 0, 0), 2.96705972839, 1.71042, 4.0, (0, -0.03, 0.12), (0.1, 0.09, 0.02)),
    (
        (0, 0, 0.2025),
        (1.57079632679, 0, 3.14159265359),
        2.09439510239,
        1.71042,
        4.0,
        (0.0003, 0.059, 0.042),
        (0.05, 0.018, 0.044),
    ),
    (
        (0, 0.2045, 0),
        (1.57079632679, 0, 3.14159265359),
        2.96705972839,
        1.74533,
        3.0,
        (0, 0.03, 0.13),
        (0.08, 0.075, 0.01),
    ),
    (
        (0, 0, 0.2155),
        (1.57079632679, 0, 0),
        2.09439510239,
        2.26893,
        2.7,
        (0, 0.067, 0.034),
        (0.03, 0.01, 0.029),
    ),
    (
        (0, 0.1845, 0),
        (-1.57079632679, 3.14159265359, 0),
        2.96705972839,
        2.44346,
        1.7,
        (0.0001, 0.021, 0.076),
        (0.02, 0.018, 0.005),
    ),
    (
        (0, 0, 0.2155),
        (1.57079632679, 0, 0),
        2.09439510239,
        3.14159,
        1.8,
        (0, 0.0006, 0.0004),
        (0.005, 0.0036, 0.0047),
    ),
    (
        (0, 0.081, 0),
        (-1.57079632679, 3.14159265359, 0),
        3.05432619099,
        3.14159,
        0.3,
        (0, 0, 0.02),
        (0.001, 0.001, 0.001),
    ),
)
_IIWA_FLANGE = 0.045  # m from link_7's frame to the flange face


def _vec(values: tuple[float, ...]) -> str:
    return " ".join(f"{v:.12g}" for v in values)


def _link(name: str, mass: float, com: tuple, inertia: tuple, shape: str = "") -> str:
    ixx, iyy, izz = inertia
    return f"""  <link name="{name}">
    <inertial>
      <origin xyz="{_vec(com)}" rpy="0 0 0"/>
      <mass value="{mass:.12g}"/>
      <inertia ixx="{ixx:.12g}" ixy="0" ixz="0" iyy="{iyy:.12g}" iyz="0" izz="{izz:.12g}"/>
    </inertial>{shape}
  </link>
"""


def _cylinder(radius: float, length: float, center_z: float, collision_trim: float = 0.0) -> str:
    """A cylinder along z; the collision cylinder may stop `collision_trim` short of the +z end."""

    def geometry(span: float, center: float) -> str:
        origin = f'<origin xyz="0 0 {center:.12g}" rpy="0 0 0"/>'
        return f'{origin}<geometry><cylinder radius="{radius:.12g}" length="{span:.12g}"/></geometry>'

    visual = geometry(length, center_z)
    collision = geometry(length - collision_trim, center_z - collision_trim / 2)
    return f"\n    <visual>{visual}</visual>\n    <collision>{collision}</collision>"


def _sphere(radius: float) -> str:
    geometry = f'<origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="{radius:.12g}"/></geometry>'
    return f"\n    <visual>{geometry}</visual>\n    <collision>{geometry}</collision>"


def _joint(
    name: str, kind: str, parent: str, child: str, xyz: tuple, rpy: tuple = (0, 0, 0), extra: str = ""
) -> str:
    return f"""  <joint name="{name}" type="{kind}">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>{extra}
  </joint>
"""


def _limits(lower: float, upper: float, velocity: float, effort: float, axis: tuple = (0, 0, 1)) -> str:
    return (
        f'\n    <axis xyz="{_vec(axis)}"/>'
        f'\n    <limit lower="{lower:.12g}" upper="{upper:.12g}"'
        f' velocity="{velocity:.12g}" effort="{effort:.12g}"/>'
    )


def _cylinder_inertia(mass: float, radius: float, length: float) -> tuple[float, float, float]:
    side = mass * (3 * radius**2 + length**2) / 12
    return side, side, mass * radius**2 / 2


def _tool(parent: str, mount_xyz: tuple, mount_rpy: tuple, tool: ToolParams) -> str:
    """handle sensor (fixed) -> handle -> shaft -> tip sensor (fixed) -> tool_tip, along +z."""
    return _joint("handle_sensor_joint", "fixed", parent, "handle", mount_xyz, mount_rpy) + _instrument(tool)


def _instrument(tool: ToolParams) -> str:
    """handle -> shaft -> tip sensor (fixed) -> tool_tip, along +z from the handle's end."""
    handle_r, shaft_r = tool.handle_diameter / 2, tool.shaft_diameter / 2
    tip_r = tool.bead_radius
    tip_inertia = (2 / 5 * tool.tip_mass * tip_r**2,) * 3
    return (
        _link(
            "handle",
            tool.handle_mass,
            (0, 0, tool.handle_length / 2),
            _cylinder_inertia(tool.handle_mass, handle_r, tool.handle_length),
            _cylinder(handle_r, tool.handle_length, tool.handle_length / 2),
        )
        + _joint("shaft_joint", "fixed", "handle", "shaft", (0, 0, tool.handle_length))
        + _link(
            "shaft",
            tool.shaft_mass,
            (0, 0, tool.shaft_length / 2),
            _cylinder_inertia(tool.shaft_mass, shaft_r, tool.shaft_length),
            # Stop the shaft's collision shape short of the tip bead, so that contact at the end
            # of the tool goes through the tip and its sensor.
            _cylinder(shaft_r, tool.shaft_length, tool.shaft_length / 2, collision_trim=2 * shaft_r),
        )
        + _joint("tip_sensor_joint", "fixed", "shaft", "tool_tip", (0, 0, tool.shaft_length))
        + _link("tool_tip", tool.tip_mass, (0, 0, 0), tip_inertia, _sphere(tip_r))
    )


def freehand_tool_urdf(tool: ToolParams = DEFAULT_TOOL) -> str:
    """The instrument alone, a free body held in the hand (sims/freehand_tool.py): the robots'
    tool from its handle on, the handle its base link, the same tip sensor joint and bead."""
    return f'<?xml version="1.0"?>\n<robot name="freehand_tool">\n{_instrument(tool)}</robot>\n'


def iiwa_tool_urdf(tool: ToolParams = DEFAULT_TOOL) -> str:
    """The 7-DOF arm (KUKA LBR iiwa kinematics) with the tool on its flange."""
    parts = ['<?xml version="1.0"?>\n<robot name="iiwa_tool">\n']
    parts.append(_link("base", 0.0, (-0.1, 0, 0.07), (0.05, 0.06, 0.03), _cylinder(0.1, 0.1575, 0.07875)))
    parent = "base"
    for index, (xyz, rpy, limit, velocity, mass, com, inertia) in enumerate(_IIWA_JOINTS, start=1):
        link = f"link_{index}"
        parts.append(
            _joint(
                f"joint_{index}", "revolute", parent, link, xyz, rpy, _limits(-limit, limit, velocity, 300.0)
            )
        )
        parts.append(_link(link, mass, com, inertia, _cylinder(0.06, 0.12, 0.06)))
        parent = link
    parts.append(_tool(parent, (0, 0, _IIWA_FLANGE), (0, 0, 0), tool))
    parts.append("</robot>\n")
    return "".join(parts)


# Steady-hand eye robot: XYZ stages, then roll (about x) and tilt (about y) with the tool hanging
# down; a revolute joint sits between the prismatic chain and the tool (docs/references.md, "PyBullet").
STAGE_TRAVEL = 0.05  # m, each way
STAGE_SPEED = 0.05  # m/s
ROTARY_RANGE = 0.5  # rad, each way
ROTARY_SPEED = 1.0  # rad/s
TOOL_HEIGHT = 0.25  # m above the base at zero stroke


def steady_hand_urdf(tool: ToolParams = DEFAULT_TOOL) -> str:
    """XYZ linear stages, roll and tilt joints, and the tool pointing down (-z world)."""
    parts = ['<?xml version="1.0"?>\n<robot name="steady_hand">\n']
    parts.append(_link("base", 0.0, (0, 0, 0), (0.1, 0.1, 0.1), _cylinder(0.05, 0.02, 0.01)))
    parent = "base"
    for name, axis in (("stage_x", (1, 0, 0)), ("stage_y", (0, 1, 0)), ("stage_z", (0, 0, 1))):
        link = f"{name}_carriage"
        limits = _limits(-STAGE_TRAVEL, STAGE_TRAVEL, STAGE_SPEED, 200.0, axis)
        parts.append(_joint(name, "prismatic", parent, link, (0, 0, 0), (0, 0, 0), limits))
        parts.append(_link(link, 0.5, (0, 0, 0), (0.001, 0.001, 0.001)))
        parent = link
    parts.append(_joint("column", "fixed", parent, "column", (0, 0, TOOL_HEIGHT)))
    parts.append(_link("column", 0.3, (0, 0, 0), (0.001, 0.001, 0.001)))
    rotary = {"lower": -ROTARY_RANGE, "upper": ROTARY_RANGE, "velocity": ROTARY_SPEED, "effort": 20.0}
    parts.append(
        _joint(
            "roll", "revolute", "column", "roll_link", (0, 0, 0), (0, 0, 0), _limits(**rotary, axis=(1, 0, 0))
        )
    )
    parts.append(_link("roll_link", 0.1, (0, 0, 0), (1e-4, 1e-4, 1e-4)))
    parts.append(
        _joint(
            "tilt",
            "revolute",
            "roll_link",
            "tilt_link",
            (0, 0, 0),
            (0, 0, 0),
            _limits(**rotary, axis=(0, 1, 0)),
        )
    )
    parts.append(_link("tilt_link", 0.1, (0, 0, 0), (1e-4, 1e-4, 1e-4)))
    # The tool hangs from the rotary axes' intersection, z pointing down (rotated pi about x).
    parts.append(_tool("tilt_link", (0, 0, 0), (3.14159265358979, 0, 0), tool))
    parts.append("</robot>\n")
    return "".join(parts)
