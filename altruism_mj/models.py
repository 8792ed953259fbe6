"""One resolver for the MJCF files in ``models/``.

In a wheel the folder is shipped as ``altruism_mj/models``; in a source checkout it is the
repository's ``models/``. Everything that loads a model goes through :func:`model_path`.
"""

from __future__ import annotations

from pathlib import Path

from altruism_mj.errors import ModelError

_PACKAGE_MODELS = Path(__file__).resolve().parent / "models"
_SOURCE_MODELS = Path(__file__).resolve().parent.parent / "models"


def models_root() -> Path:
    """The folder holding ``robots/`` and ``scenes/``."""
    for root in (_PACKAGE_MODELS, _SOURCE_MODELS):
        if (root / "scenes").is_dir():
            return root
    raise ModelError(f"models folder not found (looked in {_PACKAGE_MODELS} and {_SOURCE_MODELS})")


def model_path(kind: str, name: str) -> Path:
    """Path of ``models/<kind>/<name>.xml``; an existing ``.xml`` path is used as it is."""
    candidate = Path(name)
    if candidate.suffix == ".xml" and candidate.exists():
        return candidate.resolve()
    path = models_root() / kind / f"{name}.xml"
    if not path.is_file():
        available = sorted(p.stem for p in (models_root() / kind).glob("*.xml"))
        raise ModelError(f"unknown {kind[:-1]} model '{name}' (available: {', '.join(available)})")
    return path


def all_model_files() -> list[Path]:
    """Every shipped MJCF file, for tests that compile them all."""
    root = models_root()
    return sorted([*root.glob("robots/*.xml"), *root.glob("scenes/*.xml")])
