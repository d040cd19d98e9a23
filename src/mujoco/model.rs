//! An owned, compiled MuJoCo model (`mjModel`), read-only once loaded.

use std::ffi::{CStr, CString, c_char, c_int};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

use mujoco_rs_sys as sys;

use super::error::MjError;
use super::handlers;

/// A compiled model. Immutable after load, so it is shared by reference between threads
/// (one [`super::Data`] per thread).
pub struct Model {
    ptr: NonNull<sys::mjModel>,
    warnings: Vec<String>,
    path: PathBuf,
}

// SAFETY: an mjModel is never written after `mj_loadXML` returns (all our accessors take
// `&self` and hand out shared slices), and MuJoCo documents concurrent read-only use of one
// model by several mjData as safe.
unsafe impl Send for Model {}
// SAFETY: see `Send`: no interior mutability is reachable through `&Model`.
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from `mj_loadXML`, is owned by us alone and is freed once here.
        unsafe { sys::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

/// Kinds of named objects, for typed id look-ups.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjKind {
    /// `mjOBJ_BODY`.
    Body,
    /// `mjOBJ_JOINT`.
    Joint,
    /// `mjOBJ_GEOM`.
    Geom,
    /// `mjOBJ_SITE`.
    Site,
    /// `mjOBJ_ACTUATOR`.
    Actuator,
    /// `mjOBJ_SENSOR`.
    Sensor,
    /// `mjOBJ_TENDON`.
    Tendon,
}

impl ObjKind {
    fn raw(self) -> c_int {
        let o = match self {
            ObjKind::Body => sys::mjtObj::BODY,
            ObjKind::Joint => sys::mjtObj::JOINT,
            ObjKind::Geom => sys::mjtObj::GEOM,
            ObjKind::Site => sys::mjtObj::SITE,
            ObjKind::Actuator => sys::mjtObj::ACTUATOR,
            ObjKind::Sensor => sys::mjtObj::SENSOR,
            ObjKind::Tendon => sys::mjtObj::TENDON,
        };
        o as c_int
    }

    /// Lower-case name used in messages.
    pub fn label(self) -> &'static str {
        match self {
            ObjKind::Body => "body",
            ObjKind::Joint => "joint",
            ObjKind::Geom => "geom",
            ObjKind::Site => "site",
            ObjKind::Actuator => "actuator",
            ObjKind::Sensor => "sensor",
            ObjKind::Tendon => "tendon",
        }
    }
}

/// An index into one of the model's object arrays, typed by what it indexes so that a
/// joint id cannot be used as a body id.
#[derive(Debug)]
pub struct Id<K> {
    index: usize,
    _kind: PhantomData<K>,
}
impl<K> Clone for Id<K> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<K> Copy for Id<K> {}
impl<K> PartialEq for Id<K> {
    fn eq(&self, other: &Self) -> bool {
        self.index == other.index
    }
}
impl<K> Eq for Id<K> {}

impl<K> Id<K> {
    /// The raw index.
    pub fn index(self) -> usize {
        self.index
    }
}

/// Marker types for [`Id`].
pub mod kind {
    /// A body.
    #[derive(Debug)]
    pub enum Body {}
    /// A joint.
    #[derive(Debug)]
    pub enum Joint {}
    /// A geom.
    #[derive(Debug)]
    pub enum Geom {}
    /// A site.
    #[derive(Debug)]
    pub enum Site {}
    /// An actuator.
    #[derive(Debug)]
    pub enum Actuator {}
    /// A sensor.
    #[derive(Debug)]
    pub enum Sensor {}
    /// A tendon.
    #[derive(Debug)]
    pub enum Tendon {}
}

/// Ties a marker type to its MuJoCo object kind.
pub trait Kind {
    /// The MuJoCo object kind.
    const KIND: ObjKind;
}
impl Kind for kind::Body {
    const KIND: ObjKind = ObjKind::Body;
}
impl Kind for kind::Joint {
    const KIND: ObjKind = ObjKind::Joint;
}
impl Kind for kind::Geom {
    const KIND: ObjKind = ObjKind::Geom;
}
impl Kind for kind::Site {
    const KIND: ObjKind = ObjKind::Site;
}
impl Kind for kind::Actuator {
    const KIND: ObjKind = ObjKind::Actuator;
}
impl Kind for kind::Sensor {
    const KIND: ObjKind = ObjKind::Sensor;
}
impl Kind for kind::Tendon {
    const KIND: ObjKind = ObjKind::Tendon;
}

/// Generates `&[T]` accessors over model arrays, sized `count * width`.
macro_rules! model_arrays {
    ($($(#[$doc:meta])* $name:ident : $ty:ty = $count:ident * $width:expr;)*) => {
        $(
            $(#[$doc])*
            pub fn $name(&self) -> &[$ty] {
                let m = self.raw();
                let len = m.$count as usize * $width as usize;
                if len == 0 {
                    return &[];
                }
                // SAFETY: MuJoCo allocates this array with exactly `count * width` elements
                // (see mjmodel.h), it lives as long as the model, and the model is never
                // written after load, so a shared slice of it is valid for `&self`.
                unsafe { std::slice::from_raw_parts(m.$name, len) }
            }
        )*
    };
}

/// Generates `&mut [T]` accessors over model arrays, for adjusting a model before it is shared.
macro_rules! model_arrays_mut {
    ($($(#[$doc:meta])* $name:ident => $field:ident : $ty:ty = $count:ident * $width:expr;)*) => {
        $(
            $(#[$doc])*
            pub fn $name(&mut self) -> &mut [$ty] {
                let m = self.raw();
                let len = m.$count as usize * $width as usize;
                let ptr = m.$field;
                if len == 0 {
                    return &mut [];
                }
                // SAFETY: as for the shared accessors; `&mut self` proves no Data and no other
                // view of the model exists, so this is the only live reference.
                unsafe { std::slice::from_raw_parts_mut(ptr, len) }
            }
        )*
    };
}

impl Model {
    /// Loads and compiles an MJCF file. Installs our MuJoCo error and warning handlers first
    /// and checks the library version. Compile warnings are kept in [`Model::warnings`].
    pub fn from_xml(path: impl AsRef<Path>) -> Result<Self, MjError> {
        let path = path.as_ref().to_path_buf();
        handlers::install();
        check_version()?;
        let load_err = |message: String| MjError::Load {
            path: path.clone(),
            message,
        };
        if !path.is_file() {
            return Err(load_err(
                "no such file (give --model PATH to an MJCF file)".into(),
            ));
        }
        let c_path = path
            .to_str()
            .and_then(|s| CString::new(s).ok())
            .ok_or_else(|| load_err("path is not valid UTF-8 or contains NUL".into()))?;
        let mut buf = vec![0 as c_char; 2048];
        handlers::take_warnings();
        // SAFETY: `c_path` is NUL-terminated, the VFS is optional (NULL), and `buf` is a
        // writable buffer whose true length we pass.
        let raw = unsafe {
            sys::mj_loadXML(
                c_path.as_ptr(),
                std::ptr::null(),
                buf.as_mut_ptr(),
                buf.len() as c_int,
            )
        };
        // SAFETY: MuJoCo writes a NUL-terminated string into `buf` (zeroed beforehand, so it
        // is terminated even when MuJoCo writes nothing).
        let message = unsafe { CStr::from_ptr(buf.as_ptr()) }
            .to_string_lossy()
            .trim()
            .to_string();
        let mut warnings = handlers::take_warnings();
        match NonNull::new(raw) {
            None => Err(load_err(if message.is_empty() {
                "MuJoCo gave no reason".into()
            } else {
                message
            })),
            Some(ptr) => {
                // On success the buffer may still hold a compiler warning.
                if !message.is_empty() {
                    warnings.insert(0, message);
                }
                Ok(Model {
                    ptr,
                    warnings,
                    path,
                })
            }
        }
    }

    /// Warnings MuJoCo raised while compiling this model (empty for a clean model).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The file this model was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    pub(super) fn as_ptr(&self) -> *const sys::mjModel {
        self.ptr.as_ptr()
    }

    fn raw(&self) -> &sys::mjModel {
        // SAFETY: `ptr` is valid for the model's lifetime and never mutated after load.
        unsafe { self.ptr.as_ref() }
    }

    /// Resolves a name to a typed id, or says which name is missing.
    pub fn id<K: Kind>(&self, name: &str) -> Result<Id<K>, MjError> {
        let missing = || MjError::MissingName {
            kind: K::KIND.label(),
            name: name.to_string(),
        };
        let c_name = CString::new(name).map_err(|_| missing())?;
        // SAFETY: model pointer valid; `c_name` NUL-terminated; MuJoCo only reads both.
        let id = unsafe { sys::mj_name2id(self.as_ptr(), K::KIND.raw(), c_name.as_ptr()) };
        if id < 0 {
            Err(missing())
        } else {
            Ok(Id {
                index: id as usize,
                _kind: PhantomData,
            })
        }
    }

    /// The name of an object, if it has one.
    pub fn name_of(&self, kind: ObjKind, index: usize) -> Option<String> {
        // SAFETY: model pointer valid; MuJoCo bounds-checks `index` and returns NULL for an
        // out-of-range id or an unnamed object.
        let p = unsafe { sys::mj_id2name(self.as_ptr(), kind.raw(), index as c_int) };
        if p.is_null() {
            return None;
        }
        // SAFETY: a non-NULL result points into the model's NUL-separated name buffer.
        let s = unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
        (!s.is_empty()).then_some(s)
    }

    /// Physics timestep, s.
    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }

    /// Sets the physics timestep, s. Only possible while the model is not shared.
    pub fn set_timestep(&mut self, dt: f64) {
        // SAFETY: `&mut self` proves no Data or other reader holds this model; the pointer
        // is valid and owned.
        unsafe { self.ptr.as_mut().opt.timestep = dt }
    }

    /// Gravity vector, m/s^2.
    pub fn gravity(&self) -> [f64; 3] {
        self.raw().opt.gravity
    }

    /// Number of position coordinates.
    pub fn nq(&self) -> usize {
        self.raw().nq as usize
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        self.raw().nv as usize
    }
    /// Number of actuators (controls).
    pub fn nu(&self) -> usize {
        self.raw().nu as usize
    }
    /// Number of activation states.
    pub fn na(&self) -> usize {
        self.raw().na as usize
    }
    /// Number of bodies, the world included.
    pub fn nbody(&self) -> usize {
        self.raw().nbody as usize
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        self.raw().njnt as usize
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        self.raw().ngeom as usize
    }
    /// Number of sites.
    pub fn nsite(&self) -> usize {
        self.raw().nsite as usize
    }
    /// Number of sensors.
    pub fn nsensor(&self) -> usize {
        self.raw().nsensor as usize
    }
    /// Total length of the sensor data vector.
    pub fn nsensordata(&self) -> usize {
        self.raw().nsensordata as usize
    }

    model_arrays! {
        /// Body masses, kg.
        body_mass: f64 = nbody * 1;
        /// Body positions in the parent frame, m.
        body_pos: f64 = nbody * 3;
        /// Body COM positions in the body frame, m.
        body_ipos: f64 = nbody * 3;
        /// Principal inertias, kg m^2.
        body_inertia: f64 = nbody * 3;
        /// Parent body ids.
        body_parentid: c_int = nbody * 1;
        /// Joint types (mjtJoint).
        jnt_type: c_int = njnt * 1;
        /// Address of each joint's first position coordinate.
        jnt_qposadr: c_int = njnt * 1;
        /// Address of each joint's first DOF.
        jnt_dofadr: c_int = njnt * 1;
        /// Body each joint belongs to.
        jnt_bodyid: c_int = njnt * 1;
        /// Joint limits, rad or m (meaningful when limited).
        jnt_range: f64 = njnt * 2;
        /// Joint each DOF belongs to.
        dof_jntid: c_int = nv * 1;
        /// Body each geom belongs to.
        geom_bodyid: c_int = ngeom * 1;
        /// Body each site belongs to.
        site_bodyid: c_int = nsite * 1;
        /// Site positions in their body's frame, m.
        site_pos: f64 = nsite * 3;
        /// Actuator transmission gear (moment arm for a joint transmission, m).
        actuator_gear: f64 = nu * 6;
        /// Actuator gain parameters (cylinder: area, m^2, first).
        actuator_gainprm: f64 = nu * sys::mjNGAIN;
        /// Actuator bias parameters (cylinder: bias0, bias1, bias2).
        actuator_biasprm: f64 = nu * sys::mjNBIAS;
        /// Actuator dynamics parameters (cylinder: time constant, s, first).
        actuator_dynprm: f64 = nu * sys::mjNDYN;
        /// Control limits.
        actuator_ctrlrange: f64 = nu * 2;
        /// Force limits, N.
        actuator_forcerange: f64 = nu * 2;
        /// Transmission target ids (joint id for a joint transmission).
        actuator_trnid: c_int = nu * 2;
        /// Sensor types (mjtSensor).
        sensor_type: c_int = nsensor * 1;
        /// Sensor output dimensions.
        sensor_dim: c_int = nsensor * 1;
        /// Sensor addresses in sensordata.
        sensor_adr: c_int = nsensor * 1;
        /// Sensor noise standard deviations.
        sensor_noise: f64 = nsensor * 1;
    }

    model_arrays_mut! {
        /// Body masses, kg (mutable).
        body_mass_mut => body_mass: f64 = nbody * 1;
        /// Principal inertias, kg m^2 (mutable).
        body_inertia_mut => body_inertia: f64 = nbody * 3;
        /// Site positions in their body's frame, m (mutable).
        site_pos_mut => site_pos: f64 = nsite * 3;
        /// Tendon length limits, m (mutable).
        tendon_range_mut => tendon_range: f64 = ntendon * 2;
        /// Geom friction (sliding, torsional, rolling) (mutable).
        geom_friction_mut => geom_friction: f64 = ngeom * 3;
        /// Geom contact solver reference (timeconst, dampratio) (mutable).
        geom_solref_mut => geom_solref: f64 = ngeom * sys::mjNREF;
    }

    /// Number of tendons.
    pub fn ntendon(&self) -> usize {
        self.raw().ntendon as usize
    }

    /// Total mass of all bodies, kg.
    pub fn total_mass(&self) -> f64 {
        self.body_mass().iter().sum()
    }
}

/// The version of the loaded libmujoco, e.g. 222.
pub fn version() -> i32 {
    // SAFETY: a pure query with no arguments.
    unsafe { sys::mj_version() }
}

/// Fails unless the loaded library is a 2.2.x, which is what the bindings' struct layouts
/// describe: a different library would misread every field.
pub fn check_version() -> Result<(), MjError> {
    let found = version();
    let expected = sys::mjVERSION_HEADER as i32;
    if found / 10 != expected / 10 {
        return Err(MjError::Version { found, expected });
    }
    Ok(())
}
