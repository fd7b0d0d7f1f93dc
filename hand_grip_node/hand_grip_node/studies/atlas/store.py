"""Storage of the grip atlas: one Parquet file, one row per case, provenance in its metadata.

Finished cases are written one file each into ``<out>.parts/`` (atomically), so an interrupted
sweep loses nothing finished; :func:`write_atlas` merges them. The provenance (config hash,
package versions, the spec) says what a table was computed with; the lookup refuses a table
whose config hash is not today's.
"""
from __future__ import annotations

import hashlib
import json
import os
import platform
from pathlib import Path
from typing import Iterable, Mapping

import yaml

from ...core.config import resolve_config_dir
from .spec import CONTINUOUS_AXES

FORMAT = "hand_grip_atlas/1"
METADATA_KEY = b"hand_grip_atlas"


_CONFIG_HASHES: dict[str, str] = {}


#: config files that decide no case's result: the node's parameters, the physics certificate's
#: bars, the lookup's interpolation (and atlas specs, by their name)
NOT_HASHED = ("hand_grip_node.yaml", "certificate.yaml", "lookup.yaml")


def config_hash(config_dir=None, cached: bool = False) -> str:
    """sha256 over the content of the config files that decide a case's result (every top-level
    *.yaml but :data:`NOT_HASHED` and atlas specs), parsed: comments and layout do not count, so
    documenting a number does not mark an atlas stale. ``cached``: once per process and folder
    (workers: their simulator config is loaded once, too)."""
    root = resolve_config_dir(config_dir)
    if cached and str(root) in _CONFIG_HASHES:
        return _CONFIG_HASHES[str(root)]
    h = hashlib.sha256()
    for path in sorted(root.glob("*.yaml")):
        if path.name in NOT_HASHED or path.name.startswith("atlas"):
            continue
        content = json.dumps(yaml.safe_load(path.read_text()), sort_keys=True)
        h.update(path.name.encode() + b"\0" + content.encode() + b"\0")
    _CONFIG_HASHES[str(root)] = h.hexdigest()
    return _CONFIG_HASHES[str(root)]


def package_versions() -> dict:
    from importlib import metadata  # noqa: PLC0415

    out = {"python": platform.python_version()}
    for name in ("hand-grip-node", "simcore", "numpy", "cma", "dask", "distributed", "pandas",
                 "pyarrow"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def schema():
    import pyarrow as pa  # noqa: PLC0415
    from simcore.certificate import PUBLISHED_FIELDS  # noqa: PLC0415

    f64, lst = pa.float64(), pa.list_(pa.float64())
    contact = pa.struct([("body", pa.string()), ("other", pa.string()), ("fingertip", pa.bool_()),
                         ("position", lst), ("normal", lst), ("force", lst)])
    cols = [("case_index", pa.int64()), ("case_id", pa.string()), ("seed", pa.int64()),
            ("handle", pa.string()), ("handle_width", f64), ("handle_height", f64),
            ("handle_depth", f64), ("handle_inclination", f64), ("gravity", pa.bool_()),
            ("strength", f64), ("direction", pa.string())]
    cols += [(k, f64) for k in CONTINUOUS_AXES[:-1]]
    cols += [("hand_orientation", lst), ("force_direction", lst), ("success", pa.bool_()),
             ("message", pa.string()), ("status", pa.int64()), ("status_name", pa.string()),
             ("max_force", f64), ("max_force_lower", f64), ("max_force_upper", f64),
             ("runner_up_force", f64), ("raw_force", f64), ("objective", f64), ("palm_position_init", lst),
             ("finger_angles_target", lst), ("palm_position", lst), ("finger_angles", lst),
             ("synergy_coefficients", lst), ("fingertips_in_contact", pa.int64()),
             ("contacts", pa.list_(contact)), ("steps", pa.int64()), ("palm_travel", f64),
             ("limit_reason", pa.string())]
    cols += [(k, f64) for k in PUBLISHED_FIELDS]      # the best grip's physics certificate
    cols += [("measured_force", f64), ("measured_force_lower", f64), ("measured_force_upper", f64),
             ("measured_draws", pa.int64()), ("measured_qualifying", pa.int64())]   # its measurement
    cols += [("evaluations", pa.int64()),
             ("failed_evaluations", pa.int64()), ("generations", pa.int64()),
             ("stop_reason", pa.string()), ("restart", pa.int64()), ("restarts", pa.int64()),
             ("restarts_agreeing", pa.int64()), ("restart_spread", f64),
             ("agreement_tolerance", f64), ("restart_forces", lst), ("cpu_time", f64),
             ("wall_time", f64),
             ("config_hash", pa.string()), ("worker", pa.string())]
    return pa.schema(cols)


def _atomic_write(table, path: Path) -> None:
    import pyarrow.parquet as pq  # noqa: PLC0415

    tmp = path.with_name(f".tmp-{os.getpid()}-{path.name}")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def parts_dir(out: Path) -> Path:
    return out.with_name(out.name + ".parts")


def write_part(row: Mapping, out: Path) -> Path:
    """One finished case, written atomically into ``<out>.parts/<case_id>.parquet``."""
    import pyarrow as pa  # noqa: PLC0415

    folder = parts_dir(out)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{row['case_id']}.parquet"
    _atomic_write(pa.Table.from_pylist([dict(row)], schema=schema()), path)
    return path


def read_rows(path: Path) -> list[dict]:
    import pyarrow.parquet as pq  # noqa: PLC0415

    return pq.read_table(path).to_pylist()


def read_metadata(path: str | os.PathLike) -> dict:
    """The provenance stored in an atlas file (spec, config hash, package versions, ...)."""
    import pyarrow.parquet as pq  # noqa: PLC0415

    meta = pq.read_schema(path).metadata or {}
    if METADATA_KEY not in meta:
        raise ValueError(f"{path}: not a hand-grip atlas (no {METADATA_KEY.decode()} metadata)")
    return json.loads(meta[METADATA_KEY])


def finished_rows(out: Path, expected_hash: str | None = None) -> tuple[dict, list[str]]:
    """{case_id: row} already computed (final file + part files) and notes on rows ignored."""
    rows, notes = {}, []
    sources = [out] if out.exists() else []
    folder = parts_dir(out)
    if folder.is_dir():
        sources += sorted(p for p in folder.glob("*.parquet") if not p.name.startswith(".tmp-"))
    for src in sources:
        try:
            for row in read_rows(src):
                if expected_hash and row.get("config_hash") != expected_hash:
                    notes.append(f"{src.name}: case {row['case_id']} was computed with another "
                                 "config; recomputing it")
                    continue
                rows[row["case_id"]] = row
        except Exception as exc:  # a torn part file (killed mid-write) is recomputed
            notes.append(f"{src}: unreadable ({exc}); recomputing its cases")
    return rows, notes


def write_atlas(rows: Iterable[Mapping], out: str | os.PathLike, metadata: Mapping) -> Path:
    """The atlas file: rows sorted by case index, provenance under the ``hand_grip_atlas`` key."""
    import pyarrow as pa  # noqa: PLC0415

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = sorted((dict(r) for r in rows), key=lambda r: r["case_index"])
    table = pa.Table.from_pylist(rows, schema=schema())
    meta = dict(table.schema.metadata or {})
    meta[METADATA_KEY] = json.dumps(dict(metadata, format=FORMAT), sort_keys=True, default=str)
    _atomic_write(table.replace_schema_metadata(meta), out)
    return out


