//! # tessera_python
//!
//! The extension module `tessera._tessera` behind the Python package
//! `tessera` (`python/tessera`): the standard command's verbs in-process
//! ([`run`], [`sweep`], [`check`], [`schema`]) and the readers of a run's
//! frames ([`read_frame`], [`read_walls`]). The Python package wraps them in
//! `Run`, `Frame` and `Sweep` objects with pandas and numpy.
//!
//! A run or sweep works on a thread of its own while the calling thread
//! waits without holding Python's lock and looks for signals every tenth of
//! a second: Ctrl-C (KeyboardInterrupt) raises the run's interrupt flag, the
//! run stops at the end of its step, writes its checkpoint and a summary with
//! `status: interrupted`, and the KeyboardInterrupt is raised in Python.

use std::{
    path::PathBuf,
    sync::{
        Arc,
        atomic::{AtomicBool, Ordering},
        mpsc,
    },
    time::Duration,
};

use pyo3::{
    create_exception,
    exceptions::{PyRuntimeError, PyValueError},
    prelude::*,
    types::{PyBytes, PyDict},
};
use tessera_cli::{CliError, Progress, RunOptions, SweepMode, SweepOptions, Tessera};

create_exception!(_tessera, SceneError, PyValueError, "Bad input: a scene field, a flag, a file or a checkpoint.");
create_exception!(
    _tessera,
    UnstableError,
    PyRuntimeError,
    "The simulation went unstable, or a result it would report is not finite."
);

fn to_python(e: CliError) -> PyErr {
    match e {
        CliError::BadInput(m) => SceneError::new_err(m),
        CliError::Unstable(m) => UnstableError::new_err(m),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// How long the waiting thread sleeps between two looks for signals.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

/// Runs `work` on a thread of its own, with the interrupt flag it is given,
/// while this thread waits outside Python's lock and looks for signals. A
/// signal's exception (KeyboardInterrupt) raises the flag, waits for the work
/// to end cleanly and is then raised.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> Result<T, CliError> + Send + 'static,
) -> PyResult<T> {
    let interrupt = Arc::new(AtomicBool::new(false));
    let (send, receive) = mpsc::channel();
    let flag = interrupt.clone();
    std::thread::spawn(move || {
        let _ = send.send(work(&flag));
    });
    let (mut signal, mut receive): (Option<PyErr>, _) = (None, receive);
    loop {
        let (received, back) = py.detach(move || (receive.recv_timeout(SIGNAL_POLL), receive));
        receive = back;
        match received {
            Ok(result) => {
                return match signal {
                    Some(e) => Err(e),
                    None => result.map_err(to_python),
                };
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err("the run's thread ended without a result"));
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if signal.is_none()
                    && let Err(e) = py.check_signals()
                {
                    interrupt.store(true, Ordering::SeqCst);
                    signal = Some(e);
                }
            }
        }
    }
}

/// Progress as lines every `every` seconds, or none; written through
/// Python's `sys.stderr` so that a notebook shows them.
fn progress(every: Option<f64>) -> PyResult<Progress> {
    match every {
        None => Ok(Progress::Quiet),
        Some(s) if s.is_finite() && s > 0.0 => {
            log::install();
            Ok(Progress::Lines { every: Duration::from_secs_f64(s), json: false })
        }
        Some(s) => Err(SceneError::new_err(format!("progress_every: must be a positive number of seconds, got {s}"))),
    }
}

/// Runs the scene file `scene` into the run directory `out`, as `tessera
/// run` does; returns `(steps, simulated seconds)`.
#[pyfunction]
// the keyword arguments of Python's `tessera.run`, one for each flag of `tessera run`
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (scene, out, threads = 1, sets = Vec::new(), seed = None, resume = None, progress_every = Some(30.0)))]
fn run(
    py: Python<'_>,
    scene: Option<PathBuf>,
    out: PathBuf,
    threads: usize,
    sets: Vec<String>,
    seed: Option<u64>,
    resume: Option<PathBuf>,
    progress_every: Option<f64>,
) -> PyResult<(u64, f64)> {
    let options =
        RunOptions { scene, out, threads, seed, sets, resume, progress: progress(progress_every)?, label: None };
    let report = interruptible(py, move |interrupt| Tessera::new().run(&options, interrupt))?;
    Ok((report.steps, report.time))
}

/// Plans the sweep file `sweep` into the new directory `out` and runs it
/// here, as `tessera sweep --out` does; returns `(runs, runs done)`. A sweep
/// whose runs did not all finish raises, naming how many did not.
#[pyfunction]
#[pyo3(signature = (sweep, out, jobs = 0, threads = 1, progress_every = Some(30.0)))]
fn sweep(
    py: Python<'_>,
    sweep: PathBuf,
    out: PathBuf,
    jobs: usize,
    threads: usize,
    progress_every: Option<f64>,
) -> PyResult<(usize, usize)> {
    let options = SweepOptions {
        sweep: Some(sweep),
        mode: SweepMode::Run(out),
        jobs,
        threads,
        progress: progress(progress_every)?,
    };
    let report = interruptible(py, move |interrupt| Tessera::new().sweep(&options, interrupt))?;
    Ok((report.runs, report.done))
}

/// Checks the scene file `scene` and returns the report `tessera check` prints.
#[pyfunction]
#[pyo3(signature = (scene, sets = Vec::new(), seed = None))]
fn check(py: Python<'_>, scene: PathBuf, sets: Vec<String>, seed: Option<u64>) -> PyResult<String> {
    py.detach(|| Tessera::new().check(&scene, &sets, seed)).map_err(to_python)
}

/// The JSON Schema of scene files, as text.
#[pyfunction]
fn schema() -> String {
    serde_json::to_string_pretty(&Tessera::new().schema()).unwrap_or_default()
}

fn f64_bytes<'py>(py: Python<'py>, values: impl Iterator<Item = f64>) -> Bound<'py, PyBytes> {
    let bytes: Vec<u8> = values.flat_map(f64::to_le_bytes).collect();
    PyBytes::new(py, &bytes)
}

fn read(path: &PathBuf) -> PyResult<String> {
    std::fs::read_to_string(path).map_err(|e| SceneError::new_err(format!("{}: cannot read ({e})", path.display())))
}

/// The frame file at `path` as a dict: `time` (s), `kind_names`, and each
/// array as little-endian bytes (`id`, `kind`, `cell_id` of i64; `position`,
/// `velocity`, `force` of three f64 a particle; `radius`, `contact_force`).
#[pyfunction]
fn read_frame<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let frame = tessera_io::read_vtp(&read(&path)?)
        .map_err(|e| SceneError::new_err(format!("{}: not a Tessera frame ({e})", path.display())))?;
    let i64_bytes = |v: Vec<i64>| PyBytes::new(py, &v.into_iter().flat_map(i64::to_le_bytes).collect::<Vec<u8>>());
    let d = PyDict::new(py);
    d.set_item("time", frame.time)?;
    d.set_item("kind_names", frame.kind_names.clone())?;
    d.set_item("id", i64_bytes(frame.id.iter().map(|&i| i as i64).collect()))?;
    d.set_item("kind", i64_bytes(frame.kind.iter().map(|&k| i64::from(k)).collect()))?;
    d.set_item("cell_id", i64_bytes(frame.cell.clone()))?;
    d.set_item("position", f64_bytes(py, frame.position.iter().flatten().copied()))?;
    d.set_item("velocity", f64_bytes(py, frame.velocity.iter().flatten().copied()))?;
    d.set_item("force", f64_bytes(py, frame.force.iter().flatten().copied()))?;
    d.set_item("radius", f64_bytes(py, frame.radius.iter().copied()))?;
    d.set_item("contact_force", f64_bytes(py, frame.contact_force.iter().copied()))?;
    Ok(d)
}

/// The walls file at `path` as a list of dicts: `name`, `point`, `normal`
/// (m), `force` (N) and `outline` (its drawn corners, m).
#[pyfunction]
fn read_walls<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let walls = tessera_io::read_walls_vtp(&read(&path)?)
        .map_err(|e| SceneError::new_err(format!("{}: not a Tessera walls file ({e})", path.display())))?;
    walls
        .walls
        .into_iter()
        .map(|w| {
            let d = PyDict::new(py);
            d.set_item("name", w.name)?;
            d.set_item("point", w.point.to_vec())?;
            d.set_item("normal", w.normal.to_vec())?;
            d.set_item("force", w.force.to_vec())?;
            d.set_item("outline", w.outline.iter().map(|p| p.to_vec()).collect::<Vec<_>>())?;
            Ok(d)
        })
        .collect()
}

mod log {
    //! The log of runs started from Python: progress and warnings as plain
    //! lines through `sys.stderr`.

    use std::io::Write;

    use pyo3::prelude::*;

    /// A line being formatted, written to `sys.stderr` when dropped.
    #[derive(Default)]
    pub struct PythonStderr(Vec<u8>);

    impl Write for PythonStderr {
        fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
            self.0.extend_from_slice(bytes);
            Ok(bytes.len())
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Drop for PythonStderr {
        fn drop(&mut self) {
            let text = String::from_utf8_lossy(&self.0).into_owned();
            Python::attach(|py| {
                let _ = py.import("sys").and_then(|sys| sys.getattr("stderr")?.call_method1("write", (text,)));
            });
        }
    }

    /// Installs the log once for the process: `RUST_LOG`'s events (default
    /// `warn`) and progress, without colour codes.
    pub fn install() {
        let _ = tracing_subscriber::fmt()
            .with_env_filter(tessera_cli::Progress::log_filter(true))
            .with_ansi(false)
            .with_writer(PythonStderr::default)
            .try_init();
    }
}

/// The extension module.
#[pymodule]
fn _tessera(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(schema, m)?)?;
    m.add_function(wrap_pyfunction!(read_frame, m)?)?;
    m.add_function(wrap_pyfunction!(read_walls, m)?)?;
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("UnstableError", m.py().get_type::<UnstableError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
