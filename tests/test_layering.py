"""The layers point one way (docs/architecture.md):

    codegen (quadmpc_codegen) -> C library (csrc/, generated/) -> runtime (quadmpc)
        -> simulator (firmware_sim) -> tools (quadmpc_tools)

Checked from the source itself: every import statement of every module (function-level
imports included, so a lazy import cannot hide an edge), and the includes of the C library.
"""
from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: package -> (folder, layer rank): a module may import its own layer and lower ranks only
PACKAGES = {"quadmpc_codegen": ("codegen", 0), "quadmpc": ("quadmpc", 1),
            "firmware_sim": ("firmware_sim", 2), "quadmpc_tools": ("quadmpc_tools", 3)}
#: third-party packages the runtime must not load (CLI, progress bars, plots, codegen)
NOT_IN_RUNTIME = ("click", "tqdm", "matplotlib", "casadi", "dask", "distributed",
                  "firmware_sim", "quadmpc_tools", "quadmpc_codegen", "scipy", "rotorpy")


def modules() -> dict[str, Path]:
    out = {}
    for pkg, (folder, _) in PACKAGES.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out[".".join([pkg, *parts])] = path
    return out


def imports(name: str, path: Path, known: set[str]) -> set[str]:
    """Project modules that `name` imports anywhere in its file (resolved, relative too)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                head = base[:len(base) - node.level + 1]
                mod = ".".join(head + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        if isinstance(node, ast.ImportFrom):
            # "from pkg import sub" imports the submodule when there is one, else pkg itself
            subs = [t for t in targets[1:] if _canon(t) in known]
            targets = subs if len(subs) == len(targets) - 1 else [targets[0], *subs]
        for t in map(_canon, targets):
            while t and t not in known:
                t = t.rpartition(".")[0]
            # a module's own parent packages are initialised before it: no real edge
            if t and t != name and not name.startswith(t + "."):
                found.add(t)
    return found


def _canon(module: str) -> str:
    if module == "codegen" or module.startswith("codegen."):     # the checkout's name for it
        return "quadmpc_codegen" + module[len("codegen"):]
    return module


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {name: imports(name, path, known) for name, path in mods.items()}


def rank(module: str) -> int:
    return PACKAGES[module.split(".")[0]][1]


def test_imports_point_down_the_layers():
    bad = [(a, b) for a, deps in graph().items() for b in deps if rank(b) > rank(a)]
    assert not bad, "imports from a lower layer into a higher one:\n" + "\n".join(
        f"  {a} -> {b}" for a, b in sorted(bad))


def path_manipulation(path: Path) -> list[str]:
    """Lines of path that touch the import path: sys.path (any use), `from sys import path`,
    site.addsitedir, or PYTHONPATH. An import that needs one is an import the layers above
    cannot see (a tool reaching into tests/, say)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        hit = (isinstance(node, ast.Attribute) and node.attr in ("path", "addsitedir")
               and isinstance(node.value, ast.Name) and node.value.id in ("sys", "site")
               or isinstance(node, ast.ImportFrom) and node.module in ("sys", "site")
               and any(a.name in ("path", "addsitedir") for a in node.names)
               or isinstance(node, ast.Constant) and node.value == "PYTHONPATH")
        if hit:
            found.append(node.lineno)
    return sorted(set(found))


def test_no_sys_path_manipulation():
    """Every package imports its dependencies as installed: none edits the import path."""
    paths = modules().values()
    assert len(paths) > 80
    bad = [f"{p.relative_to(ROOT)}:{line}" for p in paths for line in path_manipulation(p)]
    assert not bad, "import path manipulated at " + ", ".join(bad)


def test_path_manipulation_is_seen(tmp_path):
    """The check above finds the forms it names (a guard against a check that sees nothing)."""
    probe = tmp_path / "probe.py"
    probe.write_text('import sys, site, os\nsys.path.insert(0, "tests")\n'
                     'from sys import path\nsite.addsitedir("x")\n'
                     'os.environ["PYTHONPATH"] = "tests"\nprint(sys.argv)\n')
    assert path_manipulation(probe) == [2, 3, 4, 5]


def test_no_import_cycles():
    g = graph()
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def visit(v):                    # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in g[v]:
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
            if len(comp) > 1:
                cycles.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in g:
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def loaded_after(statement: str) -> list[str]:
    code = (f"import sys, json\n{statement}\n"
            "print(json.dumps(sorted(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT / "tests", check=True).stdout
    return json.loads(out)


def test_import_quadmpc_loads_no_tool_simulator_or_plotting_code():
    mods = loaded_after("import quadmpc")
    bad = [m for m in mods if m.split(".")[0] in NOT_IN_RUNTIME]
    assert not bad, bad


def test_simulator_loads_no_tool_or_plotting_code():
    """rotorpy is optional: only firmware_sim.rotorpy_plant imports it."""
    mods = loaded_after("import firmware_sim.closed_loop, firmware_sim.campaign, "
                        "firmware_sim.scenarios")
    bad = [m for m in mods if m.split(".")[0] in ("click", "tqdm", "matplotlib",
                                                   "quadmpc_tools", "casadi", "rotorpy")]
    assert not bad, bad


C_LEVEL = {"qmpc_x_": 2, "qmpc_p_": 1, "qmpc_": 0}


def c_level(name: str) -> int:
    return next(v for k, v in C_LEVEL.items() if name.startswith(k))


def test_c_library_includes_point_down():
    """csrc/: a drop-level file includes drop-level headers only; a precision-level file
    includes no instance header; public headers include no private one."""
    private = {p.name for p in (ROOT / "csrc" / "src").glob("*.h")} | {
        "qmpc_p_math.h", "qmpc_x_axis_data.h", "qmpc_x_maps.h"}
    for path in sorted((ROOT / "csrc").glob("*/*.[ch]")):
        for inc in re.findall(r'#include "([^"]+)"', path.read_text()):
            assert c_level(inc) <= c_level(path.name), (path.name, inc)
            if path.parent.name == "include":
                assert inc not in private, f"public {path.name} includes private {inc}"
