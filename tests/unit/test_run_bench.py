"""The bench runner (tools/run_bench.py) and the result lines (bench/_results.py), without ROS:
fake benches in a temporary root print result lines, fail, hang or print none."""
import importlib.util
import json
import os
import shutil
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
spec = importlib.util.spec_from_file_location("run_bench", os.path.join(ROOT, "tools", "run_bench.py"))
run_bench = importlib.util.module_from_spec(spec)
spec.loader.exec_module(run_bench)
_results = run_bench._results

GOOD = '''import sys
import _results
out = _results.Emitter("good", n=_results.sized(1000, 10))
print("human table line")
out("solve time", 1.5, "us", peer="KDL", peer_value=150.0, ratio=100.0, ratio_of="peer / ours",
    goal=">= 100x", met=True)
out("success", float("nan"), "%", goal="100 %", met=False, conditions={"seed": 3})
'''
FAILING = '''import _results
_results.emit("failing", "partial", 2, "ms")
print("something broke")
raise SystemExit(3)
'''
SILENT = 'print("a bench that prints only its human table")\n'
HANGS = 'import time\nprint("starting", flush=True)\ntime.sleep(60)\n'


def make_root(tmp_path, benches):
    bench = tmp_path / "bench"
    bench.mkdir()
    shutil.copy(os.path.join(ROOT, "bench", "_results.py"), str(bench / "_results.py"))
    for name, text in benches.items():
        (bench / name).write_text(text)
    return str(tmp_path)


def test_emit_and_parse_round_trip(capsys):
    line = _results.emit("b", "fig", float("inf"), "ms", peer="p", peer_value=2, ratio=0.5, n=3)
    got = _results.parse(["noise", line, _results.TAG + " {broken", _results.TAG + " [1]"])
    assert len(got) == 1
    assert got[0]["value"] is None and got[0]["ratio"] == 0.5 and got[0]["conditions"] == {"n": 3}
    assert json.loads(capsys.readouterr().out.split(" ", 1)[1])["figure"] == "fig"


def test_sized_follows_the_quick_switch(monkeypatch):
    monkeypatch.delenv(_results.QUICK_ENV, raising=False)
    assert _results.sized(1000, 10) == 1000
    monkeypatch.setenv(_results.QUICK_ENV, "1")
    assert _results.sized(1000, 10) == 10


def test_discover_skips_helpers_and_filters(tmp_path):
    root = make_root(tmp_path, {"a_bench.py": SILENT, "b_rtt.py": SILENT})
    names = [os.path.basename(p) for p in run_bench.discover(root)]
    assert names == ["a_bench.py", "b_rtt.py"]
    assert [os.path.basename(p) for p in run_bench.discover(root, "rtt, nothing")] == ["b_rtt.py"]


def test_runner_collects_marks_failures_and_keeps_going(tmp_path):
    root = make_root(tmp_path, {"a_good.py": GOOD, "b_failing.py": FAILING, "c_silent.py": SILENT})
    out = tmp_path / "RESULTS.md"
    rc = run_bench.main(["--root", root, "--quick", "--out", str(out), "--quiet"])
    assert rc == 1  # one bench failed
    text = out.read_text()
    for key in ("CPU ", " cores", "GiB RAM", "OS ", "load average at start", "date (UTC)", "**quick**"):
        assert key in text
    # every bench ran and is marked
    assert "| a_good.py | ok | 2 | 1 / 2 |" in text
    assert "| b_failing.py | FAILED (exit 3) | 1 |" in text
    assert "| c_silent.py | ok, no result lines | 0 |" in text
    # the figure row: value, peer, ratio, goal, met and the quick size in the conditions
    assert "| solve time | 1.50 | us | KDL | 150 | 100 (peer / ours) | >= 100x | yes | n=10 |" in text
    assert "| success |  | % |  |  |  | 100 % | NO | n=10, seed=3 |" in text
    # the command that produced each bench, and the output tail of the failed / silent ones
    assert "`RATS_BENCH_QUICK=1 python bench/a_good.py`" in text
    assert "something broke" in text and "prints only its human table" in text
    assert "human table line" not in text  # a good bench's table stays on the console


def test_runner_times_out_a_hung_bench(tmp_path):
    root = make_root(tmp_path, {"hang.py": HANGS})
    out = tmp_path / "R.md"
    t0 = time.monotonic()
    rc = run_bench.main(["--root", root, "--out", str(out), "--quiet", "--timeout", "2"])
    assert rc == 1 and time.monotonic() - t0 < 30
    text = out.read_text()
    assert "TIMEOUT (2 s)" in text and "starting" in text


OTHER = '''import _results
_results.Emitter("other")("latency", 7.0, "ms", peer="stock", peer_value=14.0, ratio=2.0, ratio_of="peer / ours")
'''
CHANGED = GOOD.replace("1.5, ", "2.5, ")


def _section(text, name):
    """The lines of one bench's section (## name up to the next ## or the end)."""
    lines = text.splitlines()
    i = lines.index("## " + name)
    j = next((k for k in range(i + 1, len(lines)) if lines[k].startswith("## ")), len(lines))
    return lines[i:j]


def test_update_reruns_some_and_keeps_the_others_sections(tmp_path, monkeypatch):
    root = make_root(tmp_path, {"a_good.py": GOOD, "b_other.py": OTHER, "c_failing.py": FAILING})
    out = tmp_path / "RESULTS.md"
    assert run_bench.main(["--root", root, "--out", str(out), "--quiet"]) == 1
    first = out.read_text()
    kept_b, kept_c = _section(first, "b_other.py"), _section(first, "c_failing.py")
    # a later run on another machine, at another load and time, of one bench only, at quick sizes
    (tmp_path / "bench" / "a_good.py").write_text(CHANGED)
    monkeypatch.setattr(run_bench, "machine_info", lambda read=None: {
        "cpu": "Quiet CPU 1", "cores": 64, "ram_gib": 256.0, "os": "Test OS", "python": "3.99"})
    monkeypatch.setattr(run_bench, "load_average", lambda: (0.25, 0.5, 0.75))
    monkeypatch.setattr(run_bench, "utc_now", lambda: "2099-01-02 03:04 UTC")
    assert run_bench.main(["--root", root, "--out", str(out), "--quiet", "--only", "a_good", "--quick",
                           "--update"]) == 0
    text = out.read_text()
    # the others' sections are as they were: same lines, their own date, machine and load
    assert _section(text, "b_other.py") == kept_b and _section(text, "c_failing.py") == kept_c
    assert "something broke" in text and "Quiet CPU" not in "\n".join(kept_b)
    # the re-run one has its new figures, date, machine, load and sizes
    a = "\n".join(_section(text, "a_good.py"))
    assert "| solve time | 2.50 | us |" in a and "| solve time | 1.50" not in text
    assert "2099-01-02 03:04 UTC" in a and "0.25/0.50/0.75" in a and "Quiet CPU 1, 64 cores" in a
    assert "quick sizes" in a and "`RATS_BENCH_QUICK=1 python bench/a_good.py`" in a
    # the header names both machines and the span of dates; the summary keeps every bench in order
    assert "| machine 1 |" in text and "| machine 2 |" in text and "**quick** for a_good.py" in text
    assert ".. 2099-01-02 03:04 UTC |" in text
    rows = [l.split(" | ")[0] for l in text.splitlines() if l.startswith("| ") and ".py |" in l]
    assert rows == ["| a_good.py", "| b_other.py", "| c_failing.py"]
    # a later update of another bench keeps the first re-run's section too
    assert run_bench.main(["--root", root, "--out", str(out), "--quiet", "--only", "b_other", "--update"]) == 0
    assert "\n".join(_section(out.read_text(), "a_good.py")) == a


def test_update_adds_a_new_bench_and_starts_a_missing_file(tmp_path):
    root = make_root(tmp_path, {"a_good.py": GOOD, "b_other.py": OTHER})
    out = tmp_path / "RESULTS.md"
    assert run_bench.main(["--root", root, "--out", str(out), "--quiet", "--only", "b_other", "--update"]) == 0
    assert "## b_other.py" in out.read_text() and "## a_good.py" not in out.read_text()
    assert run_bench.main(["--root", root, "--out", str(out), "--quiet", "--only", "a_good", "--update"]) == 0
    sections = run_bench.parse_sections(out.read_text())
    assert sorted(sections) == ["a_good.py", "b_other.py"]
    assert sections["b_other.py"]["results"][0]["ratio"] == 2.0


def test_update_refuses_a_file_it_cannot_read_back(tmp_path):
    root = make_root(tmp_path, {"a_good.py": GOOD})
    out = tmp_path / "RESULTS.md"
    out.write_text("# results written by hand\n")
    assert run_bench.main(["--root", root, "--out", str(out), "--quiet", "--update"]) == 2
    assert out.read_text() == "# results written by hand\n"


def test_embedded_run_survives_comment_breakers_in_the_output():
    run = {"name": "x.py", "command": "python bench/x.py", "rc": 1, "status": "FAILED (exit 1)", "seconds": 1.0,
           "load": None, "date": "d", "machine": {}, "quick": False, "results": [],
           "tail": ["<!-- -->", "a --> b", "---", "back\\--slash"]}
    text = run_bench.render([run], "now", ["tools/run_bench.py"])
    embedded = [l for l in text.splitlines() if l.startswith(run_bench.SECTION_TAG)]
    assert len(embedded) == 1 and embedded[0].count("-->") == 1
    assert run_bench.parse_sections(text)["x.py"]["tail"] == run["tail"]


def test_machine_info_reads_the_injected_files():
    files = {"/proc/cpuinfo": "processor: 0\nmodel name\t: Test CPU 9000\n",
             "/proc/meminfo": "MemTotal:       25165824 kB\n",
             "/etc/os-release": 'PRETTY_NAME="Debian GNU/Linux 12"\n'}
    m = run_bench.machine_info(lambda p: files.get(p, ""))
    assert m["cpu"] == "Test CPU 9000" and m["ram_gib"] == 24.0 and m["os"].startswith("Debian GNU/Linux 12")
    assert m["cores"] == os.cpu_count()




def test_results_are_written_after_every_bench(tmp_path):
    """A run stopped half-way (here: the second bench looks at the file and fails) keeps the
    benches that finished before it."""
    looks = '''import os, sys
text = open(os.environ["RESULTS_OUT"]).read()
print("saw a_good section" if "## a_good.py" in text else "no a_good section")
sys.exit(0 if "| solve time | 1.50" in text else 5)
'''
    root = make_root(tmp_path, {"a_good.py": GOOD, "b_looks.py": looks})
    out = tmp_path / "RESULTS.md"
    os.environ["RESULTS_OUT"] = str(out)
    try:
        assert run_bench.main(["--root", root, "--out", str(out), "--quiet"]) == 0
    finally:
        del os.environ["RESULTS_OUT"]
    assert "| b_looks.py | ok, no result lines | 0 |" in out.read_text()


def test_jobs_from_the_cores_and_a_bench_table_in_its_section(tmp_path, monkeypatch):
    assert [run_bench.bench_jobs(c) for c in (0, 1, 2, 3, 4, 16)] == [1, 1, 1, 1, 2, 8]
    table = tmp_path / "comparison.md"
    table.write_text("# Combined\n\n| a | b |\n|---|---|\n| 1 | 2 |\n")
    tabled = ('import os, _results\nassert int(os.environ["RATS_BENCH_JOBS"]) >= 1\n'
              '_results.emit("tabled", "x", 1.0, "s")\nprint("BENCH_TABLE %s")\n' % table)
    root = make_root(tmp_path, {"tabled.py": tabled})
    out = tmp_path / "RESULTS.md"
    monkeypatch.delenv(run_bench.JOBS_ENV, raising=False)
    assert run_bench.main(["--root", root, "--out", str(out), "--quiet"]) == 0
    text = out.read_text()
    assert "**Combined**\n\n| a | b |\n|---|---|\n| 1 | 2 |" in text
    # embedded in the section, so --update keeps the table of a bench it does not re-run
    assert run_bench.parse_sections(out.read_text())["tabled.py"]["tables"][0][1][0] == "# Combined"
    assert run_bench.tables(["BENCH_TABLE /no/such/file", "other"]) == []
