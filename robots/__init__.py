"""Robot descriptions shipped with fsjf (installed as the package ``fsjf.robots``).

- ``ssrms.toml``: the paper's Tables 1-2 as data (the source of truth);
- ``ssrms.urdf``: generated from it by ``fsjf urdf`` (checked by ``fsjf urdf --check``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def robot_file(filename: str) -> Path:
    """Path of a file shipped in this package (works for editable and regular installs)."""
    return Path(str(resources.files(__name__).joinpath(filename)))


def ssrms_table_path() -> Path:
    """``ssrms.toml``: the SSRMS DH and dynamic parameter table."""
    return robot_file("ssrms.toml")


def ssrms_urdf_path() -> Path:
    """``ssrms.urdf``: the generated SSRMS URDF."""
    return robot_file("ssrms.urdf")
