"""The Python module's promises: the C++ pipeline's decisions, from every layout users have, and a
clear refusal of arrays that cannot be events. Run by ctest (python/CMakeLists.txt), which sets
PYTHONPATH to the build tree and says where the program and the shared recordings are."""

import os
import subprocess
import sys

import numpy as np
import pytest

import evdenoise

CLI = os.environ.get("EVD_CLI", "evdenoise")
SHARED = os.environ.get("EVD_SHARED_DATA_DIR", os.path.join(os.path.dirname(__file__), "../../../shared/data"))
DEMO = os.path.join(SHARED, "emlb-demo-davis346/demo-01.aedat4")


def run(*args):
    subprocess.run([CLI, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def cli_decisions(path, tmp_path, *options):
    """keep and score per event from `evdenoise filter IN OUT --decisions D`."""
    log = tmp_path / "decisions.txt"
    run("filter", str(path), str(tmp_path / "kept.aedat4"), "--decisions", str(log), *options)
    table = np.loadtxt(log, comments="#", ndmin=2)
    return table[:, 4].astype(bool), table[:, 5].astype(np.float32), table[:, :4].astype(np.int64)


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """A labelled synthetic recording: a sweeping bar under shot noise, 120x90."""
    path = tmp_path_factory.mktemp("generated") / "bar.txt"
    run("generate", str(path), "--geometry", "120x90", "--duration", "0.5", "--noise-rate", "5")
    return path


def as_layout(events, fields):
    """The same events in another structured layout (field order and types as `fields`)."""
    out = np.empty(len(events), dtype=fields)
    for name in out.dtype.names:
        out[name] = events[name]
    return out


TONIC = [("t", "<i8"), ("x", "<i8"), ("y", "<i8"), ("p", "<i8")]
METAVISION_CD = [("x", "<u2"), ("y", "<u2"), ("p", "<i2"), ("t", "<i8")]
SHUFFLED_BOOL = [("p", "?"), ("y", "<i4"), ("t", "<u8"), ("x", "<u4")]


def test_read_gives_the_event_fields_and_labels(generated):
    events = evdenoise.read(generated, geometry="120x90")
    assert events.dtype == evdenoise.LABELLED_EVENT_DTYPE
    assert len(events) > 1000
    assert set(np.unique(events["label"])) == {0, 1}
    assert np.all(np.diff(events["t"]) >= 0)
    assert events["x"].max() < 120 and events["y"].max() < 90
    assert evdenoise.geometry(generated, geometry="120x90") == (120, 90)


def test_write_then_read_round_trips_events_and_labels(generated, tmp_path):
    events = evdenoise.read(generated, geometry="120x90")
    for name in ("copy.txt", "copy.aedat4"):
        evdenoise.write(tmp_path / name, events, geometry=(120, 90))
        back = evdenoise.read(tmp_path / name, geometry="120x90")
        for field in "txyp":
            np.testing.assert_array_equal(back[field], events[field])
        if name.endswith(".txt"):  # AEDAT 4.0 holds no labels
            np.testing.assert_array_equal(back["label"], events["label"])


def test_decisions_equal_the_pipeline_on_a_generated_recording(generated, tmp_path):
    keep, score, txyp = cli_decisions(generated, tmp_path, "--geometry", "120x90")
    events = evdenoise.read(generated, geometry="120x90")
    np.testing.assert_array_equal(txyp[:, 0], events["t"])
    py_keep, py_score = evdenoise.Denoiser(120, 90).decide(events)
    np.testing.assert_array_equal(py_keep, keep)
    np.testing.assert_allclose(py_score, score, atol=1e-6)  # the log prints 6 decimals


def test_decisions_equal_the_pipeline_on_a_real_recording(tmp_path):
    if not os.path.exists(DEMO):
        pytest.skip("shared file absent: ../shared/data/emlb-demo-davis346/demo-01.aedat4")
    keep, score, _ = cli_decisions(DEMO, tmp_path)
    events = evdenoise.read(DEMO)
    width, height = evdenoise.geometry(DEMO)
    py_keep, py_score = evdenoise.Denoiser(width, height).decide(events)
    assert len(py_keep) == len(keep) == len(events)
    np.testing.assert_array_equal(py_keep, keep)
    np.testing.assert_allclose(py_score, score, atol=1e-6)


def test_a_filter_spec_decides_as_the_pipeline_does(generated, tmp_path):
    keep, _, _ = cli_decisions(generated, tmp_path, "--geometry", "120x90", "--filter", "stcf:k=2,dt=5000")
    events = evdenoise.read(generated, geometry="120x90")
    py_keep, _ = evdenoise.Denoiser(120, 90, filter="stcf:k=2,dt=5000").decide(events)
    np.testing.assert_array_equal(py_keep, keep)


@pytest.mark.parametrize("layout", [TONIC, METAVISION_CD, SHUFFLED_BOOL], ids=["tonic", "metavision", "shuffled"])
def test_every_layout_gets_the_same_decisions(generated, layout):
    events = evdenoise.read(generated, geometry="120x90")
    reference = evdenoise.Denoiser(120, 90).decide(events)
    other = as_layout(events, layout)
    keep, score = evdenoise.Denoiser(120, 90).decide(other)
    np.testing.assert_array_equal(keep, reference[0])
    np.testing.assert_array_equal(score, reference[1])


def test_streaming_equals_one_call_for_any_mode_batch_and_threads(generated):
    events = evdenoise.read(generated, geometry="120x90")
    reference_keep, reference_score = evdenoise.Denoiser(120, 90).decide(events)
    for mode, batch, threads in [("batch", 64, 1), ("batch", 1000, 2), ("sequential", 1, 1)]:
        d = evdenoise.Denoiser(120, 90, mode=mode, batch=batch, threads=threads)
        keeps, scores = [], []
        for part in np.array_split(events, 7):
            d.push(part)
            k, s = d.pull()
            keeps.append(k)
            scores.append(s)
        d.flush()
        k, s = d.pull()
        keeps.append(k)
        scores.append(s)
        np.testing.assert_array_equal(np.concatenate(keeps), reference_keep)
        np.testing.assert_array_equal(np.concatenate(scores), reference_score)
        counts = d.counts
        assert counts["in"] == len(events)
        assert counts["kept"] == int(reference_keep.sum())
        assert counts["kept"] + counts["removed"] == len(events)


def test_the_library_layout_is_used_in_place_and_others_are_gathered(generated):
    events = evdenoise.read(generated, geometry="120x90")
    assert evdenoise._evdenoise._in_place(events, 120, 90)
    assert evdenoise._evdenoise._in_place(events[["t", "x", "y", "p"]], 120, 90)  # a view of the same bytes
    assert not evdenoise._evdenoise._in_place(as_layout(events, TONIC), 120, 90)
    assert not evdenoise._evdenoise._in_place(events[::2], 120, 90)


def test_installed_package_imports_and_finds_the_shipped_model_under_its_prefix(tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", os.environ["EVD_BINARY_DIR"], "--prefix", str(prefix)], check=True, stdout=subprocess.DEVNULL)
    said = subprocess.run([sys.executable, "-c", "import evdenoise; print(evdenoise.__file__); print(evdenoise.shipped_model_path())"],
                          env={**os.environ, "PYTHONPATH": str(prefix / "lib/python3/dist-packages")}, cwd=tmp_path,
                          check=True, capture_output=True, text=True).stdout.split()
    assert said[0] == str(prefix / "lib/python3/dist-packages/evdenoise/__init__.py")
    assert said[1] == str(prefix / "share/evdenoise/models/default.safetensors")


def test_a_slice_of_an_array_is_decided_as_a_copy_of_it(generated):
    events = evdenoise.read(generated, geometry="120x90")
    strided = events[::2]  # not contiguous: gathered, not used in place
    a = evdenoise.Denoiser(120, 90).decide(strided)
    b = evdenoise.Denoiser(120, 90).decide(np.ascontiguousarray(strided))
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def events_of(rows, dtype=evdenoise.EVENT_DTYPE):
    out = np.zeros(len(rows), dtype=dtype)
    for i, (t, x, y, p) in enumerate(rows):
        out[i]["t"], out[i]["x"], out[i]["y"], out[i]["p"] = t, x, y, p
    return out


def test_bad_arrays_are_refused_with_a_clear_error():
    d = evdenoise.Denoiser(32, 24)
    with pytest.raises(ValueError, match=r"no field 'p' \(fields: t, x, y\)"):
        d.decide(np.zeros(3, dtype=[("t", "<i8"), ("x", "<u2"), ("y", "<u2")]))
    with pytest.raises(ValueError, match=r"event 1: x = 40, y = 3 is outside the 32x24 geometry"):
        d.decide(events_of([(0, 1, 1, 1), (10, 40, 3, 0)]))
    with pytest.raises(ValueError, match=r"event 2: t = 5 us is before the previous event's 20 us"):
        d.decide(events_of([(0, 1, 1, 1), (20, 2, 2, 0), (5, 3, 3, 1)]))
    with pytest.raises(ValueError, match="structured array"):
        d.decide(np.zeros((4, 4), dtype=np.int64).ravel())
    with pytest.raises(ValueError, match="integer fields"):
        d.decide(np.zeros(2, dtype=[("t", "<f8"), ("x", "<u2"), ("y", "<u2"), ("p", "u1")]))
    with pytest.raises(ValueError, match="one-dimensional"):
        d.decide(np.zeros((2, 2), dtype=evdenoise.EVENT_DTYPE))
    assert d.counts["in"] == 0  # nothing of a refused array was pushed


def test_time_order_carries_across_pushes():
    d = evdenoise.Denoiser(32, 24)
    d.push(events_of([(100, 1, 1, 1)]))
    with pytest.raises(ValueError, match=r"event 0: t = 50 us is before the previous event's 100 us"):
        d.push(events_of([(50, 1, 1, 1)]))
    d.flush()
    assert len(d.pull()[0]) == 1


def test_bad_settings_and_files_are_python_errors(tmp_path):
    with pytest.raises(ValueError, match="mode must be"):
        evdenoise.Denoiser(32, 24, mode="fast")
    with pytest.raises(ValueError, match="unknown filter"):
        evdenoise.Denoiser(32, 24, filter="nosuch")
    not_a_model = tmp_path / "x.safetensors"
    not_a_model.write_bytes(b"nonsense")
    with pytest.raises(evdenoise.ModelError, match=str(not_a_model)):
        evdenoise.Denoiser(32, 24, model=str(not_a_model))
    with pytest.raises(ValueError, match="unknown reader option 'speed'"):
        evdenoise.read(tmp_path / "x.txt", speed=2)


def test_a_file_bad_part_way_keeps_the_events_before_the_fault(generated, tmp_path):
    lines = open(generated).read().splitlines(keepends=True)
    body = [line for line in lines if not line.startswith("#")]
    bad = tmp_path / "bad.txt"
    bad.write_text("".join(lines[: len(lines) - len(body)] + body[:100] + ["this is not an event\n"] + body[100:200]))
    with pytest.raises(evdenoise.FormatError) as caught:
        evdenoise.read(bad, geometry="120x90")
    assert str(bad) in str(caught.value)
    assert caught.value.file == str(bad)
    assert len(caught.value.events) == 100


def test_empty_arrays_and_files_are_fine(tmp_path):
    empty = np.zeros(0, dtype=evdenoise.EVENT_DTYPE)
    evdenoise.write(tmp_path / "empty.txt", empty, geometry=(4, 4))
    assert len(evdenoise.read(tmp_path / "empty.txt", geometry="4x4")) == 0
    keep, score = evdenoise.Denoiser(4, 4).decide(empty)
    assert keep.shape == (0,) and score.shape == (0,)
