//! `--coach tty`: the person at the terminal. After each attempt it shows the robot's
//! self-evaluation (the attempt's row of `analyze`, before the reward and the Q update the
//! advice may change) and the stroke's force as the F/T read it, as a small plot, and asks for advice: a verdict (`good`, `not peeled`, `too light`,
//! `too hard`, `uneven`) with an optional strength (`a little`, `a lot`), `partial FILE` (a
//! recorded stroke), or Enter for none. It reads lines from stdin, so a pipe can answer too;
//! at the end of the input every later attempt gets no advice.

use std::cell::RefCell;
use std::io::{BufRead, Write};
use std::rc::Rc;

use lfd_core::event::{Advice, AdviceGiven, CoachSource, CoachVerdict, Strength};
use lfd_sim::coach::{partial, Asked, Coach, CoachError};

/// The normal force the controller read during the running attempt's stroke (N), which the
/// run's sink fills ([`ForceTrace::observe`]) and the coach plots.
#[derive(Debug, Clone, Default)]
pub struct ForceTrace(Rc<RefCell<Vec<f64>>>);

impl ForceTrace {
    /// Takes an event into the trace: an attempt's start clears it, a command of a contact
    /// skill adds its F/T normal force.
    pub fn observe(&self, env: &lfd_core::Envelope, st: &lfd_core::State) {
        use lfd_core::types::Skill;
        match &env.event {
            lfd_core::Event::AttemptStarted(_) => self.0.borrow_mut().clear(),
            lfd_core::Event::SkillCommanded(c) => {
                let contact = st
                    .exec
                    .skill
                    .as_ref()
                    .is_some_and(|s| matches!(s.skill, Skill::MoveWithContact | Skill::Scoop));
                if contact {
                    self.0.borrow_mut().push(c.measured_normal_force_n);
                }
            }
            _ => {}
        }
    }

    fn samples(&self) -> Vec<f64> {
        self.0.borrow().clone()
    }
}

/// How many times a line that is no advice is asked again before the attempt gets none.
const MAX_TRIES: u32 = 5;

/// The terminal coach.
pub struct Tty {
    input: Box<dyn BufRead>,
    output: Box<dyn Write>,
    trace: ForceTrace,
    ended: bool,
}

impl std::fmt::Debug for Tty {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tty").field("ended", &self.ended).finish()
    }
}

impl Tty {
    /// The coach on stdin and stderr (stdout stays the run's summary).
    pub fn stdio() -> Tty {
        Tty::new(
            Box::new(std::io::BufReader::new(std::io::stdin())),
            Box::new(std::io::stderr()),
            ForceTrace::default(),
        )
    }

    pub fn new(input: Box<dyn BufRead>, output: Box<dyn Write>, trace: ForceTrace) -> Tty {
        Tty {
            input,
            output,
            trace,
            ended: false,
        }
    }

    /// The trace the run's sink fills for this coach's plots.
    pub fn trace(&self) -> ForceTrace {
        self.trace.clone()
    }

    fn show(&mut self, asked: &Asked<'_>) -> std::io::Result<()> {
        let e = asked.evaluation;
        let out = &mut self.output;
        writeln!(out)?;
        // The attempt's row of `analyze`, as the robot judged it before any advice (its reward
        // and Q update come after the advice).
        let model = &asked.sim.model;
        let name = model
            .objects
            .get(e.vegetable as usize)
            .map_or("-", |o| o.name.as_str());
        writeln!(
            out,
            "  {:>3}  {:<10} {:>2} {:>3} {:>7}  {:>6} {:>6} {:>6}  {:>7} {:>6} {:>7}  {:<10} {:<17}",
            "#", "vegetable", "cl", "act", "target", "F mean", "F min", "F max", "engaged",
            "losses", "peeled", "outcome", "reason"
        )?;
        writeln!(
            out,
            "  {:>3}  {:<10} {:>2} {:>3} {:>5.2} N  {:>6.3} {:>6.3} {:>6.3}  {:>6.0}% {:>6} {:>6.1}%  {:<10} {:<17}",
            e.attempt,
            name,
            e.cluster,
            e.action,
            e.target_force_n,
            e.mean_normal_force_n,
            e.min_normal_force_n,
            e.max_normal_force_n,
            100.0 * e.engaged_fraction,
            e.contact_losses,
            100.0 * e.peeled_fraction_gained,
            if e.goal_reached { "success" } else { "failed" },
            e.reason.map_or("-", |r| r.name()),
        )?;
        writeln!(
            out,
            "  the stroke's F/T normal force (N) against its commands:"
        )?;
        for row in super::plot::plot(&self.trace.samples(), e.target_force_n, 60, 8) {
            writeln!(out, "  {row}")?;
        }
        write!(
            out,
            "advice? good | not peeled | too light | too hard | uneven [a little | a lot], \
             partial FILE, Enter for none: "
        )?;
        out.flush()
    }

    fn read_line(&mut self) -> Result<Option<String>, CoachError> {
        let mut line = String::new();
        let n = self
            .input
            .read_line(&mut line)
            .map_err(|e| CoachError::Io(format!("reading the terminal: {e}")))?;
        Ok((n > 0).then(|| line.trim().to_string()))
    }
}

/// Parses a line of advice; Err names what is wrong.
pub fn parse_line(line: &str) -> Result<LineAdvice, String> {
    let line = line.trim();
    if line.is_empty() {
        return Ok(LineAdvice::Nothing);
    }
    if let Some(file) = line.strip_prefix("partial ") {
        return Ok(LineAdvice::Partial(file.trim().to_string()));
    }
    let (verdict, strength) = [(" a little", Strength::ALittle), (" a lot", Strength::ALot)]
        .into_iter()
        .find_map(|(suffix, s)| line.strip_suffix(suffix).map(|v| (v, s)))
        .unwrap_or((line, Strength::Unsaid));
    let verdict = CoachVerdict::parse(verdict).ok_or_else(|| {
        format!("`{line}` is no advice (good, not peeled, too light, too hard, uneven)")
    })?;
    Ok(LineAdvice::Verdict(verdict, strength))
}

/// A line of the terminal coach.
#[derive(Debug, Clone, PartialEq)]
pub enum LineAdvice {
    Nothing,
    Verdict(CoachVerdict, Strength),
    Partial(String),
}

impl Coach for Tty {
    fn advise(&mut self, asked: &Asked<'_>) -> Result<AdviceGiven, CoachError> {
        let given = |advice| AdviceGiven {
            attempt: asked.attempt.attempt,
            source: CoachSource::Person,
            advice,
        };
        let io = |e: std::io::Error| CoachError::Io(format!("writing to the terminal: {e}"));
        for _ in 0..MAX_TRIES {
            if self.ended {
                break;
            }
            self.show(asked).map_err(io)?;
            let Some(line) = self.read_line()? else {
                self.ended = true;
                break;
            };
            match parse_line(&line) {
                Ok(LineAdvice::Nothing) => break,
                Ok(LineAdvice::Verdict(verdict, strength)) => {
                    return Ok(given(Advice::Verdict { verdict, strength }))
                }
                Ok(LineAdvice::Partial(path)) => {
                    let stroke = std::fs::read_to_string(&path)
                        .map_err(|e| format!("{path}: cannot read the partial demonstration: {e}"))
                        .and_then(|text| {
                            partial::infer_stroke(asked.sim, &path, &text)
                                .map_err(|e| e.to_string())
                        });
                    match stroke {
                        Ok(s) => {
                            return Ok(given(Advice::PartialDemonstration {
                                path,
                                frames: s.frames,
                                relative_trajectory_m: s.relative_trajectory_m,
                            }))
                        }
                        Err(why) => writeln!(self.output, "{why}").map_err(io)?,
                    }
                }
                Err(why) => writeln!(self.output, "{why}").map_err(io)?,
            }
        }
        Ok(given(Advice::Nothing))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_parse_to_advice() {
        assert_eq!(parse_line(""), Ok(LineAdvice::Nothing));
        assert_eq!(
            parse_line("too light a lot"),
            Ok(LineAdvice::Verdict(CoachVerdict::TooLight, Strength::ALot))
        );
        assert_eq!(
            parse_line("not peeled"),
            Ok(LineAdvice::Verdict(
                CoachVerdict::NotPeeled,
                Strength::Unsaid
            ))
        );
        assert_eq!(
            parse_line("partial stroke.csv"),
            Ok(LineAdvice::Partial("stroke.csv".into()))
        );
        assert!(parse_line("perfect").is_err());
    }
}
