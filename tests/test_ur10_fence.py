"""The ground-truth fence, UR-10 side, checked on the source: decision code reads no simulator state
outside ``with ... scoring():`` blocks (the runtime fence catches true-pose reads; this also catches
``cell.data`` / ``cell.model`` fields, contacts and MuJoCo calls that it cannot see)."""

import ast
from pathlib import Path

import lfd

SRC = Path(lfd.__file__).resolve().parent

#: the UR-10 modules that decide (what to push, when to stop, what happened)
DECISION_MODULES = (
    "tasks/ur10/cycle.py",
    "tasks/ur10/push_primitive.py",
    "tasks/ur10/push_closed_form.py",
    "tasks/ur10/collection/trial.py",
    "tasks/ur10/feasibility.py",
    "tasks/ur10/replanning.py",
    "tasks/ur10/push_to.py",
    "tasks/ur10/push_to_config.py",
    "tasks/ur10/push_geometry.py",
    "envs/policies.py",
    "envs/ur10_push.py",
)
#: attributes that are simulator state (on a cell: ``cell.data``, ``cell.model``) or read it
STATE_ATTRS = {"data", "model"}
TRUTH_CALLS = {"body_pose", "contacts_between", "site_pose", "camera_pose", "true_body", "true_centre",
               "camera_info", "object_on_table"}


def _is_scoring(item: ast.withitem) -> bool:
    e = item.context_expr
    return isinstance(e, ast.Call) and isinstance(e.func, ast.Attribute) and e.func.attr == "scoring"


def _raw_reads(tree: ast.AST) -> list[str]:
    found: list[str] = []

    def visit(node: ast.AST, scoring: bool) -> None:
        if isinstance(node, ast.With | ast.AsyncWith) and any(_is_scoring(i) for i in node.items):
            scoring = True
        if not scoring:
            if isinstance(node, ast.Attribute) and node.attr in STATE_ATTRS and (
                    (isinstance(node.value, ast.Name) and node.value.id == "cell")
                    or (isinstance(node.value, ast.Attribute) and node.value.attr == "cell")):
                found.append(f"line {node.lineno}: .{node.attr} of a cell")
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in TRUTH_CALLS:
                found.append(f"line {node.lineno}: {node.func.attr}()")
            if isinstance(node, ast.Name) and node.id == "mujoco":
                found.append(f"line {node.lineno}: mujoco")
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            if any(n.split(".")[0] == "mujoco" for n in names):
                found.append(f"line {node.lineno}: imports mujoco")
        for child in ast.iter_child_nodes(node):
            visit(child, scoring)

    visit(tree, False)
    return found


def test_ur10_decision_modules_read_no_simulator_state_outside_scoring():
    bad = {m: r for m in DECISION_MODULES if (r := _raw_reads(ast.parse((SRC / m).read_text())))}
    assert not bad, bad


def test_the_check_sees_a_raw_read():
    src = "def f(ctx):\n    q = ctx.cell.data.qpos\n    with ctx.cell.scoring():\n        p = ctx.true_centre()\n"
    assert _raw_reads(ast.parse(src)) == ["line 2: .data of a cell"]
    assert _raw_reads(ast.parse("import mujoco\n")) == ["line 1: imports mujoco"]
    assert _raw_reads(ast.parse("def g(cell):\n    return cell.body_pose('brick')\n")) == ["line 2: body_pose()"]
