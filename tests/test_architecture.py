"""The floors of docs/architecture.md hold: the import-linter contracts of pyproject.toml pass
on the sources, and fail, naming the contract, when a violating import is added."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"

# the lint-imports console script, run with this interpreter (the venv's, whichever runs pytest)
LINT = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"


def lint_imports(root: Path) -> subprocess.CompletedProcess:
    """Run the contracts of ``root/pyproject.toml`` on the package under ``root/src``."""
    env = {**os.environ, "PYTHONPATH": str(root / "src")}
    return subprocess.run([sys.executable, "-c", LINT, "pyproject.toml", "--no-logo", "--no-cache"],
                          cwd=root, env=env, capture_output=True, text=True, timeout=120)


def copy_of_the_project(tmp_path: Path) -> Path:
    """pyproject.toml and the sources, without caches, as a tree the contracts can run on."""
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    shutil.copytree(SRC, tmp_path / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    return tmp_path


def test_the_contracts_pass_on_the_sources():
    result = lint_imports(ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


def test_geometry_importing_the_cli_is_caught(tmp_path):
    root = copy_of_the_project(tmp_path)
    earth = root / "src" / "seacam" / "geometry" / "earth.py"
    earth.write_text(earth.read_text() + "\nimport seacam.cli  # a violation planted by the test\n")
    result = lint_imports(root)
    assert result.returncode == 1, result.stdout
    broken = result.stdout.split("Broken contracts")[1]
    for name in ("floors: cli > capabilities", "geometry imports no part", "library never imports seacam.cli"):
        assert name in broken, result.stdout
    assert "seacam.geometry.earth -> seacam.cli" in broken


def test_a_capability_reaching_into_another_is_caught(tmp_path):
    root = copy_of_the_project(tmp_path)
    area = root / "src" / "seacam" / "search" / "area.py"
    original = area.read_text()
    area.write_text(original + "\nimport seacam.attitude  # the public surface: allowed\n")
    result = lint_imports(root)
    assert result.returncode == 0, result.stdout
    area.write_text(original + "\nimport seacam.attitude.estimator.refine  # internals: planted\n")
    result = lint_imports(root)
    assert result.returncode == 1, result.stdout
    broken = result.stdout.split("Broken contracts")[1]
    assert "search uses attitude only through seacam.attitude" in broken
    assert "seacam.search.area -> seacam.attitude.estimator.refine" in broken


def test_a_new_sub_package_must_be_given_a_floor(tmp_path):
    root = copy_of_the_project(tmp_path)
    (root / "src" / "seacam" / "unplaced").mkdir()
    (root / "src" / "seacam" / "unplaced" / "__init__.py").write_text('"""A part with no floor."""\n')
    result = lint_imports(root)
    assert result.returncode == 1, result.stdout
    assert "seacam.unplaced" in result.stdout.split("Broken contracts")[1]


# Private *names* (``from seacam.terrain.x import _kernel``) are invisible to import-linter,
# which sees modules only; a part uses another part through its public names.
# Known crossings, being removed by issue 8 item 2 (one ray march for terrain and sim): the
# test fails when one of them is gone too, so delete it from here then.
KNOWN_PRIVATE_CROSSINGS: set[tuple[str, str, str]] = set()


def private_names_imported_across_parts(src: Path) -> set[tuple[str, str, str]]:
    """(importer, module, name) for every ``_name`` one part imports from another part."""
    found = set()
    for path in sorted((src / "seacam").rglob("*.py")):
        importer = ".".join(path.relative_to(src).with_suffix("").parts)
        part = importer.split(".")[1]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("seacam."):
                for alias in node.names:
                    private = alias.name.startswith("_") and not alias.name.startswith("__")
                    if private and node.module.split(".")[1] != part:
                        found.add((importer, node.module, alias.name))
    return found


def test_no_part_imports_another_parts_private_names():
    found = private_names_imported_across_parts(SRC)
    assert found - KNOWN_PRIVATE_CROSSINGS == set(), "private names imported across parts"
    assert KNOWN_PRIVATE_CROSSINGS - found == set(), "gone: delete from KNOWN_PRIVATE_CROSSINGS"


def test_a_private_name_crossing_is_caught(tmp_path):
    src = copy_of_the_project(tmp_path) / "src"
    area = src / "seacam" / "search" / "area.py"
    area.write_text(area.read_text() + "\nfrom seacam.geometry.camera import _planted  # noqa\n")
    found = private_names_imported_across_parts(src) - KNOWN_PRIVATE_CROSSINGS
    assert found == {("seacam.search.area", "seacam.geometry.camera", "_planted")}
