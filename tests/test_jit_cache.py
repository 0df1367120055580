"""numba's cache of the package's compiled functions (turnout.jit_cache): a damaged entry is
compiled again, not run or a crash, and a full disk while saving one is a warning (issue 14,
items 9 and 8). Checked in a child process, on a probe module guarded as the package is."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

NUMBA_PROBE = """
import importlib, sys, warnings
from pathlib import Path
import turnout, turnout.jit_cache as jit
here = Path(sys.argv[1]).resolve()
jit.GUARDED.append(here)
sys.path.insert(0, str(here))
import numba, probe
from numba.core import caching
print(probe.f(3.0))  # compiled, then saved
folder = here / "__pycache__"
entries = {p.suffix: p for p in folder.iterdir()}
whole = {s: p.read_bytes() for s, p in entries.items()}
flip = lambda d: d[:100] + bytes([d[100] ^ 0x10]) + d[101:]  # in the machine code: 6.5, not 7
damages = [("flip", ".nbc", flip), ("truncated", ".nbc", lambda d: d[: len(d) // 2]),
           ("zero", ".nbi", lambda d: b""), ("garbage", ".nbi", lambda d: b"x" * len(d))]
for name, suffix, damage in damages:
    for s, p in entries.items():
        p.write_bytes(whole[s])
    entries[suffix].write_bytes(damage(whole[suffix]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        value = importlib.reload(probe).f(3.0)
    print(name, value, [str(w.message) for w in caught if "numba's cache" in str(w.message)])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        value = importlib.reload(probe).f(3.0)  # replaced: loaded, silently
    print(name, "again", value, len([w for w in caught if "numba's cache" in str(w.message)]))
def full(self, name, data):
    raise OSError(28, "No space left on device")
caching.IndexDataCacheFile._save_data = full
for p in entries.values():
    p.unlink()
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    value = importlib.reload(probe).f(3.0)
print("full", value, [str(w.message) for w in caught if "numba's cache" in str(w.message)])
"""


def test_a_damaged_numba_cache_entry_is_compiled_again_not_run(tmp_path: Path) -> None:
    """numba trusts its cache files: a flipped byte in the machine code ran (2·3 + 1 gave 6.5),
    a truncated or empty file was an UnpicklingError or EOFError on every call, a full disk
    while saving failed the computation. Through turnout.jit_cache each is one warning, the
    function compiled again and its entry replaced."""
    (tmp_path / "probe.py").write_text(
        "import numba\n\n@numba.njit(cache=True)\ndef f(x):\n    return x * 2.0 + 1.0\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(NUMBA_PROBE), str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == "7.0"
    for name in ("flip", "truncated", "zero", "garbage"):
        damaged = next(line for line in lines if line.startswith(f"{name} 7.0 ["))
        assert damaged.count("removed, compiled again") == 1, damaged
        assert f"{name} again 7.0 0" in lines
    assert "flip 7.0" in lines[1] and "checksum mismatch" in lines[1]
    full = lines[-1]
    assert full.startswith("full 7.0 [") and "No space left on device" in full, full
