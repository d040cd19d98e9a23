//! Simulation state (`mjData`) tied to the model it was made from.

use std::ffi::c_int;
use std::ptr::NonNull;

use mujoco_rs_sys as sys;
use nalgebra::{Matrix3, Vector3};

use super::error::MjError;
use super::model::{Id, Model, ObjKind, kind};

/// One simulation's state. Borrowing its [`Model`] keeps the model alive and unchanged for
/// as long as the state exists; stepping takes `&mut self`, so no slice handed out earlier
/// can observe a step.
pub struct Data<'m> {
    ptr: NonNull<sys::mjData>,
    model: &'m Model,
}

// SAFETY: an mjData is plain memory owned by this value; moving it to another thread is fine
// (the model it reads is `Sync`). It is not `Sync`: stepping needs exclusive access.
unsafe impl Send for Data<'_> {}

impl std::fmt::Debug for Data<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data")
            .field("time", &self.time())
            .finish_non_exhaustive()
    }
}

impl Drop for Data<'_> {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from `mj_makeData`, is owned by us alone and is freed once here.
        unsafe { sys::mj_deleteData(self.ptr.as_ptr()) }
    }
}

/// Generates shared slice accessors over mjData arrays sized from the model (`read`), and for
/// the arrays a caller may write (`write`: the state and the inputs) mutable ones too: what
/// MuJoCo computes from the state (positions, sensors, actuator forces) gets no writer.
macro_rules! data_arrays {
    (@read $(#[$doc:meta])* $name:ident $(, $of:ident)? : $ty:ty = $count:ident * $width:expr) => {
        $(#[$doc])*
        pub fn $name(&self) -> &[$ty] {
            let len = self.model.$count() * $width;
            if len == 0 {
                return &[];
            }
            // SAFETY: mj_makeData allocates this array with `count * width` elements for
            // this model; the pointer stays valid for the data's lifetime and `&self`
            // excludes writers.
            unsafe { std::slice::from_raw_parts(self.raw().$name, len) }
        }
        $(
            #[doc = concat!("Object `i`'s values of [`Self::", stringify!($name), "`].")]
            pub fn $of(&self, i: usize) -> &[$ty] {
                &self.$name()[i * $width..(i + 1) * $width]
            }
        )?
    };
    (
        write { $($(#[$wdoc:meta])* $w:ident, $w_mut:ident $(, $w_of_mut:ident)? : $wty:ty = $wcount:ident * $wwidth:expr;)* }
        read { $($(#[$rdoc:meta])* $r:ident $(, $r_of:ident)? : $rty:ty = $rcount:ident * $rwidth:expr;)* }
    ) => {
        $(
            data_arrays!(@read $(#[$wdoc])* $w : $wty = $wcount * $wwidth);
            $(#[$wdoc])*
            pub fn $w_mut(&mut self) -> &mut [$wty] {
                let len = self.model.$wcount() * $wwidth;
                if len == 0 {
                    return &mut [];
                }
                // SAFETY: as for the shared view, and `&mut self` makes this the only live
                // view.
                unsafe { std::slice::from_raw_parts_mut(self.raw().$w, len) }
            }
            $(
                #[doc = concat!("Object `i`'s values of [`Self::", stringify!($w_mut), "`].")]
                pub fn $w_of_mut(&mut self, i: usize) -> &mut [$wty] {
                    &mut self.$w_mut()[i * $wwidth..(i + 1) * $wwidth]
                }
            )?
        )*
        $(data_arrays!(@read $(#[$rdoc])* $r $(, $r_of)? : $rty = $rcount * $rwidth);)*
    };
}

/// One active contact, copied out of mjData. Its force is computed only when asked for
/// ([`Data::contact_force`]): most contacts a caller meets are not the ones it measures.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    /// Contact point in world coordinates, m.
    pub pos: Vector3<f64>,
    /// Contact frame, rows: normal (from geom 0 to geom 1), then two tangents, world axes.
    pub frame: Matrix3<f64>,
    /// Penetration distance, m (negative when penetrating).
    pub dist: f64,
    /// The two geoms in contact.
    pub geom: [usize; 2],
    /// Index in mjData's contact list.
    index: usize,
}

impl Contact {
    /// If `g` is one of the two geoms: the other one, and the sign that turns
    /// [`Data::contact_force`] (the force on `geom[1]`) into the force on `g`.
    pub fn involving(&self, g: usize) -> Option<(usize, f64)> {
        match self.geom {
            [a, b] if b == g => Some((a, 1.0)),
            [a, b] if a == g => Some((b, -1.0)),
            _ => None,
        }
    }
}

/// A copy of a simulation's whole state (`mj_copyData`: positions, velocities, warm-start
/// accelerations, actuator states, sensors, contacts, time), owned apart from any [`Data`] so
/// that it can outlive the run it came from; [`Data::restore`] puts it back into a state of
/// the same model. What a run that branches keeps of its common prefix.
pub struct SavedData {
    ptr: NonNull<sys::mjData>,
    /// The serial of the model it was made on: it restores into a state of that model only.
    model: u64,
}

// SAFETY: plain memory owned by this value, like `Data`'s; shared references only read it
// (`mj_copyData` takes its source as `const`), so it may be read from several threads.
unsafe impl Send for SavedData {}
// SAFETY: see above: nothing writes through a shared reference.
unsafe impl Sync for SavedData {}

impl Drop for SavedData {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from `mj_makeData`, is owned by us alone and is freed once here.
        unsafe { sys::mj_deleteData(self.ptr.as_ptr()) }
    }
}

/// [`Data::restore`] was handed a state saved on another model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("a saved state restores only into a state of the model it was saved on")]
pub struct OtherModel;

impl std::fmt::Debug for SavedData {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SavedData")
            .field("model", &self.model)
            .finish_non_exhaustive()
    }
}

/// The first bytes of [`Data::state_bytes`]: what they are and the MuJoCo they are for.
const STATE_TAG: &[u8] = b"fipm mjData state, MuJoCo 2.2.2\n";

/// Why [`Data::set_state_bytes`] refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StateBytesError {
    /// Not bytes [`Data::state_bytes`] wrote (cut short, or something else).
    #[error("not a MuJoCo state written by this fipm (cut short or another file)")]
    NotAState,
    /// Written from another model.
    #[error("the state is of another model (digest {saved}; this one is {here})")]
    OtherModel {
        /// The digest the state was written with.
        saved: String,
        /// The digest of the model it was to go into.
        here: String,
    },
    /// Written where MuJoCo's sizes differ.
    #[error(
        "the state was written with other MuJoCo sizes (another build or version of MuJoCo or fipm): save it again with this one"
    )]
    Sizes,
}

/// The padding bytes of the `nconmax` contacts of a state's contact array, as ranges from
/// the array's start: each `mjContact` ends in five `int`s after its `mjtNum`s, and the
/// struct is padded to the `mjtNum`'s alignment.
fn contact_padding(nconmax: c_int) -> impl Iterator<Item = std::ops::Range<usize>> {
    let size = std::mem::size_of::<sys::mjContact>();
    let end = std::mem::offset_of!(sys::mjContact, efc_address) + std::mem::size_of::<c_int>();
    (0..nconmax.max(0) as usize).map(move |i| i * size + end..(i + 1) * size)
}

/// Whether the first `ncon` contacts in a state's `buffer` (bytes to be restored, laid out
/// as `d`'s) name geoms of the model and constraint rows within the first `nefc`: what
/// `mj_contactForce` and [`Data::contacts`] index by.
fn contacts_fit(
    d: &sys::mjData,
    m: &sys::mjModel,
    buffer: &[u8],
    ncon: c_int,
    nefc: c_int,
) -> bool {
    let at = d.contact as usize - d.buffer as usize;
    let size = std::mem::size_of::<sys::mjContact>();
    let elliptic = m.opt.cone == sys::mjtCone_::ELLIPTIC as c_int;
    let int = |base: usize, field: usize| -> Option<c_int> {
        let b = buffer.get(base + field..base + field + 4)?;
        Some(c_int::from_ne_bytes(b.try_into().ok()?))
    };
    (0..ncon as usize).all(|i| {
        let base = at + i * size;
        let (Some(dim), Some(g1), Some(g2), Some(efc)) = (
            int(base, std::mem::offset_of!(sys::mjContact, dim)),
            int(base, std::mem::offset_of!(sys::mjContact, geom1)),
            int(base, std::mem::offset_of!(sys::mjContact, geom2)),
            int(base, std::mem::offset_of!(sys::mjContact, efc_address)),
        ) else {
            return false;
        };
        // Rows a contact takes: 2 (dim - 1) in a pyramidal cone, dim in an elliptic one
        // (a frictionless contact one in either).
        let rows = if dim == 1 || elliptic {
            dim
        } else {
            2 * (dim - 1)
        };
        matches!(dim, 1 | 3 | 4 | 6)
            && (0..m.ngeom).contains(&g1)
            && (0..m.ngeom).contains(&g2)
            && (efc < 0 || efc.checked_add(rows).is_some_and(|end| end <= nefc))
    })
}

/// Reads [`Data::state_bytes`]'s layout.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], StateBytesError> {
        let end = self.at.checked_add(n).ok_or(StateBytesError::NotAState)?;
        let s = self
            .bytes
            .get(self.at..end)
            .ok_or(StateBytesError::NotAState)?;
        self.at += n;
        Ok(s)
    }
    fn int(&mut self) -> Result<c_int, StateBytesError> {
        let b = self.take(4)?;
        Ok(c_int::from_le_bytes(b.try_into().expect("4 bytes")))
    }
    fn num(&mut self) -> Result<f64, StateBytesError> {
        let b = self.take(8)?;
        Ok(f64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
}

impl<'m> Data<'m> {
    /// A copy of the whole state, to [`Data::restore`] later.
    pub fn save(&self) -> SavedData {
        // SAFETY: the model pointer is valid; mj_makeData returns a valid pointer or calls
        // mju_error (ours ends the process). mj_copyData then copies `self`, a state of the
        // same model and so of the same sizes, into it.
        let raw = unsafe {
            let dest = sys::mj_makeData(self.model.as_ptr());
            sys::mj_copyData(dest, self.model.as_ptr(), self.ptr.as_ptr())
        };
        let ptr = NonNull::new(raw).expect("mj_makeData returned NULL after mju_error");
        SavedData {
            ptr,
            model: self.model.serial(),
        }
    }

    /// Puts a saved state back, exactly: the simulation goes on as the one it was saved
    /// from went on. It must have been saved on this very model (not a copy of it).
    pub fn restore(&mut self, saved: &SavedData) -> Result<(), OtherModel> {
        if saved.model != self.model.serial() {
            return Err(OtherModel);
        }
        // SAFETY: both states were made by mj_makeData on this model (checked by serial), so
        // their buffers and stacks have the same sizes; `&mut self` excludes other access to
        // the destination, and the source is only read.
        unsafe {
            sys::mj_copyData(self.ptr.as_ptr(), self.model.as_ptr(), saved.ptr.as_ptr());
        }
        Ok(())
    }

    /// The whole state as bytes, for a file ([`Data::set_state_bytes`] puts it back, in
    /// another process too): what `mj_copyData` copies but the timers (wall-clock
    /// durations, which nothing reads back): time, energy, warning and solver statistics,
    /// the constraint counts, and the whole buffer (every array: state, controls, derived
    /// quantities, contacts, sensors). MuJoCo zeroes a state's buffer when it makes it, but
    /// it fills a contact from a copy on its stack, whose padding (the bytes after the last
    /// field of `mjContact`) is whatever that stack held: those bytes, which nothing reads,
    /// are written as zeros (by the private `contact_padding`: a layout detail, not API), so
    /// the same state gives the same bytes in any process. Laid out little-endian after a
    /// tag line naming it and MuJoCo 2.2.2, with the model's [`Model::digest`]; for this
    /// MuJoCo version and this machine's sizes (they are checked on reading).
    pub fn state_bytes(&self) -> Vec<u8> {
        let d = self.raw();
        let mut w = Vec::with_capacity(d.nbuffer as usize + 64 * 1024);
        w.extend_from_slice(STATE_TAG);
        w.extend_from_slice(self.model.digest().as_bytes());
        for i in [d.nbuffer, d.nstack, d.pstack] {
            w.extend_from_slice(&i.to_le_bytes());
        }
        for i in [d.maxuse_stack, d.maxuse_con, d.maxuse_efc] {
            w.extend_from_slice(&i.to_le_bytes());
        }
        for s in &d.warning {
            w.extend_from_slice(&s.lastinfo.to_le_bytes());
            w.extend_from_slice(&s.number.to_le_bytes());
        }
        for s in &d.solver {
            for x in [s.improvement, s.gradient, s.lineslope] {
                w.extend_from_slice(&x.to_le_bytes());
            }
            for i in [s.nactive, s.nchange, s.neval, s.nupdate] {
                w.extend_from_slice(&i.to_le_bytes());
            }
        }
        for i in [d.solver_iter, d.solver_nnz, d.ne, d.nf, d.nefc, d.ncon] {
            w.extend_from_slice(&i.to_le_bytes());
        }
        for x in [
            d.solver_fwdinv[0],
            d.solver_fwdinv[1],
            d.time,
            d.energy[0],
            d.energy[1],
        ] {
            w.extend_from_slice(&x.to_le_bytes());
        }
        // SAFETY: `buffer` holds `nbuffer` bytes that MuJoCo allocated and zeroed (mj_makeData
        // runs mj_resetData), read here under `&self`.
        let buffer =
            unsafe { std::slice::from_raw_parts(d.buffer as *const u8, d.nbuffer as usize) };
        let start = w.len();
        w.extend_from_slice(buffer);
        let at = start + (d.contact as usize - d.buffer as usize);
        for range in contact_padding(self.model.raw().nconmax) {
            w[at + range.start..at + range.end].fill(0);
        }
        w
    }

    /// Puts back a state [`Data::state_bytes`] wrote: the simulation goes on exactly as the
    /// one it was written from. Refused, leaving this state as it was, when the bytes are not
    /// such a state, or one of another model or build (sizes, [`Model::digest`]).
    pub fn set_state_bytes(&mut self, bytes: &[u8]) -> Result<(), StateBytesError> {
        let mut r = Reader { bytes, at: 0 };
        if r.take(STATE_TAG.len())? != STATE_TAG {
            return Err(StateBytesError::NotAState);
        }
        let digest = r.take(16)?;
        let ours = self.model.digest();
        if digest != ours.as_bytes() {
            return Err(StateBytesError::OtherModel {
                saved: String::from_utf8_lossy(digest).into_owned(),
                here: ours,
            });
        }
        let (nbuffer, nstack, pstack) = (r.int()?, r.int()?, r.int()?);
        let d = self.raw();
        if nbuffer != d.nbuffer || nstack != d.nstack {
            return Err(StateBytesError::Sizes);
        }
        if pstack != 0 {
            // Written between steps, the stack is empty.
            return Err(StateBytesError::NotAState);
        }
        // Read everything before writing anything: a refused state leaves ours untouched.
        let maxuse = [r.int()?, r.int()?, r.int()?];
        let mut warning = d.warning;
        for s in &mut warning {
            s.lastinfo = r.int()?;
            s.number = r.int()?;
        }
        let mut solver = d.solver;
        for s in &mut solver {
            s.improvement = r.num()?;
            s.gradient = r.num()?;
            s.lineslope = r.num()?;
            s.nactive = r.int()?;
            s.nchange = r.int()?;
            s.neval = r.int()?;
            s.nupdate = r.int()?;
        }
        let counts = [r.int()?, r.int()?, r.int()?, r.int()?, r.int()?, r.int()?];
        let nums = [r.num()?, r.num()?, r.num()?, r.num()?, r.num()?];
        let buffer = r.take(nbuffer as usize)?;
        if r.at != bytes.len() {
            return Err(StateBytesError::NotAState);
        }
        let [solver_iter, solver_nnz, ne, nf, nefc, ncon] = counts;
        let m = self.model.raw();
        let fits = |n: c_int, max: c_int| (0..=max).contains(&n);
        let sane = fits(ncon, m.nconmax)
            && fits(nefc, m.njmax)
            && fits(ne + nf, nefc)
            && ne >= 0
            && nf >= 0
            && (0..=solver.len() as c_int).contains(&solver_iter);
        if !sane || !contacts_fit(d, m, buffer, ncon, nefc) {
            return Err(StateBytesError::NotAState);
        }
        // SAFETY: `&mut self` excludes every other access to the state; `buffer` has exactly
        // `nbuffer` bytes (checked), the size of the state's buffer on this model. What is
        // read through indices before the next step recomputes them stays in bounds: the
        // counts lie within the arrays the buffer holds (nconmax, njmax), and each listed
        // contact's geoms and constraint rows within theirs (`contacts_fit`; its force is
        // read at its efc_address). Every other index array MuJoCo rewrites in a step before
        // reading it.
        unsafe {
            let d = self.ptr.as_mut();
            [d.maxuse_stack, d.maxuse_con, d.maxuse_efc] = maxuse;
            d.warning = warning;
            d.solver = solver;
            (d.solver_iter, d.solver_nnz, d.ne, d.nf, d.nefc, d.ncon) =
                (solver_iter, solver_nnz, ne, nf, nefc, ncon);
            let [f0, f1, time, e0, e1] = nums;
            d.solver_fwdinv = [f0, f1];
            d.time = time;
            d.energy = [e0, e1];
            std::ptr::copy_nonoverlapping(buffer.as_ptr(), d.buffer as *mut u8, buffer.len());
        }
        Ok(())
    }

    /// Allocates a state for `model`, at the model's reference configuration.
    pub fn new(model: &'m Model) -> Self {
        // SAFETY: the model pointer is valid; mj_makeData either returns a valid pointer or
        // calls mju_error, whose handler (ours) ends the process.
        let raw = unsafe { sys::mj_makeData(model.as_ptr()) };
        let ptr = NonNull::new(raw).expect("mj_makeData returned NULL after mju_error");
        Data { ptr, model }
    }

    /// The model this state belongs to.
    pub fn model(&self) -> &'m Model {
        self.model
    }

    pub(super) fn as_ptr(&self) -> *mut sys::mjData {
        self.ptr.as_ptr()
    }

    fn raw(&self) -> &sys::mjData {
        // SAFETY: `ptr` is valid for our lifetime; `&self` excludes concurrent mutation.
        unsafe { self.ptr.as_ref() }
    }

    /// Simulation time, s.
    pub fn time(&self) -> f64 {
        self.raw().time
    }

    data_arrays! {
        write {
            /// Joint positions (nq).
            qpos, qpos_mut: f64 = nq * 1;
            /// Joint velocities (nv).
            qvel, qvel_mut: f64 = nv * 1;
            /// Actuator activations (na): the cylinders' pressure states, Pa.
            act, act_mut: f64 = na * 1;
            /// Controls (nu).
            ctrl, ctrl_mut: f64 = nu * 1;
            /// External Cartesian force and torque on each body (nbody x 6: force, then torque).
            xfrc_applied, xfrc_applied_mut, xfrc_applied_of_mut: f64 = nbody * 6;
        }
        read {
            /// Sensor outputs (nsensordata).
            sensordata: f64 = nsensordata * 1;
            /// Body frame positions, world, m (nbody x 3).
            xpos, xpos_of: f64 = nbody * 3;
            /// Body COM positions, world, m (nbody x 3).
            xipos, xipos_of: f64 = nbody * 3;
            /// Body frame orientations as row-major matrices (nbody x 9).
            xmat, xmat_of: f64 = nbody * 9;
            /// Site positions, world, m (nsite x 3).
            site_xpos, site_xpos_of: f64 = nsite * 3;
            /// Subtree centres of mass, world, m (nbody x 3).
            subtree_com, subtree_com_of: f64 = nbody * 3;
            /// Actuator forces, N (nu).
            actuator_force: f64 = nu * 1;
        }
    }

    /// Number of active contacts.
    pub fn ncon(&self) -> usize {
        self.raw().ncon.max(0) as usize
    }

    /// The active contacts (valid after the position stage).
    pub fn contacts(&self) -> impl Iterator<Item = Contact> + '_ {
        (0..self.ncon()).map(move |i| {
            // SAFETY: `contact` holds at least `ncon` elements and `i < ncon`.
            let c = unsafe { &*self.raw().contact.add(i) };
            Contact {
                pos: Vector3::from(c.pos),
                // MuJoCo stores the frame row-major, one axis per row.
                frame: Matrix3::from_row_slice(&c.frame),
                dist: c.dist,
                geom: [c.geom1 as usize, c.geom2 as usize],
                index: i,
            }
        })
    }

    /// Force of contact `c` on its `geom[1]` (from `geom[0]`), world axes, N. Consistent
    /// with the contact list only after the acceleration stage (mj_step2, mj_step,
    /// mj_forward), and only for a contact of this step's list.
    pub fn contact_force(&self, c: &Contact) -> Vector3<f64> {
        assert!(
            c.index < self.ncon(),
            "contact {} is not in this step's list ({})",
            c.index,
            self.ncon()
        );
        let mut f = [0.0; 6];
        // SAFETY: valid model/data pointers of one model, `index < ncon` (checked above), and
        // `f` holds the 6 numbers mj_contactForce writes.
        unsafe {
            sys::mj_contactForce(
                self.model.as_ptr(),
                self.ptr.as_ptr(),
                c.index as c_int,
                f.as_mut_ptr(),
            )
        };
        // The force is in the contact frame's axes.
        c.frame.transpose() * Vector3::new(f[0], f[1], f[2])
    }

    /// Velocity of a body's centre of mass in world coordinates: [angular (rad/s), linear (m/s)].
    /// Valid after the velocity stage (mj_step1, mj_forward).
    /// Fails for an id resolved on another model.
    pub fn body_com_velocity(&self, body: Id<kind::Body>) -> Result<[f64; 6], MjError> {
        let index = self.model.index_of(body)?;
        let mut out = [0.0; 6];
        // SAFETY: valid pointers; `index_of` proved `body` belongs to this model, so it is
        // below nbody; `out` has the 6 slots mj_objectVelocity writes.
        unsafe {
            sys::mj_objectVelocity(
                self.model.as_ptr(),
                self.ptr.as_ptr(),
                sys::mjtObj::BODY as c_int,
                index as c_int,
                out.as_mut_ptr(),
                0,
            )
        };
        Ok(out)
    }

    /// Recomputes all derived quantities (kinematics, sensors, forces) without advancing time.
    pub fn forward(&mut self) {
        // SAFETY: valid model and data of that model; `&mut self` is exclusive.
        unsafe { sys::mj_forward(self.model.as_ptr(), self.ptr.as_ptr()) }
    }

    /// Resets to the model's reference state (time 0, qpos0, zero velocities, warnings cleared).
    pub fn reset(&mut self) {
        // SAFETY: as in `forward`.
        unsafe { sys::mj_resetData(self.model.as_ptr(), self.ptr.as_ptr()) }
    }

    /// One full physics step. Fails, rather than letting MuJoCo reset silently, when the
    /// state diverges.
    pub fn step(&mut self) -> Result<(), MjError> {
        let t0 = self.time();
        // SAFETY: as in `forward`.
        unsafe { sys::mj_step(self.model.as_ptr(), self.ptr.as_ptr()) };
        self.check(t0)
    }

    /// First half of a step: position and velocity stages, with their sensors, for the
    /// current state. Set controls, then call [`Data::step2`]. Only valid with the Euler
    /// integrator (the model's default here).
    pub fn step1(&mut self) -> Result<(), MjError> {
        let t0 = self.time();
        // SAFETY: as in `forward`.
        unsafe { sys::mj_step1(self.model.as_ptr(), self.ptr.as_ptr()) };
        self.check(t0)
    }

    /// Second half of a step: acceleration stage (with its sensors) and integration.
    pub fn step2(&mut self) -> Result<(), MjError> {
        let t0 = self.time();
        // SAFETY: as in `forward`.
        unsafe { sys::mj_step2(self.model.as_ptr(), self.ptr.as_ptr()) };
        self.check(t0)
    }

    /// Every MuJoCo warning ends the step with an error: the BADQ* ones mean MuJoCo reset
    /// the state, the others that it dropped contacts or constraints or ignored a control.
    fn check(&self, t0: f64) -> Result<(), MjError> {
        // The common case in a few instructions and one cache line of code: a tick calls
        // this three times between the physics' own code, and the reports below, inlined,
        // cost 20 instruction-cache misses a call (callgrind --cache-sim).
        if self.raw().warning.iter().all(|w| w.number == 0) && self.time() >= t0 {
            return Ok(());
        }
        self.warned(t0)
    }

    /// [`Data::check`]'s report, once something is wrong.
    #[cold]
    #[inline(never)]
    fn warned(&self, t0: f64) -> Result<(), MjError> {
        use sys::mjtWarning as W;
        let w = &self.raw().warning;
        for (warn, what) in [
            (W::BADQPOS, "bad qpos (NaN, Inf or huge)"),
            (W::BADQVEL, "bad qvel (NaN, Inf or huge)"),
            (W::BADQACC, "bad qacc (NaN, Inf or huge)"),
        ] {
            let stat = &w[warn as usize];
            if stat.number > 0 {
                let index = stat.lastinfo;
                let joint = self.joint_of(warn == W::BADQPOS, index);
                return Err(MjError::Diverged {
                    time: t0,
                    what,
                    dof: index,
                    joint,
                });
            }
        }
        for (warn, what, fix) in [
            (
                W::CONTACTFULL,
                "contact buffer full: contacts were dropped",
                "raise nconmax in the model's <size> element",
            ),
            (
                W::CNSTRFULL,
                "constraint buffer full: constraints were dropped",
                "raise njmax in the model's <size> element",
            ),
            (
                W::BADCTRL,
                "bad control (NaN, Inf or huge): MuJoCo zeroed ctrl",
                "check the controller's output",
            ),
            (
                W::INERTIA,
                "(near) singular inertia matrix",
                "check the model's masses and inertias",
            ),
        ] {
            let stat = &w[warn as usize];
            if stat.number > 0 {
                return Err(MjError::Warning {
                    time: t0,
                    what,
                    info: stat.lastinfo,
                    fix,
                });
            }
        }
        let t = self.time();
        if t < t0 || t.is_nan() {
            return Err(MjError::Diverged {
                time: t0,
                what: "time went backwards (MuJoCo reset the state)",
                dof: -1,
                joint: None,
            });
        }
        Ok(())
    }

    /// Name of the joint owning a qpos address (`is_qpos`) or a DOF index.
    fn joint_of(&self, is_qpos: bool, index: i32) -> Option<String> {
        let m = self.model;
        let index = usize::try_from(index).ok()?;
        let joint = if is_qpos {
            let adr = m.jnt_qposadr();
            (0..m.njnt()).rev().find(|&j| adr[j] as usize <= index)?
        } else {
            *m.dof_jntid().get(index)? as usize
        };
        m.name_of(ObjKind::Joint, joint)
    }
}
