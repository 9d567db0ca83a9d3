"""run_member's main refuses a bad member id with a clear message before it touches ROS (no master)."""
from rats.ros_io.member_runtime import run_member
from rats.toy import ToyMember


def test_bad_name_remap_is_refused_clearly(capsys):
    # "Alpha" is a valid ROS node name but not a RATS id: the core would refuse every registration
    assert run_member(ToyMember, ["toy_member", "__name:=Alpha"]) == 2
    err = capsys.readouterr().err
    assert "'Alpha'" in err and "[a-z][a-z0-9_]*" in err
