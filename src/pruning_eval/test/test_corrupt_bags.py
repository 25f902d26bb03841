"""Truncated or corrupt trial bags (docs/bad_input.md: "truncated or corrupt bag -> analysis reports
it and still analyses the rest"). Every corruption is made here from a good bag (trial_bag_fixture):
the test parses the bag's records (format 2.0) to aim each corruption at a known part of the
file (the file header, a chunk's connection and message records, the chunk's index records,
the connection and chunk-info records at the end), so it does not depend on what the good
bag holds. Each corrupt bag either is a BagProblem or still reads into figures; no other
exception may come out, and a run folder with good and corrupt bags still gets its report."""
import collections
import json
import os
import random
import struct
import subprocess
import sys

import pytest
import rosbag

from pruning_eval import bag_reader, report

TEST_DIR = os.path.dirname(os.path.abspath(__file__))
WORKSPACE = os.path.dirname(os.path.dirname(os.path.dirname(TEST_DIR)))
sys.path.insert(0, TEST_DIR)
from trial_bag_fixture import write_trial_bag  # noqa: E402

MAGIC = b"#ROSBAG V2.0\n"
(OP_MSG_DATA, OP_FILE_HEADER, OP_INDEX_DATA, OP_CHUNK, OP_CHUNK_INFO,
 OP_CONNECTION) = 2, 3, 4, 5, 6, 7

Record = collections.namedtuple("Record", "pos op fields data_start data_len")
# fields: name -> (offset of the value in the file, value bytes). A connection record's data
# is a header too (topic, type, md5sum, message_definition, ...).


def _fields(blob, start, end):
    """The name=value fields of a record header in blob[start:end]: name -> (offset, value)."""
    p, fields = start, {}
    while p < end:
        field_len, = struct.unpack_from("<I", blob, p)
        name, _, value = bytes(blob[p + 4:p + 4 + field_len]).partition(b"=")
        fields[name] = (p + 4 + len(name) + 1, value)
        p += 4 + field_len
    return fields


def _records(blob, start, end):
    """The records in blob[start:end] (offsets are offsets in blob)."""
    pos = start
    while pos + 4 <= end:
        header_len, = struct.unpack_from("<I", blob, pos)
        fields = _fields(blob, pos + 4, pos + 4 + header_len)
        data_len, = struct.unpack_from("<I", blob, pos + 4 + header_len)
        yield Record(pos, fields[b"op"][1][0], fields, pos + 8 + header_len, data_len)
        pos += 8 + header_len + data_len


class Layout:
    """Where the parts of a good bag lie."""

    def __init__(self, data):
        assert data.startswith(MAGIC), "not a bag of format 2.0"
        top = list(_records(data, len(MAGIC), len(data)))
        self.file_header = top[0]
        assert self.file_header.op == OP_FILE_HEADER
        self.index_pos, = struct.unpack("<Q", self.file_header.fields[b"index_pos"][1])
        self.chunks = [r for r in top if r.op == OP_CHUNK]
        self.index_data = [r for r in top if r.op == OP_INDEX_DATA]
        self.end_connections = [r for r in top if r.op == OP_CONNECTION and r.pos >= self.index_pos]
        self.chunk_infos = [r for r in top if r.op == OP_CHUNK_INFO]
        # A chunk's own records (connections, then messages) when it is not compressed.
        self.inner = []
        for chunk in self.chunks:
            if chunk.fields[b"compression"][1] == b"none":
                self.inner += list(_records(data, chunk.data_start,
                                            chunk.data_start + chunk.data_len))
        self.messages = [r for r in self.inner if r.op == OP_MSG_DATA]
        self.chunk_connections = [r for r in self.inner if r.op == OP_CONNECTION]
        self.topic_of = {
            struct.unpack("<I", r.fields[b"conn"][1])[0]: r.fields[b"topic"][1].decode()
            for r in self.end_connections}


def _overwrite(data, offset, new):
    blob = bytearray(data)
    blob[offset:offset + len(new)] = new
    return bytes(blob)


def _flip(data, low, high, count, seed):
    rng = random.Random(seed)
    blob = bytearray(data)
    for _ in range(count):
        blob[rng.randrange(low, high)] ^= rng.randrange(1, 256)
    return bytes(blob)


def _message_of(layout, topic):
    return next(r for r in layout.messages
                if layout.topic_of[struct.unpack("<I", r.fields[b"conn"][1])[0]] == topic)


def corruptions(data):
    """name -> (bytes, sure): sure means no reader can make a trial of it (it must be a
    BagProblem); the others may happen to leave a readable bag."""
    layout = Layout(data)
    assert layout.messages and layout.end_connections and layout.chunk_infos, \
        "the good bag must have an uncompressed chunk, connection and chunk-info records"
    n = len(data)
    rng = random.Random(1234)
    out = {
        "truncated_10pc": (data[:n // 10], True),
        "truncated_50pc": (data[:n // 2], True),
        "truncated_90pc": (data[:n * 9 // 10], True),
        "truncated_before_index": (data[:layout.index_pos - 1], True),
        "truncated_at_index": (data[:layout.index_pos], True),
        "truncated_last_byte": (data[:-1], True),
        "zero_length": (b"", True),
        "random_bytes": (bytes(rng.randrange(256) for _ in range(n)), True),
        "random_after_magic": (MAGIC + bytes(rng.randrange(256) for _ in range(n - len(MAGIC))),
                               True),
        # The file header's index position pointing into the chunk.
        "file_header_index_pos": (_overwrite(data, layout.file_header.fields[b"index_pos"][0],
                                             struct.pack("<Q", layout.chunks[0].data_start + 7)),
                                  True),
    }
    for seed in range(4):  # bytes flipped in the connection and chunk-info records at the end
        out["index_flipped_%d" % seed] = (_flip(data, layout.index_pos, n, 24, seed), False)
    # Bytes flipped in the chunks' index records (message times and offsets).
    index = layout.index_data[0]
    out["chunk_index_flipped"] = (_flip(data, index.data_start, index.data_start + index.data_len,
                                        12, 5), False)
    # An index record's first message offset pointing into the middle of a message.
    out["chunk_index_offset"] = (_overwrite(data, index.data_start + 8, struct.pack("<I", 3)), True)
    # A message's data all 0xff: a header's seq, stamp and a string length of 4 GB (its
    # deserialization fails); the first message, one in the middle, the last one.
    for name, record in (("first", layout.messages[0]),
                         ("middle", layout.messages[len(layout.messages) // 2]),
                         ("last", layout.messages[-1])):
        out["message_data_ff_" + name] = (_overwrite(data, record.data_start,
                                                     b"\xff" * record.data_len), False)
    # The servo state every trial needs, its data overwritten (the analysis cannot do without).
    servo = _message_of(layout, bag_reader.SERVO_STATE)
    out["servo_state_data_ff"] = (_overwrite(data, servo.data_start, b"\xff" * servo.data_len),
                                  True)
    # A known string in a message (a frame id, with its length in front) gets a huge length.
    found = None
    for record in layout.messages:
        for frame in (bag_reader.CAMERA_FRAME, bag_reader.WORLD_FRAME, bag_reader.TCP_FRAME):
            pattern = struct.pack("<I", len(frame)) + frame.encode()
            at = data.find(pattern, record.data_start, record.data_start + record.data_len)
            if at >= 0:
                found = at
                break
        if found is not None:
            break
    if found is not None:
        out["message_string_length"] = (_overwrite(data, found, struct.pack("<I", 0x7ffffff0)),
                                        False)
    # A message record whose connection id no connection record has.
    out["message_unknown_connection"] = (_overwrite(data, servo.fields[b"conn"][0],
                                                    struct.pack("<I", 0x7ffffff0)), True)
    # A message record whose op code is not a message's.
    out["message_op_code"] = (_overwrite(data, servo.fields[b"op"][0], b"\x09"), True)
    # Header intact, a connection record corrupted: the ones at the end (read when the bag is
    # opened), its type, its message definition, its md5sum, its header length; and one in
    # the chunk. Bytes that are not UTF-8 (rosbag fails to open the bag) ...
    conn = layout.end_connections[0]
    conn_data = _fields(data, conn.data_start, conn.data_start + conn.data_len)
    for field in (b"type", b"message_definition", b"md5sum"):
        offset, value = conn_data[field]
        garbage = bytes(rng.choice(b"!@#$%^&*(){}[]<>?|~\x80\xff") for _ in range(len(value)))
        out["connection_%s_binary" % field.decode()] = (_overwrite(data, offset, garbage), False)
    # ... and text (it opens; the messages of that connection cannot be read). Those of the
    # servo states, which every trial needs.
    servo_conn = next(r for r in layout.end_connections
                      if r.fields[b"topic"][1].decode() == bag_reader.SERVO_STATE)
    servo_data = _fields(data, servo_conn.data_start, servo_conn.data_start + servo_conn.data_len)
    definition_at, definition = servo_data[b"message_definition"]
    md5_at, md5 = servo_data[b"md5sum"]
    text = bytes(rng.choice(b"abc XYZ=#[]\n") for _ in range(len(definition)))
    fresh_md5 = b"%032x" % rng.getrandbits(128)
    # A garbage definition under an md5sum no class has: rosbag builds a class without fields.
    out["connection_definition_text"] = (_overwrite(_overwrite(data, definition_at, text), md5_at,
                                                    fresh_md5), True)
    # The md5sum alone: the class built from the (good) definition has another md5sum.
    out["connection_md5sum_text"] = (_overwrite(data, md5_at, fresh_md5), True)
    # The definition alone: rosbag uses the class it built for that md5sum from an earlier bag
    # of the process if there is one (then the bag reads), else builds one without fields.
    out["connection_definition_only"] = (_overwrite(data, definition_at, text), False)
    # Every connection's type renamed to one no package has (same length): rosbag then builds
    # the classes from the bag's own definitions, the bag may still read.
    blob = data
    for record in layout.end_connections:
        offset, value = _fields(data, record.data_start,
                                record.data_start + record.data_len)[b"type"]
        blob = _overwrite(blob, offset, b"x" * (len(value) - 2) + b"/y")
    out["connection_types_unknown"] = (blob, False)
    out["connection_header_length"] = (_overwrite(data, conn.pos, struct.pack("<I", 0x7ffffff0)),
                                       True)
    inner = layout.chunk_connections[0]
    out["chunk_connection_flipped"] = (_flip(data, inner.pos, inner.data_start + inner.data_len,
                                             16, 7), False)
    # Random bytes flipped anywhere in a chunk.
    chunk = layout.chunks[0]
    for seed in range(6):
        out["chunk_flipped_%d" % seed] = (_flip(data, chunk.data_start,
                                                chunk.data_start + chunk.data_len, 8, 100 + seed),
                                          False)
    return out


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A run folder: two good bags and every corrupt one; returns (folder, {name: sure})."""
    folder = tmp_path_factory.mktemp("corrupt_run")
    bags = folder / "bags"
    bags.mkdir()
    write_trial_bag(str(bags / "trial_000.bag"))
    write_trial_bag(str(bags / "trial_001.bag"))
    data = (bags / "trial_000.bag").read_bytes()
    sure = {}
    for name, (blob, is_sure) in corruptions(data).items():
        (bags / ("bad_%s.bag" % name)).write_bytes(blob)
        sure["bad_%s.bag" % name] = is_sure
    return folder, sure


def _outcome(path):
    """'problem: ...' or 'figures'; any other exception propagates (a failure)."""
    try:
        bag_reader.analyse_bag(path)
    except bag_reader.BagProblem as problem:
        return "problem: %s" % problem
    return "figures"


def test_the_layout_parser_finds_the_parts_of_a_good_bag(tmp_path):
    path = str(tmp_path / "good.bag")
    write_trial_bag(path)
    data = open(path, "rb").read()
    layout = Layout(data)
    connections, = struct.unpack("<I", layout.file_header.fields[b"conn_count"][1])
    chunks, = struct.unpack("<I", layout.file_header.fields[b"chunk_count"][1])
    assert len(layout.end_connections) == connections and len(layout.chunk_infos) == chunks
    assert layout.end_connections[0].pos == layout.index_pos
    assert bag_reader.SERVO_STATE in layout.topic_of.values()
    assert bag_reader.analyse_bag(path)  # the good bag itself reads


def test_every_corrupt_bag_is_a_bag_problem_or_still_reads(run):
    folder, sure = run
    outcomes = {name: _outcome(str(folder / "bags" / name)) for name in sorted(sure)}
    for name, outcome in outcomes.items():
        if sure[name]:
            assert outcome.startswith("problem: "), (name, outcome)
        if outcome.startswith("problem: "):
            assert name in outcome, (name, outcome)  # the problem names the bag
    # The corruptions that fail while reading say how (the exception class and its message).
    assert "KeyError" in outcomes["bad_message_unknown_connection.bag"]
    assert "ROSBagFormatException" in outcomes["bad_message_op_code.bag"]
    assert "DeserializationError" in outcomes["bad_servo_state_data_ff.bag"]
    print("\n".join("%s: %s" % item for item in outcomes.items()))


@pytest.mark.parametrize("name", ["bad_message_unknown_connection.bag",
                                  "bad_servo_state_data_ff.bag",
                                  "bad_zero_length.bag", "bad_truncated_90pc.bag"])
def test_a_bag_that_cannot_be_read_is_a_bag_problem_with_the_reason(run, name):
    folder, _ = run
    path = str(folder / "bags" / name)
    with pytest.raises(bag_reader.BagProblem, match=r"^cannot read .*%s: \w+: " % name):
        bag_reader.analyse_bag(path)


def test_a_corrupt_message_definition_does_not_spoil_the_good_bags_read_after_it(run):
    folder, _ = run
    rosbag.bag._message_types.clear()  # as in a fresh process: no class built yet
    with pytest.raises(bag_reader.BagProblem, match="does not match its md5sum"):
        bag_reader.analyse_bag(str(folder / "bags" / "bad_connection_definition_only.bag"))
    assert bag_reader.analyse_bag(str(folder / "bags" / "trial_000.bag"))


def _unreadable(folder, sure):
    return sorted(name for name in sure if _outcome(str(folder / "bags" / name)) != "figures")


def test_the_report_analyses_the_good_bags_and_lists_every_bad_one(run, tmp_path):
    folder, sure = run
    unreadable = _unreadable(folder, sure)
    out = tmp_path / "report"
    summary = report.write_report(str(folder), out_dir=str(out), progress=False, title="corrupt")
    assert summary["bags_found"] == len(sure) + 2
    assert summary["total_trials"] == len(sure) + 2 - len(unreadable)
    skipped = summary["bags_skipped"]
    assert len(skipped) == len(unreadable)
    for name in unreadable:
        entries = [entry for entry in skipped if name in entry]
        assert len(entries) == 1, (name, skipped)
        assert entries[0].split(name, 1)[1].strip(" :"), entries[0]  # a reason after the name
    assert all(name not in entry
               for entry in skipped for name in ("trial_000.bag", "trial_001.bag"))
    for artefact in ("report.md", "trials.csv", "summary.json"):
        assert (out / artefact).stat().st_size > 0, artefact
    assert json.loads((out / "summary.json").read_text())["bags_skipped"] == skipped
    assert len((out / "trials.csv").read_text().splitlines()) == summary["total_trials"] + 1
    markdown = (out / "report.md").read_text()
    assert "Skipped bags" in markdown and all(name in markdown for name in unreadable)


def test_a_bug_in_the_analysis_of_one_bag_does_not_lose_the_report(tmp_path, monkeypatch):
    for index in range(4):
        write_trial_bag(str(tmp_path / ("trial_%03d.bag" % index)))
    analyse = bag_reader.analyse_bag

    def analyse_with_a_bug(path, trial_index=0):
        if path.endswith("trial_001.bag"):
            raise ZeroDivisionError("float division by zero")
        if path.endswith("trial_002.bag"):  # a problem whose text does not name the bag
            raise bag_reader.BagProblem("no ground truth")
        return analyse(path, trial_index=trial_index)

    monkeypatch.setattr(bag_reader, "analyse_bag", analyse_with_a_bug)
    summary = report.write_report(str(tmp_path), out_dir=str(tmp_path / "report"), progress=False)
    assert summary["total_trials"] == 2
    assert summary["bags_skipped"] == [
        "%s: analysis failed: ZeroDivisionError: float division by zero"
        % (tmp_path / "trial_001.bag"),
        "%s: no ground truth" % (tmp_path / "trial_002.bag")]
    assert (tmp_path / "report" / "report.md").stat().st_size > 0


def _analyze_bags_command():
    relay = os.path.join(WORKSPACE, "devel", "lib", "pruning_eval", "analyze_bags")
    script = relay if os.path.isfile(relay) else os.path.join(WORKSPACE, "src", "pruning_eval",
                                                              "scripts", "analyze_bags")
    # This interpreter: the one with ROS (a script's python3 shebang may find another one).
    return [sys.executable, script]


def test_the_analyze_bags_script_reports_the_bad_bags_and_exits_0(run, tmp_path):
    folder, sure = run
    unreadable = _unreadable(folder, sure)
    out = tmp_path / "report"
    result = subprocess.run(_analyze_bags_command()
                            + [str(folder), "--out", str(out), "--title", "corrupt"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    skipped_lines = [line for line in result.stderr.splitlines() if line.startswith("skipped: ")]
    for name in unreadable:
        assert any(name in line for line in skipped_lines), (name, result.stderr[-3000:])
    # A bag whose only corruption is its message definition may read here and not in a fresh
    # process (rosbag's classes by md5sum): a skipped bag is a bad one, the good ones are read.
    named = [name for name in sure if any(name in line for line in skipped_lines)]
    assert len(named) == len(skipped_lines), skipped_lines
    assert not any("trial_00" in line for line in skipped_lines), skipped_lines
    assert "analysed %d of %d bags" % (len(sure) + 2 - len(named), len(sure) + 2) in result.stdout
    for artefact in ("report.md", "trials.csv", "summary.json"):
        assert (out / artefact).stat().st_size > 0, artefact


def test_the_analyze_bags_script_exits_1_when_no_bag_could_be_analysed(tmp_path):
    (tmp_path / "bad.bag").write_bytes(b"")
    result = subprocess.run(_analyze_bags_command() + [str(tmp_path), "--no-progress"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "Traceback" not in result.stderr and "bad.bag" in result.stderr
