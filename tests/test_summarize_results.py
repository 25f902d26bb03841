"""The CI's count (tests/summarize_results.py) sees a test node's error that rostest's own
result file reports as a pass, counts each test once, and counts a node with no result."""
import os
import subprocess
import sys

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "summarize_results.py")


def case(name, inner=""):
    return '<testcase classname="c" name="%s">%s</testcase>' % (name, inner)


def write(path, *cases):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as stream:
        stream.write('<?xml version="1.0"?><testsuite>%s</testsuite>' % "".join(cases))


def summary(results):
    result = subprocess.run([sys.executable, SCRIPT, str(results)], capture_output=True,
                            text=True)
    return result.returncode, result.stdout.strip().splitlines()


def test_an_error_inside_a_passing_rostest_counts_as_failed(tmp_path):
    # rostest's file: the node "passed"; the node's own file: one test passed, one raised.
    write(str(tmp_path / "pkg" / "rostest-test_node.xml"), case("testcheck_node"))
    write(str(tmp_path / "pkg" / "rosunit-check_node.xml"), case("test_a"),
          case("test_b", '<error message="TypeError"/>'))
    write(str(tmp_path / "pkg" / "gtest-core.xml"), case("A"), case("B"))
    code, lines = summary(tmp_path)
    assert lines[-1] == "3 passed, 1 failed" and code == 1, lines
    assert any("test_b" in line for line in lines), lines


def test_a_rostest_node_without_results_counts_as_failed_and_passes_count_once(tmp_path):
    write(str(tmp_path / "pkg" / "rostest-test_crash.xml"),
          case("testcrash", '<failure message="did not generate test results"/>'))
    write(str(tmp_path / "pkg" / "rostest-test_ok.xml"), case("testok"))
    write(str(tmp_path / "pkg" / "rosunit-ok.xml"), case("test_one"))
    code, lines = summary(tmp_path)
    assert lines[-1] == "1 passed, 1 failed" and code == 1, lines
    write(str(tmp_path / "pkg" / "rostest-test_crash.xml"), case("testcrash"))
    write(str(tmp_path / "pkg" / "rosunit-crash.xml"), case("test_two"))
    assert summary(tmp_path) == (0, ["2 passed, 0 failed"])
