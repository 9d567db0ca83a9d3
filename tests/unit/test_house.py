"""The house's rules (README "Packages depend only downwards", issue 19): the table points only
downwards, every package keeps to its row (imports, launch files, package.xml), no import circle
or late import between a package's modules, the ROS side only in ros_io - and the README's table
is the one tools/house.py checks."""
import importlib.util
import os
import re
import shutil
import textwrap

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
spec = importlib.util.spec_from_file_location("house", os.path.join(ROOT, "tools", "house.py"))
house = importlib.util.module_from_spec(spec)
spec.loader.exec_module(house)


def test_the_table_points_only_downwards():
    assert house.check_table() == []


def test_every_package_keeps_to_its_row():
    problems = house.check_dependencies(ROOT)
    assert problems == [], "\n".join(problems)


def test_no_import_circle_and_no_late_import_within_a_package():
    problems = house.check_modules(ROOT)
    assert problems == [], "\n".join(problems)


def test_only_ros_io_imports_the_ros_client_library():
    problems = house.check_ros_side(ROOT)
    assert problems == [], "\n".join(problems)


def test_the_readme_table_is_the_checked_one():
    with open(os.path.join(ROOT, "README.md")) as f:
        text = f.read()
    section = text.split("### Packages depend only downwards", 1)[1].split("###", 1)[0]
    rows = [r for r in section.splitlines() if r.startswith("| ") and "`" in r.split("|")[2]]
    seen = {}
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        uses = re.findall(r"`([a-z_]+)`", cells[2])
        for pkg in re.findall(r"`([a-z_]+)`", cells[1]):
            seen[pkg] = "every" if cells[2].startswith("every") else sorted(uses)
    assert set(seen) == set(house.MAY_USE), sorted(set(seen) ^ set(house.MAY_USE))
    for pkg, uses in seen.items():
        want = sorted(house.MAY_USE[pkg])
        if uses == "every":
            floors = house.floor_of()
            assert want == sorted(p for p in house.MAY_USE if floors[p] < floors[pkg]), pkg
        else:
            assert uses == want, (pkg, uses, want)


def _package(tmp_path, name, files):
    pkg = tmp_path / "src" / name
    (pkg / "src" / name).mkdir(parents=True)
    (pkg / "package.xml").write_text(textwrap.dedent("""\
        <?xml version="1.0"?>
        <package format="2"><name>%s</name><version>0.0.1</version><description>d</description>
        <maintainer email="dev@example.org">m</maintainer><license>BSD</license>
        <buildtool_depend>catkin</buildtool_depend></package>
        """ % name))
    for rel, text in files.items():
        (pkg / "src" / name / rel).write_text(textwrap.dedent(text))
    return pkg


def test_the_checker_finds_a_circle_a_late_import_and_rospy_outside_ros_io(tmp_path):
    _package(tmp_path, "rats", {
        "__init__.py": "",
        "a.py": "from rats import b\n",
        "b.py": "import rats.a\n",
        "c.py": "def f():\n    from rats.a import x\n",
        "d.py": "import rospy\n",
        "ros_io.py": "import rospy\nfrom rats import a\n",
    })
    modules = house.check_modules(str(tmp_path))
    assert any("import circle rats.a <-> rats.b" in p for p in modules), modules
    assert any("c.py:2: late import of rats.a" in p for p in modules), modules
    ros = house.check_ros_side(str(tmp_path))
    assert len(ros) == 1 and "d.py:1: imports rospy" in ros[0], ros


def test_the_checker_refuses_an_upward_dependency(tmp_path):
    (tmp_path / "setup").mkdir()
    shutil.copy(os.path.join(ROOT, "setup", "rosdep-keys.yaml"), tmp_path / "setup")
    _package(tmp_path, "lab_sim", {"__init__.py": "import rats\n"})
    _package(tmp_path, "rats", {"__init__.py": ""})
    problems = house.check_dependencies(str(tmp_path))
    assert any("lab_sim: uses rats" in p for p in problems), problems
