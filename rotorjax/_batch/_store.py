r"""On-disk store of a sweep, written chunk by chunk so that an interrupted sweep resumes.

Layout of a store folder:

- `sweep.json`: the sweep's full definition (base parameters, control name and values,
  speed, revolutions, initial state, contact law, solver, tolerances, chunk size, and the
  code that computes it: the rotorjax version, a hash of its arithmetic's sources, the
  versions of JAX and diffrax) and its SHA-256 `hash`. A store whose definition differs
  in anything, the code included, is refused: chunks from two versions never mix.
- `chunk-000000.npz`, ...: the results of one chunk of members, plain numeric arrays.
- `chunk-000000.json`, ...: the definition hash, the chunk index and the SHA-256 of the
  `.npz` file's bytes.

Why npz: the results are a handful of small dense arrays per chunk; numpy reads and
writes them without a new dependency, and `np.load(allow_pickle=False)` never runs code
from the file. A chunk is written to a temporary file and moved into place with
`os.replace` (atomic on POSIX and Windows), the `.npz` first and its `.json` record last;
a chunk counts as done only when its record exists and the checksum of the `.npz` matches
it, so a crash mid-write leaves a chunk that is detected and recomputed, never trusted.

Why not zarr (measured by `benchmarks/files.py`, numbers in docs/benchmarks.md): the npz
store writes a chunk, with its SHA-256, an fsync and the atomic rename, faster than zarr
v3 writes one with none of them, in 2 files per chunk against 12; a flipped byte in a
chunk is caught by the npz store's checksum, while zarr returns the altered numbers
silently unless every array carries a `Crc32cCodec`; and zarr's multi-file writes are not
atomic, so resuming would still need a record written last. Finished sweeps are kept as
netCDF (`rotorjax.save`), where labelled, self-describing files matter; the store stays the
fast, checksummed scratch space of a running sweep.

Before a sweep computes anything, the folder is checked: writable (`os.access` and a probe
file) and with room for the chunks (`shutil.disk_usage` against `estimate_bytes`); a
refusal raises `OSError` naming the folder. Files get the process's default permissions
(0666 less the umask). A write that still fails later (disk filled meanwhile) is not fatal:
`sweep` warns, keeps the computed results and every chunk already written, and a rerun
resumes from there.

`open_store`, `read_chunk` and `write_chunk` are how `rotorjax.sweep` uses a store: which
process writes it, a chunk read back or None, a failed write warned about.
"""

import hashlib
import io
import json
import os
import shutil
import tempfile
import warnings
import zipfile
from pathlib import Path

import jax
import numpy as np

from ._members import Members

_FORMAT = "rotorjax-sweep"
_VERSION = 1
_DEFINITION = "sweep.json"


def definition_hash(definition: dict) -> str:
    """SHA-256 of the definition's canonical JSON (sorted keys, exact float reprs)."""
    text = json.dumps(definition, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; use the default mode
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def estimate_bytes(members: int, keep: int, chunks: int) -> int:
    """A generous estimate of a store's size: the arrays of every member (the keep
    Poincaré points, the final state and four scalars, 8 bytes each) twice over, plus 16
    KiB of npz and record overhead per chunk."""
    return 2 * members * 8 * (4 * keep + 4 + 4) + 16384 * (chunks + 1)


def check_writable(path, needed: int) -> None:
    """Raise `OSError` naming `path` unless a file can be written in the folder `path`
    (created if absent) and its file system has `needed` bytes free."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        if not os.access(path, os.W_OK | os.X_OK):
            raise PermissionError("no write permission")
        fd, probe = tempfile.mkstemp(dir=path, prefix=".probe.", suffix=".tmp")
        os.close(fd)
        os.unlink(probe)
    except OSError as error:
        raise OSError(
            f"rotorjax.sweep: cannot write the store folder {path} ({error}); nothing was "
            "computed. Choose a writable folder (or fix its permissions)."
        ) from None
    free = shutil.disk_usage(path).free
    if free < needed:
        raise OSError(
            f"rotorjax.sweep: the store folder {path} has {free} bytes free, and the sweep's "
            f"chunks need about {needed}; nothing was computed. Free space or choose another "
            "folder."
        )


def _differences(old: dict, new: dict, prefix: str = "") -> list[str]:
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key, "<absent>"), new.get(key, "<absent>")
        if isinstance(a, dict) and isinstance(b, dict):
            out += _differences(a, b, f"{prefix}{key}.")
        elif a != b:
            shown_a, shown_b = (
                repr(v) if len(repr(v)) < 60 else repr(v)[:57] + "..." for v in (a, b)
            )
            out.append(f"{prefix}{key}: store has {shown_a}, this sweep has {shown_b}")
    return out


class SweepStore:
    """A folder holding one sweep's definition and its finished chunks.

    **Arguments:**

    - `path`: the folder; created if absent.
    - `definition`: the sweep's definition (JSON-serialisable, floats finite).
    - `create`: write the definition if the folder has none (False: read only, for the
      processes other than 0 of a multi-host sweep).

    **Raises:** `ValueError` if the folder holds a store of a different definition, or
    files that are not a rotorjax sweep store.
    """

    def __init__(self, path, definition: dict, create: bool = True):
        self.path = Path(path)
        self.definition = definition
        self.hash = definition_hash(definition)
        header = {
            "format": _FORMAT,
            "version": _VERSION,
            "hash": self.hash,
            "definition": definition,
        }
        target = self.path / _DEFINITION
        if target.exists():
            try:
                existing = json.loads(target.read_text())
            except (OSError, ValueError) as error:
                raise ValueError(
                    f"rotorjax.sweep: store {self.path} has an unreadable {_DEFINITION} "
                    f"({error}); use a new store folder"
                ) from None
            if existing.get("format") != _FORMAT or existing.get("version") != _VERSION:
                raise ValueError(
                    f"rotorjax.sweep: {self.path} is not a rotorjax sweep store of format "
                    f"version {_VERSION}; use a new store folder"
                )
            if existing.get("hash") != self.hash:
                old = existing.get("definition", {})
                changes = _differences(old, definition)
                listing = "; ".join(changes[:6]) + ("; ..." if len(changes) > 6 else "")
                what = "a different sweep"
                if old.get("code") != definition.get("code") and "code" in definition:
                    what = "chunks computed by other code (another rotorjax or its dependencies)"
                raise ValueError(
                    f"rotorjax.sweep: store {self.path} holds {what}, refusing to mix results "
                    f"({listing or 'definitions differ'}). To start afresh, delete the folder "
                    f"{self.path} or pass a new store path."
                )
        elif create:
            if self.path.exists() and any(not p.name.startswith(".") for p in self.path.iterdir()):
                raise ValueError(
                    f"rotorjax.sweep: store folder {self.path} exists, is not empty and has "
                    f"no {_DEFINITION}; refusing to write into it"
                )
            self.path.mkdir(parents=True, exist_ok=True)
            _atomic_write(target, json.dumps(header, indent=1, allow_nan=False).encode())

    def _files(self, index: int | str) -> tuple[Path, Path]:
        stem = f"chunk-{index:06d}" if isinstance(index, int) else index
        return self.path / f"{stem}.npz", self.path / f"{stem}.json"

    def write(self, index: int | str, arrays: dict[str, np.ndarray]) -> None:
        """Write chunk `index` (or the sweep's other record `index`, a name such as
        "order") atomically: the arrays first, then the record with their checksum."""
        data_path, record_path = self._files(index)
        buffer = io.BytesIO()
        np.savez(buffer, **{k: np.asarray(v) for k, v in arrays.items()})
        data = buffer.getvalue()
        _atomic_write(data_path, data)
        record = {"hash": self.hash, "index": index, "sha256": hashlib.sha256(data).hexdigest()}
        _atomic_write(record_path, json.dumps(record).encode())

    def read(self, index: int | str, shapes: dict[str, tuple]) -> dict[str, np.ndarray] | None:
        """Chunk `index` (or the record named `index`) if it is complete and intact, else
        None.

        A chunk with a missing record, a checksum mismatch, an unreadable file or arrays of
        the wrong names or shapes is reported (a warning) and treated as not done.
        """
        data_path, record_path = self._files(index)
        if not record_path.exists():
            return None
        try:
            record = json.loads(record_path.read_text())
            data = data_path.read_bytes()
            if record.get("hash") != self.hash or record.get("index") != index:
                raise ValueError("its record belongs to another sweep or chunk")
            if hashlib.sha256(data).hexdigest() != record.get("sha256"):
                raise ValueError("checksum mismatch (truncated or corrupt file)")
            with np.load(io.BytesIO(data), allow_pickle=False) as npz:
                arrays = {name: npz[name] for name in shapes}
            for name, shape in shapes.items():
                if arrays[name].shape != tuple(shape):
                    raise ValueError(f"{name} has shape {arrays[name].shape}, expected {shape}")
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as error:
            warnings.warn(
                f"rotorjax.sweep: chunk {index} in store {self.path} is not usable "
                f"({error}); recomputing it",
                stacklevel=3,
            )
            return None
        return arrays


def open_store(store, definition: dict, members: int, static: Members, chunk_size: int):
    """The sweep's store (None: none) and whether this process writes it. Every process
    reads the store, so that all agree on which chunks to compute (each chunk is a
    computation all of them join); process 0 alone writes. `members`: all members (in
    follow mode both branches')."""
    writer = store is not None and jax.process_index() == 0
    if writer:
        per_branch = members // (2 if definition["mode"] == "follow" else 1)
        chunks = -(-per_branch // chunk_size)
        check_writable(store, estimate_bytes(members, static.keep, chunks))
    if store is not None:
        store = SweepStore(store, definition, create=writer)
    return store, writer


def read_chunk(store, writer, index, shapes):
    return None if store is None else store.read(index, shapes)


def write_chunk(store, index: int, arrays: dict) -> bool:
    """Write chunk `index`; on failure warn (the sweep goes on, unstored) and return False."""
    try:
        store.write(index, arrays)
    except OSError as error:
        warnings.warn(
            f"rotorjax.sweep: writing chunk {index} to the store {store.path} failed ({error}); "
            "the sweep goes on without storing and returns its results; the chunks already "
            "written stay stored, and rerunning the same sweep resumes from them.",
            RuntimeWarning,
            stacklevel=4,
        )
        return False
    return True
