"""Make the synthetic-bag helpers (analysis_helpers.py) importable from this directory."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
