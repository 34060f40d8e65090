"""The packages' layers: imports point only downwards, and the solver stands alone."""
import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parent.parent
# Floors from the bottom; a module may import its own floor and the floors below it.
FLOORS = [
    ("sumo_scenarios",),
    ("letsdrive_plugin.despot", "letsdrive_plugin.physics", "letsdrive_plugin.settings"),
    ("letsdrive_plugin.driving",),
    ("letsdrive_plugin.features",),
    ("letsdrive_plugin.nets",),
    ("letsdrive_plugin.planners",),
    ("letsdrive_plugin.sim",),
    ("letsdrive_plugin.envs", "letsdrive_plugin.studies"),
    ("letsdrive_plugin.runs",),
    ("letsdrive_plugin.cli", "letsdrive_plugin.bench"),
    ("training", "evaluation"),
]
OURS = ("sumo_scenarios", "letsdrive_plugin", "training", "evaluation")


def _floor(module: str) -> tuple[int, str]:
    for level, names in enumerate(FLOORS):
        for name in names:
            if module == name or module.startswith(name + "."):
                return level, name
    raise AssertionError(f"{module} is on no floor: add it to FLOORS")


def _imports(path: Path, module: str):
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                yield ".".join(base + ([node.module] if node.module else []))
            else:
                yield node.module


def _modules():
    for top in OURS:
        for path in sorted((ROOT / top).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            yield path, ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_imports_point_only_downwards():
    wrong = []
    for path, module in _modules():
        if module in ("letsdrive_plugin",):
            continue
        level, home = _floor(module)
        for target in _imports(path, module):
            if not target.startswith(OURS) or target == "letsdrive_plugin":
                continue
            t_level, t_home = _floor(target)
            if t_level > level:
                wrong.append(f"{module} imports {target} (floor {t_level} above {level})")
    assert not wrong, "\n".join(wrong)


def test_the_solver_imports_only_numpy_and_numba():
    for path, module in _modules():
        if module.startswith("letsdrive_plugin.despot"):
            for target in _imports(path, module):
                assert not target.startswith(OURS) or target.startswith("letsdrive_plugin.despot"), (module, target)
    heavy = ("gymnasium", "libsumo", "sumolib", "traci", "torch", "sumo_scenarios", "shapely", "cv2")
    code = ("import sys, letsdrive_plugin, letsdrive_plugin.despot; "
            f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({heavy!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]"
