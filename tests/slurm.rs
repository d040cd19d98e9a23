//! A study run for real as a Slurm job array on a single-node cluster started here (Debian's
//! slurm-wlm and munge, which `scripts/test.sh` installs), merged by a dependent job, equals
//! the in-process run byte for byte, and so does one a binary of one's own submits
//! (`submit.sh --fipm`, its controller in the study's modes). The daemons live in a
//! temporary folder and are stopped by pid when the test ends, passed or failed.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_fipm");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The daemons of a one-node cluster; stopped on drop.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for pid_file in ["slurmd.pid", "slurmctld.pid", "munged.pid"] {
            if let Ok(pid) = std::fs::read_to_string(self.dir.join(pid_file)) {
                let pid = pid.trim().to_string();
                let _ = Command::new("kill").arg(&pid).status();
                // Up to 5 s to go, then for good.
                let gone = (0..50).any(|_| {
                    std::thread::sleep(Duration::from_millis(100));
                    !Path::new(&format!("/proc/{pid}")).exists()
                        || std::fs::read_to_string(format!("/proc/{pid}/stat"))
                            .is_ok_and(|s| s.contains(") Z "))
                });
                if !gone {
                    let _ = Command::new("kill").args(["-9", &pid]).status();
                }
            }
        }
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn need(program: &str) -> PathBuf {
    for dir in ["/usr/sbin", "/usr/bin"] {
        let p = Path::new(dir).join(program);
        if p.exists() {
            return p;
        }
    }
    panic!(
        "{program} is missing: scripts/test.sh installs slurm-wlm and munge (scripts/setup.sh --test)"
    );
}

fn start(dir: &Path) -> Cluster {
    let host = String::from_utf8(Command::new("hostname").arg("-s").output().unwrap().stdout)
        .unwrap()
        .trim()
        .to_string();
    let d = dir.display();
    for sub in ["state", "spool"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    let conf = dir.join("slurm.conf");
    std::fs::write(
        &conf,
        format!(
            "ClusterName=fipmtest\nSlurmctldHost={host}\nSlurmUser=root\nSlurmdUser=root\n\
             AuthType=auth/munge\nAuthInfo=socket={d}/munge.socket\nCredType=cred/munge\n\
             StateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/slurmctld.log\nSlurmdLogFile={d}/slurmd.log\n\
             SlurmctldPort={}\nSlurmdPort={}\nProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\nSelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n\
             MpiDefault=none\nReturnToService=2\nSchedulerType=sched/builtin\n\
             JobCompType=jobcomp/none\nAccountingStorageType=accounting_storage/none\n\
             JobAcctGatherType=jobacct_gather/none\n\
             NodeName={host} CPUs=2 RealMemory=1000 State=UNKNOWN\n\
             PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
            free_port(),
            free_port()
        ),
    )
    .unwrap();
    let cluster = Cluster {
        dir: dir.to_path_buf(),
        conf: conf.clone(),
    };
    let ok = Command::new(need("munged"))
        .arg("--force")
        .arg(format!("--socket={d}/munge.socket"))
        .arg(format!("--pid-file={d}/munged.pid"))
        .arg(format!("--log-file={d}/munged.log"))
        .arg(format!("--seed-file={d}/munged.seed"))
        .status()
        .unwrap();
    assert!(ok.success(), "munged did not start (see {d}/munged.log)");
    for daemon in ["slurmctld", "slurmd"] {
        let ok = Command::new(need(daemon))
            .env("SLURM_CONF", &conf)
            .status()
            .unwrap();
        assert!(
            ok.success(),
            "{daemon} did not start (see {d}/{daemon}.log)"
        );
    }
    // Up when the node is idle.
    let start = Instant::now();
    loop {
        let out = Command::new(need("sinfo"))
            .env("SLURM_CONF", &conf)
            .args(["-h", "-o", "%t"])
            .output()
            .unwrap();
        if String::from_utf8_lossy(&out.stdout).trim() == "idle" {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the node never became idle (see {d}/slurmd.log)"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    cluster
}

#[test]
fn a_study_as_a_slurm_job_array_equals_the_in_process_run() {
    let dir = std::env::temp_dir().join(format!("fipm-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("g.toml"),
        "scenario = \"push\"\nmodes = [\"ipm\", \"fipm\"]\nduration = 3\n[grid]\n\"push.force\" = [100, 300, 500]\n",
    )
    .unwrap();
    let cluster = start(&dir.join("cluster"));
    let status = Command::new(format!("{ROOT}/scripts/slurm/submit.sh"))
        .args(["g.toml", "array", "3"])
        .env("SLURM_CONF", &cluster.conf)
        .env("FIPM", BIN)
        .current_dir(&dir)
        .status()
        .unwrap();
    assert!(status.success());
    let merged = dir.join("array/merged/study.json");
    let start = Instant::now();
    while !merged.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no merged study after 300 s: see {}/array/slurm-*.out and the cluster's logs",
            dir.display()
        );
        std::thread::sleep(Duration::from_millis(250));
    }
    let out = Command::new(BIN)
        .args(["study", "run", "g.toml", "--out", "local"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let local = std::fs::read(dir.join("local/results.csv")).unwrap();
    assert_eq!(
        local,
        std::fs::read(dir.join("array/merged/results.csv")).unwrap()
    );
    assert_eq!(String::from_utf8_lossy(&local).lines().count(), 7);
    // Each shard ran its own third, in its own task.
    for k in 1..=3 {
        let rows =
            std::fs::read_to_string(dir.join(format!("array/shard-{k}/results.csv"))).unwrap();
        assert_eq!(rows.lines().count(), 3, "shard {k}: {rows}");
    }

    // A binary of one's own (`fipm::cli::main` with its controller) runs the shards and
    // the merge of a study that names its controller: `submit.sh --fipm BINARY`.
    let mine = common::example_binary("my_fipm");
    std::fs::write(
        dir.join("u.toml"),
        "scenario = \"push\"\nmodes = [\"servo-stand\", \"fipm\"]\nduration = 2.5\n[grid]\n\"push.force\" = [100, 250]\n",
    )
    .unwrap();
    let status = Command::new(format!("{ROOT}/scripts/slurm/submit.sh"))
        .arg("--fipm")
        .arg(&mine)
        .args(["u.toml", "own", "2"])
        .env("SLURM_CONF", &cluster.conf)
        .env_remove("FIPM")
        .current_dir(&dir)
        .status()
        .unwrap();
    assert!(status.success());
    let merged = dir.join("own/merged/study.json");
    let start = Instant::now();
    while !merged.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no merged study of my_fipm after 300 s: see {}/own/slurm-*.out",
            dir.display()
        );
        std::thread::sleep(Duration::from_millis(250));
    }
    let out = Command::new(&mine)
        .args(["study", "run", "u.toml", "--out", "own-local"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let local = std::fs::read(dir.join("own-local/results.csv")).unwrap();
    assert_eq!(
        local,
        std::fs::read(dir.join("own/merged/results.csv")).unwrap()
    );
    assert_eq!(
        String::from_utf8_lossy(&local)
            .lines()
            .filter(|l| l.contains("servo-stand"))
            .count(),
        2
    );
    drop(cluster);
    std::fs::remove_dir_all(&dir).unwrap();
}
