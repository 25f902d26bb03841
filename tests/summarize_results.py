#!/usr/bin/env python3
"""Counts JUnit XML results of every runner and prints "N passed, N failed" last.

catkin writes gtest-*.xml, and for each rostest a rostest-*.xml (one case per test node) and
each node's own rosunit-*.xml (its test cases); pytest and the integration rostests write their
own files. A test node's cases are counted from its rosunit-*.xml: rostest-*.xml says "passed"
for a node whose unittest raised an error (only the rosunit file has it), so it counts only
its failures (a node that crashed or wrote no result), never its passes. A file that cannot be
parsed counts as a failure: a crashed runner must not look like a pass.
"""
import os
import sys
import xml.etree.ElementTree as ET


def count(path):
    """(passed, failed, skipped, failure descriptions) of one JUnit file."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as error:
        return 0, 1, 0, ["%s: unreadable result file (%s)" % (path, error)]
    passed = failed = skipped = 0
    failures = []
    for case in root.iter("testcase"):
        name = "%s.%s" % (case.get("classname", ""), case.get("name", ""))
        if case.find("failure") is not None or case.find("error") is not None:
            failed += 1
            failures.append("%s (%s)" % (name, os.path.relpath(path)))
        elif case.find("skipped") is not None:
            skipped += 1
        else:
            passed += 1
    return passed, failed, skipped, failures


def main(results_dir):
    totals = [0, 0, 0]
    failures = []
    for directory, _, files in sorted(os.walk(results_dir)):
        for name in sorted(files):
            if not name.endswith(".xml"):
                continue
            passed, failed, skipped, messages = count(os.path.join(directory, name))
            if name.startswith("rostest-"):
                passed = skipped = 0  # the nodes' cases are in their rosunit-*.xml
            totals[0] += passed
            totals[1] += failed
            totals[2] += skipped
            failures += messages
    for message in failures:
        print("FAILED: " + message)
    if sum(totals) == 0:
        print("no test result was found under %s" % results_dir)
        totals[1] = 1
    line = "%d passed, %d failed" % (totals[0], totals[1])
    if totals[2]:
        line += ", %d skipped" % totals[2]
    print(line)
    return 1 if totals[1] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "build/test_results"))
