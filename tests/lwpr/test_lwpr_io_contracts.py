"""Loading LWPR model files: every damaged or foreign file gives a ValueError naming the file
and the field; a file that loads predicts finitely. Parameters of the wrong type are refused."""

import io
import json
import math
import os
import tempfile
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpteleop.lwpr import LWPR, load, save
from mpteleop.lwpr.io import _checksum

SETTINGS = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _trained(d=2, n_out=2, **kw):
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (300, d))
    Y = np.stack([np.sin(2 * X.sum(1)) * (o + 1) for o in range(n_out)], axis=1)
    return LWPR(init_D=10.0, **kw).partial_fit(X, Y if n_out > 1 else Y[:, 0])


MODEL = _trained()
PROBE = np.random.default_rng(2).uniform(-1.5, 1.5, (64, 2))


def _bytes(model) -> bytes:
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "m.npz")
        save(model, path)
        with open(path, "rb") as fh:
            return fh.read()


def _arrays(data: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _write(tmp_path, arrays, name="m.npz") -> str:
    path = tmp_path / name
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    return str(path)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    path = tmp_path_factory.mktemp("lwpr") / "good.npz"
    save(MODEL, path)
    return path.read_bytes()


def assert_loads_sound(path):
    """load() either raises ValueError naming the file, or gives a model that predicts
    finitely (conf may be inf where no field is trustworthy)."""
    try:
        m = load(path)
    except ValueError as exc:
        assert str(path) in str(exc)
        return None
    if m._is_fitted():
        y, conf = m.predict(PROBE[:, : m.n_features_in_], return_conf=True)
        assert np.all(np.isfinite(y))
        assert not np.any(np.isnan(conf)) and np.all(conf >= 0)
    return m


def test_round_trip_is_exact_and_has_a_checksum(tmp_path, saved):
    path = tmp_path / "m.npz"
    path.write_bytes(saved)
    arrays = _arrays(saved)
    assert str(arrays["checksum"]).startswith("sha256:")
    m = load(path)
    np.testing.assert_array_equal(m.predict(PROBE), MODEL.predict(PROBE))


# ------------------------------------------------------------------ byte-level damage
@given(cut=st.integers(0, 10**7))
@SETTINGS
def test_truncated_files(tmp_path, saved, cut):
    path = tmp_path / "cut.npz"
    path.write_bytes(saved[: cut % len(saved)])
    with pytest.raises(ValueError, match="cut.npz"):
        load(path)


@given(flips=st.lists(st.tuples(st.integers(0, 10**7), st.integers(1, 255)), min_size=1))
@SETTINGS
def test_flipped_bytes(tmp_path, saved, flips):
    data = bytearray(saved)
    for pos, mask in flips:
        data[pos % len(data)] ^= mask
    path = tmp_path / "flipped.npz"
    path.write_bytes(bytes(data))
    m = assert_loads_sound(path)
    if m is not None:  # only when the damage hit bytes outside every array (zip metadata)
        np.testing.assert_array_equal(m.predict(PROBE), MODEL.predict(PROBE))


@pytest.mark.parametrize(
    "content",
    [b"", b"hello", b"PK\x03\x04" + b"\0" * 40, b"\x93NUMPY garbage"],
    ids=["empty", "text", "zip-header", "npy-header"],
)
def test_foreign_bytes(tmp_path, content):
    path = tmp_path / "foreign.npz"
    path.write_bytes(content)
    with pytest.raises(ValueError, match="foreign.npz"):
        load(path)


def test_other_archives_and_formats(tmp_path):
    np.save(tmp_path / "one.npy", np.zeros(3))
    with pytest.raises(ValueError, match="one.npy.*npz"):
        load(tmp_path / "one.npy")
    with zipfile.ZipFile(tmp_path / "plain.zip", "w") as zf:
        zf.writestr("readme.txt", "hi")
    with pytest.raises(ValueError, match="plain.zip"):
        load(tmp_path / "plain.zip")
    obj = tmp_path / "obj.npz"
    np.savez(obj, format=np.array(["mpteleop.lwpr", None], dtype=object))
    with pytest.raises(ValueError, match="obj.npz"):
        load(obj)


def test_missing_file_and_folder_are_os_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        load(tmp_path / "nope.npz")
    with pytest.raises(OSError):
        load(tmp_path)


# ------------------------------------------------------------------ array-level damage
def _corruptions(arrays):
    """Named edits of the arrays of a good file (each returns the edited dict)."""
    sub_keys = sorted(k for k in arrays if k.startswith("sub"))
    float_keys = [k for k in sub_keys if arrays[k].dtype.kind == "f"] + ["stats"]
    return sub_keys, float_keys


GOOD = _arrays(_bytes(MODEL))


@st.composite
def corruption(draw):
    arrays = dict(GOOD)
    sub_keys, float_keys = _corruptions(arrays)
    key = draw(st.sampled_from(sorted(arrays)))
    kind = draw(
        st.sampled_from(
            [
                "drop",
                "nonfinite",
                "value",
                "dtype",
                "shape",
                "extra",
                "scalar-type",
                "nreg",
                "counter",
                "params",
            ]
        )
    )
    a = dict(arrays)
    if kind == "drop":
        del a[key]
    elif kind == "nonfinite":
        k = draw(st.sampled_from(float_keys))
        v = a[k].copy()
        v.flat[draw(st.integers(0, v.size - 1))] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        a[k] = v
    elif kind == "value":
        k = draw(st.sampled_from(float_keys))
        v = a[k].copy()
        v.flat[draw(st.integers(0, v.size - 1))] = draw(
            st.floats(-1e6, 1e6, allow_nan=False) | st.sampled_from([0.0, -1.0, 1e300, -1e300])
        )
        a[k] = v
    elif kind == "dtype":
        k = draw(st.sampled_from(sub_keys + ["stats", "version", "fitted", "n_features_in"]))
        a[k] = a[k].astype(draw(st.sampled_from([np.float32, np.int32, np.bool_, "U3"])))
    elif kind == "shape":
        k = draw(st.sampled_from(sub_keys + ["stats"]))
        v = a[k]
        op = draw(st.sampled_from(["more", "less", "flat", "scalar"]))
        if op == "more":
            a[k] = np.concatenate([v, v[:1]]) if v.ndim else np.array([v, v])
        elif op == "less":
            a[k] = v[:-1] if v.ndim and len(v) else v.reshape(1)
        elif op == "flat":
            a[k] = v.reshape(-1)
        else:
            a[k] = v.reshape(-1)[:1].reshape(())
    elif kind == "extra":
        a[draw(st.sampled_from(["sub9.mats", "junk", "param.init_D"]))] = np.zeros(2)
    elif kind == "scalar-type":
        k = draw(st.sampled_from(["n_features_in", "n_outputs", "version", "fitted"]))
        a[k] = np.array(draw(st.sampled_from([0, -1, 3, 99, "x"])))
    elif kind == "nreg":
        k = draw(st.sampled_from([k for k in sub_keys if k.endswith("nreg")]))
        v = a[k].copy()
        v[draw(st.integers(0, v.size - 1))] = draw(st.sampled_from([0, -1, 3, 2**40]))
        a[k] = v
    elif kind == "counter":
        k = draw(st.sampled_from([k for k in sub_keys if k.endswith("counters")]))
        a[k] = np.array(draw(st.sampled_from([[-1, 0], [0, -5]])), dtype=np.int64)
    else:
        p = json.loads(str(a["params"]))
        edit = draw(
            st.sampled_from(
                [
                    ("init_D", "25"),
                    ("w_gen", "0.1"),
                    ("kernel", 3),
                    ("nonsense", 1.0),
                    ("init_D", {"__array__": "nowhere"}),
                    ("init_D", [1.0, 2.0]),
                    ("diag_only", "yes"),
                    ("w_gen", 7.0),
                ]
            )
        )
        p[edit[0]] = edit[1]
        a["params"] = np.array(draw(st.sampled_from([json.dumps(p), "{not json", "[1, 2]"])))
    keep_checksum = draw(st.booleans())
    if not keep_checksum:
        a.pop("checksum", None)
    return kind, a, keep_checksum


@given(case=corruption())
@SETTINGS
def test_corrupted_arrays_never_escape_as_other_errors(tmp_path, case):
    _, arrays, keep_checksum = case
    path = _write(tmp_path, arrays, "damaged.npz")
    m = assert_loads_sound(path)
    changed = arrays.keys() != GOOD.keys() or any(
        arrays[k].dtype != GOOD[k].dtype
        or arrays[k].shape != GOOD[k].shape
        or not np.array_equal(arrays[k], GOOD[k], equal_nan=arrays[k].dtype.kind == "f")
        for k in arrays
    )
    if keep_checksum and "checksum" in arrays and changed:
        assert m is None  # any change of content is caught by the checksum


def _zero_sss2(pvec):
    """A projection variance of 0 in a projection prediction uses (it divides by it)."""
    from mpteleop.lwpr import _kernels as K

    out = pvec.copy()
    out[:, K.V_SSS2, 0] = 0.0
    return out


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda a: a.pop("sub1.mats"), "sub1.mats"),
        (lambda a: a.__setitem__("sub0.pvec", a["sub0.pvec"][:, :5]), "sub0.pvec"),
        (lambda a: a.__setitem__("sub0.scal", a["sub0.scal"] + np.inf), "sub0.scal"),
        (lambda a: a.__setitem__("sub0.nreg", a["sub0.nreg"] * 0), "sub0.nreg"),
        (lambda a: a.__setitem__("sub0.counters", np.array([-1, 0])), "sub0.counters"),
        (lambda a: a.__setitem__("stats", a["stats"][:-1]), "stats"),
        (lambda a: a.__setitem__("n_outputs", np.array(3)), "n_outputs"),
        (lambda a: a.__setitem__("n_features_in", np.array(2**40)), "n_features_in"),
        (lambda a: a.__setitem__("n_outputs", np.array(2**40)), "n_outputs"),
        (lambda a: a.__setitem__("sub0.mats", a["sub0.mats"].astype(np.float32)), "sub0.mats"),
        (lambda a: a.__setitem__("params", np.array("{")), "params"),
        (lambda a: a.__setitem__("version", np.array(2)), "version"),
        (lambda a: a.__setitem__("sub0.pvec", _zero_sss2(a["sub0.pvec"])), "sub0.pvec"),
    ],
)
def test_messages_name_the_file_and_the_field(tmp_path, edit, field):
    arrays = dict(GOOD)
    arrays.pop("checksum")
    edit(arrays)
    path = _write(tmp_path, arrays, "named.npz")
    with pytest.raises(ValueError, match=f"named.npz.*{field}"):
        load(path)


def _set(key, index, value):
    """An edit of the file's arrays: ``key[index] = value``."""

    def edit(a):
        v = a[key].copy()
        v[index] = value
        a[key] = v

    return edit


@pytest.mark.parametrize(
    "edit, field, what",
    [
        # λ = 0 in a projection in use: the next update divided by a variance of 0
        (_set("sub0.pvec", (0, 8, 0), 0.0), "sub0.pvec", "forgetting factors in use"),
        # one projection at d = 2 (fields start with two): the update read the error of
        # projection -1, an unused one, and divided by its weight sum of 0
        (_set("sub0.nreg", 0, 1), "sub0.nreg", "within 2..2"),
        (_set("sub1.pvec", (0, 1, 1), 0.0), "sub1.pvec", "projection variances in use"),
    ],
    ids=["lambda-0", "nreg-1", "sss2-0"],
)
def test_values_training_never_produces_are_refused(tmp_path, edit, field, what):
    arrays = dict(GOOD)
    arrays.pop("checksum")
    edit(arrays)
    with pytest.raises(ValueError, match=f"range.npz.*{field}.*{what}"):
        load(_write(tmp_path, arrays, "range.npz"))


@pytest.mark.parametrize(
    "edit, field",
    [
        (_set("stats", 0, 1e300), "stats"),
        (_set("stats", 4, 1e300), "stats"),
        (_set("sub0.xvec", (0, 1, 0), -1e60), "sub0.xvec"),
        (_set("sub0.scal", (0, 0), 1e60), "sub0.scal"),
        (_set("sub1.proj", (0, 1, 0, 1), 1.5), "sub1.proj"),
        (_set("sub1.proj", (0, 2, 0, 0), 1e200), "sub1.proj"),
        (_set("sub0.pvec", (0, 0, 0), -1e150), "sub0.pvec"),
        (_set("sub0.pvec", (0, 7, 0), 1e17), "sub0.pvec"),
    ],
    ids=["stats-mean", "stats-count", "mean", "beta0", "U", "P", "beta", "n_data"],
)
def test_values_beyond_the_bound_of_their_kind_are_refused(tmp_path, edit, field):
    arrays = dict(GOOD)
    arrays.pop("checksum")
    edit(arrays)
    with pytest.raises(ValueError, match=f"huge.npz.*{field}.*within"):
        load(_write(tmp_path, arrays, "huge.npz"))


def _state_is_finite(m):
    arrays = [getattr(s, n)[: s.nrf] for s in m._subs for n in ("mats", "proj", "pvec", "xvec")]
    arrays += [s.scal[: s.nrf] for s in m._subs] + [m._stats]
    return all(np.all(np.isfinite(a)) for a in arrays)


def test_random_single_value_changes_are_refused_or_harmless(tmp_path):
    """Any one float of a saved model (no checksum) set to a random value up to ±1e308.

    Before the magnitude bounds about 20 of 600 such files (values of ±1e300) loaded, and
    one partial_fit on good data left inf/NaN in the model.
    """
    rng = np.random.default_rng(25)
    base = dict(GOOD)
    base.pop("checksum")
    keys = sorted(k for k in base if base[k].dtype.kind == "f" and k != "param.init_D")
    n_loaded = 0
    for case in range(600):
        arrays = dict(base)
        key = keys[rng.integers(len(keys))]
        v = arrays[key].copy()
        i = int(rng.integers(v.size))
        size = 1e300 if case % 4 == 0 else 10 ** rng.uniform(0, 308)
        v.flat[i] = rng.choice([-1.0, 1.0]) * size
        arrays[key] = v
        path = _write(tmp_path, arrays, "one.npz")
        try:
            m = load(path)
        except ValueError as exc:
            assert "one.npz" in str(exc) and "field '" in str(exc), exc
            continue
        n_loaded += 1
        X = rng.uniform(-1, 1, (40, 2))
        m.partial_fit(X, np.stack([np.sin(2 * X.sum(1)), 2 * np.sin(2 * X.sum(1))], axis=1))
        y, conf = m.predict(PROBE, return_conf=True)
        where = f"{key}.flat[{i}] = {v.flat[i]:g}"
        assert _state_is_finite(m) and np.all(np.isfinite(y)), where
        assert not np.any(np.isnan(conf)), where
    assert n_loaded > 50  # values within their bounds (and the guarded ones) still load


@pytest.mark.parametrize(
    "scale_x, scale_y, kw",
    [(1.0, 1e49, {}), (1.0, 1e45, {"meta": True}), (1e45, 1e45, {"diag_only": False})],
    ids=["y-1e49", "y-1e45-meta", "x-y-1e45-full"],
)
def test_models_trained_at_the_training_limits_load(tmp_path, scale_x, scale_y, kw):
    """Training on values near ±1e50 stays within the bounds that load checks."""
    rng = np.random.default_rng(4)
    X = rng.uniform(-1, 1, (600, 3 if kw.get("diag_only") is False else 2)) * scale_x
    y = np.sin(3 * X.sum(1) / scale_x) * scale_y
    m = LWPR(init_D=10.0 / scale_x**2, **kw)
    for _ in range(3):
        m.partial_fit(X, y)
    path = tmp_path / "limit.npz"
    save(m, path)
    np.testing.assert_array_equal(load(path).predict(X[:20]), m.predict(X[:20]))


def test_checksum_catches_a_changed_value_that_is_otherwise_plausible(tmp_path):
    arrays = dict(GOOD)
    arrays["sub0.scal"] = arrays["sub0.scal"].copy()
    arrays["sub0.scal"][0, 0] += 0.5  # beta0 of one field: still finite and plausible
    with pytest.raises(ValueError, match="checksum"):
        load(_write(tmp_path, arrays))
    arrays.pop("checksum")  # without the checksum the file is structurally valid
    m = load(_write(tmp_path, arrays, "nock.npz"))
    assert np.all(np.isfinite(m.predict(PROBE)))


def test_checksum_covers_names_dtypes_and_shapes():
    a = {"x": np.zeros(4)}
    assert _checksum(a) != _checksum({"y": np.zeros(4)})
    assert _checksum(a) != _checksum({"x": np.zeros((2, 2))})
    assert _checksum(a) != _checksum({"x": np.zeros(4, dtype=np.float32)})


@given(
    d=st.integers(1, 3),
    n_out=st.integers(1, 2),
    kw=st.sampled_from(
        [{}, {"diag_only": False}, {"meta": True}, {"kernel": "bisquare"}, {"max_rfs": 2}]
    ),
)
@settings(
    max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
def test_every_trained_model_round_trips(tmp_path, d, n_out, kw):
    """The invariants checked at load hold for models that training produces."""
    m = _trained(d, n_out, **kw)
    path = tmp_path / "rt.npz"
    save(m, path)
    r = load(path)
    X = PROBE[:, :1].repeat(d, axis=1) if d > 2 else PROBE[:, :d]
    np.testing.assert_array_equal(r.predict(X), m.predict(X))


# ------------------------------------------------------------------ parameter types
@pytest.mark.parametrize(
    "params",
    [
        {"init_D": "25"},
        {"init_D": ["25", "25"]},
        {"init_D": 25 + 0j},
        {"init_alpha": "50"},
        {"norm_in": "1"},
        {"norm_out": np.array([1 + 1j])},
        {"w_gen": "0.1"},
        {"cutoff": None},
        {"max_rfs": "3"},
        {"kernel": 0},
        {"init_D": object()},
    ],
    ids=lambda p: f"{next(iter(p))}={type(next(iter(p.values()))).__name__}",
)
def test_parameters_of_the_wrong_type_are_refused(params):
    name = next(iter(params))
    with pytest.raises(ValueError, match=name):  # at construction, naming the parameter
        LWPR(**params)
    m = LWPR()
    with pytest.raises(ValueError, match=name):  # and when set, which then changes nothing
        m.set_params(**params)
    with pytest.raises(ValueError, match=name):
        setattr(m, name, next(iter(params.values())))
    assert m.get_params() == LWPR().get_params()


@pytest.mark.parametrize(
    "name, value, field",
    [
        ("init_D", "25", "params"),
        ("init_D", -5, "params"),
        ("kernel", "box", "params"),
        ("max_rfs", 0.5, "params"),
        ("max_rfs", 10**400, "params"),
        ("init_D", {"__array__": "param.init_D"}, "param.init_D"),
    ],
    ids=[
        "init_D-str",
        "init_D-negative",
        "kernel-box",
        "max_rfs-float",
        "max_rfs-huge",
        "init_D-array",
    ],
)
@pytest.mark.parametrize("fitted", [False, True], ids=["unfitted", "fitted"])
def test_bad_parameters_of_a_file_are_refused_naming_the_file_and_field(
    tmp_path, name, value, field, fitted
):
    model = MODEL if fitted else LWPR()
    arrays = _arrays(_bytes(model))
    arrays.pop("checksum")
    p = json.loads(str(arrays["params"]))
    p[name] = value
    arrays["params"] = np.array(json.dumps(p))
    if field == "param.init_D":
        arrays["param.init_D"] = np.array([10.0, -1.0])
    path = _write(tmp_path, arrays, "params.npz")
    with pytest.raises(ValueError, match=f"params.npz: field '{field}': {name}"):
        load(path)


def test_saved_parameters_are_json_numbers_and_checked(tmp_path):
    from fractions import Fraction

    m = LWPR(w_gen=Fraction(1, 10), max_rfs=np.int64(3), init_D=np.float32(20.0))
    m.save(tmp_path / "f.npz")
    assert load(tmp_path / "f.npz").get_params() == {
        **LWPR().get_params(),
        "w_gen": 0.1,
        "max_rfs": 3,
        "init_D": 20.0,
    }
    init_D = [20.0, 10.0]
    m = LWPR(init_D=init_D)
    init_D.append("x")  # changed in place after it was checked
    with pytest.raises(ValueError, match="cannot save.*bad.npz.*init_D"):
        m.save(tmp_path / "bad.npz")
    assert not (tmp_path / "bad.npz").exists()


@given(X=st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=1, max_size=6))
@settings(max_examples=50, deadline=None)
def test_fit_and_predict_refuse_non_finite_input_without_changing_the_model(X):
    m = MODEL.copy()
    X = np.array(X)
    row = np.resize(X, 2)
    before = m.predict(PROBE)
    finite = np.all(np.isfinite(row)) and np.all(np.abs(row) <= 1e50)
    if finite:
        m.partial_fit(row, [0.0, 0.0])
        assert np.all(np.isfinite(m.predict(PROBE)))
    else:
        with pytest.raises(ValueError):
            m.partial_fit(row, [0.0, 0.0])
        with pytest.raises(ValueError) if not np.all(np.isfinite(row)) else _nothing():
            m.predict(row)
        np.testing.assert_array_equal(m.predict(PROBE), before)


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_predict_inputs_of_the_wrong_kind():
    for bad in ("0.5", [[1 + 1j, 0.0]], [[None, 1.0]], np.zeros((2, 3)), np.zeros((2, 2, 2))):
        with pytest.raises(ValueError):
            MODEL.predict(bad)
    assert math.isfinite(float(MODEL.predict([0.1, 0.2])[0]))
