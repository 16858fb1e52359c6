"""The roller-bench protocol on CAN, as the shipped DBC (benches/dyno.dbc) describes it.

One module for both ends, the host adapter (can_bench.py) and the dyno peer (dyno_sim.py), so the
two cannot disagree. cantools reads the DBC; the fixed frames of a control step are then packed and
unpacked by codecs compiled from its layout (can_codec.py), values in the fixed orders below, with
no dictionary and no cantools call per frame. docs/can.md.
"""

from __future__ import annotations

import socket
import sys
from importlib import resources
from pathlib import Path

import can
import cantools

from maneuver.bench.can_codec import FrameCodec

MODE_IDLE, MODE_SPEED, MODE_FORCE = 0, 1, 2
ALIVE_MOD = 16  # the 4-bit alive counters wrap at 16
FAULT_NONE, FAULT_DRIVE, FAULT_LOAD_CELL, FAULT_HOST_WATCHDOG, FAULT_OVERSPEED = 0, 1, 2, 3, 4
# the fixed frames' signals, in the order their codecs take and give them
CMD_SIGNALS = ("SetSpeed", "SetAccel", "SetForce", "Mode", "Gear", "AliveCounter", "EStop")
MEAS_SIGNALS = ("LoadCell", "RollerSpeed", "AliveCounter", "Saturated", "CmdCounter")
STATUS_SIGNALS = ("Ready", "Fault", "EStop", "Standstill", "Mode", "AliveCounter", "FaultCode")
ROBOT_SIGNALS = ("Pedal", "Brake", "Clutch", "Gear", "ManualGear", "AliveCounter")
VEHICLE_SIGNALS = ("EngineSpeed", "Selected", "Locked", "ShiftLeft", "AliveCounter", "ManualGear")
# what a received frame is (Protocol.known)
CMD, MEAS, STATUS, ROBOT, VEHICLE, OTHER = range(6)
FAULT_TEXT = {FAULT_DRIVE: "drive fault", FAULT_LOAD_CELL: "load-cell fault",
              FAULT_HOST_WATCHDOG: "the dyno lost the host's commands", FAULT_OVERSPEED: "over-speed"}


def dbc_path(name: str, base: Path | None = None) -> Path:
    """The shipped DBC by file name, or a path relative to the bench file's folder."""
    shipped = resources.files("maneuver").joinpath("benches", name)
    if shipped.is_file():
        return Path(str(shipped))
    p = Path(name)
    return p if p.is_absolute() or base is None else base / p


class Protocol:
    """The messages of one bench: command, measurement and status frames, encoded with cantools."""

    def __init__(self, dbc: Path, rollers: int):
        self.db = cantools.database.load_file(str(dbc))
        self.cmd = [self.db.get_message_by_name(f"HOST_CMD_{r}") for r in range(rollers)]
        self.meas = [self.db.get_message_by_name(f"DYNO_MEAS_{r}") for r in range(rollers)]
        self.status = self.db.get_message_by_name("DYNO_STATUS")
        # its cycle (the DBC's GenMsgCycleTime): the dyno sends it that often and at once on a change;
        # none in the DBC: with every answer (the protocol before)
        self.status_cycle_s = (self.status.cycle_time or 0) / 1000.0
        self.robot = self.db.get_message_by_name("ROBOT_CMD")
        self.vehicle = self.db.get_message_by_name("VEHICLE_MEAS")
        self.brake_hold = self.db.get_message_by_name("BRAKE_HOLD")
        self.by_id = {m.frame_id: m for m in self.db.messages}
        self.lengths = {m.frame_id: m.length for m in self.db.messages}
        self.cmd_codec = [FrameCodec(m, CMD_SIGNALS) for m in self.cmd]
        # CmdCounter (the command a measurement was taken under) is optional: a DBC without it pairs
        # each measurement with the last command sent, as a dyno that steps and then measures would
        self.cmd_counter = all("CmdCounter" in {s.name for s in m.signals} for m in self.meas)
        meas_signals = MEAS_SIGNALS if self.cmd_counter else MEAS_SIGNALS[:-1]
        self.meas_codec = [FrameCodec(m, meas_signals) for m in self.meas]
        self.status_codec = FrameCodec(self.status, STATUS_SIGNALS)
        self.robot_codec = FrameCodec(self.robot, ROBOT_SIGNALS)
        self.vehicle_codec = FrameCodec(self.vehicle, VEHICLE_SIGNALS)
        # frame id -> (what it is, its roller, its codec; None for a message without a fixed codec)
        self.kinds = {m.frame_id: (OTHER, 0, None) for m in self.db.messages}
        for tag, codecs in ((CMD, self.cmd_codec), (MEAS, self.meas_codec), (STATUS, [self.status_codec]),
                            (ROBOT, [self.robot_codec]), (VEHICLE, [self.vehicle_codec])):
            self.kinds.update({c.frame_id: (tag, r, c) for r, c in enumerate(codecs)})
        # the DBC's ranges are the plausibility limits of the values received
        self.load_cell_range = (self.meas[0].get_signal_by_name("LoadCell").minimum,
                                self.meas[0].get_signal_by_name("LoadCell").maximum)

    @staticmethod
    def frame(message, values: dict) -> can.Message:
        """Any message of the DBC from a dictionary of its signals (cantools encodes it)."""
        return can.Message(arbitration_id=message.frame_id, data=message.encode(values, strict=False),
                           is_extended_id=False)

    @staticmethod
    def _message(codec: FrameCodec, *values) -> can.Message:
        return can.Message(arbitration_id=codec.frame_id, data=codec.encode_values(values), is_extended_id=False)

    def command(self, roller: int, mode: int, speed: float, accel: float, force: float, gear: int, alive: int,
                estop: bool) -> can.Message:
        return self._message(self.cmd_codec[roller], min(max(speed, 0.0), 104.8575), min(max(accel, -20.48), 20.47),
                             min(max(force, -26214.4), 26214.35), mode, min(max(gear, 0), 15), alive % ALIVE_MOD,
                             int(estop))

    def measurement(self, roller: int, load_cell: float, speed: float, alive: int, saturated: bool,
                    cmd_counter: int = 0) -> can.Message:
        """`cmd_counter`: the alive counter of the host command in force while this was measured."""
        values = (load_cell, min(max(speed, 0.0), 104.8575), alive % ALIVE_MOD, int(saturated))
        return self._message(self.meas_codec[roller], *values, *((cmd_counter % ALIVE_MOD,) if self.cmd_counter else ()))

    def status_frame(self, ready: bool, fault: int, estop: bool, standstill: bool, mode: int,
                     alive: int) -> can.Message:
        return self._message(self.status_codec, int(ready), int(fault != FAULT_NONE), int(estop), int(standstill),
                             mode, alive % ALIVE_MOD, fault)

    def robot_command(self, car, alive: int) -> can.Message:
        """The robot's actuators, as they stand on the host's mirror of the car (can_car.py)."""
        pt = car.pt
        return self._message(self.robot_codec, min(max(pt.pedal, 0.0), 1.0), min(max(car.brake, 0.0), 1.0),
                             min(max(pt.clutch, 0.0), 1.0), min(max(car.gear, 0), 15),
                             getattr(pt, "manual_gear", None) or 0, alive % ALIVE_MOD)

    def brake_hold_frame(self, pressures, alive: int) -> can.Message:
        """The pressure held on each wheel's brake (fl, fr, rl, rr; 0..1): `set brake`."""
        return self.frame(self.brake_hold, {
            **{f"Pressure{w}": min(max(p, 0.0), 1.0) for w, p in zip(("FL", "FR", "RL", "RR"), pressures)},
            "AliveCounter": alive % ALIVE_MOD})

    def vehicle_state(self, pt, alive: int) -> can.Message:
        return self._message(self.vehicle_codec, min(max(pt.engine_w, 0.0), 1310.7), getattr(pt, "selected", 0),
                             int(pt.locked), min(max(getattr(pt, "shift_left_s", 0.0), 0.0), 65.5),
                             alive % ALIVE_MOD, getattr(pt, "manual_gear", None) or 0)

    def known(self, msg: can.Message) -> tuple[int, int, FrameCodec | None] | None:
        """-> (CMD, MEAS, ... or OTHER, roller, codec) for a frame of this protocol, or None for one it
        does not know; `codec.decode(msg.data)` gives its values. A known frame that does not decode
        (wrong length) raises ValueError."""
        kind = self.kinds.get(msg.arbitration_id)
        if kind is None or msg.is_extended_id or msg.is_error_frame or msg.is_remote_frame:
            return None
        if len(msg.data) != self.lengths[msg.arbitration_id]:
            m = self.by_id[msg.arbitration_id]
            raise ValueError(f"{m.name} with {len(msg.data)} bytes, the DBC says {m.length}")
        return kind

    def decode(self, msg: can.Message) -> tuple[object, dict] | None:
        """-> (message definition, values), or None for a frame this protocol does not know.
        A known frame that does not decode (wrong length) raises ValueError."""
        if self.known(msg) is None:
            return None
        m = self.by_id[msg.arbitration_id]
        return m, m.decode(bytes(msg.data), decode_choices=False)


#: Linux's IP_MULTICAST_ALL and IPV6_MULTICAST_ALL (linux/in.h, linux/in6.h; not in `socket`)
MULTICAST_ALL = {socket.AF_INET: (socket.IPPROTO_IP, 49), socket.AF_INET6: (socket.IPPROTO_IPV6, 29)}


def open_bus(link, **extra) -> can.BusABC:
    """A python-can bus from a bench file's [can] table (interface, channel, bitrate)."""
    kwargs = dict(extra)
    if link.bitrate is not None:
        kwargs["bitrate"] = link.bitrate
    if link.port is not None:
        kwargs["port"] = link.port
    bus = can.Bus(interface=link.interface, channel=link.channel, **kwargs)
    if link.interface == "udp_multicast":
        own_group_only(bus)
    return bus


def own_group_only(bus: can.BusABC) -> None:
    """python-can's udp_multicast binds its port on every address, and Linux then hands the socket the
    datagrams of every group any socket on the machine joined: two benches on two groups would hear
    each other's dynos. Only the bench's own group, then (elsewhere a group is already private)."""
    sock = getattr(getattr(bus, "_multicast", None), "_socket", None)
    if sock is None or not sys.platform.startswith("linux") or sock.family not in MULTICAST_ALL:
        return
    sock.setsockopt(*MULTICAST_ALL[sock.family], 0)
