"""The ground-truth fence, checked on the source: decision code of both studies reads no simulator state
outside ``with ... scoring():`` blocks (the runtime fence catches true-pose reads; this also catches
``cell.data`` / ``cell.model`` fields, contacts, camera poses and MuJoCo calls that it cannot see).

Decision code senses through the cameras and vision and through :class:`lfd.robots.arm.Arm` (joint readings,
the gripper's finger gap, the pose of a camera the arm carries); it acts through the arm's servos and steps the
simulation clock."""

import ast
from pathlib import Path

import lfd

SRC = Path(lfd.__file__).resolve().parent

#: the modules that decide: the tower (where the blocks are, what they are, what to grasp, the order, whether a
#: placement holds), the DS execution, and the UR-10's pushing (what to push, when to stop, what happened)
DECISION_MODULES = (
    "tasks/katana/tower/build.py",
    "tasks/katana/tower/sensing.py",
    "tasks/katana/tower/motion.py",
    "tasks/katana/tower/grasp.py",
    "tasks/katana/recognition.py",
    "tasks/katana/ds/loop.py",
    "tasks/katana/ds/session.py",
    "plan/stacking.py",
    "plan/push_planner.py",
    "plan/push_graph.py",
    "tasks/ur10/cycle.py",
    "tasks/ur10/push_primitive.py",
    "tasks/ur10/push_closed_form.py",
    "tasks/ur10/collection/trial.py",
    "tasks/ur10/feasibility.py",
    "tasks/ur10/replanning.py",
    "tasks/ur10/push_to.py",
    "tasks/ur10/push_to_config.py",
    "tasks/ur10/push_geometry.py",
    "tasks/ur10/push_obstacles.py",
    "perception/obstacles.py",
    "plan/obstacle_clearance.py",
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


def _on_arm(receiver: ast.expr) -> bool:
    """A call on the arm (``arm.x()``, ``self.arm.x()``): proprioception, e.g. the pose of the camera it carries."""
    return (isinstance(receiver, ast.Name) and receiver.id == "arm") or \
        (isinstance(receiver, ast.Attribute) and receiver.attr == "arm")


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
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in TRUTH_CALLS \
                    and not _on_arm(node.func.value):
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


#: decision modules allowed a raw read, and why (none of these reads an object's state)
ALLOWED = {
    "tasks/katana/ds/constraints.py": "the keep-out volume is the arm's own gripper geometry and the fixed "
                                      "pedestal, read from the model: the robot's self-knowledge",
}


def test_decision_modules_read_no_simulator_state_outside_scoring():
    bad = {m: r for m in DECISION_MODULES if (r := _raw_reads(ast.parse((SRC / m).read_text())))}
    assert not bad, bad
    for module in ALLOWED:
        assert module not in DECISION_MODULES and (SRC / module).is_file()


def test_the_check_sees_a_raw_read():
    src = "def f(ctx):\n    q = ctx.cell.data.qpos\n    with ctx.cell.scoring():\n        p = ctx.true_centre()\n"
    assert _raw_reads(ast.parse(src)) == ["line 2: .data of a cell"]
    assert _raw_reads(ast.parse("import mujoco\n")) == ["line 1: imports mujoco"]
    assert _raw_reads(ast.parse("def g(cell):\n    return cell.body_pose('brick')\n")) == ["line 2: body_pose()"]
    assert _raw_reads(ast.parse("def h(cell, arm):\n    return arm.camera_pose('w'), cell.camera_pose('w')\n")) == \
        ["line 2: camera_pose()"]  # the arm's own camera is proprioception; the cell's is the truth


def test_the_arm_knows_the_pose_of_the_camera_it_carries_and_refuses_a_room_camera():
    import numpy as np
    import pytest

    from lfd.errors import SceneError
    from lfd.robots.arm import Arm
    from lfd.robots.katana import KATANA
    from lfd.sim.cell import Cell

    with Cell.load("katana") as cell:
        arm = Arm(cell, KATANA)
        arm.forward()
        assert np.allclose(arm.camera_pose("katana_wrist"), cell.camera_pose("katana_wrist"))
        with pytest.raises(SceneError, match="not mounted on arm"):
            arm.camera_pose("overhead")
