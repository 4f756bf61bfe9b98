//! Command: one 1 ms tick of the running skill — its end (`SkillEnded`) when the goal condition
//! holds, else the skill's `SkillCommanded` and the world's facts of the tick
//! (`WorldStepped`, `ObjectChanged`…, `WrenchSampled`, `ScenePerceived`?) stamped with the
//! tick's end. It owns this pairing of the controller ([`crate::skills`]) with the world step;
//! it must not choose a skill or judge the attempt.

use lfd_core::event::{Event, SkillEnded, SkillStarted};
use lfd_core::state::State;
use lfd_core::types::TICK_NS;
use lfd_core::Model;

use super::batch::Batch;
use crate::skills;
use crate::world;

/// Pushes the running skill `skill`'s end or one tick; Err (the `RunFinished`'s reason) when the skill
/// has no policy step.
// Out of line so a profile can tell the executor's tick from the batches around it
// (tools/bench/profile_tick.sh); one call per tick.
#[inline(never)]
pub(super) fn tick(
    model: &Model,
    house: super::House<'_>,
    state: &State,
    p: &crate::percepts::Percepts<'_>,
    skill: &SkillStarted,
    batch: &mut Batch<'_>,
) -> Result<(), String> {
    // One controller context per tick serves the goal check and the command.
    let cmd = match skills::goal_or_command(model, house.knowledge, house.scratch, p) {
        Some(skills::SkillTick::Ended(outcome)) => {
            batch.push(Event::SkillEnded(SkillEnded {
                skill_index: skill.skill_index,
                outcome,
                ticks: state.exec.skill_ticks,
            }));
            return Ok(());
        }
        Some(skills::SkillTick::Command(cmd)) => cmd,
        None => return Err("a skill runs without its policy step".into()),
    };
    let facts = world::tick(house.world, model, state, &cmd.tau_nm, cmd.hand_closed);
    let t = state.sim_time_ns + TICK_NS;
    batch.push_at(t, Event::SkillCommanded(cmd));
    facts.push_events(|event| batch.push_at(t, event));
    Ok(())
}
