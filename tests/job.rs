//! The job layer: a scene key and its flag are one setting (generated from the one `JobSpec`),
//! the cache key is canonical, and a scene job writes what `bake` with the same settings writes.

mod common;

use bumpbake::batch::scene::Task;
use bumpbake::batch::Scene;
use bumpbake::job::height::height_command;
use bumpbake::job::key::{canonical, job_key};
use bumpbake::job::settings::table::{key_of, transfer_spec_from_table};
use bumpbake::job::settings::{spec_command, TextureSpec};
use bumpbake::job::transfer::spec::{transfer_command, TransferSpec};
use bumpbake::job::{height_spec_from_table, resolve, spec_from_table, HeightSpec, JobSpec, Origin};
use clap::FromArgMatches;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A sample of every flag, from `tests/keys.toml` (which the Python keywords' test reads too):
/// per table (`bake`, `maps`, `height`), each flag's long name, its text on the command line and
/// the same value in TOML.
fn samples(table: &str) -> Vec<(String, String, String)> {
    let file: toml::Table = toml::from_str(include_str!("keys.toml")).expect("tests/keys.toml");
    let toml::Value::Table(t) = &file[table] else { panic!("tests/keys.toml has no [{table}]") };
    t.iter()
        .map(|(long, v)| {
            let pair = v.as_array().filter(|a| a.len() == 2).unwrap_or_else(|| panic!("{long}: expected [flag text, TOML value]"));
            (long.clone(), pair[0].as_str().unwrap().to_string(), pair[1].as_str().unwrap().to_string())
        })
        .collect()
}

/// How a table of scene keys becomes a spec (`spec_from_table`, `height_spec_from_table`).
type FromTable<S> = fn(&BTreeMap<String, toml::Value>, &Origin) -> bumpbake::Result<S>;

fn from_flags<S: FromArgMatches>(command: &clap::Command, args: &[String]) -> S {
    let matches = command.clone().try_get_matches_from(args).unwrap_or_else(|e| panic!("{args:?}: {e}"));
    S::from_arg_matches(&matches).unwrap()
}

fn from_toml<S>(from_table: FromTable<S>, text: &str) -> S {
    let table: BTreeMap<String, toml::Value> = toml::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}"));
    from_table(&table, &Origin::Flags).unwrap_or_else(|e| panic!("{text}: {e}"))
}

/// Every flag of `command` has a sample, and parses to the same spec as its scene key, alone
/// and all of them at once (one scene table, one command line).
fn flags_and_keys_agree<S>(command: clap::Command, samples: &[(String, String, String)], from_table: FromTable<S>, at_least: usize)
where
    S: FromArgMatches + PartialEq + Default + std::fmt::Debug,
{
    let longs: Vec<String> = command.get_arguments().filter_map(|a| a.get_long().map(String::from)).collect();
    assert!(longs.len() >= at_least, "{longs:?}");
    let arg = |long: &str, flag: &str| if flag.is_empty() { format!("--{long}") } else { format!("--{long}={flag}") };
    for long in &longs {
        let (_, flag, toml) =
            samples.iter().find(|(l, _, _)| l == long).unwrap_or_else(|| panic!("no sample for --{long}: add one to tests/keys.toml"));
        let cli: S = from_flags(&command, &[arg(long, flag)]);
        assert_eq!(cli, from_toml(from_table, &format!("{} = {toml}", key_of(long))), "--{long} and the scene key {}", key_of(long));
        assert_ne!(cli, S::default(), "--{long}'s sample must differ from the default");
    }
    let args: Vec<String> = samples.iter().map(|(l, f, _)| arg(l, f)).collect();
    let text: String = samples.iter().map(|(l, _, t)| format!("{} = {t}\n", key_of(l))).collect();
    assert_eq!(from_flags::<S>(&command, &args), from_toml(from_table, &text));
}

/// Every value-taking flag of `command` and its scene key take and refuse each of `texts`
/// alike, in the same words (clap's first line, `error: ` left off); returns the comparisons.
fn keys_refuse_what_flags_refuse<S>(command: clap::Command, texts: &[&str], from_table: FromTable<S>) -> usize
where
    S: FromArgMatches + PartialEq + std::fmt::Debug,
{
    let mut compared = 0;
    for arg in command.get_arguments().filter(|a| a.get_action().takes_values()) {
        let long = arg.get_long().unwrap();
        for t in texts {
            let flag = command.clone().try_get_matches_from([format!("--{long}={t}")]);
            let table = BTreeMap::from([(key_of(long), toml::Value::String(t.to_string()))]);
            match (flag, from_table(&table, &Origin::Flags)) {
                (Ok(m), Ok(spec)) => assert_eq!(S::from_arg_matches(&m).unwrap(), spec, "--{long}={t}"),
                (Err(e), Err(s)) => {
                    let rendered = e.render().to_string();
                    let first = rendered.lines().next().unwrap_or_default();
                    assert_eq!(s.to_string(), format!("--{long}: {}", first.strip_prefix("error: ").unwrap_or(first)), "--{long}={t}");
                }
                (f, s) => panic!("--{long}={t}: the flag gives {:?}, the scene key {:?}", f.map(|_| ()), s.map(|_| ())),
            }
            compared += 1;
        }
    }
    compared
}

#[test]
fn every_bake_setting_is_a_scene_key_of_the_same_name_and_meaning() {
    flags_and_keys_agree::<JobSpec>(spec_command(), &[samples("bake"), samples("maps"), samples("textures")].concat(), spec_from_table, 40);
}

/// The scene door parses without clap; every flag's key must take and refuse what the flag
/// takes and refuses, in the same words.
#[test]
fn every_scene_key_takes_and_refuses_what_its_flag_does_in_the_same_words() {
    let texts = ["x", "-1", "0", "1,2", "1,2,3", "99999999999", "nan", "1e39", "+2", "sphere", "bc5-snorm", "Sobel", "r.png,strength=x"];
    let compared = keys_refuse_what_flags_refuse::<JobSpec>(spec_command(), &texts, spec_from_table);
    assert!(compared > 400, "{compared}");
}

#[test]
fn a_scene_key_with_a_bad_value_names_the_key_and_a_boolean_is_a_switch() {
    let table: BTreeMap<String, toml::Value> = toml::from_str("kernel = \"sobbel\"").unwrap();
    let e = spec_from_table(&table, &Origin::Flags).unwrap_err().to_string();
    assert!(e.starts_with("--kernel: ") && e.contains("sobbel"), "{e}");
    let table: BTreeMap<String, toml::Value> = toml::from_str("invert = 1").unwrap();
    assert!(spec_from_table(&table, &Origin::Flags).unwrap_err().to_string().contains("true or false"));
    assert_eq!(from_toml(spec_from_table, "invert = false"), JobSpec::default());
}

fn job(spec: &JobSpec) -> bumpbake::job::Job {
    resolve(spec, PathBuf::from("h.png"), "h.png".into(), &Origin::Flags).unwrap()
}

#[test]
fn the_cache_key_is_canonical_versioned_and_changes_with_every_setting() {
    let base = JobSpec { output: vec!["n.png".into()], ..Default::default() };
    // Pinned: the serialization's shape is part of the cache format (bump KEY_VERSION to change it).
    assert_eq!(
        canonical(&job(&base)),
        r#"{"decode":{"channel":"Luma","invert":false,"srgb":false},"encode":{"bits":"Sixteen","compression":"Zip","depth":"F16","png_compression":"Fast"},"mesh":null,"outputs":[{"content":"normal_png","name":"n.png"}],"preview":null,"replace_nonfinite":null,"settings":{"green":"Up","kernel":"Sobel","scale":{"x":1.0,"y":1.0},"surface":{"Flat":{"p_s":[1.0,0.0,0.0],"p_t":[0.0,1.0,0.0]}},"uv":{"offset":[0.0,0.0],"rotate_deg":0.0,"scale":[1.0,1.0]},"wrap_u":"Clamp","wrap_v":"Clamp"},"version":2}"#
    );
    let key = job_key(&job(&base));
    assert_eq!(key, job_key(&job(&base.clone())), "the same job, the same key");
    assert_eq!(key.len(), 64);
    let changed = [
        JobSpec { strength: Some(1.5), ..base.clone() },
        JobSpec { kernel: Some(bumpbake::Kernel::Scharr), ..base.clone() },
        JobSpec { textures: TextureSpec { bits: Some(bumpbake::io::PngBits::Eight), ..TextureSpec::default() }, ..base.clone() },
        JobSpec { invert: true, ..base.clone() },
        JobSpec { wrap_v: Some(bumpbake::Wrap::Repeat), ..base.clone() },
        JobSpec { output: vec!["m.png".into()], ..base.clone() },
        JobSpec { preview: Some("p.png".into()), ..base.clone() },
        JobSpec { output: vec!["n.dds".into()], ..base.clone() },
    ];
    // Texture settings are keyed: each one changes a texture job's key.
    let textures = TextureSpec { roughness: Some("r.png".into()), ..TextureSpec::default() };
    let texture = JobSpec { output: vec!["n.ktx2".into()], textures: textures.clone(), ..base.clone() };
    let texture_key = job_key(&job(&texture));
    let variants = [
        JobSpec { textures: TextureSpec { format: Some(bumpbake::io::TextureFormat::Rgba8), ..textures.clone() }, ..texture.clone() },
        JobSpec { textures: TextureSpec { mips: Some(3), ..textures.clone() }, ..texture.clone() },
        JobSpec { textures: TextureSpec { zstd: Some(5), ..textures.clone() }, ..texture.clone() },
        JobSpec { textures: TextureSpec { mip_normals: Some(bumpbake::MipNormals::Slope), ..textures.clone() }, ..texture.clone() },
        JobSpec { textures: TextureSpec { base_roughness: Some(0.5), ..textures.clone() }, ..texture.clone() },
        JobSpec { roughness_in: Some("rough.png".into()), ..texture.clone() },
    ];
    for spec in &variants {
        assert_ne!(job_key(&job(spec)), texture_key, "{spec:?}");
    }
    for spec in &changed {
        assert_ne!(job_key(&job(spec)), key, "{spec:?}");
    }
    // The input's path is not part of the key (its bytes are fingerprinted apart).
    let elsewhere = resolve(&base, PathBuf::from("/elsewhere/h.png"), "h.png".into(), &Origin::Flags).unwrap();
    assert_eq!(job_key(&elsewhere), key);
}

fn write_scene(dir: &Path) {
    common::write_gray16(&dir.join("h.png"), 8, 8, &(0..64).map(|i| i * 1000).collect::<Vec<u16>>());
    std::fs::write(
        dir.join("s.toml"),
        "[defaults]\noutput_dir = \"out\"\nstrength = 2.0\n\n[[job]]\ninput = \"h.png\"\noutputs = [\"normal_png\"]\n",
    )
    .unwrap();
}

#[test]
fn the_cache_key_ignores_where_the_scene_is_and_when_it_is_read() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    write_scene(a.path());
    write_scene(b.path());
    let key = |dir: &Path| job_key(Scene::load(&dir.join("s.toml")).unwrap().jobs[0].bake().unwrap());
    let first = key(a.path());
    std::thread::sleep(std::time::Duration::from_millis(20));
    assert_eq!(first, key(b.path()), "the same scene in another folder, read later");
    std::fs::write(
        a.path().join("s.toml"),
        "[defaults]\noutput_dir = \"out\"\nstrength = 2.5\n\n[[job]]\ninput = \"h.png\"\noutputs = [\"normal_png\"]\n",
    )
    .unwrap();
    assert_ne!(first, key(a.path()), "a changed setting");
}

/// A scene whose jobs read files beside their input: a mesh, a masked layer, a packed channel.
fn write_scene_with_files(dir: &Path) {
    write_scene(dir);
    for name in ["layer.png", "mask.png", "metal.png"] {
        common::write_gray16(&dir.join(name), 8, 8, &[30000; 64]);
    }
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cube.obj"), dir.join("cube.obj")).unwrap();
    std::fs::write(
        dir.join("s.toml"),
        "[defaults]\noutput_dir = \"out\"\n\n[[job]]\ninput = \"h.png\"\nmesh = \"cube.obj\"\nnormal_png = \"{stem}_m.png\"\noutputs = [\"normal_png\"]\n\
         [[job.layer]]\ninput = \"layer.png\"\nmask = \"mask.png\"\nstrength = 2\n\n\
         [[job]]\ninput = \"h.png\"\nao = \"{stem}_ao.png\"\npack = [\"orm.png=r:ao,g:metal.png:r,b:0.5\"]\noutputs = [\"normal_png\"]\n",
    )
    .unwrap();
}

#[test]
fn the_cache_key_ignores_where_the_files_a_job_reads_beside_its_input_are() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    write_scene_with_files(a.path());
    write_scene_with_files(b.path());
    let keys =
        |scene: &Path| -> Vec<String> { Scene::load(scene).unwrap().jobs.iter().map(|j| job_key(j.bake().unwrap())).collect::<Vec<_>>() };
    let first = keys(&a.path().join("s.toml"));
    assert_eq!(first.len(), 2);
    assert_eq!(first, keys(&b.path().join("s.toml")), "the same scene in another folder");
    // Read through another path to the same folder (relative, with a detour).
    let detour = a.path().join("out").join("..").join("s.toml");
    std::fs::create_dir_all(a.path().join("out")).unwrap();
    assert_eq!(first, keys(&detour), "the same scene read by another path");
}

#[test]
fn a_scene_job_writes_the_bytes_bake_writes_with_the_same_settings() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let mut rng = common::Rng(7);
    let samples: Vec<u16> = (0..48 * 40).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    common::write_gray16(&dir.join("h.png"), 48, 40, &samples);
    let settings = [
        ("kernel", "\"scharr\"", "scharr"),
        ("strength", "3.5", "3.5"),
        ("wrap_u", "\"repeat\"", "repeat"),
        ("tangent_s", "[1, 0.2, 0]", "1,0.2,0"),
        ("bits", "8", "8"),
        ("invert", "true", ""),
    ];
    let mut toml =
        String::from("[defaults]\noutput_dir = \"out\"\n\n[[job]]\ninput = \"h.png\"\noutputs = [\"normal_png\", \"derivatives\"]\n");
    let mut args: Vec<String> = ["bake", "h.png", "-o", "n.png", "--derivatives", "d.exr"].map(String::from).to_vec();
    for (key, value, flag) in settings {
        toml.push_str(&format!("{key} = {value}\n"));
        args.push(format!("--{}", key.replace('_', "-")));
        if !flag.is_empty() {
            args.push(flag.into());
        }
    }
    std::fs::write(dir.join("s.toml"), toml).unwrap();
    let Some(mut cmd) = common::cli() else { return };
    let out = cmd.args(&args).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = common::cli().unwrap().args(["batch", "s.toml", "-q"]).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read(dir.join("n.png")).unwrap() == std::fs::read(dir.join("out/h_n.png")).unwrap());
    assert!(std::fs::read(dir.join("d.exr")).unwrap() == std::fs::read(dir.join("out/h_d.exr")).unwrap());
}

// ---- Transfer jobs: `bumpbake transfer`'s flags are scene keys of the same names.

#[test]
fn every_transfer_setting_is_a_scene_key_of_the_same_name_and_meaning() {
    flags_and_keys_agree::<TransferSpec>(
        transfer_command(),
        &[samples("transfer"), samples("textures")].concat(),
        transfer_spec_from_table,
        34,
    );
}

#[test]
fn every_transfer_scene_key_takes_and_refuses_what_its_flag_does_in_the_same_words() {
    let texts = ["x", "-1", "0", "1,2", "2", "nan", "1e39", "64", "5", "0x4", "16384x2", "name", "object", "f16", "bc5", "down"];
    let compared = keys_refuse_what_flags_refuse::<TransferSpec>(transfer_command(), &texts, transfer_spec_from_table);
    assert!(compared > 300, "{compared}");
}

// ---- Height jobs: `bumpbake height`'s flags are scene keys of the same names.

#[test]
fn every_height_setting_is_a_scene_key_of_the_same_name_and_meaning() {
    flags_and_keys_agree::<HeightSpec>(height_command(), &[samples("height"), samples("maps")].concat(), height_spec_from_table, 15);
}

#[test]
fn every_height_scene_key_takes_and_refuses_what_its_flag_does_in_the_same_words() {
    let texts = ["x", "-1", "0", "1,2", "1e-6", "2", "nan", "1e39", "+2", "sphere", "f16", "Sobel", "repeat", "down"];
    let compared = keys_refuse_what_flags_refuse::<HeightSpec>(height_command(), &texts, height_spec_from_table);
    assert!(compared > 150, "{compared}");
}

fn write(dir: &Path, name: &str, text: &str) {
    std::fs::write(dir.join(name), text).unwrap();
}

#[test]
fn a_height_job_takes_only_height_settings_and_its_outputs_are_heights() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    common::write_gray16(&dir.join("n.png"), 8, 8, &[32768; 64]);
    let error = |toml: &str| {
        write(dir, "s.toml", toml);
        Scene::load(&dir.join("s.toml")).unwrap_err().to_string()
    };
    let e = error("[[job]]\ninput = \"n.png\"\noutputs = [\"height_exr\"]\nmips = 3\n");
    assert!(e.contains("mips") && e.contains("not a setting of a height job"), "{e}");
    let e = error("[[job]]\ninput = \"n.png\"\noutputs = [\"normal_png\"]\ntolerance = 1e-6\n");
    assert!(e.contains("tolerance") && e.contains("height_exr"), "{e}");
    let e = error("[[job]]\ninput = \"n.png\"\noutputs = [\"height_exr\", \"normal_png\"]\n");
    assert!(e.contains("separate jobs"), "{e}");
    let e = error("[[job]]\ninput = \"n.png\"\noutputs = [\"height_png\"]\nheight_png = \"{stem}.exr\"\n");
    assert!(e.contains(".png"), "{e}");
    let e = error("[[job]]\ninput = \"n.png\"\noutputs = [\"height_exr\"]\nsurface = \"sphere\"\n");
    assert!(e.contains("tangent frame") && e.contains("surface"), "{e}");
    // [defaults] serve each job with the settings of its kind.
    write(
        dir,
        "s.toml",
        "[defaults]\nmips = 3\ntolerance = 1e-6\nstrength = 2\n\n[[job]]\ninput = \"n.png\"\noutputs = [\"height_exr\"]\nresidual = \"{stem}_res.exr\"\n",
    );
    let scene = Scene::load(&dir.join("s.toml")).unwrap();
    let Task::Height(job) = &scene.jobs[0].task else { panic!("a height job") };
    assert_eq!((job.tolerance, job.scale.x), (1e-6, 2.0));
    assert_eq!(scene.jobs[0].names(), ["n_h.exr", "n_res.exr"]);
}

#[test]
fn a_scene_height_job_writes_what_height_writes_and_is_skipped_when_up_to_date() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let (w, h) = (40u32, 32u32);
    let mut rng = common::Rng(11);
    let heights: Vec<u16> = (0..w * h).map(|_| (rng.next_f64() * 65535.0) as u16).collect();
    common::write_gray16(&dir.join("src.png"), w, h, &heights);
    let mask: Vec<u16> = (0..w * h).map(|i| if (i % w) < 30 { 65535 } else { 0 }).collect();
    common::write_gray16(&dir.join("n_mask.png"), w, h, &mask);
    let Some(mut cmd) = common::cli() else { return };
    let baked = cmd.args(["bake", "src.png", "-o", "n.png", "--kernel", "central", "--strength", "2", "--wrap-u", "repeat"]);
    assert!(baked.current_dir(dir).status().unwrap().success());
    let flags =
        ["--kernel", "central", "--strength", "2", "--wrap-u", "repeat", "--tolerance", "1e-6", "--bits", "8", "--mask", "n_mask.png"];
    let mut args: Vec<&str> = vec!["height", "n.png", "-o", "h.exr", "-o", "h.png", "--residual", "r.exr"];
    args.extend(flags);
    let out = common::cli().unwrap().args(&args).current_dir(dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scene = "[defaults]\noutput_dir = \"out\"\nkernel = \"central\"\nstrength = 2\n\n[[job]]\ninput = \"n.png\"\n\
                 outputs = [\"height_exr\", \"height_png\"]\nwrap_u = \"repeat\"\ntolerance = 1e-6\nbits = 8\n\
                 mask = \"{stem}_mask.png\"\nresidual = \"{stem}_r.exr\"\njson = \"{stem}.json\"\n";
    write(dir, "s.toml", scene);
    let batch = || {
        let out = common::cli().unwrap().args(["batch", "s.toml", "-q", "--json", "report.json"]).current_dir(dir).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let report: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
        report["jobs"][0]["status"].as_str().unwrap().to_string()
    };
    assert_eq!(batch(), "baked");
    for (cli, scene) in [("h.exr", "out/n_h.exr"), ("h.png", "out/n_h.png"), ("r.exr", "out/n_r.exr")] {
        assert!(std::fs::read(dir.join(cli)).unwrap() == std::fs::read(dir.join(scene)).unwrap(), "{cli} and {scene}");
    }
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("out/n.json")).unwrap()).unwrap();
    assert!(json["iterations"].as_u64().unwrap() > 0 && json["mask"].as_str().unwrap().ends_with("n_mask.png"), "{json}");
    assert_eq!(batch(), "skipped", "nothing changed");
    write(dir, "s.toml", &scene.replace("tolerance = 1e-6", "tolerance = 1e-5"));
    assert_eq!(batch(), "baked", "a changed setting");
    common::write_gray16(&dir.join("n_mask.png"), w, h, &vec![65535; (w * h) as usize]);
    assert_eq!(batch(), "baked", "a changed mask");
}

#[test]
fn a_height_job_whose_input_is_no_normal_map_fails_before_the_device_opens() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    common::write_gray16(&dir.join("gray.png"), 8, 8, &[1000; 64]);
    write(dir, "s.toml", "[[job]]\ninput = \"gray.png\"\noutputs = [\"height_exr\"]\n");
    let Some(mut cmd) = common::cli() else { return };
    let out = cmd.args(["batch", "s.toml", "-q", "--json", "report.json"]).current_dir(dir).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    let job = &report["jobs"][0];
    assert_eq!(job["status"], "failed");
    assert!(job["error"].as_str().unwrap().contains("is not a normal map"), "{job}");
    assert!(report["device"].is_null(), "no device is opened for a job that cannot run: {report}");
    assert!(!dir.join("gray_h.exr").exists());
}
