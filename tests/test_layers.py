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


def test_the_q_switch_reads_in_one_screen():
    """Issue 51: ``decide()`` is at most 30 lines, and from SB3's ``_sample_action`` to the comparison the rollout goes
    through at most 4 package calls (decide -> q_pair -> critic_values -> _obs_tensor, and decide -> agent_runs ->
    agent_acts); the do-no-harm gates' code lives in shadowrl.shadow.harm_gates, not in the switch's module."""
    import ast
    import inspect

    from shadowrl.shadow import harm_gates, q_switch

    assert len(inspect.getsource(q_switch.QSwitchMixin.decide).splitlines()) <= 30
    methods = {
        n.name: n
        for cls in (q_switch.QSwitchMixin, q_switch.QSwitchRule, harm_gates.HarmGatesMixin)
        for n in ast.walk(ast.parse(inspect.getsource(cls)))
        if isinstance(n, ast.FunctionDef)
    }

    def calls(name: str) -> set[str]:
        found = {c.func.attr for c in ast.walk(methods[name]) if isinstance(c, ast.Call) and isinstance(c.func, ast.Attribute)}
        return {f for f in found if f in methods and f != name and not f.startswith("__")}

    def depth(name: str, seen: frozenset = frozenset()) -> int:
        below = calls(name) - seen
        return 1 + max((depth(f, seen | {name}) for f in below), default=0)

    assert 3 <= depth("decide") <= 4, {f: depth(f) for f in calls("decide")}  # 3: the walk finds the chain at all
    assert "decide" in calls("_sample_action")
    owned = {n.name for n in ast.walk(ast.parse(inspect.getsource(q_switch))) if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    assert not owned & {"floor_open", "margin", "BaselineResidualActor", "actor_objective", "zero_last_layer"}
