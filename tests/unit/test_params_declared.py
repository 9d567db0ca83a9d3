"""One way in per parameter (issue 19 item 3): each node's ~params are declared once, in its
package's config/<node>.yaml (default as the value, unit in the comment; ros_helpers.params reads
it), the code takes its defaults from there, and no code reads a private parameter past the
declaration (a raw ``get_param("~name", inline default)``)."""
import ast
import glob
import os

import pytest

from ros_helpers import params

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SRC = os.path.join(ROOT, "src")


def node_declarations():
    """(package, node, path) of every config/<node>.yaml whose node is in the package's nodes/."""
    out = []
    for path in sorted(glob.glob(os.path.join(SRC, "*", "config", "*.yaml"))):
        pkg_dir = os.path.dirname(os.path.dirname(path))
        node = os.path.basename(path)[:-5]
        if os.path.exists(os.path.join(pkg_dir, "nodes", node)) or node in SHARED:
            out.append((os.path.basename(pkg_dir), node, path))
    return out


# declarations several nodes read beside their own: every member node (rats), every arm member and
# rats_core's handover step (rats_youbot), and the negotiation's constants the step completes
SHARED = ("member_runtime", "arm_driver", "arm", "arm_member", "pickup", "handover", "negotiation")


@pytest.mark.parametrize("pkg,node,path", node_declarations(), ids=lambda v: str(v).split("/")[-1])
def test_every_declaration_names_its_units(pkg, node, path):
    with open(path) as f:
        decl = params.read_declarations(f.read(), path)   # ValueError names a parameter without a unit
    assert decl, "%s declares nothing" % path


def test_the_protocol_constants_are_the_declared_defaults():
    """rats.names' heartbeat period and loss time are the protocol's; the declarations default to
    them (a change of one without the other fails here)."""
    from rats import names
    from rats.ros_io.core_node import CORE_DEFAULTS
    from rats.ros_io.member_runtime import RUNTIME_DEFAULTS
    assert CORE_DEFAULTS["lost_after"] == RUNTIME_DEFAULTS["core_timeout"] == names.LOST_AFTER_S
    assert RUNTIME_DEFAULTS["heartbeat_period"] == names.HEARTBEAT_PERIOD_S


def test_the_arm_watchers_velocity_is_the_arms_limit():
    """config/arm.yaml's velocity (rad/s, for the motion timeout) is the youBot arm's joint limit
    (youbot_lab_description's velocity_limit, SPEC §2)."""
    from rats_youbot import arm
    assert arm.WATCHER_DEFAULTS["velocity"] == arm.VELOCITY_LIMIT


def test_the_handover_finger_width_is_the_grippers():
    """config/handover.yaml's finger_width (m, where the receiver may grasp) is one finger of the
    youBot gripper along the tool x (youbot_lab_description.urdf.FINGER_SIZE)."""
    from rats_youbot import handover
    from youbot_lab_description.urdf import FINGER_SIZE
    assert handover.HANDOVER_DEFAULTS["finger_width"] == FINGER_SIZE[0]


def test_the_handover_step_and_the_negotiation_share_their_keys():
    """The negotiation's defaults of the keys the handover step sets are the step's (config/handover.yaml,
    rats_core's ~handover/<key>); its other constants are config/negotiation.yaml's."""
    from rats_youbot import handover, negotiation
    neg, step = negotiation.NEGOTIATION_DEFAULTS, handover.HANDOVER_DEFAULTS
    assert neg["rule"] == step["negotiation"]
    assert {k: neg[k] for k in negotiation.STEP_KEYS} == {k: step[k] for k in negotiation.STEP_KEYS}
    assert set(neg) == {"rule"} | set(negotiation.STEP_KEYS) | set(params.declared("rats_youbot", "negotiation"))


def raw_private_reads(path):
    """(line, text) of every ``get_param`` / ``has_param`` call whose name is a literal "~..."
    (alone or as the left of a ``+``): a private parameter read past the declaration."""
    with open(path, encoding="utf-8") as f:
        tree = ast.parse(f.read(), filename=path)
    out = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr in ("get_param", "get_param_cached") and node.args):
            continue
        name = node.args[0]
        while isinstance(name, ast.BinOp):
            name = name.left
        if isinstance(name, ast.Constant) and isinstance(name.value, str) and name.value.startswith("~"):
            out.append((node.lineno, ast.unparse(node)))
    return out


def package_code():
    for pkg_dir in sorted(glob.glob(os.path.join(SRC, "*"))):
        if os.path.basename(pkg_dir) == "ros_helpers":   # the loader itself
            continue
        files = glob.glob(os.path.join(pkg_dir, "src", "**", "*.py"), recursive=True)
        files += [f for f in glob.glob(os.path.join(pkg_dir, "nodes", "*")) if os.path.isfile(f)]
        yield from sorted(files)


def test_no_private_parameter_is_read_past_its_declaration():
    found = ["%s:%d: %s" % (os.path.relpath(path, ROOT), line, text)
             for path in package_code() for line, text in raw_private_reads(path)]
    assert not found, "read through ros_helpers.ros_io.load_params(<declared defaults>) instead:\n" + "\n".join(found)


def test_the_loader_reads_namespaces_flow_mappings_and_refuses_a_missing_unit():
    text = "a: 1.5  # s\nbase:\n  v_max: 0.25  # m/s\ncolor: {h: [1, 2]}  # (hsv)\n"
    assert params.read_declarations(text) == {"a": (1.5, "s"), "base/v_max": (0.25, "m/s"),
                                              "color": ({"h": [1, 2]}, "(hsv)")}
    with pytest.raises(ValueError, match="b has no unit"):
        params.read_declarations("a: 1  # s\nb: 2\n")
    with pytest.raises(ValueError, match="mapping"):
        params.read_declarations("- 1\n")
