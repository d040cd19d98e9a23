//! Offscreen rendering through MuJoCo's own renderer (`mjv_*` scene, `mjr_*` OpenGL), headless.
//!
//! The OpenGL context comes from EGL on Mesa's surfaceless platform: it needs no X server and
//! no GPU (Mesa's llvmpipe rasterises in software), unlike GLFW, which needs a display (Xvfb),
//! and OSMesa, which Debian ships as a separate library. libEGL is opened at run time, so only
//! `fipm render` needs it and every other command runs without it.

use std::ffi::{CString, c_char, c_int, c_uint, c_void};
use std::mem::MaybeUninit;

use libloading::Library;
use mujoco_rs_sys as sys;

use super::data::Data;
use super::model::Model;

/// What stopped the renderer from starting.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// libEGL is not installed.
    #[error(
        "cannot open libEGL.so.1 ({0}); install Debian's libegl1 and libegl-mesa0 (scripts/setup.sh does)"
    )]
    NoEgl(libloading::Error),
    /// An EGL call failed.
    #[error(
        "EGL: {call} failed (error 0x{code:x}); Mesa's surfaceless EGL is needed (libegl-mesa0)"
    )]
    Egl {
        /// The call.
        call: &'static str,
        /// eglGetError().
        code: i32,
    },
    /// The frame does not fit MuJoCo's offscreen buffer.
    #[error(
        "{width}x{height} pixels exceed the model's offscreen buffer {offwidth}x{offheight}; raise <visual><global offwidth offheight> in the model or ask for a smaller frame"
    )]
    TooLarge {
        /// Asked for.
        width: i32,
        /// Asked for.
        height: i32,
        /// The model's.
        offwidth: i32,
        /// The model's.
        offheight: i32,
    },
}

type Display = *mut c_void;
type Config = *mut c_void;
type Context = *mut c_void;

const EGL_PLATFORM_SURFACELESS_MESA: c_uint = 0x31DD;
const EGL_NONE: i32 = 0x3038;
const EGL_RED_SIZE: i32 = 0x3024;
const EGL_GREEN_SIZE: i32 = 0x3023;
const EGL_BLUE_SIZE: i32 = 0x3022;
const EGL_DEPTH_SIZE: i32 = 0x3025;
const EGL_STENCIL_SIZE: i32 = 0x3026;
const EGL_RENDERABLE_TYPE: i32 = 0x3040;
const EGL_SURFACE_TYPE: i32 = 0x3033;
const EGL_PBUFFER_BIT: i32 = 0x0001;
const EGL_OPENGL_BIT: i32 = 0x0008;
const EGL_OPENGL_API: c_uint = 0x30A2;

/// The EGL entry points we call, resolved from the library once.
struct Egl {
    get_platform_display: unsafe extern "C" fn(c_uint, *mut c_void, *const isize) -> Display,
    initialize: unsafe extern "C" fn(Display, *mut i32, *mut i32) -> c_uint,
    choose_config: unsafe extern "C" fn(Display, *const i32, *mut Config, i32, *mut i32) -> c_uint,
    bind_api: unsafe extern "C" fn(c_uint) -> c_uint,
    create_context: unsafe extern "C" fn(Display, Config, Context, *const i32) -> Context,
    make_current: unsafe extern "C" fn(Display, *mut c_void, *mut c_void, Context) -> c_uint,
    destroy_context: unsafe extern "C" fn(Display, Context) -> c_uint,
    terminate: unsafe extern "C" fn(Display) -> c_uint,
    get_error: unsafe extern "C" fn() -> i32,
    // Keeps the function pointers above valid.
    _lib: Library,
}

impl Egl {
    fn load() -> Result<Self, RenderError> {
        // SAFETY: loading libEGL runs only its initialisers, which have no preconditions.
        let lib = unsafe { Library::new("libEGL.so.1") }.map_err(RenderError::NoEgl)?;
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the symbol is the EGL 1.5 function of that name, whose C signature
                // is the field's type; `_lib` keeps it loaded as long as the pointer lives.
                *unsafe { lib.get(concat!($name, "\0").as_bytes()) }.map_err(RenderError::NoEgl)?
            };
        }
        Ok(Egl {
            get_platform_display: sym!("eglGetPlatformDisplay"),
            initialize: sym!("eglInitialize"),
            choose_config: sym!("eglChooseConfig"),
            bind_api: sym!("eglBindAPI"),
            create_context: sym!("eglCreateContext"),
            make_current: sym!("eglMakeCurrent"),
            destroy_context: sym!("eglDestroyContext"),
            terminate: sym!("eglTerminate"),
            get_error: sym!("eglGetError"),
            _lib: lib,
        })
    }

    fn fail(&self, call: &'static str) -> RenderError {
        // SAFETY: eglGetError has no preconditions.
        let code = unsafe { (self.get_error)() };
        RenderError::Egl { call, code }
    }
}

/// A current OpenGL context on this thread, without a window.
struct GlContext {
    egl: Egl,
    display: Display,
    context: Context,
}

impl GlContext {
    fn new() -> Result<Self, RenderError> {
        let egl = Egl::load()?;
        // SAFETY: each call gets the handles the previous one returned, checked for failure;
        // attribute lists end with EGL_NONE.
        unsafe {
            let display = (egl.get_platform_display)(
                EGL_PLATFORM_SURFACELESS_MESA,
                std::ptr::null_mut(),
                std::ptr::null(),
            );
            if display.is_null() {
                return Err(egl.fail("eglGetPlatformDisplay(surfaceless)"));
            }
            let (mut major, mut minor) = (0, 0);
            if (egl.initialize)(display, &mut major, &mut minor) == 0 {
                return Err(egl.fail("eglInitialize"));
            }
            let attribs = [
                EGL_RED_SIZE,
                8,
                EGL_GREEN_SIZE,
                8,
                EGL_BLUE_SIZE,
                8,
                EGL_DEPTH_SIZE,
                24,
                EGL_STENCIL_SIZE,
                8,
                EGL_RENDERABLE_TYPE,
                EGL_OPENGL_BIT,
                // The surfaceless platform has no window configs, EGL's default.
                EGL_SURFACE_TYPE,
                EGL_PBUFFER_BIT,
                EGL_NONE,
            ];
            let mut config: Config = std::ptr::null_mut();
            let mut n = 0;
            if (egl.choose_config)(display, attribs.as_ptr(), &mut config, 1, &mut n) == 0 || n < 1
            {
                (egl.terminate)(display);
                return Err(egl.fail("eglChooseConfig"));
            }
            if (egl.bind_api)(EGL_OPENGL_API) == 0 {
                (egl.terminate)(display);
                return Err(egl.fail("eglBindAPI(OpenGL)"));
            }
            let context = (egl.create_context)(display, config, std::ptr::null_mut(), &EGL_NONE);
            if context.is_null() {
                (egl.terminate)(display);
                return Err(egl.fail("eglCreateContext"));
            }
            // Surfaceless: MuJoCo renders into its own framebuffer object.
            if (egl.make_current)(display, std::ptr::null_mut(), std::ptr::null_mut(), context) == 0
            {
                (egl.destroy_context)(display, context);
                (egl.terminate)(display);
                return Err(egl.fail("eglMakeCurrent"));
            }
            Ok(GlContext {
                egl,
                display,
                context,
            })
        }
    }
}

impl Drop for GlContext {
    fn drop(&mut self) {
        // SAFETY: the handles were created in `new` and are released once here.
        unsafe {
            (self.egl.make_current)(
                self.display,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                std::ptr::null_mut(),
            );
            (self.egl.destroy_context)(self.display, self.context);
            (self.egl.terminate)(self.display);
        }
    }
}

const MJ_FB_OFFSCREEN: c_int = 1;
const MJ_FONTSCALE_150: c_int = 150;
const MJ_FONT_NORMAL: c_int = 0;
const MJ_GRID_TOPLEFT: c_int = 0;
const MJ_CAT_ALL: c_int = 7;

/// Where the camera looks from: a side view of the sagittal plane, following a point.
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// Point looked at, world m.
    pub lookat: [f64; 3],
    /// Distance from it, m.
    pub distance: f64,
    /// Azimuth, deg (90: looking along +y, the robot walking to the right).
    pub azimuth: f64,
    /// Elevation, deg (negative: from above).
    pub elevation: f64,
}

/// Renders frames of one model's states. Not `Send` (its EGL handles are raw pointers): the
/// GL context is current on the thread that made it.
pub struct Renderer<'m> {
    model: &'m Model,
    // Declared before `_gl` so that MuJoCo frees its GL objects while the context is current.
    scene: Box<sys::mjvScene>,
    con: Box<sys::render::mjrContext>,
    option: sys::mjvOption,
    perturb: sys::mjvPerturb,
    camera: sys::mjvCamera,
    viewport: sys::render::mjrRect,
    // Never read: owning it keeps the GL context MuJoCo's objects live in until `drop`.
    _gl: GlContext,
}

impl<'m> Renderer<'m> {
    /// A renderer of `width` x `height` pixels, within the model's offscreen buffer.
    pub fn new(model: &'m Model, width: i32, height: i32) -> Result<Self, RenderError> {
        let vis = model.offscreen_size();
        if width > vis.0 || height > vis.1 || width < 16 || height < 16 {
            return Err(RenderError::TooLarge {
                width,
                height,
                offwidth: vis.0,
                offheight: vis.1,
            });
        }
        let gl = GlContext::new()?;
        // SAFETY: the default* functions fill the structs they are given; the scene and
        // context are boxed so the pointers MuJoCo stores inside stay put; the GL context is
        // current on this thread, as mjr_makeContext needs.
        unsafe {
            let mut scene: Box<sys::mjvScene> = Box::new(MaybeUninit::zeroed().assume_init());
            let mut con: Box<sys::render::mjrContext> =
                Box::new(MaybeUninit::zeroed().assume_init());
            let mut option = MaybeUninit::<sys::mjvOption>::zeroed().assume_init();
            let mut perturb = MaybeUninit::<sys::mjvPerturb>::zeroed().assume_init();
            let mut camera = MaybeUninit::<sys::mjvCamera>::zeroed().assume_init();
            sys::mjv_defaultScene(&mut *scene);
            sys::mjv_defaultOption(&mut option);
            sys::mjv_defaultPerturb(&mut perturb);
            sys::mjv_defaultCamera(&mut camera);
            sys::mjr_defaultContext(&mut *con);
            sys::mjv_makeScene(model.as_ptr(), &mut *scene, 2000);
            sys::mjr_makeContext(model.as_ptr(), &mut *con, MJ_FONTSCALE_150);
            sys::mjr_setBuffer(MJ_FB_OFFSCREEN, &mut *con);
            Ok(Renderer {
                model,
                scene,
                con,
                option,
                perturb,
                camera,
                viewport: sys::render::mjrRect {
                    left: 0,
                    bottom: 0,
                    width,
                    height,
                },
                _gl: gl,
            })
        }
    }

    /// Frame size in pixels.
    pub fn size(&self) -> (usize, usize) {
        (self.viewport.width as usize, self.viewport.height as usize)
    }

    /// Renders `data`'s current state (positions as of its last `mj_forward`) seen from
    /// `view`, with `text` in the top-left corner, into `rgb` (rows bottom to top, as OpenGL
    /// reads them; 3 bytes per pixel).
    ///
    /// `tint` recolours geoms: given a model geom id, the colour (RGBA, 0..1) to draw it in,
    /// or none to keep the model's.
    pub fn frame(
        &mut self,
        data: &mut Data,
        view: &View,
        text: &str,
        tint: &dyn Fn(usize) -> Option<[f32; 4]>,
        rgb: &mut Vec<u8>,
    ) {
        let (w, h) = self.size();
        rgb.resize(w * h * 3, 0);
        self.camera.lookat = view.lookat;
        self.camera.distance = view.distance;
        self.camera.azimuth = view.azimuth;
        self.camera.elevation = view.elevation;
        // Interior NULs cannot come from our own overlay text; drop them rather than fail.
        let text = CString::new(text.replace('\0', "")).expect("no NUL left");
        // SAFETY: model and data belong together (Data borrows its Model, checked equal
        // below); scene and context were made for this model on this thread's current GL
        // context; `rgb` holds width x height x 3 bytes; after mjv_updateScene the scene's
        // `geoms` points at `ngeom` initialised structs (at most `maxgeom`, its allocation).
        unsafe {
            assert!(
                std::ptr::eq(data.model(), self.model),
                "data of another model"
            );
            sys::mjv_updateScene(
                self.model.as_ptr(),
                data.as_ptr(),
                &self.option,
                &self.perturb,
                &mut self.camera,
                MJ_CAT_ALL,
                &mut *self.scene,
            );
            let geoms = std::slice::from_raw_parts_mut(self.scene.geoms, self.scene.ngeom as usize);
            for g in geoms {
                if g.objtype == sys::mjtObj::GEOM as c_int
                    && let Some(rgba) = tint(g.objid as usize)
                {
                    g.rgba = rgba;
                }
            }
            sys::mjr_render(self.viewport, &mut *self.scene, &*self.con);
            sys::mjr_overlay(
                MJ_FONT_NORMAL,
                MJ_GRID_TOPLEFT,
                self.viewport,
                text.as_ptr(),
                std::ptr::null::<c_char>(),
                &*self.con,
            );
            sys::mjr_readPixels(
                rgb.as_mut_ptr(),
                std::ptr::null_mut(),
                self.viewport,
                &*self.con,
            );
        }
    }
}

impl Drop for Renderer<'_> {
    fn drop(&mut self) {
        // SAFETY: made in `new`, freed once, while `_gl` (dropped after this) is still current.
        unsafe {
            sys::mjr_freeContext(&mut *self.con);
            sys::mjv_freeScene(&mut *self.scene);
        }
    }
}
