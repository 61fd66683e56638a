"""Where runs write their evaluation logs and bags."""
import os
from pathlib import Path


def runs_directory() -> Path:
    """Return runs/ at the repository root (WHIP_ROOT, set by scripts/env.sh) or here."""
    return Path(os.environ.get('WHIP_ROOT', '.')) / 'runs'
