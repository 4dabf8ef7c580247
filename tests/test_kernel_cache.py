"""Where compiled kernels are cached and when they are reused (solvers/cache.py, issue 17 item 2,
issue 15 item 7): an install whose package directory is not writable caches in numba's user-wide
directory, a reinstall of the same sources (new file times) keeps the kernels, and an edit of a
file that kernels inline (not their own file) makes them stale wherever they are cached.

Each case runs in a fresh process on a copy of the package, with a small kernel
(``explog.log``, compiled in about a second) standing for all of them.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

import pilotwave
from pilotwave.solvers import cache

PROBE = """
import json
from pilotwave.numerics import explog
from pilotwave.solvers import cache
from pilotwave.model import FULL
from pilotwave.solvers.cache import stabilise_cache_identity
explog.log(2.0)
stabilise_cache_identity(FULL.rhs)
s = explog.log.stats
print(json.dumps({"hits": sum(s.cache_hits.values()), "misses": sum(s.cache_misses.values()),
                  "path": cache.cache_dir_of(explog.log), "rhs_id": FULL.rhs._uuid,
                  "file": explog.__file__}))
"""


def _install(tmp_path: Path) -> Path:
    site = tmp_path / "site"
    shutil.copytree(Path(pilotwave.__file__).parent, site / "pilotwave",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return site


def _probe(site: Path, tmp_path: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env.update(PYTHONPATH=str(site), XDG_CACHE_HOME=str(tmp_path / "user-cache"),
               HOME=str(tmp_path / "home"))
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True,
                         check=True, cwd=tmp_path)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _reinstall(site: Path) -> None:
    """What pip does to an installed package: the same contents, files written anew."""
    later = time.time() + 100
    for f in (site / "pilotwave").rglob("*.py"):
        f.write_bytes(f.read_bytes())
        os.utime(f, (later, later))


def _edit_inlined_file(site: Path) -> None:
    with open(site / "pilotwave" / "solvers" / "layout.py", "a") as f:
        f.write("\n# an edit of a file that every kernel inlines\n")


def test_in_tree_cache_survives_reinstall_and_goes_stale_on_an_inlined_edit(tmp_path):
    site = _install(tmp_path)
    first = _probe(site, tmp_path)
    assert first["misses"] == 1 and first["hits"] == 0
    assert Path(first["path"]) == Path(first["file"]).parent / "__pycache__"
    again = _probe(site, tmp_path)
    assert again["hits"] == 1 and again["misses"] == 0
    _reinstall(site)
    after = _probe(site, tmp_path)
    assert after["hits"] == 1 and after["misses"] == 0
    assert after["rhs_id"] == first["rhs_id"]   # kernels taking rhs keep their cache entry
    _edit_inlined_file(site)
    stale = _probe(site, tmp_path)
    assert stale["misses"] == 1 and stale["hits"] == 0


def test_unwritable_package_caches_user_wide(tmp_path):
    site = _install(tmp_path)
    # a package directory in which __pycache__ cannot be created (a plain file is in the way:
    # unlike permission bits, this holds for root too)
    for pkg in cache.PACKAGES:
        (site / "pilotwave" / pkg / "__pycache__").write_text("not a directory")
    first = _probe(site, tmp_path)
    assert first["misses"] == 1
    assert Path(first["path"]).is_relative_to(tmp_path / "user-cache" / "numba")
    again = _probe(site, tmp_path)
    assert again["hits"] == 1 and again["misses"] == 0
    _edit_inlined_file(site)
    stale = _probe(site, tmp_path)
    assert stale["misses"] == 1 and stale["hits"] == 0


@pytest.mark.parametrize("rows", [1, 15])
def test_small_batches_run_the_one_trajectory_kernel(rows):
    """Classifying a point compiles no parallel kernel: "auto" runs fewer than SMALL_BATCH rows
    through ``dopri5.integrate_kernel`` (the lanes give bitwise the same, tests/test_lanes.py)."""
    from pilotwave.model import get_model
    from pilotwave.model.multimode import multimode_model
    from pilotwave.solvers.batch import SMALL_BATCH, kernel_for

    full, multi = get_model("full"), multimode_model("sin")
    assert rows < SMALL_BATCH
    assert kernel_for("auto", full.rhs, rows, full.dim) == "rows"
    assert kernel_for("auto", full.rhs, SMALL_BATCH, full.dim) == "lanes"
    assert kernel_for("auto", multi.rhs, SMALL_BATCH, multi.dim) == "scalar"
    assert kernel_for("lanes", full.rhs, rows, full.dim) == "lanes"


# argv: cache dir, writer name, start time, "lock" (import pilotwave: its index lock) or not;
# also run by benchmarks/cache_race.py
RACER = """
import sys, time
if sys.argv[4] == "lock":
    import pilotwave.solvers      # installs the index lock (solvers/cache.py)
from numba.core.caching import IndexDataCacheFile
f = IndexDataCacheFile(sys.argv[1], "f", "stamp")
while time.time() < float(sys.argv[3]):
    pass
for i in range(150):
    f.save((sys.argv[2], i), (sys.argv[2], i))
"""


def _env_with_src() -> dict[str, str]:
    """This process's environment, with the pilotwave it imports first on the path."""
    src = str(Path(pilotwave.__file__).resolve().parents[1])
    return dict(os.environ, PYTHONPATH=os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]))


def test_two_processes_saving_overloads_at_once_keep_every_one_and_its_own_code(tmp_path):
    """numba's unlocked save lost ~130 of 300 entries to this race and mapped 2-6 keys to another
    key's data (three trials, benchmarks/RESULTS.md); under the lock every key keeps its own."""
    from numba.core.caching import IndexDataCacheFile

    start = time.time() + 3.0
    procs = [subprocess.Popen([sys.executable, "-c", RACER, str(tmp_path), who, str(start), "lock"],
                              env=_env_with_src()) for who in "ab"]
    assert [p.wait(timeout=120) for p in procs] == [0, 0]
    f = IndexDataCacheFile(str(tmp_path), "f", "stamp")
    keys = set(f._load_index())
    assert keys == {(w, i) for w in "ab" for i in range(150)}
    assert all(f.load(k) == k for k in keys)
