"""Where one 1 ms tick of the simulation thread goes, from `callgrind_annotate --inclusive=yes
--tree=caller` of a `simulate` run (tools/bench/profile_tick.sh makes it). Reads the annotated
text on stdin; prints, per part of the tick, the inclusive instructions (Ir), the calls, the
instructions per tick and per call, and the floor of a tick: one ABA and one tool pose and
Jacobian, its forward kinematics included (issue 26). Owns only this arithmetic and its table."""

import re
import sys

# (label, source file the function lives in, function): a function's "home" entry is the one
# whose file is its own (callgrind splits inlined code into entries of the inlined file).
PARTS = [
    ("executor tick (all below)", "exec/command.rs", "lfd_sim::exec::command::tick"),
    ("  skill step (goal check, context, controller)", "skills/tick.rs", "lfd_sim::skills::tick::goal_or_command"),
    ("    controller", "skills/command.rs", "lfd_sim::skills::command::command_in"),
    ("    skill context", "skills/context.rs", "lfd_sim::skills::context::context"),
    ("    goal check", "skills/goal.rs", "lfd_sim::skills::goal::goal_in"),
    ("    contact sensing (F/T)", "skills/sensing.rs", "lfd_sim::skills::sensing::sense_contact"),
    ("  world tick", "world/tick.rs", "lfd_sim::world::tick::tick"),
    ("    integrator (ABA and its step)", "dynamics/integrator.rs", "lfd_sim::dynamics::integrator::step"),
    ("    camera frame (30 Hz)", "world/sensors.rs", "lfd_sim::world::sensors::camera_frame"),
    ("reduce (every event folded)", "core/src/reduce.rs", "lfd_core::reduce::reduce"),
    ("recorder (events to the writer)", "log/src/writer.rs", "lfd_log::writer::Recorder<W>::record"),
    ("by kind, wherever called:", None, None),
    ("  ABA", "dynamics/aba.rs", "lfd_sim::dynamics::aba::aba_impl"),
    ("  RNEA mass matrix and gravity", "dynamics/rnea.rs", "lfd_sim::dynamics::rnea::<impl lfd_sim::dynamics::chain::Arm>::inertia_gravity_torque"),
    ("  FK of every link", "dynamics/kinematics.rs", "lfd_sim::dynamics::kinematics::<impl lfd_sim::dynamics::chain::Arm>::fk_all"),
    ("  tool pose and Jacobian", "dynamics/kinematics.rs", "lfd_sim::dynamics::kinematics::<impl lfd_sim::dynamics::chain::Arm>::tip_and_jacobian"),
    ("  tool pose and Jacobians (held object)", "dynamics/kinematics.rs", "lfd_sim::dynamics::kinematics::<impl lfd_sim::dynamics::chain::Arm>::tip_and_jacobians"),
    ("  memcpy (moving event values)", "memmove-vec-unaligned-erms.S", "__memcpy_avx_unaligned_erms"),
    ("  malloc", "malloc/malloc.c", "malloc"),
    ("  free", "malloc/malloc.c", "free"),
]

LINE = re.compile(r"^\s*([\d,]+) \(\s*[\d.]+%\)\s+([<*>])\s+(\S+?):(.+?)(?: \((\d[\d,]*)x\))?(?: \[.*\])?$")


def parse(text):
    """{(file, fn): (inclusive Ir, calls)} of the home entries; calls = the sum of the counts
    of the callers listed above the entry."""
    out, callers = {}, 0
    for line in text.splitlines():
        m = LINE.match(line)
        if not m:
            if not line.strip():
                callers = 0
            continue
        ir, kind, path, fn, count = m.groups()
        if kind == "<":
            callers += int(count.replace(",", "")) if count else 0
        elif kind == "*":
            out.setdefault((path, fn.strip()), (int(ir.replace(",", "")), callers))
            callers = 0
    return out


def find(entries, file, fn):
    for (path, f), v in entries.items():
        if f == fn and path.endswith(file):
            return v
    return None


def main():
    entries = parse(sys.stdin.read())
    total = sum(v[0] for (p, f), v in entries.items() if f == "PROGRAM TOTALS") or None
    tick = find(entries, "world/tick.rs", "lfd_sim::world::tick::tick")
    if not tick or not tick[1]:
        sys.exit("profile_tick: no call of lfd_sim::world::tick::tick in the profile")
    ticks = tick[1]
    print(f"{ticks} ticks (calls of world::tick::tick)")
    print()
    print("| part | Ir | calls | Ir per tick | Ir per call |")
    print("|---|---|---|---|---|")
    per_call = {}
    for label, file, fn in PARTS:
        if file is None:
            print(f"| {label} | | | | |")
            continue
        v = find(entries, file, fn)
        if v is None:
            print(f"| {label} | (not in the profile: inlined or not called) | | | |")
            continue
        ir, calls = v
        per_call[fn] = ir / calls if calls else None
        pc = f"{ir / calls:,.0f}" if calls else ""
        print(f"| {label} | {ir:,} | {calls:,} | {ir / ticks:,.0f} | {pc} |")
    k = "lfd_sim::dynamics::kinematics::<impl lfd_sim::dynamics::chain::Arm>::"
    # tip_and_jacobian runs its own fk_all: the two together are one FK and one Jacobian.
    floor_parts = [per_call.get("lfd_sim::dynamics::aba::aba_impl"), per_call.get(k + "tip_and_jacobian")]
    ex = find(entries, "exec/command.rs", "lfd_sim::exec::command::tick")
    print()
    if all(floor_parts):
        floor = sum(floor_parts)
        print(f"floor of a tick (one ABA + one tool pose and Jacobian, its FK included): {floor:,.0f} Ir")
        if ex:
            print(f"the executor's tick: {ex[0] / ticks:,.0f} Ir per tick, {ex[0] / ticks / floor:.1f}x the floor")


if __name__ == "__main__":
    main()
