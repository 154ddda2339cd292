"""map_server map files: round trips, closed forms, every bad input, a fuzz property."""

import io
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from mpteleop.world import MAX_CELLS, MapFileError, OccupancyGrid, grid_from_array
from mpteleop.world.maps import load_map, save_map

META = {
    "image": "m.pgm",
    "resolution": 0.05,
    "origin": [0.0, 0.0, 0.0],
    "negate": 0,
    "occupied_thresh": 0.65,
    "free_thresh": 0.196,
}


def pgm(pixels, maxval=255) -> bytes:
    """A binary PGM of the rows ``pixels`` (first row the image's top)."""
    a = np.asarray(pixels)
    head = f"P5\n{a.shape[1]} {a.shape[0]}\n{maxval}\n".encode()
    return head + a.astype(">u2" if maxval > 255 else np.uint8).tobytes()


def write_map(folder: Path, image: bytes, image_name="m.pgm", **meta) -> Path:
    (folder / image_name).write_bytes(image)
    doc = {**META, "image": image_name, **meta}
    path = folder / "m.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def png(array, mode=None) -> bytes:
    buf = io.BytesIO()
    im = Image.fromarray(np.asarray(array, dtype=np.uint8))
    (im if mode is None else im.convert(mode)).save(buf, format="PNG")
    return buf.getvalue()


# ------------------------------------------------------------------ round trips
@pytest.mark.parametrize("seed", range(4))
def test_array_save_load_round_trip_is_identical(tmp_path, seed):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(1, 40, size=2)
    values = rng.choice(np.int8([-1, 0, 100]), size=(h, w))
    origin = (float(rng.normal()), float(rng.normal()), float(rng.uniform(-3, 3)))
    res = float(rng.choice([0.05, 0.1, 0.025, 1e-3, 0.3]))
    grid = OccupancyGrid(values, res, origin)
    image = save_map(grid, tmp_path / "map.yaml")
    assert image == tmp_path / "map.pgm" and image.is_file()
    back = load_map(tmp_path / "map.yaml")
    np.testing.assert_array_equal(back.values, grid.values)
    assert back.resolution == grid.resolution and back.origin == grid.origin
    assert back.frame == "map"
    np.testing.assert_array_equal(back.distance, grid.distance)


def test_mask_round_trip_and_options(tmp_path):
    mask = np.zeros((6, 9), dtype=bool)
    mask[0, :] = mask[:, 8] = True
    grid = grid_from_array(mask, 0.1, (2.0, -1.0, 0.5), frame="world")
    save_map(grid, tmp_path / "a.yml")
    back = load_map(tmp_path / "a.yml", frame="world", unknown_is_occupied=False, stamp=3.0)
    np.testing.assert_array_equal(back.values, grid.values)
    assert (back.frame, back.unknown_is_occupied, back.stamp) == ("world", False, 3.0)


def test_save_keeps_blocked_cells_of_intermediate_values(tmp_path):
    values = np.int8([[0, 30, 64, 65, 99, -1]])
    grid = OccupancyGrid(values, 0.5)
    save_map(grid, tmp_path / "m.yaml")
    back = load_map(tmp_path / "m.yaml")
    np.testing.assert_array_equal(back.values, [[0, 0, 0, 100, 100, -1]])
    np.testing.assert_array_equal(back.blocked, grid.blocked)


def test_saved_files_are_what_map_saver_writes(tmp_path):
    grid = OccupancyGrid(np.int8([[100, 0, -1]]), 0.05, (1.0, 2.0, 0.0))
    save_map(grid, tmp_path / "m.yaml")
    doc = yaml.safe_load((tmp_path / "m.yaml").read_text())
    assert doc == {
        "image": "m.pgm",
        "mode": "trinary",
        "resolution": 0.05,
        "origin": [1.0, 2.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    im = Image.open(tmp_path / "m.pgm")
    assert (im.format, im.mode) == ("PPM", "L")
    np.testing.assert_array_equal(np.asarray(im), [[0, 254, 205]])


def test_save_refuses_a_name_that_is_not_yaml(tmp_path):
    grid = OccupancyGrid(np.zeros((2, 2), np.int8), 1.0)
    with pytest.raises(ValueError, match=r"\.yaml or \.yml"):
        save_map(grid, tmp_path / "m.pgm")
    with pytest.raises(ValueError, match="OccupancyGrid"):
        save_map(np.zeros((2, 2)), tmp_path / "m.yaml")
    with pytest.raises(OSError):
        save_map(grid, tmp_path / "no" / "m.yaml")


# ------------------------------------------------------------------ closed forms
def test_trinary_pgm_cells_and_row_order(tmp_path):
    # p = (255 - x)/255: occupied for x <= 89 (p > 0.65), free for x >= 206 (p < 0.196)
    top, bottom = [0, 254, 205], [89, 90, 206]
    grid = load_map(write_map(tmp_path, pgm([top, bottom])))
    assert grid.shape == (2, 3)
    np.testing.assert_array_equal(grid.values, [[100, -1, 0], [100, 0, -1]])  # row 0 = bottom


def test_thresholds_are_strict_inequalities(tmp_path):
    # x = 204 gives p = 51/255 = 0.2 exactly: neither above 0.2 nor below 0.2
    img = pgm([[204, 0, 255]])
    g = load_map(write_map(tmp_path, img, occupied_thresh=0.2, free_thresh=0.1))
    np.testing.assert_array_equal(g.values, [[-1, 100, 0]])
    g = load_map(write_map(tmp_path, img, occupied_thresh=0.9, free_thresh=0.2))
    np.testing.assert_array_equal(g.values, [[-1, 100, 0]])


def test_negate_swaps_black_and_white(tmp_path):
    path = write_map(tmp_path, pgm([[0, 255, 128]]), negate=1)
    np.testing.assert_array_equal(load_map(path).values, [[0, 100, -1]])
    path = write_map(tmp_path, pgm([[0, 255, 128]]), negate=True)
    np.testing.assert_array_equal(load_map(path).values, [[0, 100, -1]])


def test_scale_mode_interpolates_between_the_thresholds(tmp_path):
    # x = 153: p = 0.4, (0.4 - 0.25)/(0.65 - 0.25)·100 = 37.5, rounded to even: 38
    path = write_map(tmp_path, pgm([[153, 51, 230, 255]]), mode="scale", free_thresh=0.25)
    np.testing.assert_array_equal(load_map(path).values, [[38, 100, 0, 0]])


def test_scale_mode_unknown_where_not_opaque(tmp_path):
    la = np.zeros((1, 3, 2), np.uint8)
    la[0, :, 0] = 255
    la[0, :, 1] = [255, 254, 0]
    buf = io.BytesIO()
    Image.fromarray(la, mode="LA").save(buf, format="PNG")
    path = write_map(tmp_path, buf.getvalue(), "m.png", mode="scale")
    np.testing.assert_array_equal(load_map(path).values, [[0, -1, -1]])


def test_trinary_averages_alpha_with_the_colour(tmp_path):
    # (L, L, L, A): white transparent averages to 191.25, p = 0.25: unknown
    la = np.array([[[0, 0], [255, 0], [255, 255]]], np.uint8)
    buf = io.BytesIO()
    Image.fromarray(la, mode="LA").save(buf, format="PNG")
    path = write_map(tmp_path, buf.getvalue(), "m.png")
    np.testing.assert_array_equal(load_map(path).values, [[100, -1, 0]])


def test_raw_mode_is_the_value_itself(tmp_path):
    path = write_map(tmp_path, pgm([[0, 37, 100, 101, 255]]), mode="raw", negate=1)
    np.testing.assert_array_equal(load_map(path).values, [[0, 37, 100, -1, -1]])


def test_colour_png_channels_are_averaged(tmp_path):
    rgb = np.array([[[0, 0, 255], [255, 255, 0], [250, 250, 250]]], np.uint8)
    # means 85 (p 0.667: occupied), 170 (p 0.333: unknown), 250 (free)
    path = write_map(tmp_path, png(rgb), "m.png")
    np.testing.assert_array_equal(load_map(path).values, [[100, -1, 0]])


def test_palette_and_transparent_grey_pngs(tmp_path):
    grey = np.array([[0, 255, 128]], np.uint8)
    path = write_map(tmp_path, png(grey, mode="P"), "m.png")
    np.testing.assert_array_equal(load_map(path).values, [[100, 0, -1]])
    buf = io.BytesIO()
    Image.fromarray(grey).save(buf, format="PNG", transparency=255)  # white is transparent
    path = write_map(tmp_path, buf.getvalue(), "m.png")
    np.testing.assert_array_equal(load_map(path).values, [[100, -1, -1]])
    path = write_map(tmp_path, buf.getvalue(), "m.png", mode="scale")
    np.testing.assert_array_equal(load_map(path).values, [[100, -1, 67]])


def test_sixteen_bit_images(tmp_path):
    path = write_map(tmp_path, pgm([[0, 65535, 32768]], maxval=65535))
    np.testing.assert_array_equal(load_map(path).values, [[100, 0, -1]])
    buf = io.BytesIO()
    Image.fromarray(np.array([[0, 65535]], np.uint16)).save(buf, format="PNG")
    path = write_map(tmp_path, buf.getvalue(), "m.png")
    np.testing.assert_array_equal(load_map(path).values, [[100, 0]])


def test_ascii_pgm_and_absolute_image_path(tmp_path):
    image = tmp_path / "sub" / "a.pgm"
    image.parent.mkdir()
    image.write_bytes(b"P2\n2 1\n255\n0 255\n")
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump({**META, "image": str(image)}))
    np.testing.assert_array_equal(load_map(path).values, [[100, 0]])


def test_image_is_relative_to_the_yaml_folder(tmp_path, monkeypatch):
    folder = tmp_path / "maps"
    folder.mkdir()
    write_map(folder, pgm([[0]]))
    monkeypatch.chdir(tmp_path)
    assert load_map("maps/m.yaml").values[0, 0] == 100


# ------------------------------------------------------------------ bad input
def expect_error(path: Path, key: str | None, match: str = ""):
    with pytest.raises(MapFileError) as info:
        load_map(path)
    text = str(info.value)
    assert str(path) in text, text
    if key:
        assert f"'{key}'" in text, text
    assert match in text, text
    return text


@pytest.mark.parametrize(
    "key", ["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"]
)
def test_each_missing_key_is_named(tmp_path, key):
    path = write_map(tmp_path, pgm([[0]]))
    doc = yaml.safe_load(path.read_text())
    del doc[key]
    path.write_text(yaml.safe_dump(doc))
    expect_error(path, key, "missing")


BAD_VALUES = [
    ("image", 5),
    ("image", ""),
    ("image", None),
    ("image", ["m.pgm"]),
    ("resolution", "0.05"),
    ("resolution", True),
    ("resolution", None),
    ("resolution", [0.05]),
    ("resolution", 0),
    ("resolution", -0.05),
    ("resolution", float("inf")),
    ("resolution", float("nan")),
    ("origin", [0, 0]),
    ("origin", [0, 0, 0, 0]),
    ("origin", "0 0 0"),
    ("origin", [0, 0, "a"]),
    ("origin", [0, float("nan"), 0]),
    ("origin", {"x": 0}),
    ("negate", 2),
    ("negate", "no"),
    ("negate", 0.5),
    ("negate", None),
    ("occupied_thresh", 1.5),
    ("occupied_thresh", -0.1),
    ("occupied_thresh", "0.65"),
    ("occupied_thresh", float("nan")),
    ("free_thresh", -0.1),
    ("free_thresh", 1.01),
    ("free_thresh", 0.7),
    ("free_thresh", 0.65),
    ("mode", "Trinary"),
    ("mode", "binary"),
    ("mode", 3),
    ("mode", None),
]


@pytest.mark.parametrize(("key", "value"), BAD_VALUES, ids=lambda v: repr(v)[:20])
def test_each_ill_typed_or_out_of_range_key_is_named(tmp_path, key, value):
    (tmp_path / "m.pgm").write_bytes(pgm([[0]]))
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump({**META, key: value}))
    expect_error(path, key)


def test_file_level_errors_name_the_file(tmp_path):
    expect_error(tmp_path / "none.yaml", None, "cannot read")
    expect_error(tmp_path, None, "cannot read")  # a folder
    bad = tmp_path / "bad.yaml"
    for text, match in [
        ("image: [", "not valid YAML"),
        ("- 1\n- 2\n", "mapping"),
        ("", "mapping"),
        ("[" * 5000, "YAML"),
        ("x: " + "a" * (1 << 20), "larger than"),
    ]:
        bad.write_text(text)
        expect_error(bad, None, match)
    bad.write_bytes(b"\xff\xfe\x00bad")
    expect_error(bad, None, "YAML")
    with pytest.raises(ValueError, match="NUL"):
        load_map("a\x00.yaml")


@pytest.mark.parametrize(
    ("name", "data", "match"),
    [
        ("missing.pgm", None, "cannot read the image"),
        ("m.pgm", b"hello, not an image", "not a readable"),
        ("m.pgm", b"P5\n3 2\n255\n\x00\x00", "not a readable"),  # truncated
        ("m.pgm", b"P5\n3 2\n0\n", "not a readable"),  # maxval 0
        ("m.png", png(np.zeros((4, 4)))[:40], "not a readable"),
        ("m.pgm", b"P5\n10001 10000\n255\n", "100,000,000"),  # over MAX_CELLS
        ("m.pgm", b"P5\n40000 40000\n255\n", "100,000,000"),  # over Pillow's own limit
        ("m.pgm", b"P5\n0 0\n255\n", ""),
    ],
)
def test_bad_images_are_refused_naming_the_key(tmp_path, name, data, match):
    assert 10001 * 10000 > MAX_CELLS
    if data is not None:
        (tmp_path / name).write_bytes(data)
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump({**META, "image": name}))
    text = expect_error(path, "image", match)
    assert name in text


def test_other_image_formats_are_refused(tmp_path):
    buf = io.BytesIO()
    Image.fromarray(np.zeros((3, 3), np.uint8)).save(buf, format="BMP")
    expect_error(write_map(tmp_path, buf.getvalue(), "m.bmp"), "image", "PGM or PNG")
    (tmp_path / "dir.pgm").mkdir()
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump({**META, "image": "dir.pgm"}))
    expect_error(path, "image", "cannot read the image")


# ------------------------------------------------------------------ fuzz
ANY_VALUE = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 3),
    st.integers(),
    st.floats(),
    st.text(max_size=6),
    st.sampled_from(["m.pgm", "m.png", "trinary", "scale", "raw", "/", "..", "m.yaml"]),
    st.lists(st.one_of(st.floats(), st.integers(), st.text(max_size=2)), max_size=4),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)
KEYS = [*META, "mode", "other"]


def only_value_errors(folder: Path, yaml_bytes: bytes) -> None:
    path = folder / "m.yaml"
    path.write_bytes(yaml_bytes)
    try:
        grid = load_map(path)
    except ValueError:
        return
    assert isinstance(grid, OccupancyGrid)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    changes=st.dictionaries(st.sampled_from(KEYS), ANY_VALUE, max_size=4),
    dropped=st.sets(st.sampled_from(KEYS), max_size=2),
)
def test_random_yaml_dicts_raise_only_value_errors(changes, dropped):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "m.pgm").write_bytes(pgm([[0, 128, 255]]))
        (folder / "m.png").write_bytes(png([[0, 255]]))
        doc = {k: v for k, v in {**META, **changes}.items() if k not in dropped}
        only_value_errors(folder, yaml.safe_dump(doc).encode())


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=200))
def test_random_yaml_bytes_raise_only_value_errors(data):
    with tempfile.TemporaryDirectory() as tmp:
        only_value_errors(Path(tmp), data)


SOURCES = {
    "m.pgm": pgm(np.arange(48, dtype=np.uint8).reshape(6, 8) * 5),
    "m.png": png(np.arange(48, dtype=np.uint8).reshape(6, 8) * 5),
}


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    name=st.sampled_from(sorted(SOURCES)),
    mode=st.sampled_from(["trinary", "scale", "raw"]),
    edits=st.lists(st.tuples(st.integers(0, 1 << 16), st.integers(0, 255)), max_size=6),
    cut=st.one_of(st.none(), st.integers(0, 200)),
)
def test_byte_mutated_images_raise_only_value_errors(name, mode, edits, cut):
    data = bytearray(SOURCES[name])
    for index, byte in edits:
        data[index % len(data)] = byte
    if cut is not None:
        data = data[:cut]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / name).write_bytes(bytes(data))
        only_value_errors(folder, yaml.safe_dump({**META, "image": name, "mode": mode}).encode())
