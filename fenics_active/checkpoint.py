"""Checkpoints that restart on any number of ranks (1 → 2, 2 → 1, N → M).

adios4dolfinx does this where DOLFINx has ADIOS2, which Debian 12's build does not; this is
the small part of it that a flow or a continuation needs. A state is some Functions of one
vector space V and some numbers. Each node of V is named by where it sits on the rest
surface (``key``: a Function of V holding the rest positions, e.g. ``Flow.x0``), which no
partition changes. `write` gathers the keys and values of the owned nodes to rank 0 and
writes one ``.npz``, under a temporary name that is then renamed, so a killed run never
leaves half a checkpoint. `read` finds every local node (owned and ghost) by its key (hashed
into small boxes), so no scatter is needed, and refuses a checkpoint whose keys do not all match (a
checkpoint of another mesh or degree). Each rank reads the whole file: memory O(global dofs)
per rank, 24 bytes per node and Function.
"""

from __future__ import annotations

import pathlib

import numpy as np
from mpi4py import MPI

# keys match if they lie within this fraction of the surface's extent (nodes are distinct)
_MATCH = 1e-9


def _match(saved: np.ndarray, local: np.ndarray):
    """Index into ``saved`` of each row of ``local`` (the same point to `_MATCH` of the
    extent), or None if one has no match. Points are hashed into boxes of 1e3 × the
    tolerance, far below a node spacing; a point is looked up in its box and, near a box
    face, in the neighbouring ones."""
    extent = max(float(np.ptp(saved, axis=0).max()), np.finfo(float).tiny)
    tol, box = _MATCH * extent, 1e3 * _MATCH * extent
    table = {tuple(k): i for i, k in enumerate(np.floor(saved / box).astype(np.int64))}
    if len(table) < len(saved):
        return None  # two saved nodes in one box: not a mesh's nodes
    offsets = [np.array(o) for o in np.ndindex(3, 3, 3)]
    offsets.sort(key=lambda o: np.abs(o - 1).sum())  # the point's own box first
    index = np.empty(len(local), dtype=np.int64)
    for n, (p, base) in enumerate(zip(local, np.floor(local / box).astype(np.int64), strict=True)):
        for o in offsets:
            j = table.get(tuple(base + o - 1))
            if j is not None and np.abs(saved[j] - p).max() <= tol:
                index[n] = j
                break
        else:
            return None
    return index


def _file(path) -> pathlib.Path:
    return pathlib.Path(f"{path}.npz")


def _owned(f) -> np.ndarray:
    imap, bs = f.function_space.dofmap.index_map, f.function_space.dofmap.index_map_bs
    return f.x.array[: imap.size_local * bs].reshape(-1, bs)


def write(path, key, functions: dict, numbers: dict) -> pathlib.Path:
    """Write ``functions`` (name → Function of key's space) and ``numbers`` (name → value,
    the same on every rank) to ``path``.npz; returns the file."""
    comm = key.function_space.mesh.comm
    gathered = {
        name: comm.gather(_owned(f), root=0) for name, f in {"key": key, **functions}.items()
    }
    target = _file(path)
    if comm.rank == 0:
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_name(target.name + ".partial.npz")
        arrays = {name: np.concatenate(parts) for name, parts in gathered.items()}
        np.savez(partial, **arrays, **{f"n_{k}": np.asarray(v) for k, v in numbers.items()})
        partial.replace(target)
    comm.barrier()
    return target


def read(path, key, functions: dict) -> dict:
    """Fill ``functions`` from the checkpoint ``path``.npz written by `write` on any number of
    ranks, matching nodes by ``key``; returns its numbers."""
    comm = key.function_space.mesh.comm
    name = _file(path)
    if not name.exists():
        raise FileNotFoundError(f"no checkpoint {name}")
    data = np.load(name)
    saved = data["key"]
    local = key.x.array.reshape(-1, saved.shape[1])
    total = comm.allreduce(_owned(key).shape[0])
    index = _match(saved, local) if total == len(saved) else None
    if not comm.allreduce(index is not None, op=MPI.LAND):
        raise ValueError(
            f"checkpoint {name} was written for another mesh or degree than this one "
            f"({len(saved)} nodes saved, {total} here): restart with the set-up that wrote it"
        )
    for fname, f in functions.items():
        f.x.array[:] = data[fname][index].ravel()
    return {k[2:]: data[k] for k in data.files if k.startswith("n_")}
