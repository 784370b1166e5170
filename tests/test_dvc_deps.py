"""DVC tracks everything a stage reads: every project module its command imports, the reference
facts, and the params it reads (its file of `stage_params`, resolved at the scale).

A stage's command (``roboagent-study SUB ...``) is parsed by the CLI's own parser to find the module
of its handler; a notebook stage adds the notebook's imports. The closure follows every import
statement (module level or inside a function: a lazy import runs when the handler does), parent
packages' ``__init__``, and module names given as strings (the policy registry imports by name).
"""

import ast
import re
import shlex
from pathlib import Path

import pytest
import yaml

from roboagent_study import stage_params
from roboagent_study.cli import build_parser

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
PACKAGE = "roboagent_study"
MODULE_STRING = re.compile(rf"^{PACKAGE}(\.\w+)+$")  # "pkg.mod:attr" (a gymnasium entry point) is not imported


def _dvc() -> dict:
    return yaml.safe_load((REPO / "dvc.yaml").read_text())


def _params() -> dict:
    return yaml.safe_load((REPO / "params.yaml").read_text())


def module_file(name: str) -> Path | None:
    base = SRC / Path(*name.split("."))
    for path in (base / "__init__.py", base.with_suffix(".py")):
        if path.is_file():
            return path
    return None


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_names(path: Path) -> set[str]:
    """Project modules that ``path`` names in an import statement (or a module-name string)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_pkg = path.name == "__init__.py"
    here = _module_name(path) if path.is_relative_to(SRC) else ""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = here.split(".")
                base = parts[:len(parts) - node.level + (1 if is_pkg else 0)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.add(mod)
            out |= {f"{mod}.{a.name}" for a in node.names}  # `from pkg import module`
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and MODULE_STRING.match(node.value):
            out.add(node.value)
    return {m for m in out if m == PACKAGE or m.startswith(PACKAGE + ".")}


def import_closure(roots: list[Path]) -> set[Path]:
    """Every project source file that importing (and running) ``roots`` may load."""
    seen: set[Path] = set()
    todo = list(roots)
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for name in imported_names(path):
            parts = name.split(".")
            for i in range(1, len(parts) + 1):  # a module's parent packages are imported first
                f = module_file(".".join(parts[:i]))
                if f is not None and f not in seen:
                    todo.append(f)
    return {p for p in seen if p.is_relative_to(SRC)}


def _stage_items(dvc: dict, params: dict):
    """(name, stage) for every stage, a ``foreach`` stage once with its first item."""
    for name, stage in dvc["stages"].items():
        if "foreach" in stage:
            section = stage["foreach"].strip("${} ")
            items = params[section]
            key = next(iter(items))
            yield f"{name}@{key}", stage["do"], key, items[key]
        else:
            yield name, stage, None, None


def _substitute(text: str, key, item) -> str:
    text = text.replace("${key}", str(key))
    return re.sub(r"\$\{item\.(\w+)\}", lambda m: str((item or {}).get(m.group(1), "")), text)


def stage_roots(cmd: str) -> list[Path]:
    """The handler module (and the notebook) of each ``roboagent-study`` call in ``cmd``."""
    roots = []
    for part in cmd.split("&&"):
        argv = shlex.split(part)
        if not argv or argv[0] != "roboagent-study":
            continue
        args = build_parser().parse_args(argv[1:])
        roots.append(module_file(args.handler.__module__))
        if args.command == "notebook":
            roots.append(REPO / "notebooks" / f"{args.name}.py")
    return roots


def _covered(path: Path, deps: list[str]) -> bool:
    rel = path.relative_to(REPO)
    return any(rel == Path(d) or Path(d) in rel.parents for d in deps)


STAGES = list(_stage_items(_dvc(), _params()))


@pytest.mark.parametrize("name,stage,key,item", STAGES, ids=[s[0] for s in STAGES])
def test_stage_depends_on_every_module_it_imports(name, stage, key, item):
    cmd = _substitute(" ".join(stage["cmd"].split()), key, item)
    roots = stage_roots(cmd)
    assert roots, f"{name}: no roboagent-study command in {cmd!r}"
    deps = [_substitute(d if isinstance(d, str) else next(iter(d)), key, item) for d in stage.get("deps", [])]
    closure = import_closure(roots) | {r for r in roots if not r.is_relative_to(SRC)}
    missing = sorted(str(p.relative_to(REPO)) for p in closure if not _covered(p, deps))
    assert not missing, f"stage {name} imports these but does not depend on them: {missing}"
    if any(p.name == "reference.py" for p in closure):
        assert _covered(REPO / "reference" / "paper_numbers.yaml", deps), \
            f"stage {name} reads the reference facts but does not depend on reference/"


@pytest.mark.parametrize("name,stage,key,item", STAGES, ids=[s[0] for s in STAGES])
def test_stage_depends_on_its_resolved_params_file(name, stage, key, item):
    """No stage lists params: the `params` stage depends on params.yaml as a file; every other stage on the file
    `stage_params` writes for it: what it reads, resolved at the scale (its profile overrides in)."""
    base = name.split("@")[0]
    if base == "params":
        # all of params.yaml as a file: as `params:` DVC would copy every value into dvc.lock, and
        # rewriting a lock 20% bigger after each of the ~60 stages costs the smoke run time
        assert "params.yaml" in stage["deps"] and "params" not in stage, "the params stage must track all of params.yaml"
        assert stage["outs"] == [stage_params.OUT]
        return
    assert "params" not in stage, f"stage {name} lists params: DVC would copy them into dvc.lock again"
    deps = [_substitute(d if isinstance(d, str) else next(iter(d)), key, item) for d in stage.get("deps", [])]
    assert str(stage_params.stage_file(base, key)) in deps, f"stage {name} does not depend on its params file"


def test_every_stage_has_its_keys_and_foreach_section():
    dvc = _dvc()
    assert set(stage_params.STAGE_KEYS) == set(dvc["stages"]) - {"params"}
    foreach = {n: s["foreach"].strip("${} ") for n, s in dvc["stages"].items() if "foreach" in s}
    assert foreach == stage_params.FOREACH


def test_closure_sees_lazy_and_registry_imports():
    """The closure itself: lazy imports inside functions and the registry's module names count."""
    train = import_closure([module_file("roboagent_study.training.commands")])
    names = {_module_name(p) for p in train}
    assert {"roboagent_study.data.roboset", "roboagent_study.data.language", "roboagent_study.constants",
            "roboagent_study.params", "roboagent_study.policies.bet.modeling"} <= names, sorted(names)
    assert "roboagent_study.analysis.report" not in names  # and it does not over-reach
