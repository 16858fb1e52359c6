"""The results database's tables: one schema, through SQLAlchemy Core, for SQLite and PostgreSQL.

A batch has runs; a run outside a batch (`maneuver run`) has none. A run has its steps, its
criteria, its key figures (regress/figures.py, what a baseline compares), its energy by component
and the input files it read with their SHA-256. Times of day are UTC; run times are in seconds.

The schema's version is kept in the table `meta`. A database of another version is refused with a
clear message rather than written half-compatibly. There is one version so far, so there is nothing
to migrate (no alembic yet): the first change to these tables brings alembic and a migration.
"""

from __future__ import annotations

from sqlalchemy import (BigInteger, Boolean, Column, DateTime, Double, ForeignKey, Index, Integer, MetaData, String,
                        Table, Text, create_engine, event, select)
from sqlalchemy.engine import Engine
from sqlalchemy.exc import DBAPIError, IntegrityError

from maneuver.errors import ManeuverError

SCHEMA = "maneuver.history/1"


class HistoryError(ManeuverError):
    pass


metadata = MetaData()

meta = Table("meta", metadata, Column("key", String(64), primary_key=True), Column("value", Text, nullable=False))

batches = Table(
    "batches", metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("name", Text, nullable=False),
    Column("started", DateTime(timezone=True), nullable=False),
    Column("wall_s", Double),  # wall-clock length of the batch
    Column("software_version", String(64), nullable=False),
    Column("code_hash", String(64), nullable=False),
    Column("host", Text, nullable=False),
    Column("verdict", String(32), nullable=False),
    Column("n_runs", Integer, nullable=False),
    Column("n_passed", Integer, nullable=False),
    Column("n_failed", Integer, nullable=False),
    Column("n_aborted", Integer, nullable=False),
    Column("n_error", Integer, nullable=False),
    Column("n_not_applicable", Integer, nullable=False),
    Column("matrix_path", Text),  # None: a batch of sequence files, or a rerun
    Column("folder", Text, nullable=False),  # the batch's output folder
    Column("tolerances", Text, nullable=False),  # the matrix's [tolerances], JSON: what a diff judges drift by
    Column("interrupted", Text),
    Column("complete", Boolean, nullable=False),  # every run of batch.json recorded
    sqlite_autoincrement=True,
)

runs = Table(
    "runs", metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("batch_id", Integer, ForeignKey("batches.id", ondelete="CASCADE")),  # None: a `maneuver run`
    Column("run_id", Text, nullable=False),  # the batch's run id; for `run`, the sequence's (and vehicle's) stem
    Column("study", Text),
    Column("parameters", Text),  # a study's run: its varied parameters, JSON
    Column("sequence", Text, nullable=False),
    Column("sequence_name", Text),
    Column("vehicle", Text),
    Column("vehicle_name", Text),
    Column("bench", Text),
    Column("bench_name", Text),
    Column("seed", BigInteger),
    Column("verdict", String(32), nullable=False),
    Column("reason", Text),
    Column("started", DateTime(timezone=True), nullable=False),  # in a batch: the batch's start
    Column("duration_s", Double),  # simulated
    Column("wall_s", Double),
    Column("software_version", String(64), nullable=False),
    Column("code_hash", String(64), nullable=False),
    Column("host", Text, nullable=False),
    Column("folder", Text),  # the run's output folder; None: the run wrote none (an error, not applicable)
    sqlite_autoincrement=True,
)
Index("runs_by_run_id", runs.c.run_id, runs.c.started)
Index("runs_by_batch", runs.c.batch_id)

steps = Table(
    "steps", metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("run_pk", Integer, ForeignKey("runs.id", ondelete="CASCADE"), nullable=False, index=True),
    Column("position", Integer, nullable=False),
    Column("name", Text, nullable=False),
    Column("verdict", String(32), nullable=False),
    Column("start_s", Double),
    Column("end_s", Double),
    Column("message", Text),
)

criteria = Table(
    "criteria", metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("run_pk", Integer, ForeignKey("runs.id", ondelete="CASCADE"), nullable=False, index=True),
    Column("step_pk", Integer, ForeignKey("steps.id", ondelete="CASCADE"), nullable=False),
    Column("position", Integer, nullable=False),
    Column("name", Text, nullable=False),
    Column("kind", String(32), nullable=False),
    Column("expected", Text),
    Column("expected_value", Double),
    Column("actual", Double),
    Column("unit", String(32)),
    Column("time_s", Double),
    Column("verdict", String(32), nullable=False),
    Column("message", Text),
)

figures = Table(
    "figures", metadata,
    Column("run_pk", Integer, ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True),
    Column("name", Text, primary_key=True),  # regress/figures.py's path, e.g. coastdowns/coastdown2/fit/f0_N
    Column("value", Double),  # a number
    Column("text", Text),  # or a text (a verdict)
    Column("unit", String(32), nullable=False),
)

energy = Table(
    "energy", metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("run_pk", Integer, ForeignKey("runs.id", ondelete="CASCADE"), nullable=False, index=True),
    Column("step_pk", Integer, ForeignKey("steps.id", ondelete="CASCADE")),  # None: the whole run
    Column("component", Text, nullable=False),  # aerodynamic, rolling, grade, inertial, braking, ...
    Column("value_J", Double, nullable=False),
)

inputs = Table(
    "inputs", metadata,
    Column("run_pk", Integer, ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True),
    Column("role", String(32), primary_key=True),  # sequence, vehicle, bench, calibration, trace, cycle, ...
    Column("path", Text, primary_key=True),  # absolute
    Column("sha256", String(64)),  # None: the file was not there when the run was recorded
    Column("size_bytes", BigInteger),
)


def _sqlite_pragmas(dbapi_conn, _record) -> None:
    cur = dbapi_conn.cursor()
    cur.execute("PRAGMA foreign_keys=ON")
    cur.close()


def connect(url: str, display: str) -> Engine:
    """An engine on the database, its tables created if it has none; a database of another schema
    version is refused. `display` names it in messages (a path, or a URL without its password)."""
    sqlite = url.startswith("sqlite")
    # a second maneuver writing the same SQLite file waits for it instead of failing at once
    engine = create_engine(url, connect_args={"timeout": 30} if sqlite else {})
    if sqlite:
        event.listen(engine, "connect", _sqlite_pragmas)
    try:
        metadata.create_all(engine)
    except DBAPIError:  # another process created the tables at the same moment: they are there now
        metadata.create_all(engine)
    found = _schema_of(engine)
    if found is None:
        try:
            with engine.begin() as conn:
                conn.execute(meta.insert().values(key="schema", value=SCHEMA))
        except IntegrityError:  # another process wrote it at the same moment
            pass
        found = _schema_of(engine)
    if found != SCHEMA:
        engine.dispose()
        raise HistoryError(f"{display}: a results database of schema {found}; this maneuver reads and writes "
                           f"{SCHEMA}")
    return engine


def _schema_of(engine: Engine) -> str | None:
    with engine.connect() as conn:
        return conn.execute(select(meta.c.value).where(meta.c.key == "schema")).scalar()
