#!/usr/bin/env python3
"""Interoperability check of an lfd run log and its exports with the official readers.

Run by tools/tests/cli/export.rs inside the venv of tools/interop/venv.sh (pinned PyPI `mcap`
and `mcap-protobuf-support`). It reads, with those readers only:

* the run log (--log, optional): every message of every channel; log time = publish time; the
  per-channel counts equal the summary's statistics; the MCAP sequence and log time of every
  event equal the seq and sim time of the same event in the JSONL export;
* the JSONL export (--jsonl): one event per line, seq 0..N-1;
* the CSV export (--csv): index.csv and every file with the csv module; row counts add up to N
  and match the JSONL's count of each event type; every row has the header's width;
* the Foxglove export (--foxglove): every message decoded (protobuf through
  mcap-protobuf-support, json through json.loads); the expected schema per topic; log time =
  publish time = every typed timestamp in the message (or `sim_time_ns` of a JSON message);
  the message counts that follow from the events (1 kHz channels = one message per event,
  the 100 Hz view channels = the decimation rule); the /tf tree composed from the root puts
  `tool_point` where the world's `tool_in_world_m` is (the arm's FK from the log's URDF).

Prints a JSON report; exits 1 with every failure listed.
"""

import argparse
import csv
import json
import sys
from collections import Counter, defaultdict

from mcap.decoder import DecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory

VIEW_PERIOD_NS = 10_000_000  # tools/src/export/foxglove.rs VIEW_RATE_HZ = 100

EXPECTED_SCHEMA = {
    "/tf": "foxglove.FrameTransforms",
    "/joint_states": "foxglove.JointStates",
    "/scene/arm": "foxglove.SceneUpdate",
    "/scene/objects": "foxglove.SceneUpdate",
    "/scene/vegetable": "foxglove.SceneUpdate",
    "/scene/demonstrator": "foxglove.SceneUpdate",
    "/scene/contact": "foxglove.SceneUpdate",
    "/log": "foxglove.Log",
    "/plot/contact": "lfd.plot.Contact",
    "/plot/wrench": "lfd.plot.Wrench",
    "/plot/command": "lfd.plot.Command",
    "/plot/peeled": "lfd.plot.Peeled",
    "/plot/q": "lfd.plot.QUpdate",
    "/plot/attempt": "lfd.plot.Attempt",
}

# Foxglove channels with exactly one message per event of a type.
ONE_PER_EVENT = {
    "/joint_states": "WorldStepped",
    "/plot/contact": "WorldStepped",
    "/plot/wrench": "WrenchSampled",
    "/plot/command": "SkillCommanded",
    "/plot/peeled": "ScenePerceived",
    "/plot/q": "QUpdated",
    "/plot/attempt": "AttemptEvaluated",
}

failures = []


def fail(msg):
    failures.append(msg)


class JsonDecoderFactory(DecoderFactory):
    def decoder_for(self, message_encoding, schema):
        if message_encoding == "json":
            return lambda data: json.loads(data)
        return None


def ts_ns(t):
    return t.seconds * 1_000_000_000 + t.nanos


def read_jsonl(path):
    events = []
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            env = json.loads(line)
            if set(env) != {"seq", "sim_time_ns", "event"} or len(env["event"]) != 1:
                fail(f"{path}:{n}: not an Envelope: {line[:120]}")
                continue
            events.append((env["seq"], env["sim_time_ns"], next(iter(env["event"]))))
    for i, (seq, _, _) in enumerate(events):
        if seq != i:
            fail(f"{path}: line {i + 1} has seq {seq}, expected {i}")
            break
    return events


def check_log(path, events):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None:
            fail(f"{path}: no summary")
            return {}
        counts = Counter()
        by_seq = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            counts[channel.topic] += 1
            if message.log_time != message.publish_time:
                fail(f"{path}: {channel.topic}: log time {message.log_time} != publish time {message.publish_time}")
            if schema.encoding != "bincode" or channel.message_encoding != "bincode":
                fail(f"{path}: {channel.topic}: encoding {schema.encoding}/{channel.message_encoding}")
            if channel.topic != "/snapshot":
                by_seq[message.sequence] = message.log_time
        stats = summary.statistics
        for cid, ch in summary.channels.items():
            want = stats.channel_message_counts.get(cid, 0)
            if counts[ch.topic] != want:
                fail(f"{path}: {ch.topic}: read {counts[ch.topic]} messages, statistics say {want}")
        if len(by_seq) != len(events):
            fail(f"{path}: {len(by_seq)} events, the JSONL has {len(events)}")
        for seq, t, name in events:
            if by_seq.get(seq) != t:
                fail(f"{path}: seq {seq} ({name}): log time {by_seq.get(seq)} != JSONL sim time {t}")
                break
        meta = {m.name for m in reader.iter_metadata()}
        if "lfd.run" not in meta:
            fail(f"{path}: no lfd.run metadata")
        attachments = [a.name for a in reader.iter_attachments()]
        if not attachments:
            fail(f"{path}: no attachments (the scenario sources)")
    return {"channels": dict(sorted(counts.items())), "attachments": attachments}


def check_csv(d, events):
    want = Counter(name for _, _, name in events)
    with open(f"{d}/index.csv", newline="", encoding="utf-8") as f:
        index = list(csv.DictReader(f))
    total = 0
    seqs = []
    files = {}
    for row in index:
        path = f"{d}/{row['file']}"
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
        header, data = rows[0], rows[1:]
        for col in ("seq", "sim_time_ns", "sim_time_s"):
            if col not in header:
                fail(f"{path}: no column {col}")
        width = len(header)
        for i, r in enumerate(data):
            if len(r) != width:
                fail(f"{path}: row {i + 2} has {len(r)} fields, the header {width}")
                break
        if len(data) != int(row["rows"]):
            fail(f"{path}: {len(data)} rows, index.csv says {row['rows']}")
        if len(data) != want[row["event"]]:
            fail(f"{path}: {len(data)} rows, the JSONL has {want[row['event']]} {row['event']}")
        si = header.index("seq")
        seqs.extend(int(r[si]) for r in data)
        total += len(data)
        files[row["file"]] = {"rows": len(data), "columns": width}
    if sorted(seqs) != list(range(len(events))):
        fail(f"{d}: the CSV rows' seqs are not exactly 0..{len(events) - 1}")
    if total != len(events):
        fail(f"{d}: {total} rows in all, {len(events)} events")
    with open(f"{d}/log.csv", newline="", encoding="utf-8") as f:
        log = list(csv.DictReader(f))[0]
    if int(log["events"]) != len(events):
        fail(f"{d}/log.csv: events {log['events']} != {len(events)}")
    try:
        import pandas  # noqa: F401  (optional: the csv module is the check)

        df = pandas.read_csv(f"{d}/world_stepped.csv")
        if len(df) != want["WorldStepped"]:
            fail(f"pandas: world_stepped.csv has {len(df)} rows")
        pandas_note = "pandas read world_stepped.csv"
    except ImportError:
        pandas_note = "pandas not installed: checked with the csv module"
    return {"files": len(files), "rows": total, "note": pandas_note, "truncated": log["truncated"], "log_note": log["note"]}


def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def qrot(q, v):
    w, x, y, z = qmul(qmul(q, (0.0, *v)), (q[0], -q[1], -q[2], -q[3]))
    return (x, y, z)


def frame_in_root(transforms, child):
    """Position of `child`'s origin in the tree's root frame, composing the FrameTransforms."""
    parent_of = {t.child_frame_id: t for t in transforms}
    p = (0.0, 0.0, 0.0)
    while child in parent_of:
        t = parent_of[child]
        q = (t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z)
        r = qrot(q, p)
        p = (r[0] + t.translation.x, r[1] + t.translation.y, r[2] + t.translation.z)
        child = t.parent_frame_id
    return p


def view_ticks(events):
    """Number of /tf messages the decimation rule gives: one at seq 0, then one per WorldStepped
    at or after the next 10 ms boundary."""
    n = 1
    nxt = 0
    for _, t, name in events:
        if name == "WorldStepped" and t >= nxt:
            n += 1
            nxt = t - t % VIEW_PERIOD_NS + VIEW_PERIOD_NS
    return n


def check_foxglove(path, events):
    want = Counter(name for _, _, name in events)
    last_t = events[-1][1] if events else 0
    counts = Counter()
    schemas = {}
    last_per_topic = defaultdict(int)
    skin_cells_seen = 0
    tf_children = set()
    required = {}
    log_lines = []
    tool_by_t = {}
    tf_tool = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[ProtobufDecoderFactory(), JsonDecoderFactory()])
        summary = reader.get_summary()
        if summary is None:
            fail(f"{path}: no summary")
            return {}
        for s in summary.schemas.values():
            if s.encoding == "jsonschema":
                required[s.name] = json.loads(s.data).get("required", [])
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            topic = channel.topic
            counts[topic] += 1
            schemas[topic] = schema.name
            t = message.log_time
            if EXPECTED_SCHEMA.get(topic) != schema.name:
                fail(f"{path}: {topic}: schema {schema.name}, expected {EXPECTED_SCHEMA.get(topic)}")
            if t != message.publish_time:
                fail(f"{path}: {topic}: log time {t} != publish time {message.publish_time}")
            if t < last_per_topic[topic]:
                fail(f"{path}: {topic}: time goes back at {t}")
            last_per_topic[topic] = t
            if t > last_t:
                fail(f"{path}: {topic}: message at {t} after the last event ({last_t})")
            stamps = []
            if schema.encoding == "protobuf":
                if decoded.DESCRIPTOR.full_name != schema.name:
                    fail(f"{path}: {topic}: decoded {decoded.DESCRIPTOR.full_name}")
                kind = schema.name
                if kind == "foxglove.FrameTransforms":
                    stamps = [ts_ns(x.timestamp) for x in decoded.transforms]
                    tf_children.update(x.child_frame_id for x in decoded.transforms)
                    tf_tool.append((t, frame_in_root(decoded.transforms, "tool_point")))
                elif kind == "foxglove.SceneUpdate":
                    stamps = [ts_ns(e.timestamp) for e in decoded.entities]
                    stamps += [ts_ns(d.timestamp) for d in decoded.deletions]
                    if topic == "/scene/vegetable":
                        skin_cells_seen = max(
                            skin_cells_seen,
                            sum(len(tr.points) // 6 for e in decoded.entities for tr in e.triangles),
                        )
                else:
                    stamps = [ts_ns(decoded.timestamp)]
                if kind == "foxglove.Log":
                    log_lines.append(decoded.message)
            else:
                stamps = [decoded.get("sim_time_ns")]
                if topic == "/plot/contact":
                    w = decoded["tool_in_world_m"]
                    tool_by_t[t] = (w["x"], w["y"], w["z"])
                for key in required.get(schema.name, []):
                    if key not in decoded:
                        fail(f"{path}: {topic}: message at {t} lacks required {key}")
                        break
            for s in stamps:
                if s != t:
                    fail(f"{path}: {topic}: timestamp {s} != log time {t}")
                    break
    for topic in EXPECTED_SCHEMA:
        if topic not in {c.topic for c in summary.channels.values()}:
            fail(f"{path}: no channel {topic}")
    for topic, event in ONE_PER_EVENT.items():
        if counts[topic] != want[event]:
            fail(f"{path}: {topic}: {counts[topic]} messages, {want[event]} {event} events")
    if events:
        if counts["/tf"] != view_ticks(events):
            fail(f"{path}: /tf: {counts['/tf']} messages, the 100 Hz rule gives {view_ticks(events)}")
        if counts["/scene/arm"] != 1:
            fail(f"{path}: /scene/arm: {counts['/scene/arm']} messages, expected 1")
        if counts["/scene/demonstrator"] < want["DemoFramePerceived"]:
            fail(f"{path}: /scene/demonstrator: {counts['/scene/demonstrator']} < {want['DemoFramePerceived']} frames")
        if want["ObjectChanged"] and counts["/scene/vegetable"] == 0:
            fail(f"{path}: /scene/vegetable has no message")
    # The arm's forward kinematics in /tf put the tool point where the world says it is.
    fk_err = 0.0
    fk_checked = 0
    for t, p in tf_tool:
        if t in tool_by_t:
            w = tool_by_t[t]
            fk_err = max(fk_err, max(abs(a - b) for a, b in zip(p, w)))
            fk_checked += 1
    if want["WorldStepped"] and fk_checked == 0:
        fail(f"{path}: no /tf message at the time of a WorldStepped")
    if fk_err > 1e-9:
        fail(f"{path}: /tf puts the tool point {fk_err:.3g} m from WorldStepped.tool_in_world_m")
    return {
        "tool_point_fk_checked": fk_checked,
        "tool_point_fk_max_error_m": fk_err,
        "channels": {
            t: {"schema": schemas.get(t), "messages": counts[t]} for t in sorted(counts)
        },
        "tf_frames": sorted(tf_children),
        "most_skin_cells_drawn": skin_cells_seen,
        "log_first": log_lines[:1],
        "log_last": log_lines[-1:],
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--log")
    ap.add_argument("--jsonl", required=True)
    ap.add_argument("--csv")
    ap.add_argument("--foxglove")
    ap.add_argument("--expect-truncated", action="store_true")
    a = ap.parse_args()
    events = read_jsonl(a.jsonl)
    report = {"events": len(events), "event_types": dict(sorted(Counter(n for _, _, n in events).items()))}
    if a.log:
        report["log"] = check_log(a.log, events)
    if a.csv:
        report["csv"] = check_csv(a.csv, events)
        if a.expect_truncated and report["csv"]["truncated"] != "true":
            fail(f"{a.csv}/log.csv does not say the log was truncated")
    if a.foxglove:
        report["foxglove"] = check_foxglove(a.foxglove, events)
        if a.expect_truncated and not any("truncated" in m for m in report["foxglove"]["log_last"]):
            fail(f"{a.foxglove}: the last /log message does not say the log was truncated")
    report["failures"] = failures
    print(json.dumps(report, indent=1))
    if failures:
        print(f"FAIL: {len(failures)} problem(s):", *failures, sep="\n  ", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
