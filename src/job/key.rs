//! The up-to-date key of a job: a canonical, versioned serialization of everything that decides
//! its output bytes, hashed. Objects are written with their keys sorted and numbers in serde's
//! shortest round-trip form, so the key depends on the resolved values only: not on `Debug`,
//! field order, the scene's location, the host or the time.

use super::height::HeightJob;
use super::resolve::Job;
use serde_json::Value;

/// Bumped whenever the serialization below changes meaning. 2: the mesh, the layers' files
/// and the packs' files are keyed by their contents alone (the cache fingerprints them), not by
/// their paths, which moved with the scene's folder.
pub const KEY_VERSION: u32 = 2;

/// The canonical text of what decides a job's outputs, less its input bytes (which the cache
/// fingerprints on their own, with the mesh's, the layers' and the packs' files, in order):
/// settings, decoding, encoding, outputs by name and content, the preview, the mesh's settings,
/// the texture outputs', AO's and curvature's settings, each layer's settings and whether it is
/// masked, and each pack's sources (a file's by its channel). No path is in it: the same scene
/// in another folder, or read from another one, has the same keys.
pub fn canonical(job: &Job) -> String {
    let outputs: Vec<Value> = job.outputs.iter().map(|o| serde_json::json!({ "name": o.name, "content": o.content })).collect();
    let mesh = job.mesh.as_ref().map(|m| serde_json::json!({ "job": m.job, "view": m.view }));
    let mut value = serde_json::json!({
        "version": KEY_VERSION,
        "settings": job.settings,
        "decode": job.decode,
        "replace_nonfinite": job.replace_nonfinite,
        "encode": job.encode,
        "outputs": outputs,
        "preview": job.preview,
        "mesh": mesh,
    });
    // Only jobs with texture outputs (or layers) have the key, so the others keep theirs.
    if let (Some(t), Value::Object(map)) = (&job.texture, &mut value) {
        map.insert("texture".into(), serde_json::json!(t));
    }
    // Likewise AO and curvature, only where written.
    if let (Some(a), Value::Object(map)) = (&job.ao, &mut value) {
        map.insert("ao".into(), serde_json::json!(a));
    }
    if let (Some(c), Value::Object(map)) = (&job.curvature, &mut value) {
        map.insert("curvature".into(), serde_json::json!(c));
    }
    if let (false, Value::Object(map)) = (job.packs.is_empty(), &mut value) {
        let packs: Vec<Value> =
            job.packs.iter().map(|p| serde_json::json!(p.channels.iter().map(pack_source).collect::<Vec<_>>())).collect();
        map.insert("packs".into(), Value::Array(packs));
    }
    if let (false, Value::Object(map)) = (job.layers.is_empty(), &mut value) {
        let layers: Vec<Value> = job
            .layers
            .iter()
            .map(|l| serde_json::json!({ "decode": l.decode, "settings": l.settings, "mask": l.mask.is_some() }))
            .collect();
        map.insert("layers".into(), Value::Array(layers));
    }
    let mut out = String::new();
    write_sorted(&value, &mut out);
    out
}

/// A pack's source in the key: a file's by its channel alone (its bytes are fingerprinted).
fn pack_source(source: &super::pack::spec::PackSource) -> String {
    match source {
        super::pack::spec::PackSource::File(_, _, channel) => format!("file:{channel}"),
        other => other.name(),
    }
}

/// The key: BLAKE3 of bumpbake's version, the digest of its shaders' SPIR-V and [`canonical`],
/// in hex.
pub fn job_key(job: &Job) -> String {
    hashed(&canonical(job))
}

/// The canonical text of what decides a height job's files, less its input bytes (the normal
/// map and the mask, which the cache fingerprints): the solve's settings, the encodings, and
/// each file by its name (`names`: the heights, then the residual and the JSON where written).
pub fn height_canonical(job: &HeightJob, names: &[String]) -> String {
    let mut value = serde_json::json!({
        "version": KEY_VERSION,
        "pass": "height",
        "kernel": job.kernel,
        "scale": job.scale,
        "wraps": job.wraps,
        "green": job.green,
        "mask": job.mask.is_some(),
        "depth": job.depth,
        "bits": job.bits,
        "replace_nonfinite": job.replace_nonfinite,
        "tolerance": job.tolerance,
        "formats": job.outputs.iter().map(|(_, f)| f).collect::<Vec<_>>(),
        "residual": job.residual.is_some(),
        "json": job.json.is_some(),
        "files": names,
    });
    // AO and curvature only where written, so other jobs keep their keys.
    if let (Some((_, c, s)), Value::Object(map)) = (&job.ao, &mut value) {
        map.insert("ao".into(), serde_json::json!({ "content": c, "settings": s }));
    }
    if let (Some((_, c, s)), Value::Object(map)) = (&job.curvature, &mut value) {
        map.insert("curvature".into(), serde_json::json!({ "content": c, "settings": s }));
    }
    let mut out = String::new();
    write_sorted(&value, &mut out);
    out
}

/// The canonical text of what decides a transfer's files, less the meshes' bytes (the cache
/// fingerprints the low mesh, each high part and the cage): the pass's settings (the
/// distances as given: relative ones follow the high mesh, whose bytes are fingerprinted), the
/// files as a bake's [`canonical`] has them, and each file by its name (`names`).
pub fn transfer_canonical(plan: &super::transfer::TransferPlan, names: &[String]) -> String {
    let value = serde_json::json!({
        "version": KEY_VERSION,
        "pass": "transfer",
        "job": plan.job,
        "size": plan.size,
        "front": plan.front,
        "back": plan.back,
        "match": plan.match_names,
        "cage": plan.cage.is_some(),
        "map_distances": plan.map_distances,
        "high_parts": plan.high.len(),
        "files": canonical(&plan.files),
        "names": names,
    });
    let mut out = String::new();
    write_sorted(&value, &mut out);
    out
}

/// A transfer's key, as [`job_key`] is a bake's.
pub fn transfer_key(plan: &super::transfer::TransferPlan, names: &[String]) -> String {
    hashed(&transfer_canonical(plan, names))
}

/// A height job's key, as [`job_key`] is a bake's.
pub fn height_key(job: &HeightJob, names: &[String]) -> String {
    hashed(&height_canonical(job, names))
}

/// BLAKE3 of bumpbake's version, its shaders' digest and `canonical`, in hex.
fn hashed(canonical: &str) -> String {
    // The shaders are the same for every job: hashed once per process.
    static SHADERS: std::sync::OnceLock<blake3::Hash> = std::sync::OnceLock::new();
    let shaders = SHADERS.get_or_init(|| {
        let mut h = blake3::Hasher::new();
        for spirv in crate::shaders::ALL {
            h.update(&(spirv.len() as u64).to_le_bytes());
            h.update(spirv);
        }
        h.finalize()
    });
    let mut h = blake3::Hasher::new();
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.update(shaders.as_bytes());
    h.update(canonical.as_bytes());
    h.finalize().to_hex().to_string()
}

/// JSON with every object's keys in sorted order, whatever map serde_json was built with.
fn write_sorted(v: &Value, out: &mut String) {
    match v {
        Value::Object(map) => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(k.clone()).to_string());
                out.push(':');
                write_sorted(&map[k], out);
            }
            out.push('}');
        }
        Value::Array(items) => {
            out.push('[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_sorted(item, out);
            }
            out.push(']');
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}
