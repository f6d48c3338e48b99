"""The layers are a contract (``.importlinter``): the method knows no task, the report never trains, no circles."""

import os

from importlinter.cli import lint_imports

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_the_import_contracts_hold():
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        code = lint_imports(config_filename=os.path.join(ROOT, ".importlinter"), no_cache=True)
    finally:
        os.chdir(cwd)
    assert code == 0, "an import crosses the layers: run `.venv/bin/lint-imports` for the chain"


def test_neither_switch_module_imports_the_other():
    """Issue 51: the Q switch (q_switch) and the agent switch (agent_switch, agent_decision) share what they share
    through shadowrl.shadow.choices and shadowrl.shadow.earned, not through each other."""
    import ast

    root = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "shadowrl", "shadow")

    def imports(module: str) -> set[str]:
        tree = ast.parse(open(os.path.join(root, f"{module}.py")).read())
        found = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        return found | {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}

    agent = {"shadowrl.shadow.agent_switch", "shadowrl.shadow.agent_decision"}
    assert not imports("q_switch") & agent
    for module in ("agent_switch", "agent_decision"):
        assert "shadowrl.shadow.q_switch" not in imports(module), module
