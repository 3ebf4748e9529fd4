"""Safe reading of ``.npz`` files: data only, never pickles, every failure one clear line."""

from __future__ import annotations

import os
import zipfile

import numpy as np

from ..errors import InputError


def read_npz(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read every array of an ``.npz`` file, refusing pickled objects.

    Raises
    ------
    InputError
        If the file is missing, unreadable, truncated, not an ``.npz`` or holds object arrays.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(path, "file not found")
    if os.path.isdir(path):
        raise InputError(path, "is a directory, expected an .npz file")
    try:
        with np.load(path, allow_pickle=False) as data:
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise InputError(path, "holds a single array, expected an .npz archive of named arrays")
            out = {}
            for key in data.files:
                try:
                    out[key] = data[key]
                except ValueError as exc:
                    if "allow_pickle" in str(exc):
                        raise InputError(
                            path, f"{key} holds pickled Python objects, refused (data arrays only)"
                        ) from None
                    raise InputError(path, f"{key} cannot be read: {exc}") from None
                except (zipfile.BadZipFile, EOFError, OSError) as exc:
                    raise InputError(path, f"{key} is truncated or corrupt: {exc}") from None
            return out
    except InputError:
        raise
    except (zipfile.BadZipFile, EOFError) as exc:
        raise InputError(path, f"is not a valid .npz archive (truncated or corrupt): {exc}") from None
    except ValueError as exc:
        raise InputError(path, f"is not a valid .npz archive: {exc}") from None
    except OSError as exc:
        raise InputError(path, f"cannot be read: {exc.strerror or exc}") from None


def write_npz(fh, arrays: dict[str, np.ndarray], compresslevel: int | None = 1) -> None:
    """Write ``arrays`` as an ``.npz`` archive to the open binary file ``fh``.

    ``compresslevel`` None stores uncompressed; 1 (fast deflate) is the default because depth
    video compresses about as well at level 1 as at NumPy's level 6, in half the time.
    """
    mode = zipfile.ZIP_STORED if compresslevel is None else zipfile.ZIP_DEFLATED
    with zipfile.ZipFile(fh, "w", compression=mode, compresslevel=compresslevel, allowZip64=True) as zf:
        for key, value in arrays.items():
            with zf.open(f"{key}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


def describe(a: np.ndarray) -> str:
    """``shape (2, 3)`` style text for error messages."""
    return f"shape {tuple(a.shape)}"


def require_dtype(path, key: str, a: np.ndarray, kinds: str, expected: str) -> None:
    """Raise unless ``a.dtype.kind`` is one of ``kinds``."""
    if a.dtype.kind not in kinds:
        raise InputError(path, f"{key} has dtype {a.dtype}, expected {expected}")


def require_finite(path, key: str, a: np.ndarray) -> None:
    """Raise if ``a`` holds NaN or infinity."""
    if not np.all(np.isfinite(a)):
        raise InputError(path, f"{key} holds NaN or infinite values, expected finite numbers")
