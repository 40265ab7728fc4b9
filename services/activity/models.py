"""Model files: a trained recogniser as one ``.npz`` of named arrays (no pickle).

``make models`` trains the default model, ``deploy/models/activity.npz``, from the
activity data set (``hri activity train``), deterministically: the same data give the
same file.  :func:`load` refuses, with the reason, a file that is missing, not a model,
of another format, or trained on other features.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from common.errors import ConfigError
from services.activity.core import ActivityRecognizer

ROOT = Path(__file__).resolve().parents[2]
#: The model the service loads unless told otherwise.
DEFAULT_MODEL = ROOT / "deploy" / "models" / "activity.npz"


def save(path: Path, recognizer: ActivityRecognizer, about: dict[str, Any]) -> None:
    """Write the recogniser and a description of how it was made (JSON-able)."""
    arrays = recognizer.to_arrays()
    arrays["about"] = np.array(json.dumps(about, sort_keys=True))
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(".part.npz")
    # Fixed member times: the same recogniser gives the same bytes.
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(2027, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            with archive.open(info, "w") as member:
                np.lib.format.write_array(member, np.asarray(array), allow_pickle=False)
    partial.replace(path)


def load(path: Path) -> tuple[ActivityRecognizer, dict[str, Any]]:
    """The recogniser of a model file and its description.

    Raises
    ------
    ConfigError
        The file is missing, unreadable, not an activity model or incompatible.
    """
    if not path.exists():
        raise ConfigError(f"activity model {path} not found: build it with 'make models'")
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        raise ConfigError(f"{path}: not an activity model file ({error})") from None
    try:
        recognizer = ActivityRecognizer.from_arrays(arrays)
        about = json.loads(str(arrays["about"])) if "about" in arrays else {}
    except ValueError as error:
        raise ConfigError(f"{path}: {error}") from None
    return recognizer, about
