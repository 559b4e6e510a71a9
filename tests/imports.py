"""What a source file imports, read with ast (shared by the layering and package.xml tests)."""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
STDLIB = frozenset(sys.stdlib_module_names)


@dataclass(frozen=True)
class Import:
    """One imported name: ``module`` (absolute, dotted) and ``name`` (None for ``import m``)."""

    file: Path
    line: int
    module: str
    name: str | None = None
    level: int = 0  # > 0: a relative import

    @property
    def top(self) -> str:
        return self.module.split(".")[0]

    def __str__(self) -> str:
        what = self.module + (f".{self.name}" if self.name else "")
        where = self.file.relative_to(ROOT) if self.file.is_relative_to(ROOT) else self.file
        return f"{where}:{self.line}: {what}"


def imports_of_source(text: str, file: Path, package: str | None = None) -> list[Import]:
    """Every import statement of ``text``, at any depth (lazy imports in functions count);
    relative imports resolved against ``package`` (the file's dotted package)."""
    out = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            out += [Import(file, node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:
                base = (package or "").split(".")
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                module = ".".join([*base, module] if module else base)
            out += [Import(file, node.lineno, module, a.name, node.level) for a in node.names]
    return out


def package_modules(pkg_dir: Path) -> list[Path]:
    """The Python files of an ament_python package (its module folder, launch files), not
    setup.py."""
    return sorted(p for p in pkg_dir.rglob("*.py") if p.name != "setup.py"
                  and "__pycache__" not in p.parts)


def imports_of_package(pkg_dir: Path) -> list[Import]:
    """Every import in the package's files (relative ones resolved)."""
    out = []
    for f in package_modules(pkg_dir):
        rel = f.relative_to(pkg_dir).with_suffix("")
        dotted = ".".join(rel.parts[:-1]) if rel.parts[0] == pkg_dir.name else None
        out += imports_of_source(f.read_text(), f, dotted)
    return out


def workspace_packages() -> dict[str, Path]:
    """Package name to its folder under src/."""
    return {p.parent.name: p.parent for p in sorted(SRC.glob("*/package.xml"))}
