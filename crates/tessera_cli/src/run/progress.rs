//! How a run reports where it stands on standard error: a bar on a terminal,
//! one plain line every few seconds where standard error is a file (a Slurm
//! log), or nothing. Lines are `tracing` events of the target
//! `tessera::progress`, so they take the log's format (text or JSON lines)
//! and its timestamps.

use std::time::{Duration, Instant};

/// How a run reports its progress.
#[derive(Clone, Debug, PartialEq)]
pub enum Progress {
    /// A bar redrawn in place (for a terminal).
    Bar,
    /// A line when each phase starts and one every `every` while it runs,
    /// with the phase, step, simulated time, strain, rate and an estimate of
    /// the time left. `json` gives the line's values as fields of the event
    /// (for `--log-format json`) instead of in its message.
    Lines {
        /// Time between two lines.
        every: Duration,
        /// Whether the values go in fields rather than in the message.
        json: bool,
    },
    /// Nothing.
    Quiet,
}

impl Progress {
    /// The log filter a host installs: `RUST_LOG`'s directives (default
    /// `warn`) and, when `progress` is true, this module's lines.
    ///
    /// ```
    /// let filter = tessera_cli::Progress::log_filter(true);
    /// assert!(filter.to_string().contains("tessera::progress=info"));
    /// ```
    pub fn log_filter(progress: bool) -> tracing_subscriber::EnvFilter {
        let filter = tracing_subscriber::EnvFilter::try_from_default_env()
            .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
        match "tessera::progress=info".parse() {
            Ok(directive) if progress => filter.add_directive(directive),
            _ => filter,
        }
    }

    /// The interval of [`Progress::Lines`] unless one is asked for.
    pub const DEFAULT_EVERY: Duration = Duration::from_secs(30);

    /// A bar when standard error is a terminal, lines every 30 s otherwise.
    pub fn for_stderr() -> Self {
        if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            Self::Bar
        } else {
            Self::Lines { every: Self::DEFAULT_EVERY, json: false }
        }
    }

    /// Says a command's outcome (`done: ...`) in the log's form: a plain line
    /// on standard error, an event of the JSON log, or nothing when quiet.
    pub fn say(&self, message: &str) {
        match self {
            Self::Quiet => {}
            Self::Lines { json: true, .. } => tracing::info!(target: "tessera::progress", "{message}"),
            _ => eprintln!("{message}"),
        }
    }
}

/// Where a run stands, as a progress report reads it.
pub(super) struct Position<'a> {
    pub phase: &'a str,
    pub step: u64,
    pub time_s: f64,
    /// The strain of the wall that the phase compresses with, if it does.
    pub strain: Option<f64>,
}

/// A run's progress reporter.
pub(super) struct Reporter {
    progress: Progress,
    /// The sweep run this is, for lines of runs side by side.
    label: Option<String>,
    bar: indicatif::ProgressBar,
    expected: u64,
    started: Instant,
    first_step: u64,
    last_line: Instant,
}

impl Reporter {
    pub fn new(progress: &Progress, label: Option<String>, expected: u64, step: u64) -> Self {
        let bar = match progress {
            Progress::Bar => bar(expected, step),
            _ => indicatif::ProgressBar::hidden(),
        };
        let now = Instant::now();
        Self { progress: progress.clone(), label, bar, expected, started: now, first_step: step, last_line: now }
    }

    fn prefix(&self) -> String {
        self.label.as_ref().map_or(String::new(), |l| format!("run {l}: "))
    }

    /// Says what the run is about to do (lines only).
    pub fn starts(&self, particles: usize, dt: f64, resumed_at: Option<u64>) {
        if let Progress::Lines { json, .. } = self.progress {
            let from = resumed_at.map_or(String::new(), |s| format!(", resumed at step {s}"));
            if json {
                tracing::info!(
                    target: "tessera::progress",
                    run = self.label,
                    particles,
                    expected_steps = self.expected,
                    dt_s = dt,
                    resumed_at,
                    "run starts"
                );
            } else {
                tracing::info!(
                    target: "tessera::progress",
                    "{}{particles} particles, about {} steps of {dt:.3e} s{from}",
                    self.prefix(),
                    self.expected
                );
            }
        }
    }

    /// Says that a phase starts (lines only).
    pub fn phase_starts(&self, at: &Position<'_>) {
        if let Progress::Lines { json, .. } = self.progress {
            if json {
                tracing::info!(
                    target: "tessera::progress",
                    run = self.label,
                    phase = at.phase,
                    step = at.step,
                    time_s = at.time_s,
                    "phase starts"
                );
            } else {
                tracing::info!(
                    target: "tessera::progress",
                    "{}phase {} starts at step {}, t = {:.4e} s",
                    self.prefix(),
                    at.phase,
                    at.step,
                    at.time_s
                );
            }
        }
    }

    /// Reports the run's position: redraws the bar, or writes a line when
    /// the interval has passed.
    pub fn tick(&mut self, at: &Position<'_>) {
        let strain = at.strain.map_or(String::new(), |s| format!(", strain {s:.4}"));
        match self.progress {
            Progress::Bar => {
                self.bar.set_position(at.step);
                self.bar.set_message(format!("t = {:.4e} s{strain}, phase {}", at.time_s, at.phase));
            }
            Progress::Lines { every, json } if self.last_line.elapsed() >= every => {
                self.last_line = Instant::now();
                let rate = (at.step - self.first_step) as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
                let left = self.expected.saturating_sub(at.step);
                let seconds_left = (rate > 0.0).then(|| left as f64 / rate);
                if json {
                    tracing::info!(
                        target: "tessera::progress",
                        run = self.label,
                        phase = at.phase,
                        step = at.step,
                        expected_steps = self.expected,
                        time_s = at.time_s,
                        strain = at.strain,
                        steps_per_s = rate,
                        seconds_left,
                        "progress"
                    );
                } else {
                    let percent = 100.0 * at.step as f64 / self.expected.max(1) as f64;
                    tracing::info!(
                        target: "tessera::progress",
                        "{}phase {}, step {} of about {} ({percent:.1}%), t = {:.4e} s{strain}, {rate:.0} steps/s, {}",
                        self.prefix(),
                        at.phase,
                        at.step,
                        self.expected,
                        at.time_s,
                        seconds_left.map_or("time left unknown".to_string(), |s| format!("about {} left", duration(s)))
                    );
                }
            }
            _ => {}
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

fn bar(total: u64, position: u64) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::with_draw_target(Some(total), indicatif::ProgressDrawTarget::stderr());
    if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:30} step {pos}/{len} ({per_sec}, ETA {eta}) {msg}")
    {
        bar.set_style(style);
    }
    bar.set_position(position);
    bar
}

/// A span of seconds as a reader says it: `45 s`, `12 min`, `3.4 h`.
fn duration(seconds: f64) -> String {
    if seconds < 90.0 {
        format!("{seconds:.0} s")
    } else if seconds < 5400.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

#[cfg(test)]
mod tests {
    use super::duration;

    #[test]
    fn durations_read_in_the_unit_a_reader_would_use() {
        assert_eq!(duration(45.2), "45 s");
        assert_eq!(duration(720.0), "12 min");
        assert_eq!(duration(12_240.0), "3.4 h");
    }
}
