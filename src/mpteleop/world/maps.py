"""Map files in the ROS ``map_server`` format: a YAML file naming a PGM or PNG image.

The YAML keys are ``image`` (a path, relative to the YAML file's folder unless absolute),
``resolution`` (m per pixel), ``origin`` (``[x, y, yaw]`` of the lower-left pixel's outer
corner, m and rad), ``negate`` (0 or 1), ``occupied_thresh`` and ``free_thresh`` (in
[0, 1], free below occupied) and the optional ``mode`` (``trinary``, the default,
``scale`` or ``raw``); other keys are ignored.

A pixel's colour ``x`` (the mean of its channels, full scale ``M`` = 255, or 65535 for
16-bit images) gives the occupancy probability ``p = (M − x)/M``, or ``p = x/M`` with
``negate``. ``trinary``: ``p > occupied_thresh`` is occupied (100), ``p < free_thresh``
free (0), anything else unknown (−1); the alpha channel, if any, is averaged in with the
colour. ``scale``: a pixel that is not fully opaque is unknown, otherwise as trinary but
with ``round(100·(p − free)/(occupied − free))`` between the thresholds. ``raw``: the
value ``round(255·x/M)`` itself (``negate`` and alpha ignored), unknown above 100.

The image's first row is the top of the map (highest y): it becomes the grid's last row.
"""

from __future__ import annotations

import io
import os
import warnings
from pathlib import Path

import numpy as np
import yaml
from PIL import Image

from mpteleop.atomic import atomic_write
from mpteleop.validators import path_text, real_scalar
from mpteleop.world.grid import MAX_CELLS, UNKNOWN, OccupancyGrid

__all__ = ["MODES", "MapFileError", "load_map", "save_map"]

#: The ``mode`` values of ``map_server``.
MODES = ("trinary", "scale", "raw")
#: Largest YAML file read, bytes (a map's YAML is a few hundred bytes).
MAX_YAML_BYTES = 1 << 20
#: Image formats read (Pillow names; ``PPM`` covers PGM, PPM and PBM).
IMAGE_FORMATS = ("PPM", "PNG")
#: Pixel values :func:`save_map` writes (those of ``map_saver``) and its thresholds.
SAVE_FREE, SAVE_OCCUPIED, SAVE_UNKNOWN = 254, 0, 205
SAVE_OCCUPIED_THRESH, SAVE_FREE_THRESH = 0.65, 0.196


class MapFileError(ValueError):
    """A map file that cannot be read; the message names the file and the key."""


def _error(path, key: str | None, problem: str) -> MapFileError:
    where = f"{os.fspath(path)}: key {key!r}" if key else os.fspath(path)
    return MapFileError(f"{where}: {problem}")


# ------------------------------------------------------------------ the YAML file
def _read_yaml(path: Path) -> dict:
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_YAML_BYTES + 1)
    except OSError as exc:
        raise _error(path, None, f"cannot read the map file ({exc.strerror or exc})") from None
    if len(raw) > MAX_YAML_BYTES:
        raise _error(path, None, f"larger than {MAX_YAML_BYTES} bytes: not a map YAML file")
    try:
        doc = yaml.safe_load(raw)
    except (yaml.YAMLError, RecursionError) as exc:
        reason = "nested too deeply" if isinstance(exc, RecursionError) else str(exc)
        raise _error(path, None, f"not valid YAML ({reason})") from None
    if not isinstance(doc, dict):
        raise _error(path, None, f"must be a YAML mapping of keys, got {type(doc).__name__}")
    return doc


def _number(path: Path, doc: dict, key: str) -> float:
    if key not in doc:
        raise _error(path, key, "missing")
    try:
        return real_scalar(key, doc[key])
    except ValueError as exc:
        raise _error(path, key, str(exc)) from None


def _parse(path: Path, doc: dict) -> dict:
    """The checked map parameters of the YAML mapping ``doc`` read from ``path``."""
    image = doc.get("image")
    if "image" not in doc:
        raise _error(path, "image", "missing")
    if not isinstance(image, str) or not image or "\x00" in image:
        raise _error(path, "image", f"must be a non-empty file name, got {image!r:.80}")
    resolution = _number(path, doc, "resolution")
    if not resolution > 0:
        raise _error(path, "resolution", f"must be > 0 m per pixel, got {resolution!r}")
    origin = doc.get("origin")
    if "origin" not in doc:
        raise _error(path, "origin", "missing")
    if not isinstance(origin, list | tuple) or len(origin) != 3:
        raise _error(path, "origin", f"must be [x, y, yaw] (3 numbers), got {origin!r:.80}")
    try:
        xyz = tuple(real_scalar("origin", v) for v in origin)
    except ValueError as exc:
        raise _error(path, "origin", str(exc)) from None
    if "negate" not in doc:
        raise _error(path, "negate", "missing")
    negate = doc["negate"]
    if isinstance(negate, bool):
        negate = int(negate)
    if not isinstance(negate, int) or negate not in (0, 1):
        raise _error(path, "negate", f"must be 0 or 1, got {negate!r:.80}")
    thresholds = {}
    for key in ("occupied_thresh", "free_thresh"):
        value = _number(path, doc, key)
        if not 0.0 <= value <= 1.0:
            raise _error(path, key, f"must lie in [0, 1], got {value!r}")
        thresholds[key] = value
    if not thresholds["free_thresh"] < thresholds["occupied_thresh"]:
        raise _error(
            path,
            "free_thresh",
            f"must be below occupied_thresh ({thresholds['occupied_thresh']!r}), "
            f"got {thresholds['free_thresh']!r}",
        )
    mode = doc.get("mode", "trinary")
    if not isinstance(mode, str) or mode not in MODES:
        raise _error(path, "mode", f"must be one of {', '.join(MODES)}, got {mode!r:.80}")
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    return {
        "image": image_path,
        "resolution": resolution,
        "origin": xyz,
        "negate": bool(negate),
        "mode": mode,
        **thresholds,
    }


# ------------------------------------------------------------------ the image
def _read_image(path: Path, image: Path) -> tuple[np.ndarray, int, int, np.ndarray | None]:
    """Colour sums (H, W), channels summed, full scale and alpha (H, W) of an image file.

    The size is checked against ``MAX_CELLS`` from the header, before any pixel is decoded.
    """
    try:
        fh = image.open("rb")
    except OSError as exc:
        raise _error(
            path, "image", f"cannot read the image {os.fspath(image)} ({exc.strerror or exc})"
        ) from None
    with fh, warnings.catch_warnings():
        # the size is checked below against MAX_CELLS, above Pillow's warning limit
        warnings.simplefilter("ignore", Image.DecompressionBombWarning)
        try:
            im = Image.open(fh, formats=IMAGE_FORMATS)
            width, height = im.size
            if width < 1 or height < 1 or width * height > MAX_CELLS:
                raise _error(
                    path,
                    "image",
                    f"the image {os.fspath(image)} is {width} x {height} pixels; a map has "
                    f"1 to {MAX_CELLS:,} cells",
                )
            im.load()
            return _pixels(im)
        except MapFileError:
            raise
        except Image.DecompressionBombError as exc:
            raise _error(
                path,
                "image",
                f"the image {os.fspath(image)} is larger than {MAX_CELLS:,} cells ({exc})",
            ) from None
        except Exception as exc:  # noqa: BLE001 - any failure to decode untrusted bytes
            raise _error(
                path,
                "image",
                f"not a readable PGM or PNG image: {os.fspath(image)} "
                f"({type(exc).__name__}: {exc})",
            ) from None


def _pixels(im: Image.Image) -> tuple[np.ndarray, int, int, np.ndarray | None]:
    """(colour channel sum (H, W), channels summed, full scale, alpha (H, W) or None).

    Arrays stay small integers (uint8 or uint16, int32 for 16-bit grey): a map of
    ``MAX_CELLS`` pixels takes 1 to 4 bytes a pixel here.
    """
    if im.mode in ("I", "I;16", "I;16B", "I;16L"):  # 16-bit grey (PNG or PGM, maxval > 255)
        grey = np.asarray(im)
        if grey.min() < 0 or grey.max() > 65535:
            raise ValueError(f"16-bit pixel values outside [0, 65535] in mode {im.mode}")
        return grey, 1, 65535, None
    has_alpha = "A" in im.mode or "transparency" in im.info
    if im.mode in ("1", "L") and not has_alpha:
        return np.asarray(im.convert("L")), 1, 255, None
    if im.mode == "LA":
        la = np.asarray(im)
        return 3 * la[..., 0].astype(np.uint16), 3, 255, la[..., 1]
    rgb = np.asarray(im.convert("RGBA" if has_alpha else "RGB"))
    alpha = rgb[..., 3] if has_alpha else None
    return rgb[..., :3].sum(axis=-1, dtype=np.uint16), 3, 255, alpha


def _cell_values(
    total: np.ndarray, channels: int, full: int, alpha: np.ndarray | None, p: dict
) -> np.ndarray:
    """Occupancy (H, W) int8 of the image rows as read (first row the map's top)."""
    mode = p["mode"]
    if mode == "trinary" and alpha is not None:
        total, channels = total.astype(np.uint16) + alpha, channels + 1
    # one value per possible channel sum: a table, exact and small (≤ 4·65535 + 1 entries)
    sums = np.arange(channels * full + 1, dtype=np.float64)
    x = sums / channels
    if mode == "raw":
        level = np.floor(x / full * 255.0 + 0.5)
        table = np.where(level <= 100, level, UNKNOWN)
    else:
        occ = x / full if p["negate"] else (full - x) / full
        occupied, free = p["occupied_thresh"], p["free_thresh"]
        if mode == "trinary":
            middle = np.full_like(occ, UNKNOWN)
        else:
            middle = np.rint((occ - free) / (occupied - free) * 100.0)
        table = np.where(occupied < occ, 100, np.where(occ < free, 0, middle))
    values = table.astype(np.int8)[total]
    if mode == "scale" and alpha is not None:
        values[alpha < full] = UNKNOWN
    return values


# ------------------------------------------------------------------ public
def load_map(yaml_path: str | os.PathLike, **options) -> OccupancyGrid:
    """The :class:`OccupancyGrid` of a ``map_server`` map (YAML file and its image).

    Parameters
    ----------
    yaml_path : path
        The YAML file; the image path in it is relative to its folder unless absolute.
    **options
        Other fields of :class:`OccupancyGrid` (``frame``, default ``"map"``,
        ``occupied_threshold``, ``unknown_is_occupied``, ``stamp``); the file has none.

    Raises
    ------
    MapFileError
        (a ``ValueError``) naming the file and the key for a missing or unreadable file,
        a missing or ill-typed key, thresholds outside [0, 1] or ``free_thresh`` not below
        ``occupied_thresh``, a non-positive resolution, an unknown mode, an image that is
        missing, unreadable, not PGM or PNG, or of more than ``MAX_CELLS`` pixels.
    """
    path = Path(path_text("yaml_path", yaml_path))
    params = _parse(path, _read_yaml(path))
    total, channels, full, alpha = _read_image(path, params["image"])
    values = np.flipud(_cell_values(total, channels, full, alpha, params))
    return OccupancyGrid(values, params["resolution"], params["origin"], **options)


def save_map(grid: OccupancyGrid, yaml_path: str | os.PathLike) -> Path:
    """Write ``grid`` as a ``map_server`` trinary map: ``yaml_path`` and a PGM beside it.

    The image is ``yaml_path`` with the suffix ``.pgm``; pixels are 254 (free), 0
    (occupied: values at or above ``grid.occupied_threshold``) and 205 (unknown), with
    ``occupied_thresh`` 0.65 and ``free_thresh`` 0.196, as ``map_saver`` writes them. A
    grid of values −1, 0 and 100 reads back identical; other values are written as free
    or occupied by the grid's threshold, so which cells are blocked is kept. The frame,
    threshold and stamp are not stored (pass them to :func:`load_map`).

    Returns the image's path. Raises ``ValueError`` unless ``yaml_path`` ends in
    ``.yaml`` or ``.yml``, ``OSError`` if a file cannot be written (both are written
    atomically, the image first).
    """
    if not isinstance(grid, OccupancyGrid):
        raise ValueError(f"grid must be an OccupancyGrid, got {type(grid).__name__}")
    path = Path(path_text("yaml_path", yaml_path))
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise ValueError(f"{os.fspath(path)}: a map file name must end in .yaml or .yml")
    image = path.with_suffix(".pgm")
    pixels = np.full(grid.shape, SAVE_FREE, dtype=np.uint8)
    pixels[grid.values >= grid.occupied_threshold] = SAVE_OCCUPIED
    pixels[grid.values == UNKNOWN] = SAVE_UNKNOWN
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(np.flipud(pixels))).save(buf, format="PPM")
    meta = {
        "image": image.name,
        "mode": "trinary",
        "resolution": grid.resolution,
        "origin": [float(v) for v in grid.origin],
        "negate": 0,
        "occupied_thresh": SAVE_OCCUPIED_THRESH,
        "free_thresh": SAVE_FREE_THRESH,
    }
    with atomic_write(image, "wb") as fh:
        fh.write(buf.getvalue())
    with atomic_write(path) as fh:
        yaml.safe_dump(meta, fh, sort_keys=False, default_flow_style=None)
    return image
