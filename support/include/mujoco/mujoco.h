/* fipm: a guard in front of MuJoCo's header, found first through CPATH (.cargo/config.toml).
 *
 * mujoco-rs-sys runs bindgen on <mujoco/mujoco.h> before our own build.rs can look for
 * MuJoCo, so without this a machine lacking MuJoCo only says "file not found". This file
 * forwards to the real header when it is there, and otherwise stops the build saying what to
 * install. It declares nothing itself. */
#if __has_include_next(<mujoco/mujoco.h>)
#include_next <mujoco/mujoco.h>
#if mjVERSION_HEADER / 10 != 22
#error "fipm needs the MuJoCo 2.2 headers (Debian bookworm libmujoco-dev 2.2.2); another version is installed. Install libmujoco-dev=2.2.2-3 or run scripts/setup.sh"
#endif
#else
#error "MuJoCo 2.2 is not installed (no mujoco/mujoco.h). Install it with: sudo apt-get install libmujoco-dev libclang-dev   (or run scripts/setup.sh, which does this)"
#endif
