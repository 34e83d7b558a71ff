//! The farm contract on a real Slurm (issue 14): a one-node cluster on localhost
//! (`farm/slurm/cluster.sh`), the README's recipes submitted with `sbatch`:
//! an array over `configs/assignment4.toml` gives the files of one machine
//! (`diff -r`), a tiled antialiased gem merged by a job that waits on the array
//! (`--dependency=afterok`) is byte-identical, and a tile that fails with exit 2
//! leaves the merge cancelled.
//!
//! The cluster is the one `SLURM_CONF` names when it answers (`.ci/run` starts one);
//! otherwise the test starts its own, on ports free at the time, and stops it by its
//! recorded PIDs. Without the Slurm packages it says SKIPPED, and under `CI=true` it
//! fails instead.

use crate::harness::*;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A cluster this test started, stopped when dropped.
struct OwnCluster(PathBuf);

impl Drop for OwnCluster {
    fn drop(&mut self) {
        let _ = Command::new(repo("farm/slurm/cluster.sh")).arg("stop").arg(&self.0).status();
    }
}

fn answers(conf: &str) -> bool {
    Command::new("sinfo").env("SLURM_CONF", conf).arg("-h").output().is_ok_and(|o| o.status.success())
}

/// The `SLURM_CONF` to use, and the cluster to stop afterwards if this test started it.
fn cluster(scratch: &Path) -> Option<(String, Option<OwnCluster>)> {
    if let Ok(conf) = std::env::var("SLURM_CONF")
        && answers(&conf)
    {
        return Some((conf, None));
    }
    let ci = std::env::var("CI").as_deref() == Ok("true");
    if Command::new("sbatch").arg("--version").output().is_err() {
        assert!(!ci, "Slurm is required in CI (apt-get install slurmctld slurmd slurm-client munge)");
        println!("SKIPPED: Slurm is not installed");
        return None;
    }
    let dir = scratch.join("slurm");
    let (ctld_port, slurmd_port) = free_ports();
    let out = Command::new(repo("farm/slurm/cluster.sh"))
        .env("RAYTRACER_SLURMCTLD_PORT", ctld_port.to_string())
        .env("RAYTRACER_SLURMD_PORT", slurmd_port.to_string())
        .arg("start")
        .arg(&dir)
        .output()
        .expect("cluster.sh");
    let own = OwnCluster(dir.clone());
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!ci, "cluster.sh start failed: {stderr}");
        println!("SKIPPED: no local Slurm cluster: {stderr}");
        return None;
    }
    Some((dir.join("slurm.conf").display().to_string(), Some(own)))
}

/// Two TCP ports that are free now. A cluster this test starts must not take the default
/// ports (6817, 6818) while another cluster holds them, such as the one a clean-clone
/// CI run starts beside it: its commands would then reach the other cluster's
/// controller, and its node would answer for the other cluster's jobs.
fn free_ports() -> (u16, u16) {
    let port = |listener: &TcpListener| listener.local_addr().expect("local address").port();
    // Both held until both are read, so that the two differ.
    let (a, b) = (
        TcpListener::bind("127.0.0.1:0").expect("a free port"),
        TcpListener::bind("127.0.0.1:0").expect("a free port"),
    );
    (port(&a), port(&b))
}

/// `sbatch --parsable ARGS` in `dir`; the job id.
fn sbatch(conf: &str, dir: &Path, args: &[&str]) -> String {
    let out = Command::new("sbatch")
        .env("SLURM_CONF", conf)
        .env("RAYTRACER", env!("CARGO_BIN_EXE_raytracer"))
        .current_dir(dir)
        .arg("--parsable")
        .args(args)
        .output()
        .expect("sbatch");
    assert!(out.status.success(), "sbatch {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).trim().split(';').next().unwrap_or_default().to_string()
}

/// `(JobState, ExitCode)` of every record of job `id` (one per array task), once none
/// is pending or running.
fn wait(conf: &str, id: &str, timeout: Duration) -> Vec<(String, String)> {
    let deadline = Instant::now() + timeout;
    loop {
        let out =
            Command::new("scontrol").env("SLURM_CONF", conf).args(["show", "job", id]).output().expect("scontrol");
        let text = String::from_utf8_lossy(&out.stdout);
        let field = |record: &str, key: &str| {
            record.split_whitespace().find_map(|w| w.strip_prefix(key)).unwrap_or_default().to_string()
        };
        let records: Vec<(String, String)> = text
            .split("\n\n")
            .filter(|r| r.contains("JobState="))
            .map(|r| (field(r, "JobState="), field(r, "ExitCode=")))
            .collect();
        let busy = |s: &str| matches!(s, "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING");
        if !records.is_empty() && !records.iter().any(|(s, _)| busy(s)) {
            return records;
        }
        assert!(Instant::now() < deadline, "job {id} still busy after {timeout:?}: {text}");
        std::thread::sleep(Duration::from_millis(500));
    }
}

fn diff_r(a: &Path, b: &Path) {
    let out = Command::new("diff").arg("-r").arg(a).arg(b).output().expect("diff");
    assert!(out.status.success(), "diff -r {} {}:\n{}", a.display(), b.display(), String::from_utf8_lossy(&out.stdout));
}

#[test]
fn slurm_arrays_shard_and_tile_with_the_bytes_of_one_machine() {
    let dir = scratch();
    let Some((conf, _own)) = cluster(dir.path()) else { return };
    let d = dir.path();
    let (jobs, slurm) = (repo("configs/assignment4.toml"), repo("farm/slurm"));
    let (jobs, slurm) = (jobs.to_str().unwrap(), slurm.to_str().unwrap());

    // 1. The 27 jobs over a 4-task array, against one machine.
    let start = Instant::now();
    let array =
        sbatch(&conf, d, &["--array=0-3", "-o", "shards-%a.log", &format!("{slurm}/shards.sbatch"), jobs, "shards"]);
    let states = wait(&conf, &array, Duration::from_secs(600));
    println!("4 array tasks: {:.1} s from submission to the last task's end", start.elapsed().as_secs_f64());
    assert_eq!(states.len(), 4, "{states:?}");
    assert!(states.iter().all(|(s, c)| s == "COMPLETED" && c == "0:0"), "{states:?}");
    raytracer_ok(d, &["render", jobs, "--quiet", "--skip-existing", "--out-dir", "one"]);
    diff_r(&d.join("one"), &d.join("shards"));

    // 2. A tiled antialiased 400×400 gem, merged by a job that waits for the array.
    let gem = repo("scenes/course/scene4_14_faceted_gem.txt");
    let toml = format!(
        "[[job]]\nname = \"gem\"\nscene = {:?}\nsize = [400, 400]\nshadows = true\nshade_back = true\nbounces = 5\n\
         weight = 0.01\nsamples = 4\nsampler = \"jittered\"\npasses = \"all\"\nexr = \"{{name}}.exr\"\n\
         ldr = [\"{{name}}.tga\", \"{{name}}.png\"]\n[job.filter]\nkind = \"tent\"\nradius = 1.0\n",
        gem.to_str().unwrap()
    );
    std::fs::write(d.join("gem.toml"), toml).unwrap();
    let tiles = sbatch(
        &conf,
        d,
        &["--array=0-3", "-o", "tile-%a.log", &format!("{slurm}/tiles.sbatch"), "gem.toml", "gem", "tiled"],
    );
    let dependency = format!("--dependency=afterok:{tiles}");
    let merge = sbatch(
        &conf,
        d,
        &[
            &dependency,
            "--kill-on-invalid-dep=yes",
            "-o",
            "merge.log",
            &format!("{slurm}/merge.sbatch"),
            "gem.toml",
            "gem",
            "tiled",
        ],
    );
    assert!(wait(&conf, &tiles, Duration::from_secs(600)).iter().all(|(s, _)| s == "COMPLETED"));
    assert_eq!(wait(&conf, &merge, Duration::from_secs(120)), vec![("COMPLETED".to_string(), "0:0".to_string())]);
    raytracer_ok(d, &["render", "gem.toml", "--quiet", "--out-dir", "whole"]);
    for name in ["gem.exr", "gem.tga", "gem.png"] {
        let (a, b) =
            (std::fs::read(d.join("whole").join(name)).unwrap(), std::fs::read(d.join("tiled").join(name)).unwrap());
        assert!(a == b, "{name}: the merged file differs from the one-machine render");
    }

    // 3. A tile task that fails for good (exit 2: tile 3 of 3 does not exist) leaves
    // the merge cancelled, and the others done.
    let wrap = format!(
        "{} render gem.toml --job gem --out-dir failing --tile $SLURM_ARRAY_TASK_ID/3 --quiet",
        env!("CARGO_BIN_EXE_raytracer")
    );
    let failing = sbatch(&conf, d, &["--array=0-3", "-o", "failing-%a.log", "--wrap", &wrap]);
    let dependency = format!("--dependency=afterok:{failing}");
    let merge = sbatch(
        &conf,
        d,
        &[
            &dependency,
            "--kill-on-invalid-dep=yes",
            "-o",
            "merge2.log",
            &format!("{slurm}/merge.sbatch"),
            "gem.toml",
            "gem",
            "failing",
        ],
    );
    let mut states = wait(&conf, &failing, Duration::from_secs(600));
    states.sort();
    assert_eq!(states.iter().filter(|(s, c)| s == "FAILED" && c == "2:0").count(), 1, "{states:?}");
    assert_eq!(states.iter().filter(|(s, _)| s == "COMPLETED").count(), 3, "{states:?}");
    let merged = wait(&conf, &merge, Duration::from_secs(180));
    assert_eq!(merged[0].0, "CANCELLED", "the merge of a failed array: {merged:?}");
    assert!(!d.join("failing/gem.exr").exists());
}
