"""Haptic master devices: the CRTK device interface, a simulated master, the safety layer and
the master loop (compliance fixtures + scaled tip force -> safety -> device)."""

from haptics.device import DEVICE_SPECS, Buttons, DeviceSpec, HapticDevice, OperatingState, device_spec
from haptics.master_loop import MasterLoop
from haptics.safety import SafetyEvent, SafetyLayer, SafetyParams
from haptics.simulated_master import MasterDynamics, SimulatedMaster

__all__ = [
    "DEVICE_SPECS",
    "Buttons",
    "DeviceSpec",
    "HapticDevice",
    "MasterDynamics",
    "MasterLoop",
    "OperatingState",
    "SafetyEvent",
    "SafetyLayer",
    "SafetyParams",
    "SimulatedMaster",
    "device_spec",
]
