//! Finds MuJoCo 2.2 (Debian's libmujoco-dev) and stops with install instructions otherwise.

use std::path::{Path, PathBuf};

const INSTALL: &str = "install it with `sudo apt-get install libmujoco-dev libclang-dev` \
                       (Debian bookworm ships 2.2.2), or run `scripts/setup.sh`, which does this";

fn fail(what: &str) -> ! {
    eprintln!("\nerror: {what}\n  fipm needs MuJoCo 2.2: {INSTALL}.\n");
    std::process::exit(1);
}

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    let include = std::env::var_os("MUJOCO_INCLUDE_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/include"));
    let header = include.join("mujoco/mujoco.h");
    println!("cargo:rerun-if-changed={}", header.display());
    let text = std::fs::read_to_string(&header)
        .unwrap_or_else(|_| fail(&format!("MuJoCo header {} not found", header.display())));
    let version = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("#define mjVERSION_HEADER"))
        .and_then(|v| v.trim().parse::<u32>().ok())
        .unwrap_or_else(|| fail(&format!("no mjVERSION_HEADER in {}", header.display())));
    if version / 10 != 22 {
        fail(&format!(
            "{} is MuJoCo version {version}, not 2.2.x (the bindings and the model target 2.2.2)",
            header.display()
        ));
    }
    let lib_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("support/mujoco-debian/lib");
    let lib = lib_dir.join("libmujoco.so");
    println!("cargo:rerun-if-changed={}", lib.display());
    if std::fs::metadata(&lib).is_err() {
        fail(&format!(
            "{} does not lead to a libmujoco.so (it links to Debian's /usr/lib/x86_64-linux-gnu/libmujoco.so)",
            lib.display()
        ));
    }
    git_revision();
    // The binary must find the library at run time without LD_LIBRARY_PATH.
    let real = std::fs::canonicalize(&lib).expect("checked above");
    if let Some(dir) = real.parent() {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", dir.display());
    }
}

/// `FIPM_GIT_REVISION` for the summaries: the commit built, `-dirty` with uncommitted changes
/// to tracked files; unset outside a git checkout (a crates.io build, a tarball).
fn git_revision() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(root)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    // What a commit or a checkout rewrites, asked of git: in a worktree `.git` is a file
    // naming the real folder, and a commit moves the branch's ref, not HEAD.
    let dir = git(&["rev-parse", "--absolute-git-dir"]).map(std::path::PathBuf::from);
    let common = git(&["rev-parse", "--git-common-dir"]).map(|d| root.join(d));
    let branch = git(&["rev-parse", "--symbolic-full-name", "HEAD"]);
    let mut watched: Vec<std::path::PathBuf> = Vec::new();
    if let Some(dir) = &dir {
        watched.extend([dir.join("HEAD"), dir.join("index")]);
    }
    if let (Some(common), Some(branch)) = (&common, &branch) {
        watched.extend([common.join(branch), common.join("packed-refs")]);
    }
    for f in watched.iter().filter(|f| f.exists()) {
        println!("cargo:rerun-if-changed={}", f.display());
    }
    if let Some(rev) = git(&["rev-parse", "--short=12", "HEAD"]) {
        let dirty =
            git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
        println!(
            "cargo:rustc-env=FIPM_GIT_REVISION={rev}{}",
            if dirty { "-dirty" } else { "" }
        );
    }
}
