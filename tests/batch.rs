//! `bumpbake batch` through the binary: a scene of 50 maps with three bad ones, the up-to-date
//! cache, dry runs, shards, determinism and scene-file errors.

mod common;

use common::{cli, write_gray16, Rng};
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Output;

fn batch(dir: &Path, args: &[&str]) -> Option<Output> {
    let mut cmd = cli()?;
    Some(cmd.arg("batch").args(args).current_dir(dir).output().unwrap())
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn statuses(report: &serde_json::Value) -> (usize, usize, usize) {
    let jobs = report["jobs"].as_array().unwrap();
    let count = |s: &str| jobs.iter().filter(|j| j["status"] == s).count();
    (count("baked"), count("skipped"), count("failed"))
}

/// 47 good 16-bit maps and 3 bad files under `tex/`, and a scene baking them all.
fn scene(dir: &Path) {
    std::fs::create_dir_all(dir.join("tex")).unwrap();
    for i in 0..47 {
        let mut rng = Rng(1000 + i);
        let samples: Vec<u16> = (0..16 * 12).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
        write_gray16(&dir.join(format!("tex/m{i:02}.png")), 16, 12, &samples);
    }
    std::fs::write(dir.join("tex/bad_text.png"), "not a png").unwrap();
    std::fs::write(dir.join("tex/bad_empty.png"), "").unwrap();
    let good = std::fs::read(dir.join("tex/m00.png")).unwrap();
    std::fs::write(dir.join("tex/bad_truncated.png"), &good[..good.len() / 2]).unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        r#"# Every map as EXR and PNG with Sobel; the first ten again with central4 derivatives.
[defaults]
output_dir = "out"
outputs = ["normal_exr", "normal_png"]
strength = 4.0
wrap = "repeat"

[[job]]
input = "tex/*.png"

[[job]]
input = "tex/m0?.png"
kernel = "central4"
outputs = ["derivatives"]
derivatives = "deriv/{stem}_d.exr"
"#,
    )
    .unwrap();
}

#[test]
fn a_scene_bakes_what_it_needs_skips_what_is_up_to_date_and_reports_failures() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    scene(dir);
    let Some(out) = batch(dir, &["scene.toml", "--json", "r1.json"]) else { return };
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let r1 = json(&dir.join("r1.json"));
    // 50 files from the glob plus 10 derivative jobs; the 3 bad files fail, the rest bake.
    assert_eq!(r1["jobs"].as_array().unwrap().len(), 60);
    assert_eq!(statuses(&r1), (57, 0, 3));
    let failed: BTreeSet<String> = r1["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|j| j["status"] == "failed")
        .map(|j| j["input"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(failed, ["tex/bad_empty.png", "tex/bad_text.png", "tex/bad_truncated.png"].map(String::from).into());
    for bad in &failed {
        assert!(stderr(&out).contains(&format!("failed: {bad}")), "{}", stderr(&out));
    }
    assert!(dir.join("out/m46_n.exr").is_file() && dir.join("out/m46_n.png").is_file() && dir.join("out/deriv/m09_d.exr").is_file());
    assert!(!dir.join("out/bad_text_n.exr").exists());
    assert_eq!(r1["variants"].as_array().unwrap().len(), 2);
    let job = r1["jobs"].as_array().unwrap().iter().find(|j| j["input"] == "tex/m05.png").unwrap();
    assert!(job["decode_ms"].as_f64().unwrap() > 0.0 && job["encode_ms"].as_f64().unwrap() > 0.0);

    // A batch output is the same file a single bake writes.
    let mut single = cli().unwrap();
    let o =
        single.args(["bake", "tex/m05.png", "-o", "single.exr", "--strength", "4", "--wrap", "repeat"]).current_dir(dir).output().unwrap();
    assert!(o.status.success());
    assert_eq!(std::fs::read(dir.join("single.exr")).unwrap(), std::fs::read(dir.join("out/m05_n.exr")).unwrap());

    // Nothing changed: every good job is skipped and no device is opened.
    let before = std::fs::read(dir.join("out/m07_n.png")).unwrap();
    let out = batch(dir, &["scene.toml", "--json", "r2.json"]).unwrap();
    assert_eq!(out.status.code(), Some(1));
    let r2 = json(&dir.join("r2.json"));
    assert_eq!(statuses(&r2), (0, 57, 3));
    assert!(r2["device"].is_null(), "no GPU work when everything is up to date");

    // Touching one input's bytes re-bakes its two jobs only; a deleted output re-bakes its job.
    let mut rng = Rng(7);
    let samples: Vec<u16> = (0..16 * 12).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&dir.join("tex/m03.png"), 16, 12, &samples);
    std::fs::remove_file(dir.join("out/m20_n.png")).unwrap();
    let out = batch(dir, &["scene.toml", "--json", "r3.json"]).unwrap();
    assert_eq!(out.status.code(), Some(1));
    let r3 = json(&dir.join("r3.json"));
    let baked: BTreeSet<(String, String)> = r3["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|j| j["status"] == "baked")
        .map(|j| (j["input"].as_str().unwrap().to_string(), j["reason"].as_str().unwrap().to_string()))
        .collect();
    assert_eq!(
        baked,
        [
            ("tex/m03.png".to_string(), "the input changed".to_string()),
            ("tex/m03.png".to_string(), "the input changed".to_string()),
            ("tex/m20.png".to_string(), "output m20_n.png is missing".to_string()),
        ]
        .into_iter()
        .collect()
    );
    assert_eq!(statuses(&r3), (3, 54, 3));

    // Forced re-bakes give byte-identical files, whatever the number of threads the EXR
    // encoder compresses with.
    let exr_before = std::fs::read(dir.join("out/m07_n.exr")).unwrap();
    for threads in ["1", "2", "4"] {
        let mut cmd = cli().unwrap();
        let out = cmd.args(["batch", "scene.toml", "--force", "-q"]).env("RAYON_NUM_THREADS", threads).current_dir(dir).output().unwrap();
        assert_eq!(out.status.code(), Some(1));
        assert_eq!(std::fs::read(dir.join("out/m07_n.png")).unwrap(), before, "{threads} threads");
        assert_eq!(std::fs::read(dir.join("out/m07_n.exr")).unwrap(), exr_before, "{threads} threads");
    }
}

#[test]
fn dry_runs_list_the_variants_and_shards_partition_the_jobs() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    scene(dir);
    let Some(out) = batch(dir, &["scene.toml", "--dry-run"]) else { return };
    // A dry run reads no image, so the bad files are only found out by a real run.
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let plan = String::from_utf8_lossy(&out.stdout);
    assert!(plan.contains("pipeline variants (2):"), "{plan}");
    assert!(plan.contains("bake_normals sobel") && plan.contains("bake_derivatives central4"), "{plan}");
    assert!(!plan.contains("scharr") && !plan.contains("normals_derivatives"), "{plan}");
    assert!(!dir.join("out").exists(), "a dry run writes nothing");

    let mut seen = Vec::new();
    for i in 0..3 {
        let name = format!("s{i}.json");
        let shard = format!("{i}/3");
        batch(dir, &["scene.toml", "--dry-run", "--shard", &shard, "--json", &name]).unwrap();
        let r = json(&dir.join(&name));
        seen.extend(r["jobs"].as_array().unwrap().iter().map(|j| j["index"].as_u64().unwrap()));
    }
    seen.sort();
    assert_eq!(seen, (0..60).collect::<Vec<u64>>(), "shards cover every job exactly once");
    let bad = batch(dir, &["scene.toml", "--shard", "3/3"]).unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn scene_errors_name_the_file_line_and_key() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    for (text, line, key) in [
        ("[defaults]\nstrength = 2\nkernal = \"sobel\"\n", 3, "kernal"),
        ("[[job]]\ninput = \"a.png\"\n\n[[job]]\ninput = \"b.png\"\nwrap = \"wobble\"\n", 6, "wrap"),
        ("[[job]]\ninput = \"a.png\"\nnormal_exr = \"../{stem}.exr\"\n", 3, "normal_exr"),
        ("[[job]]\ninput = \"a.png\"\nnormal_exr = \"/tmp/{stem}.exr\"\n", 3, "normal_exr"),
        ("[[job]]\ninput = \"a.png\"\nbits = 12\n", 3, "bits"),
        ("[[job]]\nkernel = \"sobel\"\n", 1, "input"),
        ("[[job]]\ninput = \"a.png\"\n[[job]]\ninput = \"a.png\"\n", 3, "normal_exr"),
    ] {
        std::fs::write(dir.join("s.toml"), text).unwrap();
        let Some(out) = batch(dir, &["s.toml"]) else { return };
        assert_eq!(out.status.code(), Some(2), "{text}: {}", stderr(&out));
        let err = stderr(&out);
        assert!(err.contains(&format!("s.toml:{line}: {key}:")), "{text}\n-> {err}");
        assert!(!err.contains("panicked"));
    }
}

#[test]
fn shards_balance_by_texels_and_merged_reports_check_completeness() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::create_dir_all(dir.join("tex")).unwrap();
    // One big map and six small ones: the big one gets a shard of its own.
    let mut rng = Rng(3);
    for (name, side) in [("big", 64u32), ("s1", 16), ("s2", 16), ("s3", 16), ("s4", 16), ("s5", 16), ("s6", 16)] {
        let samples: Vec<u16> = (0..side * side).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
        write_gray16(&dir.join(format!("tex/{name}.png")), side, side, &samples);
    }
    std::fs::write(dir.join("scene.toml"), "[defaults]\noutput_dir = \"out\"\n\n[[job]]\ninput = \"tex/*.png\"\n").unwrap();
    let Some(out) = batch(dir, &["scene.toml", "--plan-shards", "2", "--json", "plan.json"]) else { return };
    assert!(out.status.success(), "{}", stderr(&out));
    let plan = json(&dir.join("plan.json"));
    let shards = plan["shards"].as_array().unwrap();
    assert_eq!(shards[0]["jobs"], serde_json::json!([0]), "big.png alone: {plan}");
    assert_eq!(shards[0]["texels"], 64 * 64);
    assert_eq!(shards[1]["jobs"].as_array().unwrap().len(), 6);

    std::fs::create_dir_all(dir.join("reports")).unwrap();
    for i in 0..2 {
        let out = cli()
            .unwrap()
            .arg("batch")
            .arg("scene.toml")
            .arg("--shard-from-env")
            .args(["--json", "reports/shard-{shard}.json", "-q"])
            .env("SLURM_ARRAY_TASK_ID", (10 + i).to_string())
            .env("SLURM_ARRAY_TASK_MIN", "10")
            .env("SLURM_ARRAY_TASK_COUNT", "2")
            .current_dir(dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    }
    assert!(dir.join("reports/shard-0.json").is_file() && dir.join("reports/shard-1.json").is_file());
    let out = batch(dir, &["scene.toml", "--merge-reports", "reports", "--json", "reports/merged.json"]).unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let merged = json(&dir.join("reports/merged.json"));
    assert_eq!(merged["jobs"].as_array().unwrap().len(), 7);
    assert!(merged["problems"].as_array().unwrap().is_empty());
    // One schema: a merged report is a report, with its own fields beside a shard's.
    let shard = json(&dir.join("reports/shard-0.json"));
    for key in shard.as_object().unwrap().keys() {
        assert!(merged.get(key).is_some(), "the merged report lacks '{key}': {merged}");
    }
    assert!(merged.get("report").is_none() && merged["shard"].is_null());
    // The merge reads its own output back never; a missing shard fails it.
    std::fs::remove_file(dir.join("reports/merged.json")).unwrap();
    std::fs::remove_file(dir.join("reports/shard-1.json")).unwrap();
    let out = batch(dir, &["scene.toml", "--merge-reports", "reports"]).unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(err.contains("shard 1/2 has no report") && err.contains("is in no report"), "{err}");
}

#[test]
fn maps_beyond_4096_squared_bake_streamed_in_a_batch_with_the_bytes_bake_writes() {
    // 4100² > STREAM_ABOVE_TEXELS: streamed from file to file; the small map beside it is
    // held in memory as before. Both must match `bumpbake bake` byte for byte.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut rng = Rng(77);
    let big: Vec<u16> = (0..4100 * 4100).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    write_gray16(&d.join("big.png"), 4100, 4100, &big);
    write_gray16(&d.join("small.png"), 64, 48, &big[..64 * 48]);
    std::fs::write(
        d.join("scene.toml"),
        "[defaults]\noutput_dir = \"out\"\noutputs = [\"normal_exr\", \"normal_png\", \"derivatives\"]\nstrength = 2.0\nwrap = \"repeat\"\n\n[[job]]\ninput = \"*.png\"\n",
    )
    .unwrap();
    let Some(out) = batch(d, &["scene.toml", "--json", "r.json"]) else { return };
    assert!(out.status.success(), "{}", stderr(&out));
    let report = json(&d.join("r.json"));
    assert_eq!(statuses(&report), (2, 0, 0));
    for job in report["jobs"].as_array().unwrap() {
        let big = job["input"].as_str().unwrap().contains("big");
        assert_eq!(job["streamed"].as_bool(), Some(big), "{job}");
    }
    std::fs::create_dir(d.join("cli")).unwrap();
    for stem in ["big", "small"] {
        let o = cli()
            .unwrap()
            .current_dir(d)
            .args([
                "bake",
                &format!("{stem}.png"),
                "-o",
                "cli/b.exr",
                "-o",
                "cli/b.png",
                "--derivatives",
                "cli/bd.exr",
                "--strength",
                "2",
                "--wrap",
                "repeat",
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        for (mine, theirs) in [("cli/b.exr", "_n.exr"), ("cli/b.png", "_n.png"), ("cli/bd.exr", "_d.exr")] {
            let a = std::fs::read(d.join(mine)).unwrap();
            let b = std::fs::read(d.join("out").join(format!("{stem}{theirs}"))).unwrap();
            assert!(a == b, "{stem}{theirs} differs from bumpbake bake's");
        }
    }
    // The streamed job is recorded in the cache like any other.
    let again = batch(d, &["scene.toml", "--json", "r2.json"]).unwrap();
    assert!(again.status.success());
    assert_eq!(statuses(&json(&d.join("r2.json"))), (0, 2, 0));
}

#[test]
fn a_scene_never_takes_its_own_outputs_as_inputs() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::create_dir_all(dir.join("t")).unwrap();
    for i in 0..2 {
        write_gray16(&dir.join(format!("t/t0{i}.png")), 8, 8, &(0..64).map(|v| v * 900 + i * 7).collect::<Vec<u16>>());
    }
    std::fs::write(
        dir.join("scene.toml"),
        "[defaults]\noutput_dir = \"baked\"\noutputs = [\"normal_png\"]\n\n[[job]]\ninput = \"*/*.png\"\n",
    )
    .unwrap();
    let Some(out) = batch(dir, &["scene.toml", "--json", "r1.json", "-q"]) else { return };
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(statuses(&json(&dir.join("r1.json"))), (2, 0, 0));
    assert!(dir.join("baked/t00_n.png").is_file());
    // The glob now also matches baked/t00_n.png and baked/t01_n.png: never inputs.
    let out = batch(dir, &["scene.toml", "--json", "r2.json", "-q"]).unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let r2 = json(&dir.join("r2.json"));
    assert_eq!(statuses(&r2), (0, 2, 0), "{r2}");
    assert!(!dir.join("baked/t00_n_n.png").exists());
    // A dry run says what the glob left out.
    let out = batch(dir, &["scene.toml", "--dry-run"]).unwrap();
    let plan = String::from_utf8_lossy(&out.stdout);
    assert!(plan.contains("left out 2 match(es) under the output root"), "{plan}");
    // Nor inside the cache, even with the output root beside the scene.
    std::fs::write(dir.join("flat.toml"), "[[job]]\ninput = \"**/*.stamp\"\nstrength = 2.0\n").unwrap();
    std::fs::create_dir_all(dir.join(".bumpbake-cache")).unwrap();
    std::fs::write(dir.join(".bumpbake-cache/x.stamp"), "input a\nsettings b\n").unwrap();
    let out = batch(dir, &["flat.toml", "--dry-run"]).unwrap();
    let plan = String::from_utf8_lossy(&out.stdout);
    assert!(plan.contains("0 job(s)") && plan.contains("left out 3"), "{plan}");
}

#[test]
fn every_output_path_key_of_a_scene_is_a_template_and_its_errors_name_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::create_dir_all(dir.join("t")).unwrap();
    for i in 0..2 {
        let mut rng = Rng(70 + i);
        let samples: Vec<u16> = (0..16 * 16).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
        write_gray16(&dir.join(format!("t/m0{i}.png")), 16, 16, &samples);
    }
    // `roughness` expands `{stem}` per input, as `output` does.
    std::fs::write(
        dir.join("s.toml"),
        "[defaults]\noutput_dir = \"out\"\n\n[[job]]\ninput = \"t/*.png\"\noutput = [\"{stem}.dds\"]\nroughness = \"{stem}_r.dds\"\n",
    )
    .unwrap();
    let Some(out) = batch(dir, &["s.toml"]) else { return };
    assert!(out.status.success(), "{}", stderr(&out));
    for stem in ["m00", "m01"] {
        for file in [format!("out/{stem}.dds"), format!("out/{stem}_r.dds")] {
            let bytes = std::fs::read(dir.join(&file)).unwrap_or_else(|e| panic!("{file}: {e}"));
            assert_eq!(&bytes[..4], b"DDS ", "{file}");
        }
    }
    assert!(!dir.join("out/{stem}_r.dds").exists());
    // Two jobs naming one roughness file: the error names the key as written, on its own line.
    let text = "[defaults]\noutput_dir = \"out\"\n\n[[job]]\ninput = \"t/m00.png\"\noutput = [\"a.dds\"]\nroughness = \"r.dds\"\n\n[[job]]\ninput = \"t/m01.png\"\noutput = [\"b.dds\"]\n\nroughness = \"r.dds\"\n";
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let out = batch(dir, &["s.toml"]).unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("s.toml:13: roughness: r.dds would be written twice (by t/m00.png and t/m01.png)"), "{}", stderr(&out));
    // A roughness template and a listed roughness output are one too many.
    let text = "[[job]]\ninput = \"t/m00.png\"\noutputs = [\"normal_dds\", \"roughness_ktx2\"]\nroughness = \"{stem}_r.dds\"\n";
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let out = batch(dir, &["s.toml"]).unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("s.toml:4: roughness: give a roughness template or a roughness_* output"), "{}", stderr(&out));
}
