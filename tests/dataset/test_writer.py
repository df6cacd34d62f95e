"""The streaming dataset writer: layout of format 2, the chunks as HDF5 reads them, the
same bits streamed or whole, memory that does not grow with the rows, atomic writing."""
import hashlib
import tracemalloc

import h5py
import numpy as np
import pytest

from rins import dataset
from rins.config.scenario import load_scenario
from rins.dataset import (CHUNK_ROWS, ERROR_NAMES, FORMAT, IMU_NAMES, LABEL_DIMS, STATE_NAMES,
                          DatasetWriter, OutputExists, encode_chunk, read_dataset, write_dataset)
from rins.report import check_result, format_summary, summary_rows
from rins.simulation import POST_BLOCK, OutputBlock, _SummaryRows, simulate

from tests.helpers import SCENARIOS

PAPER = SCENARIOS / "paper-3.1-rotating.yaml"
# two blocks of output rows, the second one partial; a biased, misaligned IMU
FAST = ["duration=5 min", "output.rate=100 Hz", "imu.accel.bias=[30 ug, -20 ug, 50 ug]",
        "imu.gyro.misalignment=2 arcsec", "navigation.initial_errors.attitude=[5 arcsec, -3 arcsec, 20 arcsec]"]
SHIP = ["duration=2 min", "output.rate=10 Hz", "turntable.encoder.noise=[2 arcsec, 2 arcsec]"]


def _scenario(path, overrides):
    return load_scenario(path, overrides)


@pytest.fixture(scope="module")
def fast():
    sc = _scenario(PAPER, FAST)
    return sc, simulate(sc)


def _streamed(sc, tmp_path, name="s.h5", **kw):
    path = tmp_path / name
    blocks = []

    with DatasetWriter(path, sc, **kw) as w:
        def sink(block):
            blocks.append(block)
            w.sink(block)
        res = simulate(sc, sink=sink, imu_sink=w.imu_sink if kw.get("imu") else None)
    return path, res, blocks


def _sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_format_2_layout(fast, tmp_path):
    sc, res = fast
    path = tmp_path / "d.h5"
    write_dataset(path, res)
    n = sc.n_out
    assert n > POST_BLOCK and n % CHUNK_ROWS                  # a partial edge chunk
    with h5py.File(path) as f:
        assert f.attrs["format"] == FORMAT == "rins-dataset 2"
        for key in ("scenario", "rins_version", "seed", "name", "conventions"):
            assert key in f.attrs, key
        for g, names in (("truth", STATE_NAMES), ("nav", STATE_NAMES), ("error", ERROR_NAMES)):
            t = f[g]["t"]
            assert t.is_scale and t.shape == (n,)
            for name in names + ("t",):
                ds = f[g][name]
                for a in ("units", "frame", "description"):
                    assert a in ds.attrs, (g, name, a)
                assert ds.chunks[0] == CHUNK_ROWS and ds.compression == "gzip" and ds.shuffle
                pipeline = [ds.id.get_create_plist().get_filter(i)[0]
                            for i in range(ds.id.get_create_plist().get_nfilters())]
                assert pipeline == [h5py.h5z.FILTER_SHUFFLE, h5py.h5z.FILTER_DEFLATE]
                if name != "t":
                    assert ds.dims[0][0] == t, (g, name)
                if ds.ndim == 2:
                    label = ds.dims[1][0]
                    assert label.name.split("/")[-1] in LABEL_DIMS
                    assert len(label) == ds.shape[1]
        assert [s.decode() if isinstance(s, bytes) else s for s in f["error/enu"][()]] == \
            ["E", "N", "U"]
    d = read_dataset(path)
    np.testing.assert_array_equal(d["error"]["t"], res.t)
    assert set(d["error"]) == set(ERROR_NAMES) | {"t"}
    assert set(d["truth"]) == set(STATE_NAMES) | {"t", "imu_errors"}


def _kinds(n, rng):
    return {"random walk": np.cumsum(rng.standard_normal((n, 3)), axis=0),
            "constant": np.full((n, 3), 0.5235987755982988),
            "every byte random": rng.integers(0, 2**63, (n, 3)).view("<f8"),
            "zeros": np.zeros((n, 3)),
            "non-finite": np.where(rng.random((n, 3)) < 0.1, np.nan,
                                   np.where(rng.random((n, 3)) < 0.1, -np.inf, 1e-300))}


@pytest.mark.parametrize("rows", [2 * CHUNK_ROWS + 77, 100])
def test_chunks_read_back_through_hdf5s_filters(tmp_path, rows):
    """The writer's shuffle + deflate with stored planes, inflated by HDF5 (planes stored,
    deflated, the last one stored, a partial edge chunk, a chunk too short to sample),
    and what HDF5's own filters store inflating to the same bytes."""
    import zlib
    rng = np.random.default_rng(3)
    cr = min(rows, CHUNK_ROWS)
    with h5py.File(tmp_path / "c.h5", "w") as f:
        for name, a in _kinds(rows, rng).items():
            ds = f.create_dataset(name, shape=a.shape, dtype="<f8", chunks=(cr, 3),
                                  shuffle=True, compression="gzip", compression_opts=1)
            for r in range(0, a.shape[0], cr):
                ds.id.write_direct_chunk((r, 0), encode_chunk(a[r:r + cr], ds.chunks))
            assert ds[()].tobytes() == a.tobytes(), name
            ref = f.create_dataset(name + " (h5py)", data=a, chunks=(cr, 3), shuffle=True,
                                   compression="gzip", compression_opts=1)
            for r in range(0, a.shape[0], cr):
                mine = ds.id.read_direct_chunk((r, 0))[1]
                theirs = ref.id.read_direct_chunk((r, 0))[1]
                assert zlib.decompress(mine) == zlib.decompress(theirs), name
                if name == "every byte random" and r + cr <= rows:   # stored planes: a copy
                    assert 0.85 * cr * 24 < len(mine) < cr * 24 + 200


@pytest.mark.parametrize("chunk_rows", [1000, CHUNK_ROWS])
def test_streamed_file_holds_the_whole_runs_bits(fast, tmp_path, monkeypatch, chunk_rows):
    """simulate(sc, sink=...) writes the bits of simulate(sc), whatever the chunk length
    of the file (1000 rows: blocks split over chunks, a chunk filled from two blocks)."""
    monkeypatch.setattr(dataset, "CHUNK_ROWS", chunk_rows)
    sc, whole = fast
    path, res, blocks = _streamed(sc, tmp_path)
    assert [b.start for b in blocks] == list(range(0, sc.n_out, POST_BLOCK))
    d = read_dataset(path)
    for g in ("truth", "nav", "error"):
        ref = getattr(whole, g)
        assert set(d[g]) - {"imu_errors"} == set(ref) | {"t"}
        for k, v in ref.items():
            assert d[g][k].tobytes() == np.ascontiguousarray(v).tobytes(), (g, k)
    for k, v in whole.imu_errors.items():       # /truth/imu_errors, streamed as held whole
        assert d["truth"]["imu_errors"][k].tobytes() == v.tobytes(), k
        assert d[g]["t"].tobytes() == whole.t.tobytes()
    with h5py.File(path) as f:
        assert f["error/phi"].chunks == (chunk_rows, 1)          # a chunk per column


def test_streamed_and_whole_write_the_same_bytes(fast, tmp_path):
    sc, whole = fast
    write_dataset(tmp_path / "w.h5", whole)
    path, _, _ = _streamed(sc, tmp_path)
    assert _sha(path) == _sha(tmp_path / "w.h5")


def test_streamed_result_keeps_the_summary(fast, tmp_path):
    sc, whole = fast
    _, res, _ = _streamed(sc, tmp_path)
    assert res.n_rows == whole.n_rows == sc.n_out
    assert res.rows is not None and len(res.rows) < 100
    assert summary_rows(res) == summary_rows(whole)
    assert format_summary(res) == format_summary(whole)
    assert check_result(res) == check_result(whole)
    np.testing.assert_array_equal(res.t, whole.t[res.rows])
    with pytest.raises(ValueError, match="summary rows"):
        write_dataset(tmp_path / "x.h5", res)


def test_summary_rows_against_the_whole_series():
    """The kept rows give the whole run's final and peak values, ties and non-finite
    values included, over blocks of any length."""
    rng = np.random.default_rng(7)
    n = 1000
    t = np.arange(n) * 0.5
    err = {"phi": rng.standard_normal((n, 3)), "dh": np.round(rng.standard_normal(n), 1)}
    err["phi"][[100, 700], 1] = 9.0                 # a tie: the first one is kept
    err["phi"][400, 2], err["phi"][650, 0] = np.nan, np.inf
    nav = {"h": rng.standard_normal(n)}
    nav["h"][[820, 830]] = np.nan
    kept = _SummaryRows()
    for a in range(0, n, 333):
        s = slice(a, a + 333)
        kept.add(OutputBlock(a, t[s], {}, {k: v[s] for k, v in nav.items()},
                             {k: v[s] for k, v in err.items()}))
    rows = kept.rows
    assert {0, n - 1, 100, 400, 650, 820} <= set(rows) and 700 not in rows
    for k, v in err.items():
        sub = kept.groups["error"][k]
        np.testing.assert_array_equal(sub[-1], v[-1])
        np.testing.assert_array_equal(np.max(np.abs(sub), axis=0), np.max(np.abs(v), axis=0))
        np.testing.assert_array_equal(np.argmax(np.abs(v), axis=0),
                                      rows[np.argmax(np.abs(sub), axis=0)])
    bad = ~np.isfinite(nav["h"])
    assert rows[np.argmax(~np.isfinite(kept.groups["nav"]["h"]))] == np.argmax(bad)


def test_general_truth_streams_the_same_bits(tmp_path):
    """The moving vehicle (Chebyshev truth, encoder noise drawn at the output times in
    order) streamed and whole."""
    sc = _scenario(SCENARIOS / "ship-dual-axis.yaml", SHIP)
    whole = simulate(sc)
    path, res, _ = _streamed(sc, tmp_path)
    d = read_dataset(path)
    for g in ("truth", "nav", "error"):
        for k, v in getattr(whole, g).items():
            assert d[g][k].tobytes() == np.ascontiguousarray(v).tobytes(), (g, k)
    assert format_summary(res) == format_summary(whole)


def test_imu_group_streams_in_pieces(tmp_path, monkeypatch):
    """/imu from the increments' chunks (777 samples: not a chunk multiple, sample 0 alone)."""
    monkeypatch.setattr(dataset, "CHUNK_ROWS", 500)
    sc = _scenario(PAPER, ["duration=1 min", "imu.gyro.bias=[1 deg/h, 2 deg/h, 3 deg/h]"])
    got = []
    path = tmp_path / "i.h5"
    with DatasetWriter(path, sc, imu=True) as w:
        def imu_sink(k, *arrays):
            got.append([a.copy() for a in arrays])
            w.imu_sink(k, *arrays)
        simulate(sc, chunk_size=777, sink=w.sink, imu_sink=imu_sink)
    d = read_dataset(path)
    for i, name in enumerate(IMU_NAMES):
        np.testing.assert_array_equal(d["imu"][name], np.concatenate([g[i] for g in got]))
    assert d["imu"]["t"].tobytes() == (np.arange(sc.n_steps + 1) * sc.dt).tobytes()
    with h5py.File(path) as f:
        assert f["imu/dtheta"].dims[1][0].name == "/imu/xyz"
        assert f["imu/dtheta"].chunks == (500, 1)


def test_peak_memory_does_not_grow_with_the_output_rows(tmp_path, monkeypatch):
    """Traced numpy memory of a streamed run: 4x the output rows, about the same peak
    (the writer's queue, shortened here, is the bound); the whole Result grows with them."""
    monkeypatch.setattr(dataset, "MAX_PENDING", 8)
    def peak(minutes, sink):
        sc = _scenario(PAPER, [f"duration={minutes} min", "output.rate=100 Hz"])
        tracemalloc.start()
        if sink:
            with DatasetWriter(tmp_path / f"m{minutes}.h5", sc, force=True) as w:
                simulate(sc, sink=w.sink)
        else:
            simulate(sc)
        p = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return p
    peak(1, True)                                   # compile / warm
    short, long_ = peak(12, True), peak(36, True)   # 72001 and 216001 rows
    assert long_ < 1.1 * short, (short, long_)
    assert peak(36, False) > 2 * long_


class Boom(Exception):
    pass


def test_an_error_leaves_no_file_and_keeps_the_old_one(fast, tmp_path):
    sc, _ = fast
    out = tmp_path / "out.h5"
    with pytest.raises(Boom):
        with DatasetWriter(out, sc) as w:
            w.write_result(fast[1])
            raise Boom
    assert list(tmp_path.iterdir()) == []
    out.write_bytes(b"old")
    with pytest.raises(OutputExists):
        with DatasetWriter(out, sc):
            pass
    # the API's own words: its keyword, not the command line's --force
    with pytest.raises(OutputExists, match="exists; pass force=True to overwrite it"):
        write_dataset(out, fast[1])
    assert out.read_bytes() == b"old"
    for exc in (Boom, KeyboardInterrupt):
        calls = []

        def sink(block, w=None):
            calls.append(block.start)
            w.sink(block)
            if len(calls) == 2:
                raise exc
        with pytest.raises(exc):
            with DatasetWriter(out, sc, force=True) as w:
                simulate(sc, sink=lambda b: sink(b, w))
        assert out.read_bytes() == b"old"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["out.h5"], exc
    with DatasetWriter(out, sc, force=True) as w:
        w.write_result(fast[1])
    assert read_dataset(out)["error"]["phi"].shape == (sc.n_out, 3)


def test_a_failed_chunk_write_is_raised_and_nothing_is_left(fast, tmp_path, monkeypatch):
    sc, res = fast

    def full_disk(rows, shape, level=1):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(dataset, "encode_chunk", full_disk)
    with pytest.raises(OSError, match="No space"):
        write_dataset(tmp_path / "f.h5", res)
    assert list(tmp_path.iterdir()) == []


def test_an_incomplete_dataset_is_not_renamed(fast, tmp_path):
    sc, res = fast
    with pytest.raises(RuntimeError, match="incomplete dataset"):
        with DatasetWriter(tmp_path / "p.h5", sc) as w:
            w.sink(OutputBlock(0, res.t[:10], {k: v[:10] for k, v in res.truth.items()},
                               {k: v[:10] for k, v in res.nav.items()},
                               {k: v[:10] for k, v in res.error.items()}))
    assert list(tmp_path.iterdir()) == []
