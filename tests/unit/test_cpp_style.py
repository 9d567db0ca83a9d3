"""One C++ style (issue 19): every tracked .cpp/.h/.hpp is as clang-format makes it with the root
.clang-format (the ROS style: Allman braces, 2-space indent, 120 columns).

Pinned to Debian 12's clang-format 14 (setup/debian-packages.txt): another major version lays out
some constructs differently, so its verdict would not be the one the tree was formatted with."""
import os
import re
import shutil
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MAJOR = 14
EXTENSIONS = (".cpp", ".h", ".hpp")


def clang_format():
    """The clang-format binary of version MAJOR (clang-format-14 first, then clang-format)."""
    for name in ("clang-format-%d" % MAJOR, "clang-format"):
        path = shutil.which(name)
        if path:
            out = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30).stdout
            m = re.search(r"version (\d+)\.", out)
            if m and int(m.group(1)) == MAJOR:
                return path
    pytest.fail("clang-format %d is not installed (Debian 12's clang-format package, setup/debian-packages.txt: "
                "run 'make setup')" % MAJOR)


def cpp_files():
    out = subprocess.run(["git", "-C", ROOT, "ls-files", "-z"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return sorted(f for f in out.stdout.split("\0") if f.endswith(EXTENSIONS))


def test_every_cpp_file_is_clang_formatted():
    files = cpp_files()
    assert any(f.startswith("src/rats_ik/") for f in files) and any(f.startswith("src/rats_perception/") for f in files)
    tool = clang_format()
    bad = []
    for f in files:
        proc = subprocess.run([tool, "--dry-run", "--Werror", "--style=file", f], cwd=ROOT, capture_output=True,
                              text=True, timeout=60)
        if proc.returncode != 0:
            bad.append(f)
    assert not bad, ("%d C++ file(s) differ from clang-format %d with the root .clang-format; run "
                     "clang-format -i on them:\n  %s" % (len(bad), MAJOR, "\n  ".join(bad)))
