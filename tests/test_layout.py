"""The package's layout: every module in its layer, imports running down the layers only,
no import circle, no function-level import of a taga_mj module, and an external import
in a function only where a heavy optional dependency is deferred on purpose, saying why.

The checker reads the sources with :mod:`ast` (nothing is imported); its rules are
tested first on small synthetic packages, so that each check is seen to fail.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from taga_mj import jit

PKG = "taga_mj"
ROOT = Path(__file__).resolve().parent.parent / PKG

#: Layers, lowest first: a module may import from its own layer or lower ones. A module
#: is placed by its longest prefix here (the package itself, ``taga_mj``, by its name).
LAYERS: dict[str, int] = {
    "taga_mj.errors": 0, "taga_mj.files": 0, "taga_mj.jit": 0, "taga_mj.mjlib": 0,
    "taga_mj.layout": 0,
    "taga_mj.config": 1,
    "taga_mj.model": 2,
    "taga_mj.sim": 3,
    "taga_mj.analysis": 4,
    "taga_mj.studies": 5,
    "taga_mj.media": 6,
    "taga_mj.cli": 7, "taga_mj.bench": 7, "taga_mj.bench_parts": 7, "taga_mj.__main__": 7, "taga_mj": 7,
    "taga_mj.entry": 7,
}
#: Imports forbidden inside a layer: (importer prefix, imported prefix, why).
FORBIDDEN: tuple[tuple[str, str, str], ...] = (
    ("taga_mj.model.body", "taga_mj.model.neural",
     "the musculo-skeletal system never reads the neural system (Fig. 5)"),
)
#: External modules that a function may import, deferred on purpose (the import, or the
#: function's first import of the same package, says why in a '# deferred' comment).
DEFERRED: dict[str, str] = {
    "matplotlib": "plots only (Agg, no display)",
    "PIL": "the video overlay's text",
    "mediapy": "the video encoder",
    "imageio_ffmpeg": "the video encoder",
    "cma": "the search only",
    "distributed": "an optional extra (taga-mj[dask])",
    "dask": "an optional extra (taga-mj[dask])",
    "mujoco.viewer": "the interactive viewer's GL window",
    "resource": "POSIX only",
    "scipy.signal": "one second to import; the peak counts only (every command imports cycles)",
    "scipy.optimize": "the standing start's root-finds only (0.3 s; every command imports it)",
}


def layer_of(mod: str) -> int | None:
    best = None
    for prefix, layer in LAYERS.items():
        if mod == prefix or prefix != PKG and mod.startswith(prefix + "."):
            if best is None or len(prefix) > len(best[0]):
                best = (prefix, layer)
    return None if best is None else best[1]


def _resolve(mod: str, ispkg: bool, level: int, module: str | None) -> str:
    if level == 0:
        return module or ""
    base = mod.split(".") if ispkg else mod.split(".")[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def _in_function(tree: ast.AST) -> set[int]:
    """ids of the import nodes inside a function (at any depth)."""
    out = set()
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for n in ast.walk(fn):
                if isinstance(n, (ast.Import, ast.ImportFrom)):
                    out.add(id(n))
    return out


def _as_main(tree: ast.Module) -> set[int]:
    """ids of the import nodes under a module-level ``if __name__ == "__main__":`` (they
    run only when the module is the program, importing it by its own name)."""
    out = set()
    for n in tree.body:
        if (isinstance(n, ast.If) and isinstance(n.test, ast.Compare)
                and isinstance(n.test.left, ast.Name) and n.test.left.id == "__name__"):
            out |= {id(m) for m in ast.walk(n) if isinstance(m, (ast.Import, ast.ImportFrom))}
    return out


def _functions(tree: ast.AST):
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield fn


def _has_comment(lines: list[str], node: ast.stmt) -> bool:
    return any("# deferred" in lines[i - 1] for i in range(node.lineno, node.end_lineno + 1))


def check(sources: dict[str, tuple[str, bool]]) -> list[str]:
    """Every breach of the rules in ``sources``: module name -> (source, is a package)."""
    problems: list[str] = []
    graph: dict[str, set[str]] = {m: set() for m in sources}
    for mod, (src, ispkg) in sources.items():
        tree = ast.parse(src)
        lines = src.splitlines()
        nested = _in_function(tree)
        as_main = _as_main(tree)
        here = layer_of(mod)
        if here is None:
            problems.append(f"{mod}: in no layer (add it to LAYERS)")
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                base = _resolve(mod, ispkg, node.level, node.module)
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in sources else base
                           for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            for t in targets:
                if not (t == PKG or t.startswith(PKG + ".")):
                    continue
                if id(node) in nested:
                    problems.append(f"{mod}:{node.lineno}: function-level import of {t}")
                if id(node) not in as_main:
                    graph[mod].add(t)
                there = layer_of(t)
                if here is not None and there is not None and there > here:
                    problems.append(f"{mod}:{node.lineno}: imports {t} (layer {there}) from "
                                    f"layer {here}")
                for a, b, why in FORBIDDEN:
                    if (mod == a or mod.startswith(a + ".")) and (t == b or t.startswith(b + ".")):
                        problems.append(f"{mod}:{node.lineno}: imports {t}: {why}")
        for fn in _functions(tree):
            commented: set[str] = set()
            for node in ast.walk(fn):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    names = [node.module or ""]
                else:
                    continue
                for name in names:
                    if name == PKG or name.startswith(PKG + "."):
                        continue
                    key = next((k for k in DEFERRED if name == k or name.startswith(k + ".")),
                               None)
                    top = name.split(".")[0]
                    if key is None:
                        problems.append(f"{mod}:{node.lineno}: function-level import of "
                                        f"{name} (move it to the top, or defer it on purpose: "
                                        "DEFERRED)")
                    elif _has_comment(lines, node):
                        commented.add(top)
                    elif top not in commented:
                        problems.append(f"{mod}:{node.lineno}: deferred import of {name} "
                                        "without a '# deferred: why' comment")
    problems += [f"import circle: {' -> '.join(c)}" for c in cycles(graph)]
    return problems


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The circles of the import graph (one per strongly connected component, and every
    module that imports itself)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:                 # Tarjan, recursive (the graph is small)
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp) + [sorted(comp)[0]])

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def package_sources(root: Path = ROOT) -> dict[str, tuple[str, bool]]:
    out = {}
    for p in sorted(root.rglob("*.py")):
        parts = list(p.relative_to(root.parent).with_suffix("").parts)
        ispkg = parts[-1] == "__init__"
        if ispkg:
            parts = parts[:-1]
        out[".".join(parts)] = (p.read_text(), ispkg)
    return out


# -- the checker on synthetic packages ---------------------------------------------------

def _pkg(**mods: str) -> dict[str, tuple[str, bool]]:
    out = {"taga_mj": ("", True)}
    for name, src in mods.items():
        full = "taga_mj." + name.replace("__", ".")
        parts = full.split(".")
        for k in range(2, len(parts)):
            out.setdefault(".".join(parts[:k]), ("", True))
        out[full] = (src, False)
    return out


def test_checker_passes_a_clean_package():
    assert check(_pkg(errors="", model__x="from ..errors import ConfigError\n",
                      sim__y="from ..model import x\nfrom . import z\n", sim__z="")) == []


def test_checker_finds_an_import_up_the_layers():
    probs = check(_pkg(model__x="from ..studies import y\n", studies__y=""))
    assert any("imports taga_mj.studies.y (layer 5) from layer 2" in p for p in probs), probs


def test_checker_finds_a_circle():
    probs = check(_pkg(sim__a="from . import b\n", sim__b="from .a import f\n"))
    assert any(p.startswith("import circle: taga_mj.sim.a -> taga_mj.sim.b") for p in probs), probs
    # through function-level imports too (they hide circles at import time)
    probs = check(_pkg(sim__a="from . import b\n", sim__b="def g():\n    from . import a\n"))
    assert any(p.startswith("import circle") for p in probs), probs


def test_checker_lets_a_module_run_as_main_import_itself():
    src = "def main():\n    pass\nif __name__ == '__main__':\n    from taga_mj.sim.a import main\n"
    assert check(_pkg(sim__a=src)) == []
    assert check(_pkg(sim__a=src.replace("if __name__ == '__main__':\n    ", ""))) != []


def test_checker_finds_a_function_level_package_import():
    probs = check(_pkg(sim__a="def f():\n    from ..model.x import g\n    return g\n",
                       model__x="def g():\n    pass\n"))
    assert any("function-level import of taga_mj.model.x" in p for p in probs), probs
    probs = check(_pkg(sim__a="class A:\n    def m(self):\n        import taga_mj.jit\n"))
    assert any("function-level import of taga_mj.jit" in p for p in probs), probs


def test_checker_finds_function_level_external_imports():
    probs = check(_pkg(sim__a="def f():\n    import json\n"))
    assert any("function-level import of json" in p for p in probs), probs
    probs = check(_pkg(sim__a="def f():\n    import matplotlib\n"))
    assert any("without a '# deferred: why' comment" in p for p in probs), probs
    probs = check(_pkg(sim__a="def f():\n    import mujoco\n"))           # not mujoco.viewer
    assert any("function-level import of mujoco " in p for p in probs), probs
    ok = ("def f():\n    import matplotlib  # deferred: plots only\n"
          "    matplotlib.use('Agg')\n    import matplotlib.pyplot as plt\n"
          "def g():\n    try:\n        import cma  # deferred: the search only\n"
          "    except ImportError:\n        raise\n")
    assert check(_pkg(sim__a=ok)) == []
    # the comment of one function does not cover another's import
    probs = check(_pkg(sim__a=ok + "def h():\n    import matplotlib.pyplot\n"))
    assert len(probs) == 1 and "without a '# deferred" in probs[0], probs


def test_checker_finds_a_module_in_no_layer_and_the_body_reading_the_neural_system():
    assert any("in no layer" in p for p in check(_pkg(extras__x="")))
    probs = check(_pkg(model__body__a="from ..neural import b\n", model__neural__b=""))
    assert any("never reads the neural system" in p for p in probs), probs


# -- the package ---------------------------------------------------------------------------

def test_the_package_keeps_its_layers():
    sources = package_sources()
    assert len(sources) > 50
    problems = check(sources)
    assert problems == [], "\n".join(problems)


def test_every_module_is_in_a_layer_the_tree_draws():
    """taga_mj/__init__.py draws the tree: every module file is named in it."""
    doc = ast.get_docstring(ast.parse((ROOT / "__init__.py").read_text()))
    missing = [p.relative_to(ROOT).as_posix() for p in sorted(ROOT.rglob("*.py"))
               if p.name != "__init__.py" and p.name not in doc]
    assert missing == []


def test_the_kernel_cache_key_covers_every_kernel_module():
    """jit's cache folder is a hash of the kernel sources: every module that defines a
    kernel, or imports jit in any form, and the packed parameter vector's modules."""
    got = set(jit.kernel_sources())
    decorators = {"kernel", "inline_kernel", "call_kernel"}
    for mod, (src, _) in package_sources().items():
        rel = mod.replace(".", "/").removeprefix("taga_mj/") + ".py"
        has_kernel = any(isinstance(d, ast.Name) and d.id in decorators
                         for n in ast.walk(ast.parse(src))
                         if isinstance(n, ast.FunctionDef) for d in n.decorator_list)
        if has_kernel:
            assert rel in got, rel
    assert {"jit.py", "config/params.py", "config/packing.py", "sim/loop.py",
            "model/body/dynamics.py", "model/neural/controller.py"} <= got
    for text in (b"from .jit import kernel", b"from ..jit import inline_kernel",
                 b"from ...jit import (kernel,", b"from taga_mj.jit import COMPILED",
                 b"    from .. import jit", b"import taga_mj.jit"):
        assert jit._IMPORTS_JIT.search(text), text
    assert not jit._IMPORTS_JIT.search(b"from .jitter import x\nfrom . import gait\n")


@pytest.mark.parametrize("folder", ["configs", "experiments"])
def test_the_toml_folders_are_package_data(folder):
    """The shipped TOML folders live in taga_mj/config/ and pyproject ships them."""
    assert any((ROOT / "config" / folder).glob("*.toml"))
    text = (ROOT.parent / "pyproject.toml").read_text()
    assert '"taga_mj.config" = ["configs/*.toml", "experiments/*.toml"]' in text


def test_every_script_is_in_the_scripts_index():
    """scripts/README.md lists every script with what it writes, and only scripts that
    exist."""
    scripts = ROOT.parent / "scripts"
    index = (scripts / "README.md").read_text()
    listed = set(re.findall(r"^\| `([a-z_]+\.py)` \|", index, flags=re.M))
    assert listed == {p.name for p in scripts.glob("*.py")}
