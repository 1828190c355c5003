"""Numba's cache of the kernels follows the sources of every kernel module (``_kernel_cache``): Numba alone drops a
kernel's cache only when its own file changes, and ``_form_kernels``' and ``_chord_kernels``' kernels inline helpers
of ``_kernels``.

- A digest that differs from the cache directory's stamp (or no stamp) removes the cache files of every kernel
  module, and only theirs, and stamps the new digest; a current stamp removes nothing.
- The digest changes when any kernel module's source does, and the kernel modules are every module of the package
  that compiles with Numba.
- Importing ``_kernels`` ran the check: the stamp in the kernels' cache directory is the current sources' digest.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from vsmlab.analysis.certified import _kernel_cache
from vsmlab.analysis.certified._kernel_cache import KERNEL_MODULES, STAMP_NAME, drop_stale, sources_digest

PACKAGE = Path(_kernel_cache.__file__).resolve().parent

#: Cache files as Numba names them (module, qualified name and line, Python tag; an index and an object file).
KERNEL_FILES = ("_kernels.box_bounds-1203.py311.nbi", "_kernels.box_bounds-1203.py311.1.nbc",
                "_form_kernels.form_box_bounds-1106.py311.nbi", "_form_kernels.form_box_bounds-1106.py311.2.nbc",
                "_chord_kernels.chord_face_search-348.py311.nbi")
#: Files of the same directory that are not the kernel modules' caches.
OTHER_FILES = ("_kernels.cpython-311.pyc", "_form_kernels.cpython-311.pyc", "other_kernels.f-1.py311.nbi",
               "x_kernels.f-1.py311.nbc", "_kernels_notes.txt")


@pytest.fixture
def cache_dir(tmp_path):
    for name in KERNEL_FILES + OTHER_FILES:
        (tmp_path / name).write_bytes(b"x")
    return tmp_path


def _names(d):
    return sorted(p.name for p in d.iterdir())


def test_a_changed_digest_drops_every_kernel_modules_cache(cache_dir):
    (cache_dir / STAMP_NAME).write_text("old\n")
    removed = drop_stale(cache_dir, "new")
    assert sorted(p.name for p in removed) == sorted(KERNEL_FILES)
    assert _names(cache_dir) == sorted(OTHER_FILES + (STAMP_NAME,))
    assert (cache_dir / STAMP_NAME).read_text().strip() == "new"


def test_no_stamp_counts_as_stale(cache_dir):
    removed = drop_stale(cache_dir, "d1")
    assert sorted(p.name for p in removed) == sorted(KERNEL_FILES)
    assert (cache_dir / STAMP_NAME).read_text().strip() == "d1"


def test_a_current_stamp_keeps_the_cache(cache_dir):
    (cache_dir / STAMP_NAME).write_text("same\n")
    assert drop_stale(cache_dir, "same") == []
    assert _names(cache_dir) == sorted(KERNEL_FILES + OTHER_FILES + (STAMP_NAME,))


def test_a_missing_directory_has_nothing_to_drop(tmp_path):
    assert drop_stale(tmp_path / "absent", "d") == []
    assert not (tmp_path / "absent").exists()


def test_the_digest_follows_every_kernel_modules_source(tmp_path):
    copies = []
    for m in KERNEL_MODULES:
        dst = tmp_path / f"{m}.py"
        dst.write_bytes((PACKAGE / f"{m}.py").read_bytes())
        copies.append(dst)
    base = sources_digest(copies)
    assert base == sources_digest([PACKAGE / f"{m}.py" for m in KERNEL_MODULES])
    for p in copies:
        original = p.read_bytes()
        p.write_bytes(original.replace(b"return a if (a > b or a != a) else b", b"return a")
                      if b"def mx(" in original else original + b"\n# edited\n")
        assert sources_digest(copies) != base, p.name
        p.write_bytes(original)
    assert sources_digest(copies) == base


def test_the_kernel_modules_are_every_module_that_compiles():
    compiled = sorted(p.stem for p in PACKAGE.glob("*.py")
                      if re.search(r"^from numba import|^import numba", p.read_text(), flags=re.M))
    assert compiled == sorted(KERNEL_MODULES)


def test_importing_the_kernels_stamped_their_cache_directory():
    from vsmlab.analysis.certified import _kernels

    cache = Path(_kernels.hermite_values._cache._cache_path)
    digest = sources_digest([PACKAGE / f"{m}.py" for m in KERNEL_MODULES])
    assert (cache / STAMP_NAME).read_text().strip() == digest
