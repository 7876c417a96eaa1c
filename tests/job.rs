//! The job layer: a scene key and its flag are one setting (generated from the one `JobSpec`),
//! the cache key is canonical, and a scene job writes what `bake` with the same settings writes.

mod common;

use bumpbake::batch::Scene;
use bumpbake::job::{canonical, job_key, key_of, resolve, spec_command, spec_from_table, JobSpec, Origin};
use clap::FromArgMatches;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A sample of every flag of `JobSpec`: its long name, its text on the command line and the same
/// value in TOML. Values differ from the defaults, so a setting that went missing would show.
const SAMPLES: &[(&str, &str, &str)] = &[
    ("output", "n.png", r#"["n.png"]"#),
    ("derivatives", "d.exr", r#""d.exr""#),
    ("preview", "p.png", r#""p.png""#),
    ("kernel", "scharr", r#""scharr""#),
    ("strength", "3.4028235e38", "3.4028235e38"),
    ("texel-size", "0.01,0.02", "[0.01, 0.02]"),
    ("height-range", "-0.5", "-0.5"),
    ("surface", "sphere", r#""sphere""#),
    ("radius", "2.5", "2.5"),
    ("tangent-s", "1,0,0.5", "[1, 0, 0.5]"),
    ("tangent-t", "0,2,0", "[0, 2, 0]"),
    ("uv-scale", "2,3", "[2, 3]"),
    ("uv-offset", "0.25", "[0.25]"),
    ("uv-rotate", "-30", "-30"),
    ("wrap", "mirror", r#""mirror""#),
    ("wrap-u", "repeat", r#""repeat""#),
    ("wrap-v", "clamp", r#""clamp""#),
    ("green", "down", r#""down""#),
    ("invert", "", "true"),
    ("srgb", "", "true"),
    ("replace-nonfinite", "0.25", "0.25"),
    ("channel", "g", r#""g""#),
    ("depth", "f32", r#""f32""#),
    ("compression", "zip", r#""zip""#),
    ("bits", "8", "8"),
    ("png-compression", "high", r#""high""#),
    ("format", "bc5-snorm", r#""bc5-snorm""#),
    ("dds-legacy", "", "true"),
    ("zstd", "19", "19"),
    ("mips", "4", "4"),
    ("mip-normals", "slope", r#""slope""#),
    ("roughness", "r.dds", r#""r.dds""#),
    ("base-roughness", "0.25", "0.25"),
    ("roughness-in", "rough.png", r#""rough.png""#),
    ("mesh", "m.obj", r#""m.obj""#),
    ("space", "tangent", r#""tangent""#),
    ("padding", "3", "3"),
    ("projection", "orthographic", r#""orthographic""#),
    ("view-from", "1,2,3", "[1, 2, 3]"),
    ("fov", "50", "50"),
    ("view", "sphere", r#""sphere""#),
    ("preview-size", "300", "300"),
    ("light", "1,1,1", "[1, 1, 1]"),
    ("light-colour", "1,0.5,0.25", "[1, 0.5, 0.25]"),
    ("albedo", "0.5,0.5,0.5", "[0.5, 0.5, 0.5]"),
    ("ambient", "0.2", "0.2"),
    ("specular", "0.1", "0.1"),
    ("shininess", "12", "12"),
    ("yaw", "45", "45"),
    ("layer", "rock.png,strength=2,uv_scale=8,4", r#"["rock.png,strength=2,uv_scale=8,4"]"#),
];

fn from_flags(args: &[String]) -> JobSpec {
    let matches = spec_command().try_get_matches_from(args).unwrap_or_else(|e| panic!("{args:?}: {e}"));
    JobSpec::from_arg_matches(&matches).unwrap()
}

fn from_toml(text: &str) -> JobSpec {
    let table: BTreeMap<String, toml::Value> = toml::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}"));
    spec_from_table(&table, &Origin::Flags).unwrap_or_else(|e| panic!("{text}: {e}"))
}

#[test]
fn every_bake_setting_is_a_scene_key_of_the_same_name_and_meaning() {
    let longs: Vec<String> = spec_command().get_arguments().filter_map(|a| a.get_long().map(String::from)).collect();
    assert!(longs.len() >= 40, "{longs:?}");
    for long in &longs {
        let &(_, flag, toml) = SAMPLES.iter().find(|(l, _, _)| l == long).unwrap_or_else(|| panic!("no sample for --{long}: add one"));
        let args = if flag.is_empty() { vec![format!("--{long}")] } else { vec![format!("--{long}={flag}")] };
        let cli = from_flags(&args);
        let scene = from_toml(&format!("{} = {toml}", key_of(long)));
        assert_eq!(cli, scene, "--{long} and the scene key {}", key_of(long));
        assert_ne!(cli, JobSpec::default(), "--{long}'s sample must differ from the default");
    }
    // All of them at once, as one scene table and one command line.
    let args: Vec<String> = SAMPLES.iter().map(|(l, f, _)| if f.is_empty() { format!("--{l}") } else { format!("--{l}={f}") }).collect();
    let text: String = SAMPLES.iter().map(|(l, _, t)| format!("{} = {t}\n", key_of(l))).collect();
    assert_eq!(from_flags(&args), from_toml(&text));
}

/// The scene door parses without clap; every flag's key must take and refuse what the flag
/// takes and refuses, in the same words (clap's first line, `error: ` left off).
#[test]
fn every_scene_key_takes_and_refuses_what_its_flag_does_in_the_same_words() {
    let command = spec_command();
    let texts = ["x", "-1", "0", "1,2", "1,2,3", "99999999999", "nan", "1e39", "+2", "sphere", "bc5-snorm", "Sobel", "r.png,strength=x"];
    let mut compared = 0;
    for arg in command.get_arguments().filter(|a| a.get_action().takes_values()) {
        let long = arg.get_long().unwrap();
        for t in texts {
            let flag = command.clone().try_get_matches_from([format!("--{long}={t}")]);
            let mut table = BTreeMap::new();
            table.insert(key_of(long), toml::Value::String(t.to_string()));
            let scene = spec_from_table(&table, &Origin::Flags);
            match (flag, scene) {
                (Ok(m), Ok(spec)) => assert_eq!(JobSpec::from_arg_matches(&m).unwrap(), spec, "--{long}={t}"),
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
    assert!(compared > 400, "{compared}");
}

#[test]
fn a_scene_key_with_a_bad_value_names_the_key_and_a_boolean_is_a_switch() {
    let table: BTreeMap<String, toml::Value> = toml::from_str("kernel = \"sobbel\"").unwrap();
    let e = spec_from_table(&table, &Origin::Flags).unwrap_err().to_string();
    assert!(e.starts_with("--kernel: ") && e.contains("sobbel"), "{e}");
    let table: BTreeMap<String, toml::Value> = toml::from_str("invert = 1").unwrap();
    assert!(spec_from_table(&table, &Origin::Flags).unwrap_err().to_string().contains("true or false"));
    assert_eq!(from_toml("invert = false"), JobSpec::default());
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
        r#"{"decode":{"channel":"Luma","invert":false,"srgb":false},"encode":{"bits":"Sixteen","compression":"Piz","depth":"F16","png_compression":"Fast"},"mesh":null,"outputs":[{"content":"normal_png","name":"n.png"}],"preview":null,"replace_nonfinite":null,"settings":{"green":"Up","kernel":"Sobel","scale":{"x":1.0,"y":1.0},"surface":{"Flat":{"p_s":[1.0,0.0,0.0],"p_t":[0.0,1.0,0.0]}},"uv":{"offset":[0.0,0.0],"rotate_deg":0.0,"scale":[1.0,1.0]},"wrap_u":"Clamp","wrap_v":"Clamp"},"version":1}"#
    );
    let key = job_key(&job(&base));
    assert_eq!(key, job_key(&job(&base.clone())), "the same job, the same key");
    assert_eq!(key.len(), 64);
    let changed = [
        JobSpec { strength: Some(1.5), ..base.clone() },
        JobSpec { kernel: Some(bumpbake::Kernel::Scharr), ..base.clone() },
        JobSpec { bits: Some(bumpbake::io::PngBits::Eight), ..base.clone() },
        JobSpec { invert: true, ..base.clone() },
        JobSpec { wrap_v: Some(bumpbake::Wrap::Repeat), ..base.clone() },
        JobSpec { output: vec!["m.png".into()], ..base.clone() },
        JobSpec { preview: Some("p.png".into()), ..base.clone() },
        JobSpec { output: vec!["n.dds".into()], ..base.clone() },
    ];
    // Texture settings are keyed: each one changes a texture job's key.
    let texture = JobSpec { output: vec!["n.ktx2".into()], roughness: Some("r.png".into()), ..base.clone() };
    let texture_key = job_key(&job(&texture));
    let variants = [
        JobSpec { format: Some(bumpbake::io::TextureFormat::Rgba8), ..texture.clone() },
        JobSpec { mips: Some(3), ..texture.clone() },
        JobSpec { zstd: Some(5), ..texture.clone() },
        JobSpec { mip_normals: Some(bumpbake::io::MipNormals::Slope), ..texture.clone() },
        JobSpec { base_roughness: Some(0.5), ..texture.clone() },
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
    let key = |dir: &Path| job_key(&Scene::load(&dir.join("s.toml")).unwrap().jobs[0].job);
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
