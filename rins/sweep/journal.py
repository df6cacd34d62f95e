"""The journal of a sweep in progress: ``SWEEP.h5.partial/`` beside the output, one small
file per finished run, so that a sweep stopped half-way (a signal, a lost worker, a
crash) computes only its missing runs when the same command is given again.

    SWEEP.h5.partial/sweep.json        which sweep this is: format, sha256 of the effective
                                       scenario text and of the --series flag, run count
    SWEEP.h5.partial/scenario.yaml     that text, for a reader
    SWEEP.h5.partial/run-<run>.npz     the run's summary row (SI), status and, with
                                       --series, its error series (numpy .npz, lossless)

Every file is written to a temporary name in the folder and renamed when complete, so
the folder only ever holds whole runs. The final SWEEP.h5 is assembled from these files
(``rins.sweep.output``) and the folder removed after its rename.
"""
import hashlib
import io
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

FORMAT = "rins-sweep-journal 1"
PREFIX = "series."


def fingerprint(text, series):
    return hashlib.sha256(f"series={bool(series)}\n{text}".encode()).hexdigest()


class JournalMismatch(ValueError):
    """The folder holds the journal of another sweep (another scenario or --series)."""


class Journal:
    """The journal folder of output ``out`` for the sweep of effective text ``text``."""

    def __init__(self, out, text, series, n_runs):
        self.path = Path(f"{out}.partial")
        self.text, self.series, self.n_runs = text, bool(series), int(n_runs)
        self.meta = {"format": FORMAT, "sha256": fingerprint(text, series),
                     "series": self.series, "runs": self.n_runs}

    def open(self, discard=False):
        """Create the folder, or reuse it when it is this sweep's; JournalMismatch when it
        is another's (unless ``discard``: then it is emptied). Returns the finished runs."""
        meta_file = self.path / "sweep.json"
        if self.path.exists():
            try:
                meta = json.loads(meta_file.read_text())
            except (OSError, ValueError):
                meta = None
            # a folder stopped before its fingerprint was written holds no run either
            fresh = meta is None and not any(self.path.glob("run-*.npz"))
            if meta != self.meta:
                if not (discard or fresh):
                    raise JournalMismatch(
                        f"'{self.path}' holds the runs of another sweep (another scenario or "
                        "--series); pass --force to discard them, or choose another -o")
                shutil.rmtree(self.path)
        if not self.path.exists():
            self.path.mkdir(parents=True)
            _atomic(self.path / "scenario.yaml", self.text.encode())
            _atomic(meta_file, json.dumps(self.meta, indent=1).encode())
        return self.done()

    def done(self):
        """Sorted run numbers with a file."""
        runs = []
        for p in self.path.glob("run-*.npz"):
            try:
                runs.append(int(p.stem[4:]))
            except ValueError:
                continue
        return sorted(r for r in runs if 0 <= r < self.n_runs)

    def write(self, run, row, series, status):
        """Record run ``run`` (atomically)."""
        arrays = {k: np.asarray(v, dtype=float) for k, v in row.items()}
        arrays["status"] = np.array(status, dtype=np.str_)
        for k, v in (series or {}).items():
            arrays[PREFIX + k] = v
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        _atomic(self.path / f"run-{int(run)}.npz", buf.getvalue())

    def read(self, run):
        """(row, series or None, status) of a recorded run."""
        with np.load(self.path / f"run-{int(run)}.npz") as z:
            row, series = {}, {}
            for k in z.files:
                if k.startswith(PREFIX):
                    series[k[len(PREFIX):]] = z[k]
                elif k != "status":
                    row[k] = z[k][()] if z[k].ndim == 0 else z[k]
            status = str(z["status"])
        return row, (series or None), status

    def remove(self):
        shutil.rmtree(self.path, ignore_errors=True)


def _atomic(path, data):
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
