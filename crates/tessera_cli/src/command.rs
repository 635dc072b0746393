//! The command as a library: [`Tessera`], the `tessera` command with what a
//! program adds to it (rules, kinds, pairs), and its argument parsing
//! ([`Tessera::main`]). The `tessera` binary is `Tessera::new().main()`; a
//! user's binary is the same with its own rules registered first.

use std::{
    ffi::OsString,
    io::Write,
    path::{Path, PathBuf},
    process::ExitCode,
    sync::{
        Arc,
        atomic::{AtomicBool, Ordering},
    },
    time::Duration,
};

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};
use tessera_core::KindParams;
use tessera_mechanics::{PairSpec, PaperLaw};
use tessera_scene::{ColourBy, Extensions, Rule, SceneLaw};

use crate::{BenchOptions, CliError, Progress, RunOptions, RunReport, SweepMode, SweepOptions, SweepReport};

/// The `tessera` command: every verb (`run`, `check`, `sweep`, `render`,
/// `bench`, `schema`) over the scenes it reads, with the rules, kinds and
/// pairs they may name.
///
/// A program of one's own is the command with more in it:
///
/// ```no_run
/// # struct MyRule;
/// # impl tessera_scene::Rule for MyRule {
/// #     const NAME: &'static str = "my_rule";
/// #     type Params = serde_json::Value;
/// #     fn install<const D: usize, L: tessera_mechanics::PairLaw>(
/// #         _: &mut tessera_sim::SimBuilder<D, L>, _: &serde_json::Value, _: &tessera_scene::RuleSite<'_>,
/// #     ) -> Result<(), tessera_scene::SceneError> { Ok(()) }
/// # }
/// fn main() -> std::process::ExitCode {
///     let mut command = tessera_cli::Tessera::new();
///     command.named("my_tessera").rule::<MyRule>();
///     command.main()
/// }
/// ```
///
/// The command is generic over the pair law: `Tessera::new()` reads scenes
/// of the paper's law, `Tessera::<MyLaw>::with_law()` scenes whose `law`
/// section and pair overrides are `MyLaw`'s (it implements
/// `tessera_scene::SceneLaw`).
pub struct Tessera<L: SceneLaw = PaperLaw> {
    extensions: Extensions<L>,
    program: String,
}

impl Default for Tessera {
    fn default() -> Self {
        Self::new()
    }
}

impl Tessera {
    /// The standard command: Tessera's bundled rules, the paper's law and
    /// kinds, and Table 1.
    pub fn new() -> Self {
        Self::with_law()
    }
}

impl<L: SceneLaw> Tessera<L> {
    /// The command for scenes of the pair law `L`, with Tessera's bundled
    /// rules (which install into any law) and the paper's kinds.
    pub fn with_law() -> Self {
        Self { extensions: crate::registry::standard(), program: "tessera".into() }
    }

    /// Names the program (default `tessera`): its help, the resume hint and
    /// the `sweep.sbatch` it plans use this name.
    pub fn named(&mut self, name: &str) -> &mut Self {
        self.program = name.to_string();
        self
    }

    /// Registers the rule `R`: scenes may name it in `rules`, `schema`
    /// includes its parameters, and a run's `provenance.json` lists it.
    pub fn rule<R: Rule>(&mut self) -> &mut Self {
        self.extensions.rule::<R>();
        self
    }

    /// Adds a kind to the `paper` base, so that scenes name it as they name `M`.
    pub fn kind(&mut self, kind: KindParams) -> &mut Self {
        self.extensions.kind(kind);
        self
    }

    /// Adds an interacting pair to the law's base matrix (`table1`).
    pub fn pair(&mut self, pair: PairSpec<L::Override>) -> &mut Self {
        self.extensions.pair(pair);
        self
    }

    /// What the command adds to the scenes it reads.
    pub fn extensions(&self) -> &Extensions<L> {
        &self.extensions
    }

    /// The program's name.
    pub fn program(&self) -> &str {
        &self.program
    }

    /// Runs a scene into a run directory, as `run` does.
    pub fn run(&self, options: &RunOptions, interrupt: &AtomicBool) -> Result<RunReport, CliError> {
        crate::run::run(self, options, interrupt)
    }

    /// Checks a scene and returns the report `check` prints.
    pub fn check(&self, scene: &Path, sets: &[String], seed: Option<u64>) -> Result<String, CliError> {
        crate::check::check(&self.extensions, scene, sets, seed)
    }

    /// Runs, plans or collects a sweep, as `sweep` does.
    pub fn sweep(&self, options: &SweepOptions, interrupt: &AtomicBool) -> Result<SweepReport, CliError> {
        crate::sweep::sweep(self, options, interrupt)
    }

    /// The JSON Schema of the scenes the command reads, with each rule's parameters.
    pub fn schema(&self) -> serde_json::Value {
        tessera_scene::schema_with(&self.extensions)
    }

    /// The whole command: reads the process's arguments, runs the verb, prints
    /// its errors and returns its exit code (0 done, 2 bad input, 3 unstable,
    /// 1 anything else, an interrupted run included).
    pub fn main(&self) -> ExitCode {
        self.main_with(std::env::args_os())
    }

    /// [`Self::main`] with the given arguments (the first is the program's).
    pub fn main_with(&self, args: impl IntoIterator<Item = impl Into<OsString> + Clone>) -> ExitCode {
        // the version says which lanes the force pass takes (`.cargo/config.toml`'s
        // target); clap keeps a command's name and version for the process's life
        let version: &'static str = Box::leak(
            format!("{} (force pass: {})", env!("CARGO_PKG_VERSION"), tessera_mechanics::law::lanes_path())
                .into_boxed_str(),
        );
        let name: &'static str = Box::leak(self.program.clone().into_boxed_str());
        let parsed = Cli::command()
            .name(name)
            .bin_name(self.program.clone())
            .version(version)
            .try_get_matches_from(args)
            .and_then(|matches| Cli::from_arg_matches(&matches));
        let cli = match parsed {
            Ok(cli) => cli,
            Err(e) => {
                let code = if e.use_stderr() { 2 } else { 0 };
                let _ = e.print();
                return ExitCode::from(code);
            }
        };
        let progress = match cli.log.progress() {
            Ok(progress) => progress,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(e.exit_code() as u8);
            }
        };
        cli.log.init();
        if let Some(note) = tessera_mechanics::law::unused_lanes_note() {
            tracing::warn!("{note}");
        }
        let json = cli.log.log_format == LogFormat::Json;
        match execute(self, cli.command, &progress) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                if json {
                    tracing::error!(exit_code = e.exit_code(), "{e}");
                } else {
                    eprintln!("error: {e}");
                }
                ExitCode::from(e.exit_code() as u8)
            }
        }
    }
}

#[derive(Parser)]
#[command(version, about = "Discrete-particle simulation of tissue mechanics (Gardiner et al. 2015)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    log: LogOptions,
}

/// What goes to standard error, and in what form.
#[derive(clap::Args)]
struct LogOptions {
    /// Print no progress and no closing line; warnings and errors still go
    /// to standard error.
    #[arg(long, global = true)]
    quiet: bool,
    /// The form of standard error: plain `text` lines, or `json` lines (one
    /// object per event, progress included). `RUST_LOG` sets which events
    /// besides progress are written (default `warn`; `info` or `debug` for more).
    #[arg(long, global = true, value_enum, default_value_t = LogFormat::Text)]
    log_format: LogFormat,
    /// Seconds between two progress lines where standard error is not a
    /// terminal (a batch log); on a terminal a bar is drawn instead.
    #[arg(long, global = true, value_name = "SECONDS", default_value_t = 30.0)]
    progress_every: f64,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum LogFormat {
    Text,
    Json,
}

impl LogOptions {
    /// How runs report their progress, from the flags and whether standard
    /// error is a terminal.
    fn progress(&self) -> Result<Progress, CliError> {
        if !(self.progress_every.is_finite() && self.progress_every > 0.0) {
            return Err(CliError::BadInput(format!(
                "--progress-every: must be a positive number of seconds, got {}",
                self.progress_every
            )));
        }
        let every = Duration::from_secs_f64(self.progress_every);
        Ok(match (self.quiet, self.log_format) {
            (true, _) => Progress::Quiet,
            (false, LogFormat::Json) => Progress::Lines { every, json: true },
            (false, LogFormat::Text) => match Progress::for_stderr() {
                Progress::Lines { json, .. } => Progress::Lines { every, json },
                bar => bar,
            },
        })
    }

    /// Installs the log: `RUST_LOG`'s events (default `warn`) and, unless
    /// quiet, progress; colour codes only on a terminal. A log already
    /// installed (a host program's) is kept.
    fn init(&self) {
        let filter = Progress::log_filter(!self.quiet);
        let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
        let builder = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr);
        let _ = match self.log_format {
            LogFormat::Json => builder.json().try_init(),
            LogFormat::Text => builder.with_ansi(terminal).try_init(),
        };
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene into a run directory, or continue one (`--resume DIR`).
    Run {
        /// The scene file (JSON); a resume may leave it out and continue the
        /// run directory's own scene.
        #[arg(required_unless_present = "resume")]
        scene: Option<PathBuf>,
        /// The run directory (new or empty; with --resume, the one resumed
        /// unless given).
        #[arg(long, required_unless_present = "resume")]
        out: Option<PathBuf>,
        /// Worker threads (0: one per core). Results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Replaces the scene's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Overrides a scene field, e.g. `--set walls[1].velocity=[0,-0.25]`.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Continue the run in this directory from its checkpoint.
        #[arg(long)]
        resume: Option<PathBuf>,
    },
    /// Run a parameter grid (`--out`), plan it as a Slurm job array (`--plan`),
    /// or gather a planned sweep's results (`--collect`) into `sweep.csv` and
    /// `contact_sheet.png`.
    #[command(group(clap::ArgGroup::new("mode").required(true).args(["out", "plan", "collect"])))]
    Sweep {
        /// The sweep file (JSON; not needed with --collect).
        #[arg(required_unless_present = "collect")]
        sweep: Option<PathBuf>,
        /// Plan the sweep into this new directory and run it here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Plan the sweep into this new directory: resolved scenes and `sweep.sbatch`.
        #[arg(long)]
        plan: Option<PathBuf>,
        /// Gather the results of the sweep planned in this directory.
        #[arg(long)]
        collect: Option<PathBuf>,
        /// Runs at a time with --out (0: one per core).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// Worker threads of each run with --out. Results do not depend on it.
        #[arg(long, default_value_t = 1)]
        threads: usize,
    },
    /// Validate a scene and print its kinds, counts, time step and estimates.
    Check {
        /// The scene file (JSON).
        scene: PathBuf,
        /// Replaces the scene's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Overrides a scene field.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
    },
    /// Render a frame (`frames/NNNNNN.vtp`) as a PNG, with the walls beside it
    /// (`walls/NNNNNN.vtp` of the same run directory).
    Render {
        /// The frame.
        frame: PathBuf,
        /// The PNG to write.
        #[arg(long)]
        out: PathBuf,
        /// The colouring.
        #[arg(long, value_enum, default_value_t = Colour::Kind)]
        colour_by: Colour,
        /// Width in pixels.
        #[arg(long, default_value_t = 1000)]
        width: u32,
    },
    /// Time a peer workload of the benchmark kit, or the bundled tissue,
    /// through the engine (the last line: `particle_steps_per_s=<x>
    /// pair_evals_per_s=<y>`).
    Bench {
        /// `hertz-short` (W1; `hertz-short-table` is the same law), `long-attraction` (W2),
        /// or `epithelium` (the Fig 10a layer's compression phase, 15,180 particles; --n is ignored).
        workload: String,
        /// Particles (even).
        #[arg(long, default_value_t = 10_000)]
        n: usize,
        /// Timed steps.
        #[arg(long, default_value_t = 300)]
        steps: u64,
        /// Worker threads (0: one per core).
        #[arg(long, default_value_t = 1)]
        threads: usize,
    },
    /// Print the JSON Schema of scene files.
    Schema,
}

#[derive(Clone, Copy, ValueEnum)]
enum Colour {
    Kind,
    ContactForce,
    Speed,
    Cell,
}

impl From<Colour> for ColourBy {
    fn from(c: Colour) -> Self {
        match c {
            Colour::Kind => Self::Kind,
            Colour::ContactForce => Self::ContactForce,
            Colour::Speed => Self::Speed,
            Colour::Cell => Self::Cell,
        }
    }
}

fn execute<L: SceneLaw>(command: &Tessera<L>, verb: Command, progress: &Progress) -> Result<(), CliError> {
    match verb {
        Command::Run { scene, out, threads, seed, sets, resume } => {
            let interrupt = interrupt_flag();
            let Some(out) = out.or_else(|| resume.clone()) else {
                return Err(CliError::BadInput("--out: the run directory is needed".into()));
            };
            let options = RunOptions {
                scene,
                out: out.clone(),
                threads,
                seed,
                sets,
                resume,
                progress: progress.clone(),
                label: None,
            };
            let report = command.run(&options, &interrupt)?;
            progress.say(&format!(
                "done: {} steps, {:.4e} s simulated; results in {}",
                report.steps,
                report.time,
                out.display()
            ));
            Ok(())
        }
        Command::Sweep { sweep, out, plan, collect, jobs, threads } => {
            let mode = match (out, plan, collect) {
                (Some(d), _, _) => SweepMode::Run(d),
                (_, Some(d), _) => SweepMode::Plan(d),
                (_, _, Some(d)) => SweepMode::Collect(d),
                _ => return Err(CliError::BadInput("one of --out, --plan or --collect is needed".into())),
            };
            let interrupt = interrupt_flag();
            let options = SweepOptions { sweep, mode, jobs, threads, progress: progress.clone() };
            let report = command.sweep(&options, &interrupt)?;
            if report.done > 0 || report.runs == 0 {
                progress.say(&format!(
                    "{} of {} runs done; sweep.csv and contact_sheet.png in {}",
                    report.done,
                    report.runs,
                    report.dir.display()
                ));
            }
            Ok(())
        }
        Command::Check { scene, seed, sets } => to_stdout(&command.check(&scene, &sets, seed)?),
        Command::Render { frame, out, colour_by, width } => crate::render(&frame, &out, colour_by.into(), width),
        Command::Bench { workload, n, steps, threads } => {
            let report = crate::bench(&BenchOptions { workload, n, steps, threads })?;
            to_stdout(&report.lines().iter().map(|line| format!("{line}\n")).collect::<String>())
        }
        Command::Schema => {
            to_stdout(&format!("{}\n", serde_json::to_string_pretty(&command.schema()).unwrap_or_default()))
        }
    }
}

/// A flag raised by Ctrl-C (SIGINT), SIGTERM (what Slurm sends at a time
/// limit) or SIGHUP (a closed terminal): the run then stops at the end of
/// its step, writes a checkpoint and its summary (`status: interrupted`),
/// and exits 1. A second signal while the checkpoint is written is ignored.
fn interrupt_flag() -> Arc<AtomicBool> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let flag = interrupt.clone();
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)) {
        tracing::warn!("signals will end the run without a checkpoint: {e}");
    }
    interrupt
}

/// Writes a command's report to standard output. A reader that stops early
/// (`tessera bench ... | head -1`) closes the pipe: that ends the output
/// quietly, as it ends `cat`'s; any other failure to write is an error.
fn to_stdout(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(CliError::Other(format!("could not write to standard output: {e}")))
        }
        _ => Ok(()),
    }
}
