"""What the work-precision ladders share: launching a scene and reading a program's timers."""

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def launch(scene, root, extra_environment=None):
    """True if the run succeeded; a failed run (e.g. Newton giving up) is a row, not the end."""
    env = dict(os.environ, HEART_OUTPUT_ROOT=str(root), **(extra_environment or {}))
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "launcher.py"), "run", str(scene)],
                       env=env, capture_output=True, text=True)
    if r.returncode != 0:
        reason = [line.strip() for line in r.stderr.splitlines() if "error" in line]
        print(f"{Path(scene).stem} failed: " + " ".join(reason[:2]), flush=True)
    return r.returncode == 0


def scene_with(config, values):
    """The text of a scene file with `set KEY = ...` replaced by values[KEY] wherever KEY is set."""
    text = Path(config).read_text()
    for key, value in values.items():
        text = re.sub(rf"set {re.escape(key)}\s*=.*", f"set {key} = {value}", text)
    return text


def timer(log, section):
    """Largest-rank seconds of a section of the timer table at the end of a program's log (0 if absent)."""
    for line in Path(log).read_text().splitlines():
        m = re.match(rf"{re.escape(section)}\s+\d+\s+\S+\s+\S+\s+(\S+)", line)
        if m:
            return float(m.group(1))
    return 0.0
