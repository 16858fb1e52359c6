"""The results database: every `run` and every `regress` batch, recorded after its files are written,
and `maneuver history` that reads it back (docs/regression.md, "History").

    schema.py    the tables (SQLAlchemy Core), one schema for SQLite and PostgreSQL; opening a database
    location.py  which database: --db PATH or URL, the matrix's `db`, the default under the data folder
    inputs.py    the input files of a run and their SHA-256; the software's own version and code hash
    record.py    writing a run (one transaction) and a batch (its row, then one transaction per run)
    query.py     reading: batches by a name a person types, trends, the diff of two batches
    hook.py      what `maneuver run` and `maneuver regress` call at their end: never fails them
    cli.py       `maneuver history list | show | trend | diff`, and the --db / --no-db options
    views.py     the text each history command prints
    render.py    plain-text tables (never wrapped to a width) and the trend's PNG

The files of a run stay the record (result.json is the last word); the database is an index over
them, so a database that cannot be written costs a warning, never a result.
"""
