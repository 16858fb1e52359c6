"""The unix_dgram CAN interface (bench/unix_bus.py): a bus between processes on one machine, as
python-can's entry point, with a dyno peer in another process (`maneuver dyno-sim`). Real sockets,
a real peer process: nothing mocked."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import can
import pytest

from maneuver.params.bench import resolve_bench

ROOT = Path(__file__).resolve().parent.parent
VEH = ROOT / "vehicles"


@pytest.fixture
def buses(tmp_path):
    made = []

    def bus():
        b = can.Bus(interface="unix_dgram", channel=str(tmp_path / "bus"))
        made.append(b)
        return b

    yield bus
    for b in made:
        b.shutdown()


def test_every_other_node_hears_a_frame_whole_and_no_node_hears_its_own(buses):
    a, b, c = buses(), buses(), buses()
    a.send(can.Message(arbitration_id=0x1ABCDEF0, data=b"\x00\xff\x10", is_extended_id=True))
    for other in (b, c):
        m = other.recv(2.0)
        assert (m.arbitration_id, m.is_extended_id, m.dlc, bytes(m.data)) == (0x1ABCDEF0, True, 3, b"\x00\xff\x10")
    assert a.recv(0.05) is None
    b.send(can.Message(arbitration_id=0x301, data=bytes(range(8)), is_extended_id=False))
    m = a.recv(2.0)
    assert (m.arbitration_id, m.is_extended_id, bytes(m.data)) == (0x301, False, bytes(range(8)))
    assert c.recv(2.0).arbitration_id == 0x301


def test_after_its_first_frame_a_node_sends_on_a_connected_socket_and_is_still_heard(buses):
    """The first frame to a node goes from the sender's bound socket (the receiver learns it from the
    address); the rest on a socket connected to that node (no path lookup a frame), in order."""
    import socket

    a, b = buses(), buses()
    for i in range(5):
        a.send(can.Message(arbitration_id=0x200 + i, data=bytes([i]), is_extended_id=False))
    assert [b.recv(2.0).arbitration_id for _ in range(5)] == [0x200 + i for i in range(5)]
    assert list(a._tx) == [str(b.path)] and str(a.path) in b._peers  # learned from the first frame
    b.send(can.Message(arbitration_id=0x300, data=b"", is_extended_id=False))
    assert a.recv(2.0).arbitration_id == 0x300
    # a node gone, and another at its path (a path is the process and the bus object's id, which Python
    # reuses): the connected socket is refused, the frame goes to the path again, and the newcomer hears it
    path = b.path
    b.shutdown()
    newcomer = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    newcomer.bind(str(path))
    newcomer.settimeout(2.0)
    a.send(can.Message(arbitration_id=0x400, data=b"", is_extended_id=False))
    assert newcomer.recv(64)[:4] == (0x400).to_bytes(4, "little") and str(path) in a._peers
    newcomer.close()


def test_a_node_that_left_is_dropped_and_its_socket_removed(buses, tmp_path):
    a, b = buses(), buses()
    a.send(can.Message(arbitration_id=1, data=b"x", is_extended_id=False))
    assert b.recv(2.0) is not None
    path = b.path
    b.shutdown()
    assert not path.exists()
    a.send(can.Message(arbitration_id=2, data=b"y", is_extended_id=False))  # no error: as on a bus no one acks
    assert a._peers == [] and a._tx == {}  # (its connected sending socket closed with it)
    late = buses()  # a node that joins later is heard as soon as it speaks
    late.send(can.Message(arbitration_id=3, data=b"z", is_extended_id=False))
    assert a.recv(2.0).arbitration_id == 3
    a.send(can.Message(arbitration_id=4, data=b"w", is_extended_id=False))
    assert late.recv(2.0).arbitration_id == 4


def test_it_carries_classic_frames_only(buses):
    a = buses()
    with pytest.raises(can.CanOperationError):
        a.send(can.Message(arbitration_id=1, data=bytes(12), is_fd=True, is_extended_id=False))
    with pytest.raises(can.CanInterfaceNotImplementedError):
        can.Bus(interface="unix_dgram", channel=str(a.folder), receive_own_messages=True)


def test_the_coastdown_over_can_with_the_peer_in_another_process_on_unix_dgram(tmp_path):
    """The shipped CAN bench moved to unix_dgram: `maneuver run --no-realtime` against `maneuver
    dyno-sim` in its own process passes, with the virtual bench's verdict."""
    text = Path(resolve_bench("can_2wd")).read_text()
    assert 'interface = "udp_multicast"' in text
    text = text.replace('interface = "udp_multicast"', 'interface = "unix_dgram"')
    text = text.replace('channel = "239.74.163.2"', f'channel = "{tmp_path / "bus"}"')
    text = text.replace("watchdog_ms = 50.0", "watchdog_ms = 2000.0").replace("host_timeout_ms = 100.0",
                                                                              "host_timeout_ms = 10000.0")
    (tmp_path / "bench.toml").write_text(text)
    seq = tmp_path / "s.mnv"
    seq.write_text(f'vehicle "{VEH / "sedan_1600.toml"}"\nbench "bench.toml"\nstep cd:\n    shift neutral\n'
                   "    accelerate to 62 km/h\n    coastdown from 60 km/h to 20 km/h in bands of 10 km/h\n")
    peer = subprocess.Popen([sys.executable, "-m", "maneuver", "dyno-sim", "--bench", str(tmp_path / "bench.toml"),
                             "--vehicle", str(VEH / "sedan_1600.toml"), "--idle-exit", "20"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert peer.stdout.readline().startswith("dyno peer")
        proc = subprocess.run([sys.executable, "-m", "maneuver", "run", str(seq), "--out", str(tmp_path / "o"),
                               "--benches", str(tmp_path), "--no-realtime", "--quiet",
                               "--no-db"], capture_output=True, text=True, timeout=300)
    finally:
        peer.kill()
        peer.wait(5)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    data = json.loads((tmp_path / "o" / "result.json").read_text())
    assert data["verdict"] == "passed" and data["steps"][0]["coastdowns"][0]["complete"]
    assert not any(p.suffix == ".sock" and p.name.startswith(f"{os.getpid()}-") for p in (tmp_path / "bus").iterdir())


def test_a_node_that_does_not_read_never_blocks_a_sender(buses, tmp_path):
    import socket
    import time

    a = buses()
    deaf = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)  # a node that stopped reading (a dyno-sim on Ctrl-Z)
    deaf.bind(str(tmp_path / "bus" / "deaf.sock"))
    t0 = time.monotonic()
    for i in range(2000):  # far more than its queue holds
        a.send(can.Message(arbitration_id=0x100, data=b"12345678", is_extended_id=False))
    assert time.monotonic() - t0 < 30  # it returned: frames to the deaf node are lost to it alone
    deaf.close()


def test_a_malformed_datagram_is_dropped_and_a_shared_folder_refused(buses, tmp_path):
    import socket
    import struct

    a = buses()
    other = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    for junk in (b"", b"x" * 15, b"x" * 17, struct.pack("=IB3x8s", 0x123, 200, b"12345678")):  # dlc 200
        other.sendto(junk, str(a.path))
    other.sendto(struct.pack("=IB3x8s", 0x124, 2, b"ok"), str(a.path))
    m = a.recv(2.0)
    assert (m.arbitration_id, bytes(m.data)) == (0x124, b"ok") and a.recv(0.05) is None
    other.close()
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    with pytest.raises(can.CanInitializationError, match="writable by no one else"):
        can.Bus(interface="unix_dgram", channel=str(shared))
