"""Every command the README (and the docstrings) show works as written: `-S key=value` names a
key of params.yaml, `roboagent-study SUB --option` names a sub-command and its options, `make X`
a Makefile target."""

import re
from pathlib import Path

import pytest
import yaml

from roboagent_study.cli import build_parser

REPO = Path(__file__).resolve().parents[1]
DOCS = ["README.md", "reference/README.md", "dvc.yaml", "params.yaml", "Makefile",
        *sorted(str(p.relative_to(REPO)) for p in (REPO / "src").rglob("*.py")),
        *sorted(str(p.relative_to(REPO)) for p in (REPO / "notebooks").glob("*.py"))]
SET_PARAM = re.compile(r"""-S\s+['"]?([A-Za-z_][\w.\-]*)=""")
CODE_SPAN = re.compile(r"`(roboagent-study [^`]+)`")


def _text(path: str) -> str:
    return (REPO / path).read_text()


def set_keys() -> list[tuple[str, str]]:
    return [(doc, m.group(1)) for doc in DOCS for m in SET_PARAM.finditer(_text(doc))]


def _has(tree, dotted: str) -> bool:
    node = tree
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


def test_the_docs_show_set_commands():
    keys = [k for _, k in set_keys()]
    assert "scale" in keys and len(keys) >= 3, keys  # the extraction itself finds them


@pytest.mark.parametrize("doc,key", set_keys(), ids=[f"{d}:{k}" for d, k in set_keys()])
def test_set_key_exists_in_params(doc, key):
    params = yaml.safe_load(_text("params.yaml"))
    assert _has(params, key), (f"{doc} shows `dvc exp run -S {key}=...`, but params.yaml has no key {key!r} "
                               "(DVC refuses it)")


def _subcommands():
    parser = build_parser()
    action = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return action.choices


def readme_calls() -> list[str]:
    return CODE_SPAN.findall(_text("README.md"))


@pytest.mark.parametrize("call", readme_calls())
def test_readme_cli_call_names_real_options(call):
    words = call.split()
    subs = _subcommands()
    assert words[1] in subs, f"README shows `{call}`: no sub-command {words[1]!r} (have {sorted(subs)})"
    options = {s for a in subs[words[1]]._actions for s in a.option_strings}
    shown = {w.strip("[]") for w in words[2:] if w.strip("[]").startswith("--")}
    assert shown <= options, f"README shows `{call}`: unknown option(s) {sorted(shown - options)}"


def test_readme_make_targets_exist():
    targets = set(re.findall(r"^([\w-]+):", _text("Makefile"), flags=re.M))
    shown = set(re.findall(r"\bmake ([a-z][\w-]*)", _text("README.md")))
    assert shown and shown <= targets, f"README shows make targets the Makefile lacks: {sorted(shown - targets)}"


MEASURED = re.compile(r"\d[\d.,]*\s*(%|steps/s|samples/s|episodes/min|frames/s|ms\b|min\b|minutes\b|GB\b)")


def test_readme_quotes_no_measured_figures():
    """Measured numbers live in generated files (results/SUMMARY.md); typed copies drift."""
    found = [m.group(0) for m in MEASURED.finditer(_text("README.md"))]
    assert not found, f"README.md types measured figures (link results/SUMMARY.md instead): {found}"
    assert "results/SUMMARY.md" in _text("README.md")
