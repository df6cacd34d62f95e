"""The journal of a sweep in progress: ``SWEEP.h5.partial/`` beside the output, one small
file per finished run, so that a sweep stopped half-way (a signal, a lost worker, a
crash) computes only its missing runs when the same command is given again.

    SWEEP.h5.partial/sweep.json        which sweep this is: format, sha256 of the effective
                                       scenario text and of the --series flag, run count
    SWEEP.h5.partial/scenario.yaml     that text, for a reader
    SWEEP.h5.partial/run-<run>.npz     the run's summary row (SI), status and, with
                                       --series, its error series (numpy .npz, lossless);
                                       a filter run's per-epoch series always
                                       (``series.filter.*``)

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
    """The folder holds the journal of another sweep (another scenario or --series), is
    not a folder, or is in use by another sweep; ``str(e)`` is one line."""


class Journal:
    """The journal folder of output ``out`` for the sweep of effective text ``text``.

    ``open`` takes an exclusive lock (``flock`` on ``.lock`` inside the folder) that the
    process holds until it ends: two sweeps on one output never write one journal; the
    lock goes with the process, so a killed sweep leaves none behind."""

    def __init__(self, out, text, series, n_runs):
        self.path = Path(f"{out}.partial")
        self.text, self.series, self.n_runs = text, bool(series), int(n_runs)
        self.meta = {"format": FORMAT, "sha256": fingerprint(text, series),
                     "series": self.series, "runs": self.n_runs}
        self.recomputed = 0         # damaged run files found by ``open``, to compute again
        self._lock_fd = None

    def open(self, discard=False):
        """Create the folder, or reuse it when it is this sweep's; JournalMismatch when it
        is another's (unless ``discard``: then it is emptied), is a file, or is locked by
        another sweep. A damaged run file (cut short, not a run) is removed, counted in
        ``recomputed``; a damaged ``sweep.json`` beside this sweep's own scenario text is
        written again. Returns the finished runs."""
        if self.path.exists() and not self.path.is_dir():
            raise JournalMismatch(f"'{self.path}' is a file, not the journal folder of the "
                                  "sweep; move it away or choose another -o")
        self.path.mkdir(parents=True, exist_ok=True)
        self._lock()
        try:
            return self._open(discard)
        except BaseException:
            self.close()
            raise

    def _open(self, discard):
        meta_file = self.path / "sweep.json"
        try:
            meta = json.loads(meta_file.read_text())
        except (OSError, ValueError):
            meta = None
        if meta != self.meta:
            runs = list(self.path.glob("run-*.npz"))
            ours = meta is None and self._text_is_ours() and all(
                self._has_series(p) in (None, self.series) for p in runs)
            if not (discard or not runs or ours):
                raise JournalMismatch(
                    f"'{self.path}' holds the runs of another sweep (another scenario or "
                    "--series); pass --force to discard them, or choose another -o")
            if not ours:
                for p in self.path.iterdir():
                    if p.name != ".lock":
                        shutil.rmtree(p) if p.is_dir() else p.unlink()
            _atomic(self.path / "scenario.yaml", self.text.encode())
            _atomic(meta_file, json.dumps(self.meta, indent=1).encode())
        return self.done(check=True)

    def _lock(self):
        import fcntl
        fd = os.open(self.path / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise JournalMismatch(f"another rins sweep is writing '{self.path}' (its journal "
                                  "is locked); wait for it to end, or choose another -o") from None
        self._lock_fd = fd

    def _text_is_ours(self):
        try:
            return (self.path / "scenario.yaml").read_text(encoding="utf-8") == self.text
        except (OSError, ValueError):
            return False

    @staticmethod
    def _has_series(path):
        """Whether run file ``path`` holds series (None: unreadable)."""
        try:
            with np.load(path) as z:
                # a filter run's own series (``filter.``) are there with or without it
                return any(k.startswith(PREFIX) and not k.startswith(PREFIX + "filter.")
                           for k in z.files)
        except Exception:           # a damaged file: numpy and zipfile raise many types
            return None

    def done(self, check=False):
        """Sorted run numbers with a file; ``check``: each file read back, a damaged one
        removed (and counted in ``recomputed``)."""
        runs = []
        for p in self.path.glob("run-*.npz"):
            try:
                run = int(p.stem[4:])
            except ValueError:
                continue
            if not 0 <= run < self.n_runs:
                continue
            if check:
                try:
                    self.read(run)
                except Exception:   # cut short (BadZipFile, EOFError), not a run (KeyError)
                    p.unlink(missing_ok=True)
                    self.recomputed += 1
                    continue
            runs.append(run)
        return sorted(runs)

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
        self.close()

    def close(self):
        """Give the lock up (the process's end does too)."""
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None


def _atomic(path, data):
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
