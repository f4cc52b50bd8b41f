"""Where the Baxter model files and the Hydra configs live, in a checkout and in a wheel."""

from pathlib import Path

from admittance_bench.errors import ModelError

_HERE = Path(__file__).resolve().parent


def config_dir() -> Path:
    """``configs/``: beside the package in a checkout, inside it in an installed wheel."""
    for candidate in (_HERE.parent / "configs", _HERE / "configs"):
        if (candidate / "config.yaml").is_file():
            return candidate
    raise SystemExit("admittance-bench: error: configs/config.yaml not found beside the package")


def assets_dir() -> Path:
    """The ``baxter_assets`` folder: beside the package in a checkout, inside it when installed."""
    for candidate in (_HERE.parent / "baxter_assets", _HERE / "baxter_assets"):
        if (candidate / "baxter.xml").is_file():
            return candidate
    raise ModelError("baxter_assets not found: expected baxter.xml beside or inside the package")


def scene_path(name: str) -> Path:
    """Path of a scene file in ``baxter_assets`` (e.g. ``scene_contact.xml``)."""
    path = assets_dir() / name
    if not path.is_file():
        available = sorted(p.name for p in assets_dir().glob("scene*.xml"))
        raise ModelError(f"scene {name!r} not found in baxter_assets; available: {available}")
    return path
