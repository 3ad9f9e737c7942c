//! Status lines and the progress bar on stderr, in the thesis's style (4.1-4.4):
//! `tss2map - Reading pit.tss...`, `tss2map - WARNING - ...`, `tss2map - ERROR - ...`.
//!
//! The bar is drawn only when stderr is a terminal, so piped and logged runs see the
//! status lines alone. [`Clock`] is the core's progress sink: it moves the bar and
//! times every stage with [`Instant`] (the core reads no clocks).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use quarry_core::{Progress, Stage, StageTimes, Warning};
use std::fmt::Display;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Ticks of the bar per stage.
const TICKS: u64 = 1000;

/// Where one tool's status goes.
pub struct Status {
    tool: &'static str,
    bar: ProgressBar,
}

impl Status {
    /// Status of `tool` (the subcommand's name, the prefix of every line).
    pub fn new(tool: &'static str) -> Status {
        Status { tool, bar: ProgressBar::hidden() }
    }

    /// The prefix of every line.
    pub fn tool(&self) -> &'static str {
        self.tool
    }

    /// `tool - message`.
    pub fn line(&self, message: impl Display) {
        let text = format!("{} - {message}", self.tool);
        self.bar.suspend(|| eprintln!("{text}"));
    }

    /// `tool - WARNING - warning` (settings worded as flags, as in [`Status::error`]).
    pub fn warn(&self, warning: impl Display) {
        self.line(format_args!("WARNING - {}", flags(&warning.to_string())));
    }

    /// Every warning, in order.
    pub fn warnings(&self, warnings: &[Warning]) {
        for w in warnings {
            self.warn(w);
        }
    }

    /// `tool - ERROR - error` (the error's whole chain of causes), the core's
    /// "the `x_y` setting" worded as the flag `--x-y`.
    pub fn error(&self, error: &anyhow::Error) {
        self.bar.finish_and_clear();
        eprintln!("{} - ERROR - {}", self.tool, flags(&format!("{error:#}")));
    }

    /// A progress sink over `stages` that draws the bar (when stderr is a terminal)
    /// and times each stage.
    pub fn clock(&mut self, stages: &[Stage]) -> Clock {
        let len = TICKS * stages.len().max(1) as u64;
        self.bar = if std::io::stderr().is_terminal() {
            let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template("{prefix} - [{bar:40}] {msg:<12} {elapsed}")
                .map(|s| s.progress_chars("=> "))
                .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_prefix(self.tool);
            bar
        } else {
            ProgressBar::hidden()
        };
        Clock {
            bar: self.bar.clone(),
            stages: stages.to_vec(),
            times: StageTimes::default(),
            started: Instant::now(),
        }
    }

    /// Take the bar off the screen (before the final lines).
    pub fn done(&self) {
        self.bar.finish_and_clear();
    }
}

/// The core names settings "the `max_edge` setting"; on the command line they are
/// flags: `--max-edge`.
pub fn flags(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("the `") {
        let after = &rest[i + 5..];
        match after.find("` setting") {
            Some(j) if after[..j].chars().all(|c| c.is_ascii_lowercase() || c == '_') => {
                out.push_str(&rest[..i]);
                out.push_str("--");
                out.push_str(&after[..j].replace('_', "-"));
                rest = &after[j + 9..];
            }
            _ => {
                out.push_str(&rest[..i + 5]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// The progress sink handed to the core: moves the bar, times every stage.
pub struct Clock {
    bar: ProgressBar,
    stages: Vec<Stage>,
    times: StageTimes,
    started: Instant,
}

impl Clock {
    fn now(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Time spent in each stage, in the order they ran (a stage run twice shows twice).
    pub fn times(&self) -> Vec<(Stage, Duration)> {
        self.times
            .times(self.now())
            .into_iter()
            .map(|(s, t)| (s, Duration::from_secs_f64(t.max(0.0))))
            .collect()
    }

    /// Time since the clock was made.
    pub fn total(&self) -> Duration {
        self.started.elapsed()
    }
}

impl Progress for Clock {
    fn report(&mut self, stage: Stage, fraction: f64) {
        let fraction = if fraction.is_finite() { fraction.clamp(0.0, 1.0) } else { 0.0 };
        if self.times.last() != Some(stage) {
            self.bar.set_message(stage.name());
        }
        let now = self.now();
        self.times.record(stage, fraction, now);
        if let Some(i) = self.stages.iter().position(|s| *s == stage) {
            self.bar.set_position(i as u64 * TICKS + (fraction * TICKS as f64) as u64);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_become_flags() {
        assert_eq!(
            flags("thin it with the `thin` setting or the `max_edge` setting."),
            "thin it with --thin or --max-edge."
        );
        assert_eq!(flags("the `x` thing and the `Y` setting"), "the `x` thing and the `Y` setting");
    }

    #[test]
    fn clock_times_stages_in_order() {
        let mut status = Status::new("test");
        let mut clock = status.clock(&Stage::ALL);
        clock.report(Stage::Read, 0.0);
        clock.report(Stage::Read, 1.0);
        clock.report(Stage::Cloud, 0.0);
        clock.report(Stage::Reconstruct, f64::NAN);
        clock.report(Stage::Reconstruct, 1.0);
        let stages: Vec<Stage> = clock.times().iter().map(|t| t.0).collect();
        assert_eq!(stages, [Stage::Read, Stage::Cloud, Stage::Reconstruct]);
        assert!(clock.total() >= clock.times()[0].1);
    }
}
