"""The package's shape: no import cycle among its modules, no module much over 400 lines."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "sb3_essgg"
MAX_LINES = 400


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(path: Path, name: str, modules: dict[str, Path]) -> set[str]:
    """Package modules ``name`` imports anywhere in its file (lazy imports count too)."""
    is_pkg = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative import
                pkg = name.split(".") if is_pkg else name.split(".")[:-1]
                pkg = pkg[: len(pkg) - node.level + 1]
                base = ".".join([*pkg, base] if base else pkg)
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
    return {m for m in found if m in modules and m != name}


def test_no_import_cycle():
    modules = _modules()
    graph = {name: _imports(path, name, modules) for name, path in modules.items()}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt):] + [nxt]
                raise AssertionError("import cycle: " + " → ".join(cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)


def test_no_module_over_the_line_limit():
    long = {str(p.relative_to(PACKAGE)): n for p in PACKAGE.rglob("*.py")
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def test_every_console_script_resolves_and_every_cli_has_one():
    import importlib
    import tomllib

    scripts = tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())["project"]["scripts"]
    for name, target in scripts.items():
        module, func = target.split(":")
        assert callable(getattr(importlib.import_module(module), func)), name
    clis = {".".join(p.relative_to(PACKAGE.parent).with_suffix("").parts)
            for p in PACKAGE.rglob("*.py") if 'if __name__ == "__main__"' in p.read_text()}
    wrapped = (PACKAGE / "scripts.py").read_text()
    assert all(f'"{m}"' in wrapped for m in clis), sorted(m for m in clis
                                                          if f'"{m}"' not in wrapped)


def test_every_constructor_argument_of_the_public_classes_is_documented():
    import inspect

    from sb3_essgg.envs import ESSGGEnv
    from sb3_essgg.features import ESSGGExtractor
    from sb3_essgg.policies import SequenceActorCriticPolicy
    from sb3_essgg.recurrent_a2c import RecurrentA2C
    from sb3_essgg.reinforce import REINFORCE

    for cls in (ESSGGEnv, ESSGGExtractor, RecurrentA2C, REINFORCE, SequenceActorCriticPolicy):
        params = [p for p in inspect.signature(cls.__init__).parameters
                  if p not in ("self", "args", "kwargs")]
        missing = [p for p in params if f":param {p}:" not in (cls.__doc__ or "")]
        assert not missing, f"{cls.__name__}: no :param line for {missing}"


#: The package's layers, in the data flow's order: a module imports only from its own unit or
#: from units of a lower layer (lazy imports count too). The package's ``__init__`` registers
#: the env ids and checks the zoo's own command (zoo.defaults, standard library only).
LAYERS = [
    {"arguments", "io", "scripts", "metrics"},
    {"scenes"},
    {"envs"},
    {"agents", "features"},
    {"policies", "callbacks", "expert"},
    {"common"},
    {"recurrent_a2c", "reinforce", "imitation", "dagger_ppo"},
    {"zoo"},
    {"checkpoints", "tuning"},
    {"train"},
    {"experiments"},
    {"pretrained", "demo"},
    {"evaluate"},
]


def _unit(module: str) -> str:
    """``sb3_essgg.<unit>[.…]``: a subpackage or a top-level module."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "(root)"


def test_packages_import_only_downward_in_the_data_flow():
    layer = {unit: i for i, units in enumerate(LAYERS) for unit in units}
    modules = _modules()
    assert {_unit(m) for m in modules} - {"(root)"} == set(layer), "a unit without a layer"
    wrong = []
    for name, path in sorted(modules.items()):
        src = _unit(name)
        for target in sorted(_imports(path, name, modules)):
            dst = _unit(target)
            if src == "(root)" and target == "sb3_essgg.zoo.defaults":
                continue
            if dst not in (src, "(root)") and not layer[dst] < layer.get(src, -1):
                wrong.append(f"{name} → {target}")
    assert not wrong, "imports against the data flow: " + "; ".join(wrong)
