"""The package's layers: every import — at module level or inside a function — goes down the
declared order or stays in its own layer, never up.  Read from the source with ``ast``, so an
import hidden in a function body counts as much as one at the top."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "python" / "protoimpact"

#: the layers, lowest first; a module may import its own layer and the layers below it.
#: The issue's pipeline order, where the code needs it refined: the engine sits below the bodies
#: (a body is relaxed with the engine, which knows nothing of planets), and the snapshot format
#: below the run (the run writes snapshots).
LAYERS = (
    ("generic helpers", {"__init__", "_core", "files", "stopping", "state_file"}),
    ("units/polytrope", {"units", "polytrope", "paper"}),
    ("engine", {"engine"}),
    ("bodies/encounter/config", {"bodies", "encounter", "config", "scaling_laws"}),
    ("snapshot", {"snapshot"}),
    ("run", {"run"}),
    ("analysis", {"analysis", "crosssection"}),
    ("pipeline", {"pipeline"}),
    ("sweep", {"sweep"}),
    ("report", {"report", "plots", "reproduction", "maps"}),
    ("cli", {"cli", "bench", "collision_bench"}),
)
#: the analysis reads only the file: nothing of what makes a run, though it sits above it
READS_ONLY_THE_FILE = {"analysis": {"bodies", "encounter", "config", "run"}}

LAYER_OF = {unit: rank for rank, (_, units) in enumerate(LAYERS) for unit in units}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _unit(module: str) -> str:
    """The top-level part of the package a module belongs to ("protoimpact" alone: __init__)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _is_module(name: str) -> bool:
    """A module or package of ours (the compiled engine, _core, has its .pyi beside it)."""
    path = PACKAGE.parent / name.replace(".", "/")
    return (path / "__init__.py").exists() or any(path.with_suffix(s).exists() for s in (".py", ".pyi"))


def _imports(path: Path) -> list[tuple[int, str]]:
    """(line, imported protoimpact module) for every import in the file, however deep."""
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "protoimpact"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "protoimpact":
                continue
            for alias in node.names:  # `from . import units` imports a module, `from . import x` a name
                sub = f"{target}.{alias.name}"
                found.append((node.lineno, sub if _is_module(sub) else target))
    return found


def _edges():
    for path in sorted(PACKAGE.rglob("*.py")):
        importer = _module_name(path)
        for line, imported in _imports(path):
            yield path, line, importer, imported


def test_every_module_has_a_layer():
    units = {_unit(_module_name(p)) for p in PACKAGE.rglob("*.py")}
    assert not sorted(units - set(LAYER_OF)), "place these in LAYERS"


def test_imports_follow_the_layer_order():
    wrong = []
    for path, line, importer, imported in _edges():
        a, b = _unit(importer), _unit(imported)
        if a == b:
            continue
        if LAYER_OF[b] > LAYER_OF[a]:
            wrong.append(f"{path.relative_to(PACKAGE.parent)}:{line}: {importer} ({LAYERS[LAYER_OF[a]][0]}) imports "
                         f"{imported} ({LAYERS[LAYER_OF[b]][0]}), a layer above it")
        elif b in READS_ONLY_THE_FILE.get(a, ()):
            wrong.append(f"{path.relative_to(PACKAGE.parent)}:{line}: {importer} imports {imported}: the {a} reads "
                         "only the file")
    assert not wrong, "imports against the layer order:\n" + "\n".join(wrong)


def test_the_import_reader_sees_lazy_and_relative_imports():
    """The reader itself: a lazy import inside a function and `from . import module` are found."""
    edges = {(importer, imported) for _, _, importer, imported in _edges()}
    assert ("protoimpact.analysis.core", "protoimpact._core") in edges  # inside ParticleSet.with_hydro
    assert ("protoimpact.run", "protoimpact.units") in edges  # from . import __version__, units
    assert ("protoimpact.run", "protoimpact") in edges  # __version__: the package itself
    assert ("protoimpact.pipeline", "protoimpact.analysis.report") in edges
