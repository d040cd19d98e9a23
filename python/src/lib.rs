//! `fipm._fipm`, the native half of the Python package `fipm` (python/fipm/__init__.py is
//! the other): thin calls into the fipm library, the one implementation the command line
//! uses too. A run is `fipm::commands::run::run` (what `fipm run` calls), a study
//! `fipm::study::driver::run` (what `fipm study run` calls), a bench
//! `fipm::commands::cosim_speed::run_with` (what `fipm bench` calls); a controller written in
//! Python is a [`Controller`] holding the Python object (`PyController`), registered by
//! name so that a run or a study's `modes` name it as they name `fipm` and `ipm`.
//!
//! Every call releases the GIL while it simulates; a Python controller takes it back for
//! each tick. An error is `fipm.FipmError` (a `ValueError`) with the message the command
//! line prints after `fipm: error: `.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use fipm::commands::{cosim_speed, run};
use fipm::config::{Config, Preset};
use fipm::controller::{Channel, Command, Controller, ControllerView, Support};
use fipm::experiment::registry::{Built, Registry};
use fipm::experiment::scenario::{self, Scenario};
use fipm::precision::Format;
use fipm::robot::{NJ, RobotParams, SensorSnapshot, Side};
use fipm::study::{Shard, Study, driver};

create_exception!(
    _fipm,
    FipmError,
    PyValueError,
    "An error fipm reports: bad input (a key, a value, a file), a run that cannot go on, a study refused; the message is the one the command line prints."
);

/// The error as the command line prints it (`fipm: error: {e:#}`), as a `FipmError`;
/// caused by the Python exception a controller raised, if it did.
fn to_py(py: Python<'_>, e: anyhow::Error, raised: &Raised) -> PyErr {
    let err = FipmError::new_err(format!("{e:#}"));
    if let Some(cause) = raised.lock().unwrap_or_else(|p| p.into_inner()).take() {
        err.set_cause(py, Some(cause));
    }
    err
}

/// The Python exception a controller raised, kept for the error that ends its run.
type Raised = Arc<Mutex<Option<PyErr>>>;

/// The joint names, in the order of a command's torques and of every per-joint sensor
/// array (`fipm::robot::jidx`: left hip, knee, ankle, then right).
const JOINTS: [&str; NJ] = ["hip_L", "knee_L", "ankle_L", "hip_R", "knee_R", "ankle_R"];

/// What the robot's sensors read at one tick: the `SensorSnapshot` a Rust controller sees.
#[pyclass(frozen, name = "Sensors", module = "fipm")]
struct Sensors {
    s: SensorSnapshot,
}

#[pymethods]
impl Sensors {
    /// Time of the reading, s.
    #[getter]
    fn t(&self) -> f64 {
        self.s.t
    }
    /// The six cylinders' rod displacements (arm x joint angle), m, in `fipm.JOINTS` order.
    #[getter]
    fn displacement(&self) -> [f64; NJ] {
        self.s.displacement
    }
    /// The six cylinders' rod forces, N, in `fipm.JOINTS` order.
    #[getter]
    fn force(&self) -> [f64; NJ] {
        self.s.force
    }
    /// The two feet's contact normal forces, left and right, N.
    #[getter]
    fn touch(&self) -> [f64; 2] {
        self.s.touch
    }
    /// The IMU's trunk quaternion (w, x, y, z).
    #[getter]
    fn quat(&self) -> [f64; 4] {
        self.s.quat
    }
    /// Angular rate, IMU frame, rad/s (`gyro[1]`: the pitch rate, positive tipping forward).
    #[getter]
    fn gyro(&self) -> [f64; 3] {
        self.s.gyro
    }
    /// Specific force, IMU frame, m/s^2 (+g upward at rest).
    #[getter]
    fn accel(&self) -> [f64; 3] {
        self.s.accel
    }
    /// Trunk pitch from the IMU quaternion, rad (positive: leaning forward).
    fn pitch(&self) -> f64 {
        self.s.pitch()
    }
    fn __repr__(&self) -> String {
        format!(
            "Sensors(t={}, displacement={:?}, force={:?}, touch={:?}, quat={:?}, gyro={:?}, accel={:?})",
            self.s.t,
            self.s.displacement,
            self.s.force,
            self.s.touch,
            self.s.quat,
            self.s.gyro,
            self.s.accel
        )
    }
}

/// A controller written in Python: an object with `tick(sensors)` returning six torques,
/// N m, in `fipm.JOINTS` order (the torque on each joint's distal link about +y, as a Rust
/// `Command`). Optional: `channels` (column names it adds to trace.csv) with
/// `channel_values()` (this tick's values, in order), and `view()` (a dict of
/// `ControllerView`'s fields, `support` one of "D", "L", "R").
struct PyController {
    obj: Py<PyAny>,
    has_view: bool,
    channels: &'static [Channel],
    values: Vec<f64>,
    view: ControllerView,
    raised: Raised,
    /// The tick at which it raised, once it has.
    failed: bool,
}

/// The channels' names live as long as the process: a study builds its controllers run
/// after run, so one leaked list per distinct set of names.
fn interned_channels(names: Vec<String>) -> &'static [Channel] {
    static SEEN: Mutex<Vec<(Vec<String>, &'static [Channel])>> = Mutex::new(Vec::new());
    let mut seen = SEEN.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((_, c)) = seen.iter().find(|(n, _)| *n == names) {
        return c;
    }
    let channels: Vec<Channel> = names
        .iter()
        .map(|n| (&*Box::leak(n.clone().into_boxed_str()), Format::Fixed(6)))
        .collect();
    let channels: &'static [Channel] = Box::leak(channels.into_boxed_slice());
    seen.push((names, channels));
    channels
}

impl PyController {
    fn new(py: Python<'_>, obj: Py<PyAny>, raised: Raised) -> PyResult<Self> {
        let b = obj.bind(py);
        if !b.hasattr(intern!(py, "tick"))? {
            return Err(FipmError::new_err(format!(
                "the controller {} has no tick(sensors) method",
                b.repr()?
            )));
        }
        let mut names = Vec::new();
        if b.hasattr(intern!(py, "channels"))? {
            for n in b.getattr(intern!(py, "channels"))?.try_iter()? {
                let n: String = n?.extract()?;
                let plain =
                    !n.is_empty() && n.bytes().all(|c| c.is_ascii_alphanumeric() || c == b'_');
                if !plain {
                    return Err(FipmError::new_err(format!(
                        "channel name {n:?}: use letters, digits and '_' only"
                    )));
                }
                names.push(n);
            }
            if !names.is_empty() && !b.hasattr(intern!(py, "channel_values"))? {
                return Err(FipmError::new_err(
                    "the controller names channels but has no channel_values() method",
                ));
            }
        }
        let n = names.len();
        Ok(PyController {
            has_view: b.hasattr(intern!(py, "view"))?,
            channels: interned_channels(names),
            values: vec![0.0; n],
            obj,
            view: ControllerView::initial(Support::Double),
            raised,
            failed: false,
        })
    }

    /// One tick in Python: the torques, then the channels and the view.
    fn call(&mut self, py: Python<'_>, s: &SensorSnapshot) -> PyResult<Command> {
        let b = self.obj.bind(py);
        let sensors = Bound::new(py, Sensors { s: *s })?;
        let out = b.call_method1(intern!(py, "tick"), (sensors,))?;
        let mut torque = [0.0; NJ];
        let mut k = 0;
        for v in out.try_iter()? {
            let v: f64 = v?.extract()?;
            if k < NJ {
                torque[k] = v;
            }
            k += 1;
        }
        if k != NJ {
            return Err(FipmError::new_err(format!(
                "tick returned {k} torques; it must return {NJ}, one per joint in fipm.JOINTS order ({})",
                JOINTS.join(", ")
            )));
        }
        if let Some(v) = torque.iter().find(|v| !v.is_finite()) {
            return Err(FipmError::new_err(format!(
                "tick returned the torque {v}: every torque must be finite"
            )));
        }
        if !self.values.is_empty() {
            let vals = b.call_method0(intern!(py, "channel_values"))?;
            let mut k = 0;
            for v in vals.try_iter()? {
                let v: f64 = v?.extract()?;
                if k < self.values.len() {
                    self.values[k] = v;
                }
                k += 1;
            }
            if k != self.values.len() {
                return Err(FipmError::new_err(format!(
                    "channel_values() returned {k} values for the {} channels",
                    self.values.len()
                )));
            }
        }
        if self.has_view {
            let view = b.call_method0(intern!(py, "view"))?;
            let view = view.cast::<PyDict>().map_err(|_| {
                FipmError::new_err("view() must return a dict of ControllerView's fields")
            })?;
            self.view = read_view(view)?;
        }
        Ok(Command { torque })
    }
}

/// A `ControllerView` from a dict: the fields given, the rest at zero (support D).
fn read_view(d: &Bound<'_, PyDict>) -> PyResult<ControllerView> {
    let mut v = ControllerView::initial(Support::Double);
    for (k, value) in d.iter() {
        let key: String = k.extract()?;
        let slot = match key.as_str() {
            "support" => {
                let s: String = value.extract()?;
                v.support = match s.as_str() {
                    "D" => Support::Double,
                    "L" => Support::Single(Side::L),
                    "R" => Support::Single(Side::R),
                    _ => {
                        return Err(FipmError::new_err(format!(
                            "view()'s support {s:?}: give \"D\", \"L\" or \"R\""
                        )));
                    }
                };
                continue;
            }
            "x_st" => &mut v.x_st,
            "z_st" => &mut v.z_st,
            "pitch" => &mut v.pitch,
            "vx" => &mut v.vx,
            "vx_des" => &mut v.vx_des,
            "zmp_cmd" => &mut v.zmp_cmd,
            "zmp_demand" => &mut v.zmp_demand,
            "energy" => &mut v.energy,
            "t_hip" => &mut v.t_hip,
            "t_ankle" => &mut v.t_ankle,
            _ => {
                return Err(FipmError::new_err(format!(
                    "view()'s key {key:?}: the keys are support, x_st, z_st, pitch, vx, vx_des, zmp_cmd, zmp_demand, energy, t_hip, t_ankle"
                )));
            }
        };
        *slot = value.extract()?;
    }
    Ok(v)
}

impl Controller for PyController {
    fn tick(&mut self, s: &SensorSnapshot) -> Command {
        if self.failed {
            return Command::default();
        }
        Python::attach(|py| match self.call(py, s) {
            Ok(c) => c,
            Err(e) => {
                self.failed = true;
                *self.raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                Command::default()
            }
        })
    }

    fn view(&self) -> ControllerView {
        self.view
    }

    fn channels(&self) -> &'static [Channel] {
        self.channels
    }

    fn channel_values(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.values);
    }

    fn failure(&mut self) -> Option<anyhow::Error> {
        if !self.failed {
            return None;
        }
        let text = Python::attach(|py| {
            self.raised
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .as_ref()
                .map(|e| {
                    e.value(py)
                        .repr()
                        .map_or_else(|_| e.to_string(), |r| r.to_string())
                })
        });
        Some(anyhow::anyhow!(
            "the Python controller raised {}",
            text.unwrap_or_default()
        ))
    }
}

/// JSON text into Python values (`json.loads`).
fn json_value<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import(intern!(py, "json"))?
        .call_method1(intern!(py, "loads"), (text,))
}

/// The robot as the controller knows it, and the run's complete configuration, as dicts.
fn start_args<'py>(
    py: Python<'py>,
    robot: &RobotParams,
    cfg: &Config,
) -> PyResult<Bound<'py, PyTuple>> {
    let r = serde_json::to_string(robot).map_err(|e| FipmError::new_err(e.to_string()))?;
    let c = serde_json::to_string(cfg).map_err(|e| FipmError::new_err(e.to_string()))?;
    PyTuple::new(py, [json_value(py, &r)?, json_value(py, &c)?])
}

/// How a Python controller is made for each run: `factory()` (a class, a function), or the
/// one object given to a single run.
#[derive(Clone)]
enum Source {
    Factory(Arc<Py<PyAny>>),
    Once(Arc<Mutex<Option<Py<PyAny>>>>),
}

/// Registers `source` as `name`: each run makes its controller, calls its `start(robot,
/// config)` if it has one (the robot as read from the model, the run's configuration, both
/// dicts), and wraps it.
fn register(
    reg: Registry,
    name: &str,
    source: Source,
    raised: &Raised,
) -> anyhow::Result<Registry> {
    let raised = raised.clone();
    let name_owned = name.to_string();
    reg.with(name, move |robot, cfg, _profile| {
        Python::attach(|py| {
            let obj = match &source {
                Source::Factory(f) => f.bind(py).call0()?.unbind(),
                Source::Once(slot) => slot
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .take()
                    .ok_or_else(|| {
                        FipmError::new_err(format!(
                            "the controller object given as {name_owned:?} runs once; give a class or a function that makes one for each run"
                        ))
                    })?,
            };
            let b = obj.bind(py);
            if b.hasattr(intern!(py, "start"))? {
                b.call_method1(intern!(py, "start"), start_args(py, robot, cfg)?)?;
            }
            PyController::new(py, obj, raised.clone())
        })
        .map_err(|e: PyErr| {
            let text = Python::attach(|py| {
                e.value(py)
                    .repr()
                    .map_or_else(|_| e.to_string(), |r| r.to_string())
            });
            *raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            anyhow::anyhow!("cannot make the Python controller {name_owned:?}: {text}")
        })
        .map(|c| Built {
            controller: Box::new(c),
            zmp_limits: None,
        })
    })
}

/// The built-in controllers and the Python ones in `controllers` (name: a factory, or with
/// `once` the single object of one run).
fn registry(
    py: Python<'_>,
    controllers: Option<&Bound<'_, PyDict>>,
    once: bool,
    raised: &Raised,
) -> PyResult<Registry> {
    let mut reg = Registry::builtin();
    if let Some(d) = controllers {
        for (k, v) in d.iter() {
            let name: String = k.extract()?;
            let is_class = v.is_instance_of::<pyo3::types::PyType>();
            let is_object = !is_class && v.hasattr(intern!(py, "tick"))?;
            let source = if is_object && once {
                Source::Once(Arc::new(Mutex::new(Some(v.unbind()))))
            } else if !is_object && v.is_callable() {
                Source::Factory(Arc::new(v.unbind()))
            } else {
                return Err(FipmError::new_err(format!(
                    "controller {name:?}: a study makes one controller for each run; give a class or a function that returns one, not an object"
                )));
            };
            reg = register(reg, &name, source, raised).map_err(|e| to_py(py, e, raised))?;
        }
    }
    Ok(reg)
}

fn scenario_named(py: Python<'_>, name: &str) -> PyResult<&'static Scenario> {
    Scenario::named(name).map_err(|e| to_py(py, e, &Raised::default()))
}

/// `fipm run`: the scenario `scenario` into `out`; returns the controller's name (the
/// summary's mode) and the line the command ends with.
#[pyfunction]
#[pyo3(signature = (scenario, out, mode=None, preset=None, duration=None, sets=Vec::new(), profile=None, config=None, model=None, save_at=Vec::new(), from=None, controllers=None))]
#[allow(clippy::too_many_arguments)]
fn run_scenario(
    py: Python<'_>,
    scenario: &str,
    out: PathBuf,
    mode: Option<String>,
    preset: Option<String>,
    duration: Option<f64>,
    sets: Vec<String>,
    profile: Option<PathBuf>,
    config: Option<PathBuf>,
    model: Option<PathBuf>,
    save_at: Vec<f64>,
    from: Option<PathBuf>,
    controllers: Option<&Bound<'_, PyDict>>,
) -> PyResult<(String, String)> {
    let raised = Raised::default();
    let kind = scenario_named(py, scenario)?;
    let preset = preset
        .map(|p| p.parse::<Preset>())
        .transpose()
        .map_err(FipmError::new_err)?;
    let reg = registry(py, controllers, true, &raised)?;
    let args = run::RunArgs {
        out: &out,
        duration,
        mode: mode.as_deref(),
        profile: profile.as_deref(),
        save_at: &save_at,
        from: from.as_deref(),
        model: model.as_deref(),
        config: config.as_deref(),
        preset,
        sets: &sets,
    };
    let r = py.detach(|| run::run(kind, &args, &reg));
    let (mode, s) = r.map_err(|e| to_py(py, e, &raised))?;
    Ok((mode.clone(), run::report_line(kind, &mode, &out, &s)))
}

/// `fipm study run FILE --out DIR`: runs (or resumes) the study; returns its one-line
/// summary and the counts (simulated, reused, failed) and wall time.
#[pyfunction]
#[pyo3(signature = (file, out, threads=None, shard=None, traces=false, model=None, restart=false, controllers=None))]
#[allow(clippy::too_many_arguments)]
fn run_study(
    py: Python<'_>,
    file: PathBuf,
    out: PathBuf,
    threads: Option<usize>,
    shard: Option<String>,
    traces: bool,
    model: Option<PathBuf>,
    restart: bool,
    controllers: Option<&Bound<'_, PyDict>>,
) -> PyResult<(String, usize, usize, usize, f64)> {
    let raised = Raised::default();
    let reg = registry(py, controllers, false, &raised)?;
    let go = || -> anyhow::Result<driver::Done> {
        let study = Study::load_with(&file, &reg)?;
        if restart {
            driver::restart(&out)?;
        }
        let shard = match &shard {
            Some(s) => s.parse::<Shard>().map_err(anyhow::Error::msg)?,
            None => Shard::ALL,
        };
        let pool = fipm::study::workers(threads)?;
        let options = driver::RunOptions {
            shard,
            traces,
            model: model.as_deref(),
            ..driver::RunOptions::new(&reg)
        };
        pool.install(|| driver::run(&study, &out, &options))
    };
    let done = py.detach(go).map_err(|e| to_py(py, e, &raised))?;
    let c = done.report.counts;
    Ok((
        done.summary,
        c.simulated,
        c.reused,
        c.failed,
        done.report.wall_time,
    ))
}

/// A key as `fipm config` lists it: the key, its value as TOML text, its meaning with its
/// unit, its range (if it has one).
type KeyRow = (String, String, String, Option<String>);

/// Every configuration key as `fipm config` lists it ([`KeyRow`]).
#[pyfunction]
#[pyo3(signature = (config=None, sets=Vec::new()))]
fn config_keys(
    py: Python<'_>,
    config: Option<PathBuf>,
    sets: Vec<String>,
) -> PyResult<Vec<KeyRow>> {
    let none = Raised::default();
    let cfg = Config::load(config.as_deref(), &sets).map_err(|e| to_py(py, e.into(), &none))?;
    let values = toml::Table::try_from(&cfg).map_err(|e| FipmError::new_err(e.to_string()))?;
    let mut rows = Vec::new();
    for k in Config::keys() {
        let value = fipm::config::value_in(&values, &k.key)
            .map(|v| v.to_string())
            .unwrap_or_default();
        rows.push((k.key.clone(), value, k.doc.clone(), k.range()));
    }
    for (mode, own) in &cfg.walk_modes {
        for (key, value) in own {
            rows.push((
                format!("walk.{mode}.{key}"),
                value.to_string(),
                format!(
                    "The {mode} mode's own walk.{key}, over [walk]'s ([walk.{mode}] in a file)."
                ),
                None,
            ));
        }
    }
    Ok(rows)
}

/// The complete configuration as a TOML file (`fipm config --toml`).
#[pyfunction]
#[pyo3(signature = (config=None, sets=Vec::new()))]
fn config_toml(py: Python<'_>, config: Option<PathBuf>, sets: Vec<String>) -> PyResult<String> {
    let none = Raised::default();
    let cfg = Config::load(config.as_deref(), &sets).map_err(|e| to_py(py, e.into(), &none))?;
    Ok(cfg.to_toml())
}

/// `fipm bench --scenario S` with the controller `mode` (a built-in one, or a Python one in
/// `controllers`): the `BenchResult` as JSON text.
#[pyfunction]
#[pyo3(signature = (scenario, scratch, mode=None, sets=Vec::new(), controllers=None))]
fn bench_scenario(
    py: Python<'_>,
    scenario: &str,
    scratch: PathBuf,
    mode: Option<String>,
    sets: Vec<String>,
    controllers: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let raised = Raised::default();
    let kind = scenario_named(py, scenario)?;
    let reg = registry(py, controllers, false, &raised)?;
    let name = mode.unwrap_or_else(|| kind.task.default_controller().to_string());
    let go = || -> anyhow::Result<String> {
        let cfg = Config::load(None, &sets)?;
        let path = fipm::experiment::models::find(fipm::experiment::models::BIPED)?;
        let model = scenario::load_model(&path, &cfg)?;
        let r = cosim_speed::run_with(kind, &name, reg.find(&name)?, &model, &cfg, &scratch)?;
        Ok(serde_json::to_string(&r)?)
    };
    py.detach(go).map_err(|e| to_py(py, e, &raised))
}

/// Where models are looked for last: the checkout this module was built from.
const CHECKOUT_MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../models");

/// The folder a model is found in last (after `$FIPM_MODELS` and `./models`).
#[pyfunction]
fn fallback_models() -> String {
    CHECKOUT_MODELS.to_string()
}

#[pymodule]
fn _fipm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let models = Path::new(CHECKOUT_MODELS);
    fipm::experiment::models::set_fallback(models.canonicalize().unwrap_or(models.into()));
    m.add("FipmError", m.py().get_type::<FipmError>())?;
    m.add("JOINTS", PyTuple::new(m.py(), JOINTS)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Sensors>()?;
    m.add_function(wrap_pyfunction!(run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(run_study, m)?)?;
    m.add_function(wrap_pyfunction!(config_keys, m)?)?;
    m.add_function(wrap_pyfunction!(config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(bench_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(fallback_models, m)?)?;
    Ok(())
}
