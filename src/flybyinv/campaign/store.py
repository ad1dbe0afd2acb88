"""The campaign result store: one SQLite file in WAL mode, one transaction per finished draw.

Why SQLite (not Parquet parts): a draw's rows land in one atomic commit (a SIGKILL leaves either
the whole draw or none of it), the file is one artefact to copy, ``pandas.read_sql`` and any
SQLite client read it, it needs no extra dependency, and nothing in it can execute code when
opened (no pickle). WAL lets a report read while a campaign writes. Schema
(``docs/campaigns.md``)::

    meta(key, value)                    schema_version, campaign_digest, campaign_json,
                                        flybyinv_version, code_digest, campaign_name,
                                        created_utc
    configurations(scenario_index, configuration_index, scenario, configuration, sweep,
                   source, factor, kind, cadence_s, window_t0_s, window_t1_s,
                   noise_position, noise_velocity, noise_attitude, noise_angular_velocity)
    results(scenario_index, configuration_index, draw, estimator, family, method,
            seed_entropy, spawn_key, status, message, warnings, wall_s, flybyinv_version)
    estimates(scenario_index, configuration_index, draw, estimator, parameter_index,
              parameter, value, truth, error, sigma)
    draws(scenario_index, configuration_index, draw, wall_s, finished_utc)
    crb(scenario_index, configuration_index, parameter, sigma)
    crb_scan(scenario_index, source, factor, level, parameter, sigma)

A draw is complete when its ``draws`` row exists (written last, in the same transaction as its
``results`` and ``estimates``). ``wall_s`` and ``finished_utc`` are the only columns that differ
between two runs of one campaign.
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

from .. import __version__
from ..errors import CampaignError
from .store_open import (
    LostDefinition,
    check_path,
    connect,
    connect_readonly,
    read_meta,
)

SCHEMA_VERSION = "1"
RATIO_PARAMS = ("Iyy/Ixx", "Izz/Ixx", "Ixy/Ixx", "Ixz/Ixx", "Iyz/Ixx")
OFFSET_PARAMS = ("rho_x", "rho_y", "rho_z")
KEY = "scenario_index INTEGER NOT NULL, configuration_index INTEGER NOT NULL"
_TABLES = {
    "meta": "key TEXT PRIMARY KEY, value TEXT NOT NULL",
    "configurations": f"{KEY}, scenario TEXT, configuration TEXT, sweep TEXT, source TEXT, "
                      "factor REAL, kind TEXT, cadence_s REAL, window_t0_s REAL, "
                      "window_t1_s REAL, noise_position REAL, noise_velocity REAL, "
                      "noise_attitude REAL, noise_angular_velocity REAL, "
                      "PRIMARY KEY (scenario_index, configuration_index)",
    "results": f"{KEY}, draw INTEGER NOT NULL, estimator TEXT NOT NULL, family TEXT, "
               "method TEXT, seed_entropy INTEGER, spawn_key TEXT, status INTEGER, "
               "message TEXT, warnings TEXT, wall_s REAL, flybyinv_version TEXT, "
               "PRIMARY KEY (scenario_index, configuration_index, draw, estimator)",
    "estimates": f"{KEY}, draw INTEGER NOT NULL, estimator TEXT NOT NULL, "
                 "parameter_index INTEGER NOT NULL, parameter TEXT, value REAL, truth REAL, "
                 "error REAL, sigma REAL, PRIMARY KEY (scenario_index, configuration_index, "
                 "draw, estimator, parameter_index)",
    "draws": f"{KEY}, draw INTEGER NOT NULL, wall_s REAL, finished_utc TEXT, "
             "PRIMARY KEY (scenario_index, configuration_index, draw)",
    "crb": f"{KEY}, parameter TEXT NOT NULL, sigma REAL, "
           "PRIMARY KEY (scenario_index, configuration_index, parameter)",
    "crb_scan": "scenario_index INTEGER NOT NULL, source TEXT NOT NULL, factor REAL NOT NULL, "
                "level REAL, parameter TEXT NOT NULL, sigma REAL, "
                "PRIMARY KEY (scenario_index, source, factor, parameter)",
}


def code_digest() -> str:
    """SHA-256 (first 12 hex) of the package sources that determine stored numbers (all of
    flybyinv but ``report/`` and ``cli/``): a store refuses draws from edited code, not only
    from another release number."""
    import hashlib

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        rel = f.relative_to(root)
        if rel.parts[0] in ("report", "cli"):
            continue
        h.update(str(rel).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


class CampaignStore:
    """A campaign's SQLite store (see the module docstring for the schema).

    Use :func:`open_store`; then :meth:`done_ids`, :meth:`save`, :meth:`load_meta`,
    :meth:`query`. Every write is one transaction.
    """

    def __init__(self, path: Path, conn: sqlite3.Connection, lock=None):
        self.path, self.conn, self._lock = Path(path), conn, lock

    def __repr__(self) -> str:
        """One line: the file, the campaign's name and how many draws it holds (no rows)."""
        try:
            name = self.campaign_dict().get("name", "?")
            n = self.query("SELECT COUNT(*) FROM draws")[0][0]
            body = f"campaign {str(name)[:40]!r}, {n} finished draws"
        except (CampaignError, KeyError, ValueError, sqlite3.Error):
            body = "not readable (closed or not a campaign store)"
        return f"<CampaignStore {str(self.path)[-80:]}: {body}>"

    # -- reading ------------------------------------------------------------------------------
    def query(self, sql: str, params=()) -> list:
        try:
            return self.conn.execute(sql, params).fetchall()
        except sqlite3.Error as exc:
            raise CampaignError(f"{self.path}: cannot read the store ({exc})") from None

    def rows(self, sql: str, params=()) -> list:
        """Rows as dicts (column name -> value); CampaignError naming the store on any SQLite
        error (a corrupt page, text that is not UTF-8)."""
        try:
            cur = self.conn.execute(sql, params)
            cols = [d[0] for d in cur.description]
            return [dict(zip(cols, r)) for r in cur.fetchall()]
        except sqlite3.Error as exc:
            raise CampaignError(f"{self.path}: cannot read the store ({exc})") from None

    def load_meta(self) -> dict:
        return dict(self.query("SELECT key, value FROM meta"))

    def campaign_dict(self) -> dict:
        return json.loads(self.load_meta()["campaign_json"])

    def expected_estimators(self) -> dict:
        """``(scenario, configuration) -> estimator names`` of the campaign this store holds
        (from its definition in ``meta``)."""
        return expected_from_definition(self.campaign_dict())

    def done_ids(self) -> set:
        """``(scenario, configuration, draw)`` of every finished draw."""
        return {tuple(r) for r in self.query(
            "SELECT scenario_index, configuration_index, draw FROM draws")}

    # -- writing ------------------------------------------------------------------------------
    def save(self, result: dict, *, entropy: int) -> None:
        """Write one finished draw (all its estimators) in one transaction."""
        s, c, d = (int(k) for k in result["key"])
        spawn = f"{s},{c},{d}"
        try:
            self._save(s, c, d, spawn, result, entropy)
        except sqlite3.Error as exc:
            raise CampaignError(f"{self.path}: cannot write draw {_row((s, c, d))} to the store "
                                f"({exc})") from None

    def _save(self, s, c, d, spawn, result, entropy) -> None:
        with self.conn:
            for e in result["estimates"]:
                self.conn.execute(
                    "INSERT INTO results VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)",
                    (s, c, d, e["estimator"], e["family"], e["method"], int(entropy), spawn,
                     int(e["status"]), e["message"], json.dumps(e["warnings"]),
                     float(e["wall_s"]), __version__))
                names = RATIO_PARAMS if e["family"] == "inertia" else OFFSET_PARAMS
                for i, p in enumerate(names):
                    self.conn.execute("INSERT INTO estimates VALUES (?,?,?,?,?,?,?,?,?,?)",
                                      (s, c, d, e["estimator"], i, p, e["x"][i], e["truth"][i],
                                       e["error"][i], e["sigma"][i]))
            self.conn.execute("INSERT INTO draws VALUES (?,?,?,?,?)",
                              (s, c, d, float(result["wall_s"]),
                               time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())))

    def save_definitions(self, configurations: list, crb: list, crb_scan: list) -> None:
        """Configurations and Cramér–Rao rows (seed-free numbers) in one transaction."""
        with self.conn:
            for table, rows in (("configurations", configurations), ("crb", crb),
                                ("crb_scan", crb_scan)):
                self.conn.execute(f"DELETE FROM {table}")
                if rows:
                    marks = ",".join("?" * len(rows[0]))
                    self.conn.executemany(f"INSERT INTO {table} VALUES ({marks})", rows)

    def has_definitions(self) -> bool:
        return bool(self.query("SELECT 1 FROM configurations LIMIT 1"))

    def close(self) -> None:
        try:
            self.conn.close()
        finally:
            if self._lock is not None:
                self._lock.release()

    # -- checking -----------------------------------------------------------------------------
    def verify(self, expected: dict | None = None) -> None:
        """Raise CampaignError naming the first corrupt row: a draw without all its estimator
        rows, a parameter row missing, a value of the wrong type, or a draw the campaign does
        not have. ``expected`` maps ``(scenario, configuration)`` to the estimator names that
        run there (default: from the store's own definition, :meth:`expected_estimators`)."""
        definition = self.campaign_dict()
        if expected is None:
            expected = expected_from_definition(definition)
        n_draws = definition.get("draws")
        bad = self.query("SELECT scenario_index, configuration_index, draw, estimator FROM "
                         "results WHERE typeof(status) != 'integer' OR "
                         "typeof(wall_s) NOT IN ('real', 'integer') LIMIT 1")
        if bad:
            raise CampaignError(f"{self.path}: corrupt row in `results` {_row(bad[0])}: status "
                                "or wall_s has the wrong type")
        bad = self.query("SELECT scenario_index, configuration_index, draw, estimator, "
                         "parameter FROM estimates WHERE typeof(value) NOT IN ('real', "
                         "'integer', 'null') OR typeof(truth) NOT IN ('real', 'integer', "
                         "'null') OR typeof(error) NOT IN ('real', 'integer', 'null') OR "
                         "typeof(sigma) NOT IN ('real', 'integer', 'null') LIMIT 1")
        if bad:
            raise CampaignError(f"{self.path}: corrupt row in `estimates` {_row(bad[0])}: a "
                                "value is not a number")
        counts = {}
        for s, c, d, e, fam, n in self.query(
                "SELECT r.scenario_index, r.configuration_index, r.draw, r.estimator, r.family, "
                "COUNT(x.parameter_index) FROM results r LEFT JOIN estimates x USING "
                "(scenario_index, configuration_index, draw, estimator) GROUP BY "
                "r.scenario_index, r.configuration_index, r.draw, r.estimator"):
            want = len(RATIO_PARAMS) if fam == "inertia" else len(OFFSET_PARAMS)
            if n != want:
                raise CampaignError(f"{self.path}: corrupt row in `results` {_row((s, c, d, e))}"
                                    f": {n} parameter rows in `estimates`, expected {want}")
            counts.setdefault((s, c, d), set()).add(e)
        for s, c, d in sorted(self.done_ids()):
            if (s, c) not in expected or not isinstance(d, int) or not 0 <= d < n_draws:
                raise CampaignError(f"{self.path}: corrupt row in `draws` {_row((s, c, d))}: "
                                    f"not a draw of campaign {definition.get('name')!r} "
                                    f"({len(definition.get('scenarios', []))} scenarios x "
                                    f"{len(definition.get('configurations', []))} "
                                    f"configurations x {n_draws} draws)")
            have = counts.get((s, c, d), set())
            want = set(expected.get((s, c), ()))
            if have != want or not have:
                raise CampaignError(f"{self.path}: corrupt row in `draws` {_row((s, c, d))}: "
                                    f"estimators {sorted(have)} stored, expected {sorted(want)} "
                                    "(a draw is written whole, in one transaction: the store "
                                    "was changed since)")
        orphans = set(counts) - self.done_ids()
        if orphans:
            raise CampaignError(f"{self.path}: corrupt rows in `results` "
                                f"{_row(min(orphans))}: no matching `draws` row")


def expected_from_definition(definition: dict) -> dict:
    """``(scenario, configuration) -> estimator names`` of a campaign definition (its
    ``to_dict()``, as ``meta.campaign_json`` stores it): the rule of
    :meth:`flybyinv.campaign.spec.Estimator.runs_on`."""
    import fnmatch

    out = {}
    for s in range(len(definition["scenarios"])):
        for c, conf in enumerate(definition["configurations"]):
            out[(s, c)] = [e["name"] for e in definition["estimators"]
                           if any(fnmatch.fnmatchcase(conf["name"], p)
                                  for p in e.get("configurations", ["*"]))]
    return out


def _row(key) -> str:
    names = ("scenario_index", "configuration_index", "draw", "estimator", "parameter")
    return "(" + ", ".join(f"{n}={v!r}" for n, v in zip(names, key)) + ")"


def open_store(path, campaign=None, *, force: bool = False, readonly: bool = False
               ) -> CampaignStore:
    """Open (or create, for ``campaign``) a store.

    Parameters
    ----------
    path : path
        The SQLite file.
    campaign : Campaign, optional
        Required to create a store; when the store exists, its definition digest and code
        version must match this campaign's (else CampaignError, unless ``force``).
    force : bool
        Discard the store's rows and start it afresh for ``campaign`` when they differ (or when
        the store lost its definition).
    readonly : bool
        Open an existing store for reading (reports): SQLite ``mode=ro``, no lock, so it can be
        read while a campaign writes it.

    A writer holds the store's lock (:mod:`flybyinv.campaign.store_lock`) until
    :meth:`CampaignStore.close`; every open runs SQLite's ``quick_check`` and checks that the
    store knows its campaign definition and code version (a store that lost them but holds
    rows is corrupt: whose draws they are cannot be told).

    Raises
    ------
    CampaignError
        Not a store (or a folder), a corrupt store, a store of another campaign or code
        version, a store another campaign is writing, a read-only folder (writing), or a
        missing file (reading).
    """
    from .store_lock import StoreLock

    path = Path(path)
    check_path(path, must_exist=readonly)
    if readonly:
        store = CampaignStore(path, connect_readonly(path))
        try:
            meta = read_meta(store.conn, store.path, _TABLES)
        except LostDefinition as exc:
            store.close()
            raise CampaignError(f"{path}: corrupt store: {exc}; whose draws these are cannot "
                                "be told") from None
        except BaseException:
            store.close()
            raise
        if meta is None:
            store.close()
            raise CampaignError(f"{path}: not a flybyinv campaign store (no campaign metadata)")
        return store
    if campaign is None:
        raise CampaignError("`campaign` is required to open a store for writing")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CampaignError(f"{path}: cannot create its folder ({exc.strerror or exc})"
                            ) from None
    lock = StoreLock.acquire(path)
    try:
        store = CampaignStore(path, connect(path), lock)
    except BaseException:
        lock.release()
        raise
    try:
        return _adopt(store, campaign, force)
    except BaseException:
        store.close()
        raise


def _adopt(store: CampaignStore, campaign, force: bool) -> CampaignStore:
    """Initialise an empty store, keep a matching one, else refuse (or, with ``force``,
    discard its rows and start it afresh for ``campaign``)."""
    path = store.path
    try:
        meta = read_meta(store.conn, path, _TABLES)
        reasons = [] if meta is None else _mismatches(meta, campaign)
    except LostDefinition as exc:  # rows without a definition: only --force may discard them
        if not force:
            raise CampaignError(f"{path}: corrupt store: {exc}; whose draws these are cannot "
                                "be told. Use another --store, or --force to discard them"
                                ) from None
        meta, reasons = {}, ["its definition was lost"]
    if reasons and not force:
        raise CampaignError(f"{path}: refusing to mix results: {'; '.join(reasons)}. Use "
                            "another --store, or --force to discard its results")
    if reasons:
        try:
            with store.conn:
                for t in _TABLES:
                    store.conn.execute(f"DELETE FROM {t}")
        except sqlite3.Error as exc:
            raise CampaignError(f"{path}: cannot discard the store's rows ({exc})") from None
    if meta is None or reasons:
        _initialise(store, campaign)
    return store


def _mismatches(meta: dict, campaign) -> list:
    reasons = []
    if meta.get("schema_version") != SCHEMA_VERSION:
        reasons.append(f"store schema {meta.get('schema_version')!r}, this release writes "
                       f"{SCHEMA_VERSION!r}")
    if meta.get("campaign_digest") != campaign.digest:
        reasons.append(f"it holds campaign {meta.get('campaign_name')!r} (definition "
                       f"{meta.get('campaign_digest')}), not {campaign.name!r} "
                       f"({campaign.digest})")
    if meta.get("flybyinv_version") != __version__:
        reasons.append(f"it was written by flybyinv {meta.get('flybyinv_version')}, this is "
                       f"{__version__}")
    elif meta.get("code_digest") != code_digest():
        reasons.append(f"it was written by other flybyinv code (source digest "
                       f"{meta.get('code_digest')}, this is {code_digest()})")
    return reasons


def _initialise(store: CampaignStore, campaign) -> None:
    meta = {"schema_version": SCHEMA_VERSION, "campaign_digest": campaign.digest,
            "campaign_name": campaign.name,
            "campaign_json": json.dumps(campaign.to_dict(), sort_keys=True),
            "flybyinv_version": __version__, "code_digest": code_digest(),
            "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    try:
        with store.conn:
            for name, cols in _TABLES.items():
                store.conn.execute(f"CREATE TABLE IF NOT EXISTS {name} ({cols})")
            store.conn.execute("DELETE FROM meta")
            store.conn.executemany("INSERT INTO meta VALUES (?, ?)", sorted(meta.items()))
    except sqlite3.Error as exc:
        raise CampaignError(f"{store.path}: cannot initialise the store ({exc})") from None
