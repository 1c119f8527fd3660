"""Locate a package's installed data files (``share/<pkg>/…``) the way ``ros2 run`` would.

On a colcon install the ament index (``AMENT_PREFIX_PATH``) knows the share directory; in the
editable development install of this workspace the files sit beside the sources, which is the
fallback.
"""

from __future__ import annotations

from pathlib import Path


def package_file(package: str, relative: str, source_root: Path) -> Path:
    """Path of ``share/<package>/<relative>``, else ``<source_root>/<relative>``.

    ``source_root`` is the package's source directory (the one holding ``package.xml``).
    """
    try:
        from ament_index_python.packages import get_package_share_directory

        installed = Path(get_package_share_directory(package)) / relative
        if installed.exists():
            return installed
    except (ImportError, LookupError, OSError, ValueError):
        pass
    return source_root / relative
