"""Result files and the sweep store: the measurements behind their formats.

1. Result files (`rotorjax.save`): the same sweep-sized dataset (2000 members x 100
   Poincaré points, laid out by `rotorjax._io.to_xarray`) written and read through
   xarray's two netCDF-4 engines, netCDF4-python and h5netcdf; each engine reads the
   other's file.
2. The sweep store (`rotorjax._batch._store.SweepStore`, npz chunks with a SHA-256 record, fsync
   and atomic rename) against zarr v3 (one group per chunk, with and without a CRC32C
   checksum codec): time to write and read a chunk of 256 members x 100 points, files
   per chunk, and whether a flipped byte in a chunk is caught.

    python benchmarks/files.py                                  # print the tables
    python benchmarks/files.py --markdown docs/benchmarks.md    # also write its section

h5netcdf (with h5py) and zarr are needed only here (the `[bench]` extra); a missing one is
reported and skipped.
"""

import argparse
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import recorded  # noqa: E402

MEMBERS, KEEP = 2000, 100
CHUNK, CHUNKS = 256, 20
REPEATS = 5


def _best(fn, repeats=REPEATS) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def _synthetic_sweep():
    import jax.numpy as jnp

    import rotorjax as rj
    from rotorjax._model._controls import PARAM_FIELDS

    rng = np.random.default_rng(0)
    base = rj.presets.symmetric(1, c=4820.0)
    values = np.linspace(1.3, 1.8, MEMBERS)
    params = rj.RotorParams(**{f: np.full(MEMBERS, float(getattr(base, f))) for f in PARAM_FIELDS})
    return rj.Sweep(
        name="speed_ratio",
        values=jnp.asarray(values),
        params=params,
        speed=jnp.asarray(values * float(base.omega_bar)),
        direction=jnp.zeros(MEMBERS, jnp.int32),
        poincare=jnp.asarray(rng.standard_normal((MEMBERS, KEEP, 4)) * 1e-4),
        final_state=jnp.asarray(rng.standard_normal((MEMBERS, 4)) * 1e-4),
        success=jnp.ones(MEMBERS, bool),
        result=jnp.zeros(MEMBERS, jnp.int64),
        num_steps=jnp.full(MEMBERS, 9000),
        num_rejected=jnp.full(MEMBERS, 3000),
        revolutions=500,
        mode="independent",
    )


def result_files(root: Path) -> None:
    import xarray as xr

    from rotorjax._io import to_xarray

    ds = to_xarray(_synthetic_sweep())
    size = sum(v.nbytes for v in ds.variables.values()) / 1e6
    print(
        f"result file: a Sweep of {MEMBERS} members x {KEEP} Poincaré points "
        f"({size:.1f} MB of arrays), best of {REPEATS}"
    )
    engines = []
    for engine, module in (("netcdf4", "netCDF4"), ("h5netcdf", "h5netcdf")):
        try:
            __import__(module)
            if engine == "h5netcdf":
                __import__("h5py")
        except ImportError:
            print(f"  {engine:9s}: not installed, skipped")
            continue
        path = root / f"{engine}.nc"
        write = _best(lambda e=engine, p=path: ds.to_netcdf(p, engine=e))

        def read(e=engine, p=path):
            with xr.open_dataset(p, engine=e) as opened:
                opened.load()

        print(f"  {engine:9s}: write {write * 1e3:6.1f} ms, read {_best(read) * 1e3:6.1f} ms")
        engines.append((engine, path))
    for engine, path in engines:
        for other, _ in engines:
            if other != engine:
                with xr.open_dataset(path, engine=other) as opened:
                    same = np.array_equal(opened.poincare.values, ds.poincare.values)
                print(f"  a file written by {engine} read by {other}: identical = {same}")


def _chunk_arrays():
    rng = np.random.default_rng(1)
    return {
        "poincare": rng.standard_normal((CHUNK, KEEP, 4)),
        "final_state": rng.standard_normal((CHUNK, 4)),
        "success": np.ones(CHUNK, bool),
        "result": np.zeros(CHUNK, np.int64),
        "num_steps": np.full(CHUNK, 9000),
        "num_rejected": np.full(CHUNK, 3000),
    }


def _flip_a_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 1
    path.write_bytes(bytes(data))


def sweep_store(root: Path) -> None:
    from rotorjax._batch._store import SweepStore

    arrays = _chunk_arrays()
    shapes = {k: v.shape for k, v in arrays.items()}
    print(f"sweep store: {CHUNKS} chunks of {CHUNK} members x {KEEP} Poincaré points")
    store = SweepStore(root / "npz", {"benchmark": 1})
    start = time.perf_counter()
    for i in range(CHUNKS):
        store.write(i, arrays)
    write = (time.perf_counter() - start) / CHUNKS
    start = time.perf_counter()
    for i in range(CHUNKS):
        store.read(i, shapes)
    read = (time.perf_counter() - start) / CHUNKS
    _flip_a_byte(root / "npz" / "chunk-000003.npz")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        caught = store.read(3, shapes) is None
    files = sum(1 for p in (root / "npz").iterdir() if p.is_file())
    print(
        f"  npz + sha256 + fsync + atomic rename: write {write * 1e3:6.1f} ms, read "
        f"{read * 1e3:6.1f} ms per chunk, {files} files, flipped byte caught = {caught}"
    )
    try:
        import zarr
        from zarr.codecs import Crc32cCodec
    except ImportError:
        print("  zarr: not installed, skipped")
        return
    for label, compressors in (("zarr v3, no checksum", None), ("zarr v3 + crc32c", "crc")):
        folder = root / label.replace(" ", "_").replace(",", "")
        group = zarr.open_group(folder, mode="w")
        start = time.perf_counter()
        for i in range(CHUNKS):
            sub = group.create_group(f"chunk-{i:06d}")
            for name, value in arrays.items():
                codecs = [Crc32cCodec()] if compressors else None
                array = sub.create_array(
                    name,
                    shape=value.shape,
                    dtype=value.dtype,
                    chunks=value.shape,
                    compressors=codecs,
                )
                array[...] = value
        write = (time.perf_counter() - start) / CHUNKS
        start = time.perf_counter()
        for i in range(CHUNKS):
            {name: group[f"chunk-{i:06d}"][name][...] for name in arrays}
        read = (time.perf_counter() - start) / CHUNKS
        data = next(
            p
            for p in (folder / "chunk-000003" / "poincare").rglob("*")
            if p.is_file() and p.name != "zarr.json"
        )
        _flip_a_byte(data)
        try:
            group["chunk-000003"]["poincare"][...]  # altered numbers, returned silently
            caught = False
        except ValueError:  # the checksum codec's mismatch
            caught = True
        files = sum(1 for p in folder.rglob("*") if p.is_file())
        print(
            f"  {label:36s}: write {write * 1e3:6.1f} ms, read {read * 1e3:6.1f} ms per "
            f"chunk, {files} files, flipped byte caught = {caught} (no fsync, not atomic)"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--markdown",
        metavar="PATH",
        default=None,
        help="also write this benchmark's section of PATH",
    )
    args = parser.parse_args(argv)
    root = Path(tempfile.mkdtemp(prefix="rotorjax-files-"))
    try:
        with recorded(args.markdown, "files", argv):
            result_files(root)
            sweep_store(root)
    finally:
        shutil.rmtree(root)
    return 0


if __name__ == "__main__":
    sys.exit(main())
