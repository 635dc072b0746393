//! The `tessera` command.
//!
//! Exit codes: 0 done, 2 bad input, 3 simulation unstable, 1 anything else
//! (including an interrupted run, which leaves a checkpoint to resume from).

use std::{
    io::Write,
    path::PathBuf,
    process::ExitCode,
    sync::{
        Arc,
        atomic::{AtomicBool, Ordering},
    },
};

use clap::{Parser, Subcommand, ValueEnum};
use tessera_cli::{CliError, RunOptions};
use tessera_scene::ColourBy;

#[derive(Parser)]
#[command(name = "tessera", version, about = "Discrete-particle simulation of tissue mechanics (Gardiner et al. 2015)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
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
    /// Render a frame (`frames/NNNNNN.vtp`) as a PNG.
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
    /// Time a peer workload of the benchmark kit through the engine (the
    /// last line: `particle_steps_per_s=<x> pair_evals_per_s=<y>`).
    Bench {
        /// `hertz-short` (W1; `hertz-short-table` is the same law) or `long-attraction` (W2).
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

fn execute(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Run { scene, out, threads, seed, sets, resume } => {
            let interrupt = interrupt_flag();
            let progress = std::io::IsTerminal::is_terminal(&std::io::stderr());
            let Some(out) = out.or_else(|| resume.clone()) else {
                return Err(CliError::BadInput("--out: the run directory is needed".into()));
            };
            let options = RunOptions { scene, out: out.clone(), threads, seed, sets, resume, progress };
            let report = tessera_cli::run(&options, &interrupt)?;
            eprintln!("done: {} steps, {:.4e} s simulated; results in {}", report.steps, report.time, out.display());
            Ok(())
        }
        Command::Sweep { sweep, out, plan, collect, jobs, threads } => {
            let mode = match (out, plan, collect) {
                (Some(d), _, _) => tessera_cli::SweepMode::Run(d),
                (_, Some(d), _) => tessera_cli::SweepMode::Plan(d),
                (_, _, Some(d)) => tessera_cli::SweepMode::Collect(d),
                _ => return Err(CliError::BadInput("one of --out, --plan or --collect is needed".into())),
            };
            let interrupt = interrupt_flag();
            let report = tessera_cli::sweep(&tessera_cli::SweepOptions { sweep, mode, jobs, threads }, &interrupt)?;
            if report.done > 0 || report.runs == 0 {
                eprintln!(
                    "{} of {} runs done; sweep.csv and contact_sheet.png in {}",
                    report.done,
                    report.runs,
                    report.dir.display()
                );
            }
            Ok(())
        }
        Command::Check { scene, seed, sets } => to_stdout(&tessera_cli::check(&scene, &sets, seed)?),
        Command::Render { frame, out, colour_by, width } => tessera_cli::render(&frame, &out, colour_by.into(), width),
        Command::Bench { workload, n, steps, threads } => {
            let report = tessera_cli::bench(&tessera_cli::BenchOptions { workload, n, steps, threads })?;
            to_stdout(&report.lines().iter().map(|line| format!("{line}\n")).collect::<String>())
        }
        Command::Schema => {
            to_stdout(&format!("{}\n", serde_json::to_string_pretty(&tessera_scene::schema()).unwrap_or_default()))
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

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match execute(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
