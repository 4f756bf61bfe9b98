//! One tick of the running skill as the executor asks for it: the goal check and, when the
//! skill goes on, the command, from one [`super::context::SkillContext`] (building the context,
//! and the stroke plan in it, once per tick). It owns this pairing only.

use crate::knowledge::Knowledge;
use crate::percepts::Percepts;
use lfd_core::event::{SkillCommanded, SkillOutcome};
use lfd_core::Model;

use super::command::command_in;
use super::context::context;
use super::goal::goal_in;
use super::scratch::Scratch;

/// One tick of the running skill: [`super::goal`] and, when the skill goes on,
/// [`super::command`], from one context (calling the two builds the context, and the stroke
/// plan in it, twice per tick). The same outcome and command, bit for bit, as `goal` then
/// `command`; None when no skill runs.
// Returned once per tick and matched at once: boxing the command would allocate every tick.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum SkillTick {
    /// The goal condition holds (or the skill failed): the skill ends now.
    Ended(SkillOutcome),
    /// The skill goes on with this command.
    Command(SkillCommanded),
}

/// See [`SkillTick`].
#[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); one call a tick.
pub fn goal_or_command(
    model: &Model,
    kn: &Knowledge,
    scratch: &Scratch,
    p: &Percepts<'_>,
) -> Option<SkillTick> {
    let ctx = context(model, kn, scratch, p)?;
    Some(match goal_in(&ctx) {
        Some(outcome) => SkillTick::Ended(outcome),
        None => SkillTick::Command(command_in(&ctx)),
    })
}
