"""A CAN bus between processes on one machine: python-can's interface `unix_dgram` (an entry point of
this package), for a dyno peer in another process when no CAN hardware or kernel CAN is there.

Every node is a Unix datagram socket in one folder, the channel. A frame goes to every other node's
socket, as one datagram of 16 bytes (the identifier with its flags, the length, the data), so every
node hears every frame but its own, as on a CAN bus. Why not python-can's udp_multicast: it wraps
each frame in msgpack, every node hears its own frames back, and on Linux it hears every group on
the machine; its cost per frame (about 12-25 us of CPU at each end) kept a coastdown with the peer
in another process near 30x real time (docs/performance.md). This is the same bus semantics in a
few system calls. After its first frame to a node (from its bound socket, whose address
introduces it), a node sends to it on a socket connected to it: the kernel looks the node's path up
once, not every frame.

A receive looks for a frame for up to SPIN_S before it sleeps (on more than one core): a peer in
lockstep answers within tens of microseconds, and a process put to sleep and woken again costs
more than that on a VM (the coastdown with the peer in another process: 94x real time sleeping at
once, 133x looking first; a paced bench's peer spends 0.2 ms of each period looking).
A node reads the folder for the others at its first frame and every RESCAN_S after, and learns a
node at once from the first frame it hears from it; a node that has gone (its socket refuses) is
dropped. The folder is the user's (created 0700 if missing); a node's socket is removed when its
bus shuts down.
"""

from __future__ import annotations

import os
import select
import socket
import struct
import time
from pathlib import Path

import can

_FRAME = struct.Struct("=IB3x8s")  # identifier | flags, length, data
_EXTENDED, _REMOTE, _ERROR = 1 << 31, 1 << 30, 1 << 29
_ID_MASK = (1 << 29) - 1
# how long a receive looks for a frame before it sleeps in poll; on one core it would only delay the
# peer it waits for
SPIN_S = 200e-6 if len(os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else [0, 0]) > 1 else 0.0
RESCAN_S = 0.5  # how often a sending node reads the folder again for nodes that joined


class UnixDatagramBus(can.BusABC):
    """`can.Bus(interface="unix_dgram", channel=FOLDER)`: classic CAN frames (at most 8 bytes)."""

    def __init__(self, channel: str, receive_own_messages: bool = False, **kwargs):
        if receive_own_messages:
            raise can.CanInterfaceNotImplementedError("unix_dgram does not echo a node's own frames")
        self.folder = Path(channel)
        self.folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = self.folder.stat()
        if hasattr(os, "getuid") and (st.st_uid != os.getuid() or st.st_mode & 0o022):
            raise can.CanInitializationError(f"unix_dgram: the channel folder {self.folder} must be this user's own and "
                                             "writable by no one else (another user could join the bus)")
        self.path = self.folder / f"{os.getpid()}-{id(self):x}.sock"
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self._sock.bind(str(self.path))
        os.chmod(self.path, 0o600)
        self._poll = select.poll()
        self._poll.register(self._sock.fileno(), select.POLLIN)
        self._peers: list[str] = []
        # each node's sending socket, connected to it: the kernel then looks its path up once, not at every
        # frame (a send 2.2 us instead of 3.8 here). A node learns a sender from the address of its first frame
        # (sent from the bound socket); a connected socket's frames come without one.
        self._tx: dict[str, socket.socket] = {}
        self._scanned = 0.0
        self.channel_info = f"unix datagram sockets in {self.folder}"
        super().__init__(channel=channel, **kwargs)

    def _scan(self) -> None:
        own = str(self.path)
        try:
            self._peers = sorted(str(p) for p in self.folder.glob("*.sock") if str(p) != own)
        except OSError:
            self._peers = []
        self._close_tx([p for p in self._tx if p not in self._peers])
        self._scanned = time.monotonic()

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if msg.is_fd or msg.dlc > 8:
            raise can.CanOperationError("unix_dgram carries classic CAN frames of at most 8 bytes")
        ident = (msg.arbitration_id & _ID_MASK) | (_EXTENDED if msg.is_extended_id else 0) \
            | (_REMOTE if msg.is_remote_frame else 0) | (_ERROR if msg.is_error_frame else 0)
        data = _FRAME.pack(ident, msg.dlc, bytes(msg.data))
        if time.monotonic() - self._scanned >= RESCAN_S:  # the nodes that joined since (or the first look)
            self._scan()
        gone = []
        for peer in self._peers:
            try:  # (a node that does not read never blocks the bus)
                self._send_to(peer, data)
            except (ConnectionRefusedError, FileNotFoundError):  # that node has left the bus
                gone.append(peer)
            except BlockingIOError:  # its queue is full (it stopped reading): the frame is lost to it alone
                pass
        if gone:
            self._peers = [p for p in self._peers if p not in gone]
            self._close_tx(gone)

    def _send_to(self, peer: str, data: bytes) -> None:
        """On the socket connected to that node; without one (or the node it was connected to gone, and
        maybe another at its path), from this node's own socket, which introduces it, and connect."""
        tx = self._tx.get(peer)
        if tx is not None:
            try:
                tx.send(data, socket.MSG_DONTWAIT)
                return
            except ConnectionRefusedError:
                self._close_tx([peer])
        self._sock.sendto(data, socket.MSG_DONTWAIT, peer)
        self._tx[peer] = tx = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        tx.connect(peer)

    def _close_tx(self, peers) -> None:
        for peer in peers:
            tx = self._tx.pop(peer, None)
            if tx is not None:
                tx.close()

    def _recv_internal(self, timeout: float | None):
        data, sender = self._take(timeout)
        if data is None:
            return None, False
        if len(data) != _FRAME.size:
            return None, False  # not a frame of this bus
        if sender and sender not in self._peers:
            self._peers.append(sender)  # it may not have been there when the folder was read
        ident, dlc, payload = _FRAME.unpack(data)
        if dlc > 8:
            return None, False  # no classic frame: dropped, as a controller drops a malformed one
        msg = can.Message(timestamp=time.time(), arbitration_id=ident & _ID_MASK,
                          is_extended_id=bool(ident & _EXTENDED), is_remote_frame=bool(ident & _REMOTE),
                          is_error_frame=bool(ident & _ERROR), dlc=dlc, data=payload[:dlc], channel=self.channel_info,
                          check=False)
        return msg, False

    def _take(self, timeout: float | None) -> tuple[bytes | None, str | None]:
        """The next datagram: looked for without sleeping for up to SPIN_S (a peer in lockstep answers
        within tens of microseconds, and a process put to sleep and woken costs more than that), then
        waited for in poll for the rest of the timeout."""
        sock = self._sock
        spin = SPIN_S if timeout is None else min(SPIN_S, timeout)
        end = time.perf_counter() + spin
        while True:
            try:
                return sock.recvfrom(64, socket.MSG_DONTWAIT)
            except BlockingIOError:
                pass
            if time.perf_counter() >= end:
                break
        left = None if timeout is None else timeout - spin
        if left is not None and left <= 0.0:
            return None, None
        if not self._poll.poll(None if left is None else max(0, int(left * 1000 + 0.999))):
            return None, None
        return sock.recvfrom(64)

    def fileno(self) -> int:
        return self._sock.fileno()

    def shutdown(self) -> None:
        super().shutdown()
        self._close_tx(list(self._tx))
        self._sock.close()
        try:
            self.path.unlink()
        except OSError:
            pass
