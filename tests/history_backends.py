"""The results database's two backends for the history tests: a SQLite file, and a real PostgreSQL
server that the test session starts itself (initdb and pg_ctl in a temporary folder, on a free
port, as the `postgres` user when the tests run as root: PostgreSQL refuses to run as root) and
stops at the end. Also the small batch the tests record: a short coastdown against two vehicles
copied into a temporary folder, so that a test may change a vehicle file.
"""

from __future__ import annotations

import glob
import os
import shutil
import socket
import subprocess
import tempfile
import uuid
from pathlib import Path

import pytest

from maneuver.history.location import Target, target

ROOT = Path(__file__).resolve().parent.parent

SEQUENCE = """sequence "short coastdown"
vehicle "sedan_1600.toml"
bench single_roller_2wd

step cd:
    shift neutral
    accelerate to 62 km/h
    coastdown from 60 km/h to 30 km/h in bands of 10 km/h
    check band_time within 10 %
"""

MATRIX = """name = "mini"
workers = 1
{db}
[[runs]]
sequences = ["short.mnv"]
vehicles = ["sedan_1600.toml", "van_3300.toml"]
noise = false
"""


def small_batch(folder: Path, db_line: str = "") -> Path:
    """short.mnv, two vehicle files and m.toml in `folder`; returns the matrix."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "short.mnv").write_text(SEQUENCE, encoding="utf-8")
    for name in ("sedan_1600.toml", "van_3300.toml"):
        shutil.copy(ROOT / "vehicles" / name, folder / name)
    matrix = folder / "m.toml"
    matrix.write_text(MATRIX.format(db=db_line), encoding="utf-8")
    return matrix


def pg_bindir() -> Path | None:
    """The newest PostgreSQL's bin folder that has initdb and pg_ctl."""
    candidates = sorted(glob.glob("/usr/lib/postgresql/*/bin"), key=lambda p: int(p.split("/")[-2]), reverse=True)
    which = shutil.which("initdb")
    candidates += [str(Path(which).parent)] if which else []
    return next((Path(c) for c in candidates if (Path(c) / "initdb").is_file() and (Path(c) / "pg_ctl").is_file()),
                None)


def ensure_pg_bindir() -> Path:
    """PostgreSQL's binaries, from Debian's postgresql-15 if they are not there yet (as tests/test_reports.py
    installs chromium); the tests skip only if they cannot be had."""
    found = pg_bindir()
    if found is not None:
        return found
    if shutil.which("apt-get") is None or os.geteuid() != 0:
        pytest.skip("PostgreSQL's initdb and pg_ctl are not installed (looked in /usr/lib/postgresql/*/bin and on "
                    "PATH), and there is no apt-get run as root to install them")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    try:
        subprocess.run(["apt-get", "update", "-qq"], check=True, capture_output=True, timeout=300, env=env)
        subprocess.run(["apt-get", "install", "-y", "-qq", "postgresql-15"], check=True, capture_output=True,
                       timeout=900, env=env)
    except (subprocess.SubprocessError, OSError) as e:
        pytest.skip(f"PostgreSQL's initdb and pg_ctl are not installed and cannot be installed here: {e}")
    return pg_bindir() or pytest.skip("apt-get installed no initdb and pg_ctl")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class PgServer:
    """A PostgreSQL server of its own: a cluster in a temporary folder, trust authentication on
    127.0.0.1 only, fsync off (a test's data need not survive a power cut)."""

    def __init__(self, bindir: Path):
        self.bindir = bindir
        self.as_pg = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
        self.folder = Path(tempfile.mkdtemp(prefix="maneuver-pg-"))
        if self.as_pg:
            shutil.chown(self.folder, "postgres")
        self.data = self.folder / "data"
        self.port = _free_port()

    def _run(self, *args: str) -> None:
        proc = subprocess.run([*self.as_pg, *args], capture_output=True, text=True, timeout=120)
        if proc.returncode != 0:
            log = self.folder / "server.log"
            raise RuntimeError(f"{' '.join(args)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}\n"
                               + (log.read_text() if log.is_file() else ""))

    def start(self) -> None:
        self._run(str(self.bindir / "initdb"), "-D", str(self.data), "-U", "postgres", "-A", "trust", "-E", "UTF8",
                  "--no-sync")
        self._run(str(self.bindir / "pg_ctl"), "-D", str(self.data), "-l", str(self.folder / "server.log"), "-w",
                  "-t", "60", "-o", f"-p {self.port} -k {self.folder} -c listen_addresses=127.0.0.1 -c fsync=off",
                  "start")

    def stop(self) -> None:
        try:
            if (self.data / "postmaster.pid").exists():
                self._run(str(self.bindir / "pg_ctl"), "-D", str(self.data), "-m", "fast", "-w", "stop")
        finally:
            shutil.rmtree(self.folder, ignore_errors=True)

    def url(self, dbname: str) -> str:
        return f"postgresql://postgres@127.0.0.1:{self.port}/{dbname}"

    def _admin(self, sql: str) -> None:
        import psycopg

        with psycopg.connect(f"host=127.0.0.1 port={self.port} user=postgres dbname=postgres",
                             autocommit=True) as conn:
            conn.execute(sql)

    def create_database(self) -> str:
        name = f"t_{uuid.uuid4().hex[:12]}"
        self._admin(f"CREATE DATABASE {name}")
        return name

    def drop_database(self, name: str) -> None:
        self._admin(f"DROP DATABASE IF EXISTS {name} WITH (FORCE)")


@pytest.fixture(scope="session")
def postgres_server():
    server = PgServer(ensure_pg_bindir())
    try:
        server.start()
        yield server
    finally:
        server.stop()


@pytest.fixture(params=["sqlite", "postgresql"])
def db_target(request, tmp_path) -> Target:
    """An empty results database: a SQLite file, or a database of its own on the session's server."""
    if request.param == "sqlite":
        yield target(tmp_path / "results.sqlite")
        return
    server = request.getfixturevalue("postgres_server")
    name = server.create_database()
    try:
        yield target(server.url(name))
    finally:
        server.drop_database(name)
