"""The package's own rules, checked on its files: the numba layer is rins.core alone,
docs/architecture.md lists exactly the modules there are, tools and tests need no path
hacks, no module grows past ~500 lines without saying why, and what a contracting kernel
calls says its own fastmath."""
import re

import pytest

from tests.helpers import ROOT

RINS = ROOT / "rins"
MODULES = sorted(p.relative_to(RINS).as_posix() for p in RINS.rglob("*.py"))


def _package_sections(text):
    """{package path ('' for top level): set of module file names} from the doc's tables."""
    sections, current = {}, None
    for line in text.splitlines():
        m = re.match(r"^(Top level|`rins/([a-z_]+)/`)", line)
        if m:
            current = "" if m.group(1) == "Top level" else m.group(2)
            sections.setdefault(current, set())
        elif current is not None and line.startswith("| `"):
            name = re.match(r"\| `([a-z_/]+\.py)`", line)
            if name:
                sections[current].add(name.group(1).split("/")[-1])
        elif line.startswith("## ") and current is not None and not line.startswith("## Modules"):
            current = None
    return sections


def test_architecture_doc_lists_every_module_and_nothing_else():
    sections = _package_sections((ROOT / "docs" / "architecture.md").read_text())
    listed = {f"{pkg}/{name}".lstrip("/") for pkg, names in sections.items() for name in names}
    # a subpackage's __init__ is its docstring; rins/__init__.py is listed on its own
    actual = {m for m in MODULES if not m.endswith("__init__.py") or m == "__init__.py"}
    prose = (ROOT / "docs" / "architecture.md").read_text()
    for m in actual - listed:
        # modules described in a sentence rather than a table row (numerics/chebyshev.py)
        assert f"`{m.split('/')[-1]}`" in prose or m in prose, f"{m} is not in docs/architecture.md"
    assert not listed - actual - {"truth/__init__.py", "commands/__init__.py"}, \
        f"listed but absent: {listed - actual}"


def test_numba_kernels_live_in_rins_core_only():
    outside = [m for m in MODULES if not m.startswith("core/")
               and re.search(r"^\s*@(njit|numba\.njit|vectorize)", (RINS / m).read_text(), re.M)]
    assert outside == []
    inside = [m for m in MODULES if m.startswith("core/") and m != "core/__init__.py"]
    for m in inside:
        assert "@njit" in (RINS / m).read_text(), f"{m} holds no kernel: it belongs outside core"


@pytest.mark.parametrize("folder", ["tools", "tests"])
def test_no_path_hacks(folder):
    hits = [p.name for p in (ROOT / folder).rglob("*.py")
            if "sys.path.insert" in p.read_text() and p.name != "test_architecture.py"]
    assert hits == []


def test_long_modules_say_why():
    for p in list(RINS.rglob("*.py")) + list((ROOT / "tools").glob("*.py")):
        text = p.read_text()
        if text.count("\n") > 520:
            head = text.split('"""')[1] if text.startswith('"""') else ""
            assert "lines" in head or "one module" in head.lower(), \
                f"{p.relative_to(ROOT)} has {text.count(chr(10))} lines and no reason in its docstring"


def test_simulate_dispatches_on_the_truth_protocol():
    src = (RINS / "simulation.py").read_text()
    body = src[src.index("def simulate("):]
    assert "hasattr(" not in body and "isinstance(" not in body


def _kernels():
    """{name: (file, decorator keywords, ast node)} of the @njit functions of rins."""
    import ast
    out = {}
    for p in RINS.rglob("*.py"):
        tree = ast.parse(p.read_text())
        # module constants used as options (fastmath=_CONTRACT), by their text
        consts = {t.id: ast.unparse(a.value) for a in tree.body if isinstance(a, ast.Assign)
                  for t in a.targets if isinstance(t, ast.Name)}
        for n in ast.walk(tree):
            if isinstance(n, ast.FunctionDef):
                for d in n.decorator_list:
                    if isinstance(d, ast.Call) and getattr(d.func, "id", "") == "njit":
                        kw = {k.arg: ast.unparse(k.value) for k in d.keywords}
                        out[n.name] = (p.name, {k: consts.get(v, v) for k, v in kw.items()}, n)
    return out


def test_what_a_contracting_kernel_calls_says_its_own_fastmath():
    # numba gives a kernel without an explicit fastmath the flags of the first kernel that
    # compiles it as a callee: a kernel that a contracting kernel calls (directly or
    # through inlined helpers) must say its own, or its bits depend on the compile order
    import ast
    kernels = _kernels()

    def calls(node):
        return {c.func.id for c in ast.walk(node)
                if isinstance(c, ast.Call) and isinstance(c.func, ast.Name)}

    def reached(name, seen):
        out = set()
        for c in calls(kernels[name][2]) - seen:
            if c in kernels:
                seen.add(c)
                if kernels[c][1].get("inline") == "'always'":
                    out |= reached(c, seen)
                elif "fastmath" not in kernels[c][1]:
                    out.add(f"{kernels[c][0]}:{c}")
        return out

    contracting = [k for k, (_, kw, _) in kernels.items() if "contract" in kw.get("fastmath", "")]
    assert len(contracting) >= 5, contracting      # the mechanizations, batch, chebyshev
    missing = {k: sorted(reached(k, set())) for k in contracting}
    assert not any(missing.values()), {k: v for k, v in missing.items() if v}
    assert {"radii", "gravity", "apply_errors"} <= {
        c for k in contracting for c in calls(kernels[k][2]) if c in kernels}


def _import_graph():
    """{module: the rins modules it imports}, module-level and inside functions alike, from
    the package's own files (``from .x import y`` names module ``x.y`` when that is one)."""
    import ast
    mods = {}
    for p in RINS.rglob("*.py"):
        parts = ("rins",) + p.relative_to(RINS).with_suffix("").parts
        mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    graph = {}
    for name, p in mods.items():
        package = name.split(".") if p.name == "__init__.py" else name.split(".")[:-1]
        deps = set()
        for n in ast.walk(ast.parse(p.read_text())):
            if isinstance(n, ast.ImportFrom):
                base = package[:len(package) - n.level + 1] if n.level else []
                target = ".".join(base + ([n.module] if n.module else []))
                for a in n.names:
                    full = f"{target}.{a.name}"
                    deps.add(full if full in mods else target)
            elif isinstance(n, ast.Import):
                deps |= {a.name for a in n.names}
        graph[name] = {d for d in deps if d in mods and d != name}
    return graph


def _cycles(graph):
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_finds_a_cycle_it_is_given():
    # the check below can fail: a made-up cycle through three modules is found
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    graph = _import_graph()
    assert "rins.commands.base" in graph["rins.commands.run"]      # relative imports read
    assert "rins.core.strapdown_nsample" in graph["rins.theory.coning"]   # inside functions


def test_no_import_cycle_anywhere_in_rins():
    assert _cycles(_import_graph()) == []


def test_rins_core_imports_nothing_above_it():
    bad = {m: sorted(d for d in deps if not d.startswith("rins.core"))
           for m, deps in _import_graph().items() if m.startswith("rins.core")}
    assert not any(bad.values()), {m: d for m, d in bad.items() if d}


def test_the_library_holds_no_command_code():
    # commands live in rins.commands; the library never imports them (the process
    # machinery, interrupts and warmup, included)
    graph = _import_graph()
    outside = {m: sorted(d for d in deps if d.startswith("rins.commands"))
               for m, deps in graph.items()
               if not m.startswith("rins.commands") and m != "rins.cli"}
    assert not any(outside.values()), {m: d for m, d in outside.items() if d}
    assert not [m for m in MODULES if not m.startswith("commands/") and m != "cli.py"
                and re.search(r"^def (cmd_|add_parser)", (RINS / m).read_text(), re.M)]


def test_every_command_is_one_module_with_the_same_two_functions():
    from rins.commands import COMMANDS
    files = {p.stem for p in (RINS / "commands").glob("*.py")}
    assert set(COMMANDS) <= files
    for name in COMMANDS:
        text = (RINS / "commands" / f"{name}.py").read_text()
        assert "\ndef add_arguments(p" in text and "\ndef main(args)" in text, name


@pytest.mark.parametrize("command, args", [("theory", ["scenarios/paper-3.1-rotating.yaml"]),
                                           ("plot", ["no-such-dataset.h5"])])
def test_a_command_imports_its_own_module_alone(command, args):
    # a command's start-up pays for that command alone: run in a fresh interpreter
    import json
    import subprocess
    import sys
    from rins.commands import COMMANDS
    code = ("import json, sys\nfrom rins.cli import main\n"
            f"main({[command] + args!r})\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('rins.commands.'))))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         check=True)
    loaded = set(json.loads(run.stdout.splitlines()[-1]))
    assert f"rins.commands.{command}" in loaded
    assert not loaded & {f"rins.commands.{c}" for c in COMMANDS if c != command}, loaded
