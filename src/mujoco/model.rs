//! An owned, compiled MuJoCo model (`mjModel`), read-only once loaded.

use std::ffi::{CStr, CString, c_char, c_int};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU64, Ordering};

use mujoco_rs_sys as sys;

use super::data::Data;
use super::error::MjError;
use super::handlers;

/// A compiled model. Immutable after load, so it is shared by reference between threads
/// (one [`super::Data`] per thread).
pub struct Model {
    ptr: NonNull<sys::mjModel>,
    warnings: Vec<String>,
    path: PathBuf,
    /// Unique per loaded model in this process: ids carry it, so an id resolved on one model
    /// is refused by another instead of indexing its arrays.
    serial: u64,
}

/// Serials of loaded models, never reused within a process.
static NEXT_SERIAL: AtomicU64 = AtomicU64::new(1);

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

/// Each `mjtSensor` value and its MJCF element name, paired by name rather than by
/// position so that the table cannot drift from the header's numbering.
const SENSOR_TYPES: [(sys::mjtSensor, &str); 37] = {
    use sys::mjtSensor as S;
    [
        (S::TOUCH, "touch"),
        (S::ACCELEROMETER, "accelerometer"),
        (S::VELOCIMETER, "velocimeter"),
        (S::GYRO, "gyro"),
        (S::FORCE, "force"),
        (S::TORQUE, "torque"),
        (S::MAGNETOMETER, "magnetometer"),
        (S::RANGEFINDER, "rangefinder"),
        (S::JOINTPOS, "jointpos"),
        (S::JOINTVEL, "jointvel"),
        (S::TENDONPOS, "tendonpos"),
        (S::TENDONVEL, "tendonvel"),
        (S::ACTUATORPOS, "actuatorpos"),
        (S::ACTUATORVEL, "actuatorvel"),
        (S::ACTUATORFRC, "actuatorfrc"),
        (S::BALLQUAT, "ballquat"),
        (S::BALLANGVEL, "ballangvel"),
        (S::JOINTLIMITPOS, "jointlimitpos"),
        (S::JOINTLIMITVEL, "jointlimitvel"),
        (S::JOINTLIMITFRC, "jointlimitfrc"),
        (S::TENDONLIMITPOS, "tendonlimitpos"),
        (S::TENDONLIMITVEL, "tendonlimitvel"),
        (S::TENDONLIMITFRC, "tendonlimitfrc"),
        (S::FRAMEPOS, "framepos"),
        (S::FRAMEQUAT, "framequat"),
        (S::FRAMEXAXIS, "framexaxis"),
        (S::FRAMEYAXIS, "frameyaxis"),
        (S::FRAMEZAXIS, "framezaxis"),
        (S::FRAMELINVEL, "framelinvel"),
        (S::FRAMEANGVEL, "frameangvel"),
        (S::FRAMELINACC, "framelinacc"),
        (S::FRAMEANGACC, "frameangacc"),
        (S::SUBTREECOM, "subtreecom"),
        (S::SUBTREELINVEL, "subtreelinvel"),
        (S::SUBTREEANGMOM, "subtreeangmom"),
        (S::CLOCK, "clock"),
        (S::USER, "user"),
    ]
};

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
    /// `mjOBJ_KEY`.
    Key,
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
            ObjKind::Key => sys::mjtObj::KEY,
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
            ObjKind::Key => "keyframe",
        }
    }
}

/// An index into one of the model's object arrays, typed by what it indexes so that a
/// joint id cannot be used as a body id, and stamped with the model it was resolved on so
/// that the wrapper refuses it on any other model (see [`Model::index_of`]).
#[derive(Debug)]
pub struct Id<K> {
    index: usize,
    model: u64,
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
        self.index == other.index && self.model == other.model
    }
}
impl<K> Eq for Id<K> {}

impl<K> Id<K> {
    /// The raw index into the arrays of the model it was resolved on. Indexing a slice with
    /// it is bounds-checked; anything that hands an id to MuJoCo goes through
    /// [`Model::index_of`], which also checks the model.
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

/// Generates `&[T]` accessors over model arrays, sized `count * width`, and with a second
/// name the per-object view (object `i`'s `width` values), so that no caller computes a
/// stride.
macro_rules! model_arrays {
    ($($(#[$doc:meta])* $name:ident $(, $of:ident)? : $ty:ty = $count:ident * $width:expr;)*) => {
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
            $(
                #[doc = concat!("Object `i`'s values of [`Self::", stringify!($name), "`].")]
                pub fn $of(&self, i: usize) -> &[$ty] {
                    let w = $width as usize;
                    &self.$name()[i * w..(i + 1) * w]
                }
            )?
        )*
    };
}

/// Generates `&mut [T]` accessors over model arrays for [`ModelEdit`], and with a second
/// name the per-object view.
macro_rules! model_arrays_mut {
    ($($(#[$doc:meta])* $name:ident $(, $of:ident)? => $field:ident : $ty:ty = $count:ident * $width:expr;)*) => {
        $(
            $(#[$doc])*
            pub fn $name(&mut self) -> &mut [$ty] {
                let m = self.model.raw();
                let len = m.$count as usize * $width as usize;
                let ptr = m.$field;
                if len == 0 {
                    return &mut [];
                }
                // SAFETY: as for the shared accessors; the edit holds `&mut Model`, so no Data
                // and no other view of the model exists and this is the only live reference.
                unsafe { std::slice::from_raw_parts_mut(ptr, len) }
            }
            $(
                #[doc = concat!("Object `i`'s values of [`Self::", stringify!($name), "`].")]
                pub fn $of(&mut self, i: usize) -> &mut [$ty] {
                    let w = $width as usize;
                    &mut self.$name()[i * w..(i + 1) * w]
                }
            )?
        )*
    };
}

impl Model {
    /// An independent copy (`mj_copyModel`), e.g. to edit without touching the original. It
    /// gets its own serial: ids resolved on the original are refused on the copy.
    pub fn duplicate(&self) -> Self {
        // SAFETY: a NULL destination makes mj_copyModel allocate; the source is a valid model
        // not written during the copy (`&self`). An allocation failure goes to mju_error.
        let raw = unsafe { sys::mj_copyModel(std::ptr::null_mut(), self.ptr.as_ptr()) };
        Model {
            ptr: NonNull::new(raw).expect("mj_copyModel returned NULL after mju_error"),
            warnings: self.warnings.clone(),
            path: self.path.clone(),
            serial: NEXT_SERIAL.fetch_add(1, Ordering::Relaxed),
        }
    }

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
        // The system's reason (no such file, a symlink loop, no permission), then the fix.
        match std::fs::metadata(&path) {
            Ok(m) if m.is_file() => {}
            Ok(_) => {
                return Err(load_err(
                    "not a regular file (give --model PATH to an MJCF file)".into(),
                ));
            }
            Err(e) => {
                return Err(load_err(format!("{e} (give --model PATH to an MJCF file)")));
            }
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
                    serial: NEXT_SERIAL.fetch_add(1, Ordering::Relaxed),
                })
            }
        }
    }

    /// Warnings MuJoCo raised while compiling this model (empty for a clean model).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The file this model was loaded from, or, for a scene generated from a model file (the
    /// stones), that file ([`Model::set_path`]).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Names the model file a generated scene was built from: the scene itself is a
    /// temporary file, gone once compiled.
    pub fn set_path(&mut self, path: &Path) {
        self.path = path.to_path_buf();
    }

    /// This model's serial, unique in the process: a copy gets its own. What a saved state
    /// ([`super::SavedData`]) checks it is restored on.
    pub fn serial(&self) -> u64 {
        self.serial
    }

    /// A digest of the compiled model: its sizes, options, visual and statistics header and
    /// its whole buffer (every array: geometry, inertia, actuators, names), 16 hex digits.
    /// Two models simulate alike if their digests agree: what a state saved to a file
    /// ([`super::Data::state_bytes`]) checks it is restored into. Deterministic: MuJoCo zeroes
    /// a model's header and buffer when it makes one, so padding hashes as zeros.
    pub fn digest(&self) -> String {
        let header = std::mem::offset_of!(sys::mjModel, buffer);
        let m = self.raw();
        // SAFETY: the first `header` bytes are the struct's own plain fields (ints and
        // doubles, and padding MuJoCo zeroed); `buffer` holds `nbuffer` bytes MuJoCo
        // allocated and zeroed before filling. Both are only read, under `&self`.
        let (head, buffer) = unsafe {
            (
                std::slice::from_raw_parts(self.ptr.as_ptr() as *const u8, header),
                std::slice::from_raw_parts(m.buffer as *const u8, m.nbuffer as usize),
            )
        };
        let mut h = crate::hash::Fnv::new();
        h.write(head);
        h.write(buffer);
        format!("{:016x}", h.finish())
    }

    pub(super) fn as_ptr(&self) -> *const sys::mjModel {
        self.ptr.as_ptr()
    }

    pub(super) fn raw(&self) -> &sys::mjModel {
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
                model: self.serial,
                _kind: PhantomData,
            })
        }
    }

    /// The index of `id` in this model, or an error if it was resolved on another model.
    /// Every wrapper call that passes an id to MuJoCo goes through here.
    pub fn index_of<K: Kind>(&self, id: Id<K>) -> Result<usize, MjError> {
        if id.model == self.serial {
            Ok(id.index)
        } else {
            Err(MjError::ForeignId {
                kind: K::KIND.label(),
                index: id.index,
                model: self.path.clone(),
            })
        }
    }

    /// Changes model parameters, then recomputes the constants MuJoCo derives from them
    /// (`mj_setConst`: subtree masses, inverse weights, tendon rest lengths, actuator
    /// accelerations, ...), so that an edited model behaves as if compiled with the new values.
    /// The only way to write model arrays.
    pub fn edit<R>(&mut self, f: impl FnOnce(&mut ModelEdit) -> R) -> R {
        let result = f(&mut ModelEdit { model: self });
        let scratch = Data::new(self);
        // SAFETY: both pointers are valid; `scratch` was made from this model and nothing
        // else reads the model while `&mut self` is held. mj_setConst writes only the model's
        // derived fields and the scratch data.
        unsafe { sys::mj_setConst(self.ptr.as_ptr(), scratch.as_ptr()) };
        drop(scratch);
        result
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

    /// The positions (nq) of the keyframe called `name`, if the model has one. Only the
    /// unit test that holds the `stand` keyframe to the pose every run starts from reads a
    /// keyframe: a run places the robot itself (`CoSim::place_standing`).
    #[cfg(test)]
    pub(crate) fn keyframe_qpos(&self, name: &str) -> Option<&[f64]> {
        let m = self.raw();
        let nq = m.nq as usize;
        let key = (0..m.nkey as usize)
            .find(|&k| self.name_of(ObjKind::Key, k).as_deref() == Some(name))?;
        // SAFETY: MuJoCo allocates key_qpos with nkey * nq elements; it lives as long as the
        // model and is read-only under `&self`.
        Some(unsafe { std::slice::from_raw_parts(m.key_qpos.add(key * nq), nq) })
    }

    /// Offscreen framebuffer size, pixels (`<visual><global offwidth offheight>`).
    pub fn offscreen_size(&self) -> (i32, i32) {
        let g = &self.raw().vis.global;
        (g.offwidth, g.offheight)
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

    /// The MJCF element that declares sensor `index` (`touch`, `actuatorpos`, `framequat`,
    /// ...), read from its `sensor_type`: the name a reader of the model file knows it by.
    /// `None` for a type code this MuJoCo's header does not list.
    pub fn sensor_type_name(&self, index: usize) -> Option<&'static str> {
        let t = *self.sensor_type().get(index)?;
        SENSOR_TYPES
            .iter()
            .find(|(k, _)| *k as c_int == t)
            .map(|&(_, name)| name)
    }

    model_arrays! {
        /// Body masses, kg.
        body_mass: f64 = nbody * 1;
        /// Body positions in the parent frame, m.
        body_pos, body_pos_of: f64 = nbody * 3;
        /// Body COM positions in the body frame, m.
        body_ipos, body_ipos_of: f64 = nbody * 3;
        /// Principal inertias, kg m^2.
        body_inertia, body_inertia_of: f64 = nbody * 3;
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
        jnt_range, jnt_range_of: f64 = njnt * 2;
        /// Joint each DOF belongs to.
        dof_jntid: c_int = nv * 1;
        /// Passive damping of each DOF, N m s/rad or N s/m.
        dof_damping: f64 = nv * 1;
        /// Body each geom belongs to.
        geom_bodyid: c_int = ngeom * 1;
        /// Body each site belongs to.
        site_bodyid: c_int = nsite * 1;
        /// Site positions in their body's frame, m.
        site_pos, site_pos_of: f64 = nsite * 3;
        /// Geom friction (sliding, torsional, rolling).
        geom_friction, geom_friction_of: f64 = ngeom * 3;
        /// Geom sizes (box: half-lengths), m.
        geom_size, geom_size_of: f64 = ngeom * 3;
        /// Geom contact reference (timeconst, dampratio; or -stiffness, -damping).
        geom_solref, geom_solref_of: f64 = ngeom * sys::mjNREF;
        /// Geom contact impedance (dmin, dmax, width, midpoint, power).
        geom_solimp, geom_solimp_of: f64 = ngeom * sys::mjNIMP;
        /// Geom bounding-sphere radii, m.
        geom_rbound: f64 = ngeom * 1;
        /// Predefined contact pairs' first geom.
        pair_geom1: c_int = npair * 1;
        /// Predefined contact pairs' second geom.
        pair_geom2: c_int = npair * 1;
        /// Predefined contact pairs' solver reference (direct form: -stiffness, -damping).
        pair_solref, pair_solref_of: f64 = npair * sys::mjNREF;
        /// Predefined contact pairs' solver impedance.
        pair_solimp, pair_solimp_of: f64 = npair * sys::mjNIMP;
        /// Actuator transmission gear (moment arm for a joint transmission, m).
        actuator_gear, actuator_gear_of: f64 = nu * 6;
        /// Actuator gain parameters (cylinder: area, m^2, first).
        actuator_gainprm, actuator_gainprm_of: f64 = nu * sys::mjNGAIN;
        /// Actuator bias parameters (cylinder: bias0, bias1, bias2).
        actuator_biasprm, actuator_biasprm_of: f64 = nu * sys::mjNBIAS;
        /// Actuator dynamics parameters (cylinder: time constant, s, first).
        actuator_dynprm, actuator_dynprm_of: f64 = nu * sys::mjNDYN;
        /// Control limits.
        actuator_ctrlrange, actuator_ctrlrange_of: f64 = nu * 2;
        /// Force limits, N.
        actuator_forcerange, actuator_forcerange_of: f64 = nu * 2;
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
        /// Tendon lengths at qpos0, m (derived by MuJoCo: see [`Model::edit`]).
        tendon_length0: f64 = ntendon * 1;
        /// Subtree masses, kg (derived by MuJoCo: see [`Model::edit`]).
        body_subtreemass: f64 = nbody * 1;
    }
}

/// Write access to a model's parameters, inside [`Model::edit`]; reads go through [`Model`].
pub struct ModelEdit<'a> {
    model: &'a mut Model,
}

impl std::ops::Deref for ModelEdit<'_> {
    type Target = Model;
    fn deref(&self) -> &Model {
        self.model
    }
}

impl ModelEdit<'_> {
    model_arrays_mut! {
        /// Body masses, kg (mutable).
        body_mass_mut => body_mass: f64 = nbody * 1;
        /// Principal inertias, kg m^2 (mutable).
        body_inertia_mut, body_inertia_of_mut => body_inertia: f64 = nbody * 3;
        /// Site positions in their body's frame, m (mutable).
        site_pos_mut, site_pos_of_mut => site_pos: f64 = nsite * 3;
        /// Tendon length limits, m (mutable).
        tendon_range_mut, tendon_range_of_mut => tendon_range: f64 = ntendon * 2;
        /// Geom friction (sliding, torsional, rolling) (mutable).
        geom_friction_mut, geom_friction_of_mut => geom_friction: f64 = ngeom * 3;
        /// Geom contact solver reference (timeconst, dampratio) (mutable).
        geom_solref_mut, geom_solref_of_mut => geom_solref: f64 = ngeom * sys::mjNREF;
        /// Geom sizes (box: half-lengths), m (mutable).
        geom_size_mut, geom_size_of_mut => geom_size: f64 = ngeom * 3;
        /// Geom bounding-sphere radii, m (mutable: MuJoCo derives them at compile time only).
        geom_rbound_mut => geom_rbound: f64 = ngeom * 1;
        /// Predefined contact pairs' solver reference (mutable).
        pair_solref_mut, pair_solref_of_mut => pair_solref: f64 = npair * sys::mjNREF;
        /// Predefined contact pairs' solver impedance (mutable).
        pair_solimp_mut, pair_solimp_of_mut => pair_solimp: f64 = npair * sys::mjNIMP;
        /// Geom positions in their body's frame, m (mutable).
        geom_pos_mut, geom_pos_of_mut => geom_pos: f64 = ngeom * 3;
        /// Whether a geom's frame is its body's (1) or its body's inertial frame (2), which
        /// kinematics then copies instead of applying `geom_pos` (mutable: a geom moved off
        /// that frame must be set to 0, or it stays where it was).
        geom_sameframe_mut => geom_sameframe: u8 = ngeom * 1;
        /// Site sizes, m (mutable).
        site_size_mut, site_size_of_mut => site_size: f64 = nsite * 3;
        /// Passive damping of each DOF (mutable).
        dof_damping_mut => dof_damping: f64 = nv * 1;
        /// Actuator dynamics parameters (cylinder: time constant, s, first) (mutable).
        actuator_dynprm_mut, actuator_dynprm_of_mut => actuator_dynprm: f64 = nu * sys::mjNDYN;
        /// Actuator bias parameters (cylinder: bias0, bias1, bias2) (mutable).
        actuator_biasprm_mut, actuator_biasprm_of_mut => actuator_biasprm: f64 = nu * sys::mjNBIAS;
    }
}

impl Model {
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
