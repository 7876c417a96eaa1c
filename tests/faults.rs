//! Faults mid-bake: signals, stale temporaries, a device memory cap, outputs escaping through
//! symlinks, and determinism across runs and tile sizes.

mod common;

use common::{cli, write_gray16, Rng};
use std::path::Path;
use std::time::{Duration, Instant};

fn maps(dir: &Path, n: usize, size: u32) {
    std::fs::create_dir_all(dir.join("maps")).unwrap();
    for i in 0..n {
        let mut rng = Rng(77 + i as u64);
        let samples: Vec<u16> = (0..size * size).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
        write_gray16(&dir.join(format!("maps/m{i:03}.png")), size, size, &samples);
    }
}

fn temporaries(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .map(|d| d.filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".bumpbake-tmp")).count())
        .unwrap_or(0)
}

#[test]
fn sigterm_stops_a_batch_within_a_second_leaving_whole_outputs_and_no_temporaries() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    maps(dir, 60, 192);
    std::fs::write(
        dir.join("scene.toml"),
        "[defaults]\noutput_dir = \"out\"\noutputs = [\"normal_exr\", \"normal_png\"]\n\n[[job]]\ninput = \"maps/*.png\"\n",
    )
    .unwrap();
    // A temporary left by a process that no longer exists (pid beyond Linux's maximum).
    std::fs::create_dir_all(dir.join("out")).unwrap();
    let host: String = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap()
        .trim()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' })
        .collect();
    std::fs::write(dir.join(format!("out/.m000_n.exr.{host}~4194304-1-0.bumpbake-tmp")), "stale").unwrap();
    let Some(mut cmd) = cli() else { return };
    let mut child = cmd.args(["batch", "scene.toml", "-q"]).current_dir(dir).spawn().unwrap();
    // Wait until a few outputs exist, so the signal lands mid-batch.
    let started = Instant::now();
    while std::fs::read_dir(dir.join("out")).unwrap().count() < 8 && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let signalled = Instant::now();
    assert!(std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(signalled.elapsed() < Duration::from_secs(5), "the batch did not stop");
        std::thread::sleep(Duration::from_millis(5));
    };
    let took = signalled.elapsed();
    assert!(took < Duration::from_secs(1), "stopping took {took:?}");
    assert_eq!(status.code(), Some(128 + 15), "{status:?}");
    let out = dir.join("out");
    assert_eq!(temporaries(&out), 0, "the stale and the interrupted temporaries are gone");
    let finished: Vec<_> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "exr")).collect();
    assert!(!finished.is_empty() && finished.len() < 60, "the signal came mid-batch: {} outputs", finished.len());
    for p in &finished {
        exr::prelude::read_all_flat_layers_from_file(p).unwrap_or_else(|e| panic!("{} is damaged: {e}", p.display()));
    }
    // A re-run finishes the scene, skipping what was done.
    let out = cli().unwrap().args(["batch", "scene.toml", "-q", "--json", "r.json"]).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("r.json")).unwrap()).unwrap();
    let skipped = report["jobs"].as_array().unwrap().iter().filter(|j| j["status"] == "skipped").count();
    assert!(skipped > 0 && skipped < 60);
}

#[test]
fn a_device_memory_cap_tiles_smaller_or_fails_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    maps(dir, 1, 8);
    let mut rng = Rng(5);
    let samples: Vec<u16> = (0..257 * 129).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.join("h.png"), 257, 129, &samples);
    let Some(mut cmd) = cli() else { return };
    let plain =
        cmd.args(["bake", "h.png", "-o", "plain.exr", "--derivatives", "pd.exr", "--kernel", "smooth5"]).current_dir(dir).output().unwrap();
    assert!(plain.status.success());
    // Under a 48 KiB cap every allocation is small, which the best-practices checks would
    // (rightly) flag; this run is about the cap, so it runs without the layer.
    let capped = cli()
        .unwrap()
        .args([
            "bake",
            "h.png",
            "-o",
            "capped.exr",
            "--derivatives",
            "cd.exr",
            "--kernel",
            "smooth5",
            "--max-device-memory",
            "48K",
            "--timings",
        ])
        .env("BUMPBAKE_VALIDATION", "0")
        .current_dir(dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&capped.stderr);
    assert!(capped.status.success(), "{err}");
    assert!(!err.contains(" 1 tile(s)"), "a 48 KiB cap must split the map: {err}");
    assert_eq!(std::fs::read(dir.join("plain.exr")).unwrap(), std::fs::read(dir.join("capped.exr")).unwrap());
    assert_eq!(std::fs::read(dir.join("pd.exr")).unwrap(), std::fs::read(dir.join("cd.exr")).unwrap());
    let tiny = cli()
        .unwrap()
        .args(["bake", "h.png", "-o", "tiny.exr", "--max-device-memory", "64"])
        .env("BUMPBAKE_MAX_DEVICE_MEMORY", "1G")
        .current_dir(dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&tiny.stderr);
    assert_eq!(tiny.status.code(), Some(1), "{err}");
    assert!(err.contains("64 bytes of device memory") && err.lines().count() == 1, "{err}");
    assert!(!dir.join("tiny.exr").exists());
}

#[test]
fn batch_outputs_cannot_escape_the_root_through_a_symlink() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    maps(dir, 2, 8);
    let outside = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.join("out")).unwrap();
    std::os::unix::fs::symlink(outside.path(), dir.join("out/link")).unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        "[defaults]\noutput_dir = \"out\"\nnormal_exr = \"link/{stem}.exr\"\n\n[[job]]\ninput = \"maps/*.png\"\n",
    )
    .unwrap();
    let Some(mut cmd) = cli() else { return };
    let out = cmd.args(["batch", "scene.toml", "-q"]).current_dir(dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("resolves outside the output root"), "{err}");
    assert_eq!(std::fs::read_dir(outside.path()).unwrap().count(), 0, "nothing was written outside");
}

#[test]
fn the_same_bake_is_byte_identical_across_runs_and_tile_sizes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let mut rng = Rng(9);
    let samples: Vec<u16> = (0..100 * 70).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.join("h.png"), 100, 70, &samples);
    if cli().is_none() {
        return;
    }
    let mut first: Option<Vec<Vec<u8>>> = None;
    for (run, tile) in [None, None, None, None, None, Some("1"), Some("7"), Some("64")].into_iter().enumerate() {
        let mut cmd = cli().unwrap();
        cmd.args(["bake", "h.png", "-o", "n.exr", "-o", "n.png", "--derivatives", "d.exr", "--kernel", "central4", "--wrap", "mirror"]);
        if let Some(t) = tile {
            cmd.args(["--tile", t]);
        }
        let out = cmd.current_dir(dir).output().unwrap();
        assert!(out.status.success());
        let files: Vec<Vec<u8>> = ["n.exr", "n.png", "d.exr"].iter().map(|f| std::fs::read(dir.join(f)).unwrap()).collect();
        match &first {
            None => first = Some(files),
            Some(f) => assert!(f == &files, "run {run} (tile {tile:?}) differs"),
        }
    }
}
