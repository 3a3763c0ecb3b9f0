"""Reading image files (occupancy and fitness images, the images of ROS maps): one place for the checks every
image gets (a regular file, at most MAX_IMAGE_PIXELS pixels, a format Pillow reads), each a one-line ImageError."""

from __future__ import annotations

import os
import stat
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

MAX_IMAGE_PIXELS = 50_000_000


class ImageError(Exception):
    """A problem with an image file, in one line (the caller names the scenario file, table and key)."""


def regular_file(file: Path, what: str, error: type[Exception]) -> None:
    """`error` (one line) unless `file` is a regular file that exists; `what` names it ("image", "map file")."""
    try:
        st = os.stat(file)
    except FileNotFoundError:
        raise error(f"{what} file not found: {file}" if what == "image" else f"{what} not found: {file}") from None
    except OSError as exc:
        raise error(f"cannot read {what} {file}: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{what} {file} is not a regular file")


def read_image(file: Path, convert: Callable[[Any], np.ndarray]) -> np.ndarray:
    """convert(the opened Pillow image) for a regular file of at most MAX_IMAGE_PIXELS pixels; convert may raise
    ImageError itself (a pixel format it does not take)."""
    from PIL import Image, UnidentifiedImageError

    regular_file(file, "image", ImageError)
    try:
        with warnings.catch_warnings():  # PIL's own decompression-bomb warning: the cap below says it in one line
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            img = Image.open(file)
        with img:
            if img.width * img.height > MAX_IMAGE_PIXELS:
                raise ImageError(f"image {file} has {img.width} x {img.height} pixels, more than the "
                                 f"{MAX_IMAGE_PIXELS:,} this tool reads")
            arr = convert(img)
    except ImageError:
        raise
    except Image.DecompressionBombError:
        raise ImageError(f"image {file} has more than the {MAX_IMAGE_PIXELS:,} pixels this tool reads") from None
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise ImageError(f"cannot read image {file}: {exc}") from None
    if arr.size == 0:
        raise ImageError(f"image {file} has no pixels")
    return arr
